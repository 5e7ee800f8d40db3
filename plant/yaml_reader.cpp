#include "plant/yaml_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>

namespace nmpc {

bool Range::Contains(double v) const {
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

double Range::Inside() const {
  if (Contains(0.0)) return 0.0;
  if (std::isfinite(lo)) {
    if (!lo_open) return lo;
    return std::isfinite(hi) ? lo + (hi - lo) / 2.0 : lo + 1.0;
  }
  return hi_open ? hi - 1.0 : hi;
}

std::string Range::Describe() const {
  return fmt::format("{}{}, {}{}", lo_open ? '(' : '[', lo, hi, hi_open ? ')' : ']');
}

SourceLocation LocationOf(const YAML::Node& node, const std::string& file) {
  SourceLocation loc{file, 0, 0};
  if (node.IsDefined()) {
    const YAML::Mark m = node.Mark();
    if (m.line >= 0) {
      loc.line = m.line + 1;
      loc.column = m.column + 1;
    }
  }
  return loc;
}

YAML::Node LoadYamlString(const std::string& text, const std::string& name) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    SourceLocation loc{name, e.mark.line + 1, e.mark.column + 1};
    if (e.mark.is_null()) loc.line = loc.column = 0;
    throw InputError(loc, "YAML syntax error: " + e.msg);
  }
}

YAML::Node LoadYamlFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError({path, 0, 0}, "cannot open file");
  std::ostringstream text;
  text << in.rdbuf();
  return LoadYamlString(text.str(), path);
}

void Diagnostics::Add(const SourceLocation& where, const std::string& what) { all_.push_back({where, what}); }

void Diagnostics::Add(const InputError& e) {
  for (const Diagnostic& d : e.diagnostics()) all_.push_back(d);
}

void Diagnostics::ThrowIfAny() const {
  if (all_.empty()) return;
  std::map<std::string, size_t> file_rank;
  for (const Diagnostic& d : all_) file_rank.emplace(d.where.file, file_rank.size());
  std::vector<Diagnostic> sorted;
  for (const Diagnostic& d : all_) {
    // Each once: two scenarios of a suite may name one bad parameter file.
    const bool seen = std::any_of(sorted.begin(), sorted.end(), [&](const Diagnostic& s) {
      return s.what == d.what && s.where.file == d.where.file && s.where.line == d.where.line &&
             s.where.column == d.where.column;
    });
    if (!seen) sorted.push_back(d);
  }
  std::stable_sort(sorted.begin(), sorted.end(), [&](const Diagnostic& a, const Diagnostic& b) {
    const size_t fa = file_rank.at(a.where.file), fb = file_rank.at(b.where.file);
    if (fa != fb) return fa < fb;
    if (a.where.line != b.where.line) return a.where.line < b.where.line;
    return a.where.column < b.where.column;
  });
  throw InputError(std::move(sorted));
}

namespace {

// Optimal string alignment distance: insertions, deletions, substitutions
// and swaps of neighbours, each one edit.
size_t EditDistance(const std::string& a, const std::string& b) {
  const size_t n = a.size(), m = b.size();
  std::vector<std::vector<size_t>> d(n + 1, std::vector<size_t>(m + 1, 0));
  for (size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (size_t i = 1; i <= n; ++i) {
    for (size_t j = 1; j <= m; ++j) {
      const size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[n][m];
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool Contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

}  // namespace

std::string NearestName(const std::string& name, const std::vector<std::string>& known) {
  std::string best;
  size_t best_distance = std::max<size_t>(1, name.size() / 3) + 1;
  for (const std::string& k : known) {
    if (k == name) continue;
    if (Lower(k) == Lower(name)) return k;
    const size_t distance = EditDistance(name, k);
    if (distance < best_distance) {
      best = k;
      best_distance = distance;
    }
  }
  return best;
}

SourceLocation MapReader::Locate(const YAML::Node& node) const {
  if (injected_) {
    for (const InjectedValue& v : *injected_)
      if (v.node.is(node)) return SourceLocation{v.origin, 0, 0};
  }
  return LocationOf(node, file_);
}

MapReader::MapReader(const YAML::Node& node, std::string file, std::string path,
                     const InjectedValues* injected, Diagnostics* diagnostics)
    : node_(node), file_(std::move(file)), path_(std::move(path)), injected_(injected),
      diagnostics_(diagnostics) {
  if (!node.IsMap()) {
    Report(Locate(node), fmt::format("'{}' must be a mapping of keys to values",
                                     path_.empty() ? "document" : path_));
    silent_ = true;
    return;
  }
  for (auto it = node.begin(); it != node.end(); ++it) {
    if (!it->first.IsScalar()) {
      Report(Locate(it->first), "keys must be plain names");
      continue;
    }
    const std::string key = it->first.Scalar();
    const Entry* earlier = Find(key);
    if (earlier) {
      const SourceLocation first = Locate(earlier->key_node);
      Report(Locate(it->first),
             fmt::format("duplicate key '{}' (first given at line {})", KeyPath(key), first.line), key);
      continue;
    }
    entries_.push_back({key, it->first, it->second, false});
  }
}

void MapReader::Report(const InputError& e, const std::string& key) {
  if (!diagnostics_) throw e;
  if (!key.empty() && !Failed(key)) failed_.push_back(key);
  if (!silent_) diagnostics_->Add(e);
}

void MapReader::Report(const SourceLocation& where, const std::string& what, const std::string& key) {
  Report(InputError(where, what), key);
}

bool MapReader::Failed(const std::string& key) const { return Contains(failed_, key); }

std::string MapReader::KeyPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

MapReader::Entry* MapReader::Find(const std::string& key) {
  for (Entry& e : entries_)
    if (e.key == key) return &e;
  return nullptr;
}
const MapReader::Entry* MapReader::Find(const std::string& key) const {
  for (const Entry& e : entries_)
    if (e.key == key) return &e;
  return nullptr;
}

MapReader::Entry* MapReader::Take(const std::string& key) {
  if (!Contains(asked_, key)) asked_.push_back(key);
  Entry* e = Find(key);
  if (e) e->used = true;
  return e;
}

void MapReader::Missing(const std::string& key, const std::string& what) {
  if (!diagnostics_) throw InputError(location(), what);
  if (!Failed(key)) failed_.push_back(key);
  missing_.emplace_back(key, what);
}

bool MapReader::Has(const std::string& key) const {
  if (!Contains(asked_, key)) asked_.push_back(key);
  return Find(key) != nullptr;
}

SourceLocation MapReader::LocationOfKey(const std::string& key) const {
  const Entry* e = Find(key);
  return e ? Locate(e->value) : location();
}

// The value; after a complaint while collecting, a value inside the range.
double MapReader::ToNumber(const Entry& e, Range range) {
  const SourceLocation loc = Locate(e.value);
  if (!e.value.IsScalar()) {
    Report(loc, fmt::format("'{}' must be a number", KeyPath(e.key)), e.key);
    return range.Inside();
  }
  const std::string& s = e.value.Scalar();
  double v = 0.0;
  // yaml-cpp's conversion accepts ".nan"/".inf"; reject them explicitly.
  if (!YAML::convert<double>::decode(e.value, v)) {
    Report(loc, fmt::format("'{}' must be a number, got '{}'", KeyPath(e.key), s), e.key);
    return range.Inside();
  }
  if (!std::isfinite(v)) {
    Report(loc, fmt::format("'{}' must be finite, got '{}'", KeyPath(e.key), s), e.key);
    return range.Inside();
  }
  if (!range.Contains(v)) {
    Report(loc, fmt::format("'{}' = {} is out of range {}", KeyPath(e.key), s, range.Describe()), e.key);
    return range.Inside();
  }
  return v;
}

double MapReader::Number(const std::string& key, Range range) {
  Entry* e = Take(key);
  if (!e) {
    Missing(key, fmt::format("missing required key '{}'", KeyPath(key)));
    return range.Inside();
  }
  return ToNumber(*e, range);
}

double MapReader::Number(const std::string& key, double fallback, Range range) {
  Entry* e = Take(key);
  if (!e) return fallback;
  const double v = ToNumber(*e, range);
  return Failed(key) ? fallback : v;
}

int MapReader::Integer(const std::string& key, int fallback, int lo, int hi) {
  Entry* e = Take(key);
  if (!e) return fallback;
  const SourceLocation loc = Locate(e->value);
  long long v = 0;
  if (!e->value.IsScalar() || !YAML::convert<long long>::decode(e->value, v)) {
    Report(loc, fmt::format("'{}' must be an integer", KeyPath(key)), key);
    return fallback;
  }
  if (v < lo || v > hi) {
    Report(loc, fmt::format("'{}' = {} is out of range [{}, {}]", KeyPath(key), v, lo, hi), key);
    return fallback;
  }
  return static_cast<int>(v);
}

bool MapReader::Flag(const std::string& key, bool fallback) {
  Entry* e = Take(key);
  if (!e) return fallback;
  bool v = false;
  if (!e->value.IsScalar() || !YAML::convert<bool>::decode(e->value, v)) {
    Report(Locate(e->value), fmt::format("'{}' must be true or false", KeyPath(key)), key);
    return fallback;
  }
  return v;
}

std::string MapReader::Text(const std::string& key, const std::string& fallback) {
  Entry* e = Take(key);
  if (!e) return fallback;
  if (!e->value.IsScalar()) {
    Report(Locate(e->value), fmt::format("'{}' must be a string", KeyPath(key)), key);
    return fallback;
  }
  return e->value.Scalar();
}

std::string MapReader::Choice(const std::string& key, const std::string& fallback,
                              const std::vector<std::string>& allowed) {
  const std::string v = Text(key, fallback);
  if (Contains(allowed, v)) return v;
  if (!Failed(key)) {
    std::string list;
    for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
    const std::string nearest = v.empty() ? std::string() : NearestName(v, allowed);
    Report(LocationOfKey(key),
           fmt::format("'{}' = '{}' is not one of: {}{}", KeyPath(key), v, list,
                       nearest.empty() ? std::string() : fmt::format("; did you mean '{}'?", nearest)),
           key);
  }
  // Carry on with a valid value: the fallback when it is one.
  return Contains(allowed, fallback) || allowed.empty() ? fallback : allowed.front();
}

MapReader MapReader::Child(const std::string& key) {
  Entry* e = Take(key);
  if (!e) {
    Missing(key, fmt::format("missing required section '{}'", KeyPath(key)));
    MapReader absent(YAML::Node(YAML::NodeType::Map), file_, KeyPath(key), injected_, diagnostics_);
    absent.silent_ = true;
    return absent;
  }
  MapReader child(e->value, file_, KeyPath(key), injected_, diagnostics_);
  if (child.silent_) failed_.push_back(key);
  child.silent_ = child.silent_ || silent_;
  return child;
}

YAML::Node MapReader::Raw(const std::string& key) {
  Entry* e = Take(key);
  if (!e) {
    Missing(key, fmt::format("missing required key '{}'", KeyPath(key)));
    return YAML::Node();
  }
  return e->value;
}

void MapReader::Finish() {
  std::vector<std::string> taken;  // missing keys that an unknown key was taken for
  for (const Entry& e : entries_) {
    if (e.used) continue;
    const std::string nearest = NearestName(e.key, asked_);
    if (!nearest.empty()) taken.push_back(nearest);
    Report(Locate(e.key_node),
           fmt::format("unknown key '{}'{}", KeyPath(e.key),
                       nearest.empty() ? std::string() : fmt::format("; did you mean '{}'?", KeyPath(nearest))));
  }
  for (const auto& [key, what] : missing_) {
    if (!Contains(taken, key)) Report(location(), what);
  }
  missing_.clear();
}

}  // namespace nmpc
