#pragma once
// The paper's timing (Fig. 1) with a network between device and controller,
// all in virtual time: the simulated board (simulated_board.hpp) and the
// controller's loop (controller_loop.hpp) on either side of DeviceLink. At
// t_k = k Delta the board samples both encoders and sends a frame; after the
// uplink delay the controller estimates, solves and sends u_k; after the
// downlink delay the board applies it (zero-order hold) until a newer
// command arrives. A lost or late command leaves the last one applied until
// the watchdog trips the board to zero, where it stays until the controller
// re-arms it (its policy: rearm_after_frames). The compute delay is a fixed
// model (bit-reproducible runs) or the measured time; the step's deadline
// is read on the modelled clock (ModelledStepClock) in the first case and
// on the steady clock in the second.

#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "controller/nmpc_controller.hpp"
#include "plant/encoder.hpp"
#include "plant/plant.hpp"
#include "src/board_state.hpp"
#include "src/loop_records.hpp"
#include "src/scenario.hpp"
#include "src/sim_link.hpp"

namespace nmpc {

struct LoopOptions {
  double duration_s = 10.0;
  DelayMode delay_mode = DelayMode::kFixed;
  double fixed_delay_s = 0.0;
  LinkConfig link;
  double watchdog_timeout_s = 0.1;
  std::int32_t pwm_full_scale = 1000000;  // the board applies round(u * it) / it
  // The end switches close at |p| >= this (the rail's end stops).
  double end_switch_m = std::numeric_limits<double>::infinity();
  int rearm_after_frames = 0;  // the controller's re-arm policy; 0: never
  std::uint64_t seed = 1;
  // Dispatched at the first sample at or after their t_s; disturbances are
  // the plant's (handed to it before the run) and do nothing here.
  std::vector<ScenarioEvent> events;
  double sensor_noise_p_counts = 0.0;  // initial noise, standard deviation in counts
  double sensor_noise_theta_counts = 0.0;
  PlausibilityLimits plausibility;  // the controller's check on its input
  ExcitationConfig excitation;      // an experiment's open-loop input (signal none: the NMPC)
};

using ProgressFn = std::function<void(double fraction)>;

// Runs from the plant's current state (Reset it first) for duration_s; the
// encoders are reset to that state. One merged row a sample; the board's
// counters at the end into *board_counters when given.
std::vector<LoopSample> RunClosedLoop(Plant& plant, EncoderPair& encoders,
                                      NmpcController& controller, const LoopOptions& options,
                                      const ProgressFn& progress = {}, BoardCounters* board_counters = nullptr);

}  // namespace nmpc
