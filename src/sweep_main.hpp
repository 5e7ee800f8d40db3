#pragma once
// The testbench program's `sweep` and `sweep-merge` commands (docs/sweep.md).

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace nmpc {

class SweepCommands {
 public:
  // Adds both commands to `app`.
  explicit SweepCommands(CLI::App& app);
  bool parsed() const;
  // Runs the parsed command; returns the exit status (src/exit_status.hpp).
  // Throws as the commands' work does (InputError and the rest).
  int Run() const;

 private:
  int Sweep() const;
  int Merge() const;

  CLI::App* sweep_ = nullptr;
  CLI::App* merge_ = nullptr;
  std::string file_, out_, shard_;
  int jobs_ = 0;
  bool no_figures_ = false;
  bool dry_run_ = false;
  std::vector<std::string> dirs_;
};

}  // namespace nmpc
