#include "plant/input_error.hpp"

#include <fmt/format.h>

#include "plant/contract.hpp"

namespace nmpc {
namespace {

std::string Lines(const std::vector<Diagnostic>& all) {
  std::string text;
  for (const Diagnostic& d : all) {
    if (!text.empty()) text += '\n';
    text += fmt::format("{}: {}", FormatLocation(d.where), d.what);
  }
  return text;
}

}  // namespace

std::string FormatLocation(const SourceLocation& where) {
  const std::string_view file = where.file.empty() ? std::string_view("<input>") : where.file;
  if (where.line <= 0) return std::string(file);
  if (where.column <= 0) return fmt::format("{}:{}", file, where.line);
  return fmt::format("{}:{}:{}", file, where.line, where.column);
}

InputError::InputError(const SourceLocation& where, const std::string& what)
    : InputError(std::vector<Diagnostic>{{where, what}}) {}

InputError::InputError(std::vector<Diagnostic> all) : std::runtime_error(Lines(all)), all_(std::move(all)) {
  NMPC_DEMAND(!all_.empty(), "an InputError needs at least one complaint");
}

}  // namespace nmpc
