#pragma once
// `testbench replay` (docs/prediction.md): a recorded run's measurements fed
// to a fresh controller open loop, frame by frame as the controller's loop
// handed them to it (the decoded p and theta after the scenario's
// measurement faults, dt from the board's clock, the set-point in force),
// and its commands compared with the recorded ones. Frames the loop never
// stepped (lost, or after the plausibility stop) are not stepped here
// either: the replay follows the recorded stop rather than judging the
// measurements again.

#include <optional>
#include <string>
#include <vector>

#include "controller/nmpc_controller.hpp"
#include "src/scenario.hpp"

namespace nmpc {

// One sample of the recorded run.
struct ReplayFrame {
  double t = 0.0;           // run time of the sample
  bool handled = false;     // the loop had this frame
  bool stepped = false;     // ... and stepped the controller on it (not after the plausibility stop)
  double dt_s = 0.0;        // what the loop passed as dt (0 at the first frame)
  double p = 0.0, theta = 0.0;  // the measurement as the controller got it
  double set_point_m = 0.0;
  double u_recorded = 0.0;  // the recorded command
  // The input on the motor as the loop gave it to the step (log.csv's
  // u_in_force: with lost commands the board plays the plan's later
  // entries); none in folders that predate the column.
  std::optional<double> u_in_force;
  // The mean input over each sample interval since the last frame that the
  // loop gave the step (log.csv's u_intervals, ControlRecord::u_intervals),
  // oldest first. None in folders that predate the column: the replay then
  // takes the motor to have had the previous frame's input in force, then
  // this one's from delay_compensation_s into the interval, which is what
  // the loop gives the step while every frame and command arrives in time.
  std::optional<std::vector<double>> u_intervals;
  // The recorded step's DeadlineOutcome ("none", "stopped", "hit").
  std::string step_deadline = "none";
};

struct ReplayResult {
  std::vector<double> u_replayed;  // per frame; NaN where not stepped
  long compared = 0;               // frames stepped
  double max_abs_diff = 0.0, rms_diff = 0.0;  // PWM
  long first_beyond = -1;          // the first frame whose difference exceeds the tolerance; -1: none
  double tolerance = 0.0;
  // The step's deadline: whether the replay reads it on the modelled clock
  // as the recording did (then it reproduces the recorded deadline's
  // effects to the bit), or runs without it (ReplayDeadlineClock); the
  // recorded steps it touched, and the first of them (-1: none).
  bool deadline_modelled = false;
  long deadline_stopped = 0, deadline_hit = 0;
  long first_deadline = -1;
  bool pass() const { return first_beyond < 0; }
};

// The frames of a testbench run's log.csv: dt from the sample times in the
// board's whole microseconds, as the simulated board stamps its frames, and
// the scenario's measurement_nan events applied to the measurement as the
// loop applies them.
struct LoggedSample {
  double t = 0.0;
  std::string status;  // log.csv's: a solver status, no_frame or stopped
  double p_meas = 0.0, theta_meas = 0.0, set_point_m = 0.0, u = 0.0;
  std::optional<double> u_in_force;
  std::optional<std::vector<double>> u_intervals;  // as ReplayFrame's
  std::string step_deadline = "none";
};
std::vector<ReplayFrame> ReplayFramesOf(const std::vector<LoggedSample>& log, const Scenario& sc);

// Whether the recording's step deadline ran on the modelled clock: a
// virtual-time run with a fixed compute delay (src/closed_loop.hpp).
// Otherwise it ran on the wall clock, which no replay can reproduce.
bool DeadlineOnModelledClock(const Scenario& sc, bool rig_folder);

// A fresh controller of sc.controller on the model of sc.parameters,
// stepped on every frame that was. A NaN on either side of a comparison
// counts as beyond any tolerance. With `modelled_deadline` the step's
// deadline is read on a ModelledStepClock, as the recording's was; without,
// the replay runs with none (step_deadline_s 0), deterministic, and the
// recorded steps the deadline touched are counted for the report: from
// the first of them on the replay's commands may differ for that reason.
ReplayResult Replay(const Scenario& sc, const std::vector<ReplayFrame>& frames, double tolerance,
                    bool modelled_deadline);

}  // namespace nmpc
