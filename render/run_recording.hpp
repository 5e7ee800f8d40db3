#pragma once
// A plain snapshot of a run, all the renderer ever sees: the samples of
// log.csv, the predicted horizons of horizon.csv, and the few facts of the
// scenario and parameter files that the picture needs; and, for `testbench
// replay`, the controller's view of each sample. It comes from a run
// folder on disk (a simulated run, and later a log recorded on the rig).

#include <cstddef>
#include <string>
#include <vector>

namespace nmpc {

struct RecordedSample {
  double t = 0.0;
  double p = 0.0, theta = 0.0;  // true (simulation) or measured (rig) state
  // What the encoders read (log.csv's p_meas, theta_meas; p and theta when
  // the log has no such columns). Not necessarily finite.
  double p_measured = 0.0, theta_measured = 0.0;
  double u = 0.0;               // PWM on the motor
  double solve_ms = 0.0;
  int sqp_iterations = 0;
  std::vector<double> horizon_p, horizon_theta;  // predicted x_0..x_N; may be empty
  // The rest of the controller's view (RunRecording::has_controller_view,
  // with the measurement above): the command, the set-point and log.csv's
  // status.
  double u_command = 0.0;
  double set_point_m = 0.0;
  double u_in_force = 0.0;  // log.csv's u_in_force (RunRecording::has_u_in_force)
  // log.csv's u_intervals (RunRecording::has_u_intervals): the mean input
  // on the motor over each sample interval since the previous frame that
  // the step was given, oldest first; empty on a row without a step.
  std::vector<double> u_intervals;
  std::string status;
  std::string step_deadline = "none";  // log.csv's step_deadline: none, stopped or hit (none without the column)
};

// The most inputs a row's u_intervals holds: the controller's estimator
// predicts over at most this many samples (kEkfMaxSamplesPredicted).
constexpr size_t kMaxRecordedIntervals = 8;

struct DisturbanceWindow {
  double start_s = 0.0, end_s = 0.0;
  bool at_tip = true;
  double angle_rad = 0.0;  // at the tip: direction in the x-z plane, from +x towards +z
  int sign = 1;            // on the cart: +1 towards +x, -1 towards -x
};

struct RunRecording {
  std::string name;
  std::vector<RecordedSample> samples;  // increasing t
  std::vector<DisturbanceWindow> disturbances;
  double sample_s = 0.025;
  double p_max = 0.7, u_max = 0.5;
  double rod_length_m = 0.35;
  double end_stop_m = 0.8;
  double pulley_radius_m = 0.03;
  // log.csv has p_meas, theta_meas, u, set_point and status (every run
  // folder this project writes; `testbench replay` needs them).
  bool has_controller_view = false;
  bool has_u_in_force = false;  // log.csv has the u_in_force column
  bool has_u_intervals = false;  // ... and the u_intervals column
  double duration_s() const;
};

// Reads RUN_DIR/{log.csv, horizon.csv (optional), scenario.yaml, parameters.yaml}.
// Throws RenderError naming the file and line on malformed input.
RunRecording LoadRunRecording(const std::string& run_dir);

// The state at time t, linearly interpolated between samples (theta is not
// wrapped, so the interpolation follows the pendulum through turns).
struct RecordedState {
  double p = 0.0, theta = 0.0, u = 0.0, solve_ms = 0.0;
  int sqp_iterations = 0;
  const RecordedSample* last = nullptr;  // the latest sample at or before t
};
RecordedState StateAt(const RunRecording& r, double t);

}  // namespace nmpc
