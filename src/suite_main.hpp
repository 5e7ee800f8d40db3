#pragma once
// The testbench program's `suite` command: many scenario files at once, for
// CI, with JUnit XML and report.html (src/suite.hpp, src/suite_report.hpp).

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace nmpc {

class SuiteCommand {
 public:
  // Adds the command to `app`.
  explicit SuiteCommand(CLI::App& app);
  bool parsed() const;
  // Runs the parsed command; returns the exit status (src/exit_status.hpp).
  // Throws as the command's work does (InputError and the rest).
  int Run() const;

 private:
  CLI::App* suite_ = nullptr;
  std::vector<std::string> paths_;
  std::string out_ = "runs/suite", junit_;
  int jobs_ = 0;
  bool no_figures_ = false;
  bool video_ = false;
  int width_ = 1280, height_ = 720, fps_ = 30;
};

}  // namespace nmpc
