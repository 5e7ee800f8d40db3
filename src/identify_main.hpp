#pragma once
// The testbench program's `identify` command (docs/identify.md).

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace nmpc {

class IdentifyCommand {
 public:
  explicit IdentifyCommand(CLI::App& app);  // adds the command to `app`
  bool parsed() const;
  // Returns the exit status (src/exit_status.hpp); throws InputError and
  // RenderError for bad input, as the other commands do.
  int Run() const;

 private:
  CLI::App* command_ = nullptr;
  std::vector<std::string> runs_;
  std::string parameters_, free_, out_;
  double segment_s_ = 2.0;
  int substeps_ = 4;
};

}  // namespace nmpc
