#pragma once
// What a run leaves behind: log.csv (one row a sample, deterministic with a
// modelled compute delay), timing.csv (wall-clock times) and summary.json
// (metrics, every expectation with value, limit and verdict, top-level
// "pass"). Formats: docs/run-folder.md.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "src/closed_loop.hpp"
#include "src/prediction_error.hpp"
#include "src/scenario.hpp"

namespace nmpc {

struct RunMetrics {
  double duration_s = 0.0;
  double upright_hold_s = 0.0;    // length of the final stretch with |theta| < tol
  double upright_since_s = -1.0;  // start of that stretch, -1 if never upright at the end
  double max_abs_u = 0.0;
  double max_abs_p = 0.0;
  double max_position_violation = 0.0;  // max(|p| - p_max, 0)
  int deadline_misses = 0;
  int frames_lost = 0;
  int commands_lost = 0;
  int watchdog_samples = 0;
  long fallbacks = 0;
  // Steps whose deadline (controller.step_deadline_s) kept an iteration
  // from beginning, and steps it abandoned work in (DeadlineOutcome).
  long step_deadline_stops = 0;
  long step_deadline_hits = 0;
  // Faults (scenarios/faults/).
  long end_stop_hits = 0;
  // The largest age, at a sample whose motor was driven (PWM applied != 0),
  // of the newest command to have reached the board before that tick: the
  // watchdog keeps it below watchdog_timeout_s.
  double max_driven_command_age_s = 0.0;
  int non_finite_measurements = 0;  // controlled samples whose decoded measurement was not finite
  int stopped_samples = 0;          // samples after the plausibility stop, its own included
  PlausibilityVerdict stop;         // the plausibility stop (reason kNone: none)
  double stop_t_s = -1.0;           // its sample time, -1 if none
  // From the stop's sample to the first sample from which the motor stays
  // at zero to the end; -1 without a stop or when it never does.
  double stop_zero_after_s = -1.0;
  double solve_p50_ms = 0.0, solve_p90_ms = 0.0, solve_p99_ms = 0.0, solve_max_ms = 0.0;
  double cost_eval_p50_us = 0.0, cost_eval_max_us = 0.0;
  std::vector<int> sqp_iteration_counts;  // index i: samples that used i iterations
  // The controller's model against what followed, at the standard horizons
  // and those the expectations name; truth only in a simulated run.
  PredictionReport prediction;
  bool prediction_truth = false;
};

struct MetricsOptions {
  // The rows are nmpc-controller's (no plant truth, no arrival times at
  // the board: PredictionSamplesOf).
  bool rig_log = false;
  // The prediction error at the standard horizons as well as at those the
  // expectations name (a run folder's report), or only at the latter (a
  // sweep's run, whose results.csv reports no more; none named: nothing
  // to compute).
  bool standard_prediction_horizons = true;
};

RunMetrics ComputeMetrics(const std::vector<LoopSample>& log, const Scenario& sc, const MetricsOptions& options = {});

// The horizons a run's prediction error is computed at: every one an
// expectation names, and the standard ones when `standard`.
std::vector<int> PredictionHorizons(const Expectations& e, bool standard = true);

// Evaluates the expectations; returns the summary document.
nlohmann::json MakeSummary(const Scenario& sc, const RunMetrics& m, bool* pass);

// The step's interval inputs as log.csv's and frames.csv's u_intervals
// field: ControlRecord::u_intervals, its first `intervals`, ';'-joined with
// 17 significant digits (they read back to the same doubles); empty for no
// step.
std::string IntervalInputsField(const ControlRecord& c);

// Each throws WriteError (src/output_file.hpp) naming the file and the
// system's reason when it cannot be written.
void WriteLogCsv(const std::string& path, const std::vector<LoopSample>& log);
void WriteTimingCsv(const std::string& path, const std::vector<LoopSample>& log);
// The predicted p and theta over the horizon at every controlled sample.
void WriteHorizonCsv(const std::string& path, const std::vector<LoopSample>& log);

}  // namespace nmpc
