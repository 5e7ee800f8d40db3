#pragma once
// A parameter file with some of its values replaced, keeping everything
// else of the text: the other keys, their order, the comments, the blank
// lines. Only block mappings are edited in place ("section:" on a line of
// its own, "  key: value  # comment" below it); a key the file leaves out is
// added at the end of its section (or in a new section at the end). The
// result is read back with the parameter loader: when that does not give
// exactly the new values and the old ones everywhere else (a layout the
// edit does not understand, such as a flow mapping), the whole set is
// written out instead, every key in the loader's order, and the comments
// are lost (ParameterFileEdit::rewritten says so).

#include <string>
#include <utility>
#include <vector>

#include "plant/physical_parameters.hpp"

namespace nmpc {

struct ParameterFileEdit {
  std::string text;
  bool rewritten = false;  // the fallback: the file's comments and layout are gone
};

// `values`: dotted keys (plant/parameter_keys.hpp) and their new values.
// `header` (lines without the "# ") goes first, as comments. `name` is the
// file's name for the loader's messages.
ParameterFileEdit EditParameterFile(const std::string& text, const std::string& name,
                                    const std::vector<std::pair<std::string, double>>& values,
                                    const std::vector<std::string>& header);

// Every numeric key and both encoder resolutions of `p`, as a parameter file.
std::string ParameterFileText(const PhysicalParameters& p);

}  // namespace nmpc
