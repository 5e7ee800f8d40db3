#pragma once
// The testbench program's `replay` command (docs/prediction.md).

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace nmpc {

class ReplayCommand {
 public:
  // Adds the command to `app`.
  explicit ReplayCommand(CLI::App& app);
  bool parsed() const { return command_->parsed(); }
  // Runs it; returns the exit status (src/exit_status.hpp): 0 within the
  // tolerance, 1 not. Throws InputError or RenderError for a bad folder.
  int Run() const;

 private:
  CLI::App* command_ = nullptr;
  std::string dir_, out_;
  std::vector<std::string> sets_;
  double tolerance_ = 1e-9;
  bool no_figures_ = false;
};

}  // namespace nmpc
