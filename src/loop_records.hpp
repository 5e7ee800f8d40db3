#pragma once
// The two records of a run, kept apart, and the row of log.csv that joins
// them. TruthRecord is the board's and the plant's side of tick k (the
// simulated board or rig-emulator writes it); FrameRecord is the
// controller's view of frame k (ControllerLoop writes it: it never sees the
// plant). MergeRecords joins them by k, the frame's seq.

#include <cstdint>
#include <vector>

#include "controller/nmpc_controller.hpp"
#include "src/plausibility.hpp"
#include "src/scenario.hpp"

namespace nmpc {

struct TruthRecord {
  std::uint32_t seq = 0;          // tick k
  double t = 0.0;                 // t_k = k Delta, s
  State x = State::Zero();        // the plant at t_k
  std::int32_t cart_count = 0;    // what the board's encoders read at t_k
  std::int32_t pendulum_count = 0;
  double p_measured = 0.0;        // those counts decoded with the plant's encoders
  double theta_measured = 0.0;
  double u_applied = 0.0;         // duty on the motor from t_k, after the tick's checks
  double u_mean_before = 0.0;     // the mean duty on the motor over [t_{k-1}, t_k] (0 at k = 0)
  bool tripped = false;           // the board was TRIPPED at tick k
  bool frame_lost = false;        // the link dropped frame k
  bool command_lost = false;      // the link dropped the command answering frame k
  double compute_delay_s = 0.0;   // frame delivered to command sent (modelled, or measured)
  double loop_delay_s = 0.0;      // t_k to the arrival of the command answering k (0 if none arrived)
  bool deadline_miss = false;     // that command arrived after t_k + Delta
  bool command_arrived = false;   // the command answering k reached the board (at t_k + loop_delay_s)
  long end_stop_hits = 0;         // the plant's end-stop impacts so far (Bullet plant; else 0)
};

struct FrameRecord {
  std::uint32_t seq = 0;               // the frame's seq, k
  std::uint64_t board_time_us = 0;
  std::int32_t cart_count = 0;
  std::int32_t pendulum_count = 0;
  std::uint32_t status = 0;            // wire::kStatus* bits as the frame reported them
  std::int32_t pwm_reported = 0;       // the frame's pwm_applied
  std::uint32_t applied_sensor_seq = 0;
  std::uint32_t plan_index = 0;        // the entry of that COMMAND's plan in force (the frame's)
  std::uint32_t board_commands_ignored = 0;  // the board's totals as the frame reported them
  std::uint32_t board_packets_rejected = 0;
  std::uint32_t frames_missed = 0;     // the seq gap before this frame
  double dt_s = 0.0;                   // board time since the previous frame (0 for the first)
  double p_measured = 0.0;             // the counts decoded by the controller
  double theta_measured = 0.0;
  double set_point_m = 0.0;
  ControlRecord control;
  double cost_eval_time_s = 0.0;       // mean time of one cost evaluation in the step
  std::vector<double> predicted_p, predicted_theta;  // x_0..x_N of the plan
  bool command_sent = false;
  bool rearmed = false;                // an ARM went out before this frame's command
  std::int32_t pwm = 0;                // the command's PWM
  std::uint32_t command_seq = 0;
  double received_s = 0.0;             // on the link's clock
  double latency_s = 0.0;              // wall clock: frame received to command sent
  // The plausibility check: `stop` on the frame that failed it (then a zero
  // COMMAND and DISARM went out); `stopped` on it and every frame after
  // (no command, no control step: `control` is zeroed).
  PlausibilityVerdict stop;
  bool stopped = false;
  bool open_loop = false;  // the command is an experiment's input (src/excitation.hpp), no step ran
};

// One row of log.csv: the truth of tick k and, when the controller handled
// frame k, its view.
struct LoopSample {
  double t = 0.0;
  State x_true = State::Zero();  // at t_k
  double p_measured = 0.0;       // what the device read at t_k
  double theta_measured = 0.0;
  double u_applied = 0.0;        // PWM on the motor at t_k
  double u_mean_before = 0.0;    // the mean PWM on the motor over [t_{k-1}, t_k] (TruthRecord's)
  bool frame_lost = false;       // the sensor frame never reached the controller
  bool command_lost = false;     // the command never reached the device
  bool controlled = false;       // the controller ran for this sample
  ControlRecord control;         // valid when controlled
  double compute_delay_s = 0.0;  // tau_k
  double loop_delay_s = 0.0;     // t_k to the command's arrival at the device
  bool deadline_miss = false;    // the command arrived after t_k + Delta
  bool command_arrived = false;  // the command answering k reached the device (at t + loop_delay_s)
  bool watchdog = false;         // the board was TRIPPED at t_k
  long end_stop_hits = 0;        // the plant's end-stop impacts by t_k
  bool measurement_finite = true;  // the controller's decoded p and theta (after measurement_nan)
  PlausibilityVerdict stop;      // as FrameRecord's
  bool stopped = false;
  bool open_loop = false;        // as FrameRecord's
  double set_point_m = 0.0;
  double cost_eval_time_s = 0.0;  // mean time of one cost evaluation in this step
  // The plan's predicted p and theta over the horizon, x_0..x_N (empty when
  // the controller did not run); copied after the step, for the video.
  std::vector<double> predicted_p, predicted_theta;
};

// A row for every truth record, in order (their seqs consecutive). A frame
// record joins the row of its seq; a row without one takes the set-point
// that `events` put in force by t_k.
std::vector<LoopSample> MergeRecords(const std::vector<TruthRecord>& truth,
                                     const std::vector<FrameRecord>& frames,
                                     const std::vector<ScenarioEvent>& events);

}  // namespace nmpc
