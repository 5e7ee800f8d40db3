#pragma once
// What `testbench identify` reports of a fit: the table it prints, the JSON
// file beside the parameter file it writes (format: docs/identify.md), and
// the comment lines at the head of that parameter file.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "src/identify.hpp"

namespace nmpc {

struct IdentifyInputs {
  std::vector<std::string> runs;  // the run folders
  std::string parameters_file;    // the nominal set
  std::string output_file;        // the identified set
  IdentifyOptions options;
};

std::string IdentifyTable(const IdentifyResult& r);
nlohmann::json IdentifyJson(const IdentifyResult& r, const IdentifyInputs& in);
std::vector<std::string> IdentifyHeader(const IdentifyResult& r, const IdentifyInputs& in);

// The JSON's path: the output's with .yaml or .yml replaced by .json (or
// .json appended).
std::string IdentifyJsonPath(const std::string& output_file);

}  // namespace nmpc
