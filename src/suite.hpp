#pragma once
// A suite: many scenario files run at once, for CI (`testbench suite`).
// Every file is loaded before any runs, so that a bad one is reported with
// all the others and nothing runs; then the runs go in parallel, each into
// its own run folder OUT/<scenario name>, and the suite's verdict is every
// run's. The JUnit XML and report.html of a suite: src/suite_report.hpp.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "src/parallel_runs.hpp"
#include "src/run_scenario.hpp"
#include "src/scenario.hpp"

namespace nmpc {

// The scenario files named by `paths`: a file as it is, a folder's *.yaml
// and *.yml files directly inside it (not in its subfolders, where the
// parameter files and sweeps live), each folder's in name order. Throws
// InputError naming every path that is neither, or a folder with none.
std::vector<std::string> SuiteFiles(const std::vector<std::string>& paths);

// Loads every file; throws InputError with every complaint about every
// file (each FILE:LINE:COL), and for two scenarios of one name (their run
// folders would be one).
std::vector<Scenario> LoadSuite(const std::vector<std::string>& files);

struct SuiteCaseResult {
  std::string name;
  std::string file;     // the scenario file
  std::string out_dir;  // its run folder
  bool pass = false;
  double wall_s = 0.0;      // the run's wall time, figures and video included
  nlohmann::json summary;   // the run folder's summary.json
  bool figures = false;     // response.png and timing.png are in the run folder
  bool video = false;       // video.mp4 is in it
};

struct SuiteResult {
  std::vector<SuiteCaseResult> cases;  // in the order of the files
  double wall_s = 0.0;
  int failed() const;
};

struct SuiteOptions {
  std::string out_dir;
  int jobs = 0;  // 0: every core
  // Passed to each run (figures, and the video through after_write).
  RunExtras extras;
  bool video = false;  // extras.after_write renders video.mp4
};

// Runs the scenarios into OUT/<name> in parallel. Throws as RunScenario
// does for the first run that throws (the others still finish).
SuiteResult RunSuite(const std::vector<Scenario>& scenarios, const SuiteOptions& options,
                     const RunsProgressFn& progress = {});

// The failed expectations of a run's summary, one "name VALUE (limit <=
// LIMIT)" each (>=, == for the other kinds).
std::vector<std::string> FailedExpectations(const nlohmann::json& summary);

}  // namespace nmpc
