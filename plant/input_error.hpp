#pragma once
// Bad user input (a scenario, a parameter file, a packet) is reported by
// throwing InputError at setup time. The message is ready to print:
// "FILE:LINE:COL: what is wrong" when the input came from a file; one such
// line an error when a loader reports every error of a file at once.

#include <stdexcept>
#include <string>
#include <vector>

namespace nmpc {

struct SourceLocation {
  std::string file;  // empty when the input did not come from a file
  int line = 0;      // 1-based; 0 when unknown
  int column = 0;    // 1-based; 0 when unknown
};

// One complaint about the input: where, and what is wrong there.
struct Diagnostic {
  SourceLocation where;
  std::string what;
};

class InputError : public std::runtime_error {
 public:
  InputError(const SourceLocation& where, const std::string& what);
  // Several complaints, in the order given (at least one); what() has a
  // line each.
  explicit InputError(std::vector<Diagnostic> all);
  // The first complaint's.
  const SourceLocation& where() const { return all_.front().where; }
  const std::string& detail() const { return all_.front().what; }
  const std::vector<Diagnostic>& diagnostics() const { return all_; }

 private:
  std::vector<Diagnostic> all_;
};

std::string FormatLocation(const SourceLocation& where);

}  // namespace nmpc
