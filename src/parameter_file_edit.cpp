#include "src/parameter_file_edit.hpp"

#include <map>
#include <sstream>

#include <fmt/format.h>

#include "plant/parameter_keys.hpp"

namespace nmpc {
namespace {

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

size_t Indent(const std::string& line) {
  const size_t i = line.find_first_not_of(' ');
  return i == std::string::npos ? line.size() : i;
}

bool IsBlankOrComment(const std::string& line) {
  const size_t i = line.find_first_not_of(" \t");
  return i == std::string::npos || line[i] == '#';
}

// The line's key when it is "INDENT key: ..." at `indent`, else "".
std::string KeyOf(const std::string& line, size_t indent) {
  if (IsBlankOrComment(line) || Indent(line) != indent) return "";
  const size_t colon = line.find(':', indent);
  if (colon == std::string::npos) return "";
  return line.substr(indent, colon - indent);
}

// "key: OLD  # comment" -> "key: NEW  # comment".
std::string ReplaceValue(const std::string& line, const std::string& value) {
  const size_t colon = line.find(':');
  const size_t start = line.find_first_not_of(' ', colon + 1);
  if (start == std::string::npos) return line.substr(0, colon + 1) + " " + value;
  size_t end = line.find(" #", start);
  if (end == std::string::npos) end = line.size();
  while (end > start && line[end - 1] == ' ') --end;
  return line.substr(0, start) + value + line.substr(end);
}

std::string Number(double v) { return fmt::format("{}", v); }

void Put(std::vector<std::string>& lines, const std::string& dotted, double v) {
  const size_t dot = dotted.find('.');
  const std::string value = Number(v);
  if (dot == std::string::npos) {
    for (std::string& line : lines) {
      if (KeyOf(line, 0) == dotted) {
        line = ReplaceValue(line, value);
        return;
      }
    }
    lines.insert(lines.begin(), dotted + ": " + value);
    return;
  }
  const std::string section = dotted.substr(0, dot), key = dotted.substr(dot + 1);
  size_t head = lines.size();
  for (size_t i = 0; i < lines.size(); ++i) {
    if (KeyOf(lines[i], 0) == section) {
      head = i;
      break;
    }
  }
  if (head == lines.size()) {
    lines.push_back("");
    lines.push_back(section + ":");
    lines.push_back("  " + key + ": " + value);
    return;
  }
  // The section's lines: up to the next line at indentation 0.
  size_t last = head;  // its last key line
  size_t indent = 2;
  for (size_t i = head + 1; i < lines.size(); ++i) {
    if (IsBlankOrComment(lines[i])) continue;
    if (Indent(lines[i]) == 0) break;
    indent = Indent(lines[i]);
    last = i;
    if (KeyOf(lines[i], indent) == key) {
      lines[i] = ReplaceValue(lines[i], value);
      return;
    }
  }
  lines.insert(lines.begin() + static_cast<long>(last) + 1, std::string(indent, ' ') + key + ": " + value);
}

bool SameValues(const PhysicalParameters& a, const PhysicalParameters& b) {
  for (const ParameterKey& k : NumericParameterKeys())
    if (ValueOf(k, a) != ValueOf(k, b)) return false;
  return a.encoders.cart_counts_per_rev == b.encoders.cart_counts_per_rev &&
         a.encoders.pendulum_counts_per_rev == b.encoders.pendulum_counts_per_rev;
}

}  // namespace

std::string ParameterFileText(const PhysicalParameters& p) {
  std::string out;
  std::string section;
  for (const ParameterKey& k : NumericParameterKeys()) {
    const std::string name = k.name;
    const size_t dot = name.find('.');
    if (dot == std::string::npos) {
      out += fmt::format("{}: {}\n", name, Number(ValueOf(k, p)));
      continue;
    }
    if (name.substr(0, dot) != section) {
      if (section == "drive") {
        out += fmt::format("\nencoders:\n  cart_counts_per_rev: {}\n  pendulum_counts_per_rev: {}\n",
                           p.encoders.cart_counts_per_rev, p.encoders.pendulum_counts_per_rev);
      }
      section = name.substr(0, dot);
      out += "\n" + section + ":\n";
    }
    out += fmt::format("  {}: {}\n", name.substr(dot + 1), Number(ValueOf(k, p)));
  }
  return out;
}

ParameterFileEdit EditParameterFile(const std::string& text, const std::string& name,
                                    const std::vector<std::pair<std::string, double>>& values,
                                    const std::vector<std::string>& header) {
  const PhysicalParameters old = ParsePhysicalParameters(text, name);
  PhysicalParameters wanted = old;
  for (const auto& [key, v] : values) {
    const ParameterKey* k = FindParameterKey(key);
    if (k == nullptr) throw InputError({}, fmt::format("'{}' is not a numeric parameter", key));
    k->at(wanted) = v;
  }
  std::string head;
  for (const std::string& h : header) head += h.empty() ? "#\n" : "# " + h + "\n";

  std::vector<std::string> lines = Lines(text);
  for (const auto& [key, v] : values) Put(lines, key, v);
  std::string edited = head;
  for (const std::string& line : lines) edited += line + "\n";
  bool same = false;
  try {
    same = SameValues(ParsePhysicalParameters(edited, name), wanted);
  } catch (const InputError&) {
    same = false;
  }
  if (same) return {edited, false};
  return {head + ParameterFileText(wanted), true};
}

}  // namespace nmpc
