#pragma once
// Runs one scenario end to end into a run folder. The folder is built under a
// temporary name beside the target and renamed at the end, so that an
// interrupted or failed run never leaves a half-written folder behind.

#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "src/closed_loop.hpp"
#include "src/scenario.hpp"

namespace nmpc {

// A program the run calls cannot be started or fails: the figures'
// interpreter (python3 with matplotlib). The message has its output.
struct ToolError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct RunOutcome {
  bool pass = false;
  std::string out_dir;
  nlohmann::json summary;
};

struct RunExtras {
  bool figures = true;  // response.png, timing.png and prediction.png by scripts/plot_run.py
  // The rows are nmpc-controller's: no plant truth, no command arrival
  // times (ComputeMetrics).
  bool rig_log = false;
  // Called with the temporary folder once everything is written (the video
  // goes there), before the rename.
  std::function<void(const std::string& dir, const RunOutcome&)> after_write;
};

// Throws InputError when the run folder cannot be made or written, ToolError
// when the figures cannot be drawn, and whatever `extras.after_write` throws;
// no folder is left behind then.
RunOutcome RunScenario(const Scenario& sc, const std::string& out_dir, const ProgressFn& progress,
                       const RunExtras& extras = {});

// The scenario's closed loop in virtual time with `controller` (configured
// from sc.controller and reset), as RunScenario runs it, without a run
// folder: the plant, its encoders and the loop's options from the scenario;
// the board's counters at the end into *board_counters when given.
std::vector<LoopSample> RunScenarioLoop(const Scenario& sc, NmpcController& controller,
                                        const ProgressFn& progress = {}, BoardCounters* board_counters = nullptr);

// The board's counters as summary.json's `board_counters` has them.
nlohmann::json BoardCountersJson(const BoardCounters& c);

// Writes a run folder for the rows of a run (from any transport): log.csv,
// timing.csv, horizon.csv, prediction.csv, scenario.yaml, parameters.yaml, summary.json
// (with `extra` merged into it), the figures; then `write_more` with the
// temporary folder for the transport's own files. Throws as RunScenario.
RunOutcome WriteRunFolder(const Scenario& sc, const std::vector<LoopSample>& log, const nlohmann::json& extra,
                          const std::string& out_dir, const RunExtras& extras,
                          const std::function<void(const std::string& dir)>& write_more = {});

// The scenario's plant (Bullet with its disturbance events, or CVODE), not
// yet reset.
std::unique_ptr<Plant> MakeScenarioPlant(const Scenario& sc);

// Where the plotting script lives (the source tree).
std::string PlotScript();

// Shared with the sweep's folder (src/sweep_folder.cpp).
// Runs python3 `script` with `dir` as its argument, its output into
// dir/plot.log (removed when it succeeds); throws ToolError with that
// output when the interpreter cannot be started or exits with a status
// other than 0.
void DrawFigures(const std::string& dir, const std::string& script);
// A fresh name beside `target`: .NAME.KIND-XXXXXXXX.
std::filesystem::path TemporaryBeside(const std::filesystem::path& target, const char* kind);
// Puts the complete folder `from` at `to`, replacing a folder there only
// once `from` has taken its place.
void ReplaceFolder(const std::filesystem::path& from, const std::filesystem::path& to);

}  // namespace nmpc
