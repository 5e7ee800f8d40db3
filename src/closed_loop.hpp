#pragma once
// The paper's timing (Fig. 1) with a network between device and controller,
// all in virtual time. At t_k = k Delta the device samples both encoders and
// sends a frame; after the uplink delay the controller estimates, solves and
// sends u_k; after the downlink delay the device applies it (zero-order hold)
// until a newer command arrives. A lost or late command leaves the last one
// applied until the watchdog zeroes the PWM. The compute delay is a fixed
// model (bit-reproducible runs) or the measured solve time.

#include <cstdint>
#include <functional>
#include <vector>

#include "controller/nmpc_controller.hpp"
#include "plant/encoder.hpp"
#include "plant/plant.hpp"
#include "src/scenario.hpp"
#include "src/sim_link.hpp"

namespace nmpc {

struct LoopSample {
  double t = 0.0;
  State x_true = State::Zero();  // at t_k
  double p_measured = 0.0;       // what the device read at t_k
  double theta_measured = 0.0;
  double u_applied = 0.0;        // PWM on the motor at t_k
  bool frame_lost = false;       // the sensor frame never reached the controller
  bool command_lost = false;     // the command never reached the device
  bool controlled = false;       // the controller ran for this sample
  ControlRecord control;         // valid when controlled
  double compute_delay_s = 0.0;  // tau_k
  double loop_delay_s = 0.0;     // t_k to the command's arrival at the device
  bool deadline_miss = false;    // the command arrived after t_k + Delta
  bool watchdog = false;         // the watchdog held the PWM at zero at t_k
  double set_point_m = 0.0;
  double cost_eval_time_s = 0.0;  // mean time of one cost evaluation in this step
  // The plan's predicted p and theta over the horizon, x_0..x_N (empty when
  // the controller did not run); copied after the step, for the video.
  std::vector<double> predicted_p, predicted_theta;
};

struct LoopOptions {
  double duration_s = 10.0;
  DelayMode delay_mode = DelayMode::kFixed;
  double fixed_delay_s = 0.0;
  LinkConfig link;
  double watchdog_timeout_s = 0.1;
  std::int32_t pwm_full_scale = 1000000;  // the board applies round(u * it) / it
  std::uint64_t seed = 1;
  // Dispatched at the first sample at or after their t_s; disturbances are
  // the plant's (handed to it before the run) and do nothing here.
  std::vector<ScenarioEvent> events;
  double sensor_noise_p_counts = 0.0;  // initial noise, standard deviation in counts
  double sensor_noise_theta_counts = 0.0;
};

using ProgressFn = std::function<void(double fraction)>;

// Runs from the plant's current state (Reset it first) for duration_s.
std::vector<LoopSample> RunClosedLoop(Plant& plant, EncoderPair& encoders,
                                      NmpcController& controller, const LoopOptions& options,
                                      const ProgressFn& progress = {});

}  // namespace nmpc
