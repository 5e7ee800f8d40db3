#pragma once
// Strict reading of YAML mappings: every key must be known, appear once and
// carry a value of the right type and range; every complaint names
// FILE:LINE:COL. yaml-cpp itself accepts duplicate keys and ignores unknown
// ones, which is exactly what a parameter file must not do.
//
// A reader throws at its first complaint, or, given Diagnostics, collects
// every complaint of the document and goes on with the key's default, so
// that a file's errors come all at once, as a compiler reports them.

#include <yaml-cpp/yaml.h>

#include <limits>
#include <string>
#include <vector>

#include "plant/input_error.hpp"

namespace nmpc {

// Closed or open numeric interval used to validate a value.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static Range Positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range NonNegative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
  static Range Closed(double lo, double hi) { return {lo, hi, false, false}; }
  bool Contains(double v) const;
  // A value inside the range (0 when it is): what a collecting reader
  // carries on with after a complaint about a required number.
  double Inside() const;
  std::string Describe() const;
};

// Loads a YAML document from a file; syntax errors become InputError.
YAML::Node LoadYamlFile(const std::string& path);
// Same, from text (tests, --set overrides); `name` stands in for the file.
YAML::Node LoadYamlString(const std::string& text, const std::string& name);

SourceLocation LocationOf(const YAML::Node& node, const std::string& file);

// Values put into a document from elsewhere (a command line's --set): their
// errors name where they came from instead of a line in the file.
struct InjectedValue {
  YAML::Node node;
  std::string origin;  // e.g. "--set controller.horizon=80"
};
using InjectedValues = std::vector<InjectedValue>;

// The complaints about one document (and the files it names), collected
// while it is read.
class Diagnostics {
 public:
  void Add(const SourceLocation& where, const std::string& what);
  // Every complaint of `e` (an InputError may carry several).
  void Add(const InputError& e);
  bool empty() const { return all_.empty(); }
  size_t size() const { return all_.size(); }
  // Throws InputError with every complaint once, in file order: the files
  // in the order of their first complaint, each by line and column (a
  // complaint without a line first), ties in the order they were added.
  void ThrowIfAny() const;

 private:
  std::vector<Diagnostic> all_;
};

// The name in `known` nearest to `name` by edit distance (a swap of two
// neighbours counts as one edit), when it is close enough to be a
// misspelling: at most max(1, size / 3) edits, or equal but for case;
// empty when none is.
std::string NearestName(const std::string& name, const std::vector<std::string>& known);

class MapReader {
 public:
  // `path` is the dotted key path of this mapping, for messages ("cart").
  // With `diagnostics`, complaints go there instead of being thrown, and so
  // do those of the readers made from this one (Child).
  MapReader(const YAML::Node& node, std::string file, std::string path,
            const InjectedValues* injected = nullptr, Diagnostics* diagnostics = nullptr);

  bool Has(const std::string& key) const;
  double Number(const std::string& key, Range range);  // required
  double Number(const std::string& key, double fallback, Range range);
  int Integer(const std::string& key, int fallback, int lo, int hi);
  bool Flag(const std::string& key, bool fallback);
  std::string Text(const std::string& key, const std::string& fallback);
  std::string Choice(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& allowed);
  MapReader Child(const std::string& key);  // required mapping
  // Node of a key that is present (Has(key) must hold); marks it consumed.
  YAML::Node Raw(const std::string& key);
  SourceLocation LocationOfKey(const std::string& key) const;
  SourceLocation location() const { return Locate(node_); }
  SourceLocation Locate(const YAML::Node& node) const;
  const std::string& file() const { return file_; }
  std::string KeyPath(const std::string& key) const;

  // Reports every key that no getter asked for, with the nearest key that
  // one did ask for when the key looks like its misspelling; then, when
  // collecting, every required key that was missing and that no unknown key
  // was taken for.
  void Finish();

  // A complaint about this mapping's `key` (or the mapping itself, with an
  // empty key): thrown, or collected. Field readers report through it what
  // their own checks find.
  void Report(const InputError& e, const std::string& key = "");
  void Report(const SourceLocation& where, const std::string& what, const std::string& key = "");
  // Whether a complaint about `key` was reported (collecting readers only).
  bool Failed(const std::string& key) const;
  bool collecting() const { return diagnostics_ != nullptr; }

 private:
  struct Entry {
    std::string key;
    YAML::Node key_node;
    YAML::Node value;
    bool used = false;
  };
  Entry* Find(const std::string& key);
  const Entry* Find(const std::string& key) const;
  // The entry of `key`, if any, marked consumed; records that a getter
  // asked for `key`.
  Entry* Take(const std::string& key);
  // Reports, or defers to Finish when collecting, a missing required key.
  void Missing(const std::string& key, const std::string& what);
  double ToNumber(const Entry& e, Range range);

  YAML::Node node_;
  std::string file_;
  std::string path_;
  const InjectedValues* injected_ = nullptr;
  Diagnostics* diagnostics_ = nullptr;
  // A mapping that is not one (or is missing): its complaint is made, and
  // none about its keys follows.
  bool silent_ = false;
  std::vector<Entry> entries_;
  mutable std::vector<std::string> asked_;  // every key a getter asked for (Has too)
  std::vector<std::string> failed_;  // keys with a complaint
  std::vector<std::pair<std::string, std::string>> missing_;  // key, message
};

}  // namespace nmpc
