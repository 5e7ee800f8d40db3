#pragma once
// The board as hardware around the plant, on whatever clock the caller
// keeps: the plant, the two encoders (with the scenario's noise and
// glitches), the end switches, the board's scenario events and BoardState.
// The simulated board drives it in virtual time, rig-emulator on the wall
// clock. Times are the run's seconds (t = 0 at the first tick of the run)
// and the board's microseconds.
//
// The plant advances only between the board's events, with the PWM in
// force: tick k ends interval k-1 (which ends at t_{k-1} + Delta) and starts
// interval k at t_k = k Delta.

#include <cstdint>
#include <limits>
#include <random>
#include <span>
#include <vector>

#include "plant/encoder.hpp"
#include "plant/plant.hpp"
#include "src/board_state.hpp"
#include "src/loop_records.hpp"
#include "src/scenario.hpp"

namespace nmpc {

struct BoardModelOptions {
  double sample_s = 0.025;
  double watchdog_timeout_s = 0.1;
  std::int32_t pwm_full_scale = 1000000;
  double end_switch_m = std::numeric_limits<double>::infinity();  // |p| at which a switch closes
  std::uint64_t seed = 1;                 // the sensor noise's
  double sensor_noise_p_counts = 0.0;     // initial noise, standard deviation in counts
  double sensor_noise_theta_counts = 0.0;
  std::vector<ScenarioEvent> events;      // sensor_noise, encoder_glitch and encoder_stuck act here
  std::uint32_t firmware_id = 0x53494D31u;  // "SIM1"
};

// What the board announces in BOARD_INFO.
wire::BoardInfo MakeBoardInfo(const EncoderPair& encoders, const BoardModelOptions& options);

class BoardModel {
 public:
  // `plant` at its initial state and `encoders` reset to it.
  BoardModel(Plant& plant, const EncoderPair& encoders, const BoardModelOptions& options);

  // The run's tick k (at t_k = k Delta) at board time now_us: finishes the
  // last interval, acts on the events due, reads the encoders, runs
  // BoardState's tick. Returns the truth of the tick (its seq the frame's,
  // link fields unset) and the SENSOR_FRAME. Ticking k = 0 again and again
  // holds the plant at its initial state (rig-emulator before the ARM).
  TruthRecord Tick(long k, std::uint64_t now_us, wire::Message& frame);
  // A datagram or a decoded message reaching the board at run time t.
  Disposition Deliver(std::span<const std::uint8_t> datagram, Endpoint source, double t, std::uint64_t now_us);
  Disposition Deliver(const wire::Message& message, Endpoint source, double t, std::uint64_t now_us);
  // The plant runs to run time t with the PWM in force.
  void AdvancePlantTo(double t);

  // The duty on the motor: pwm_applied / pwm_full_scale.
  double duty() const;
  const BoardState& board() const { return board_; }
  double sample_s() const { return options_.sample_s; }

 private:
  double Boundary(long k) const;

  Plant& plant_;
  EncoderPair encoders_;
  BoardModelOptions options_;
  BoardState board_;
  std::mt19937_64 noise_rng_;
  double noise_p_, noise_theta_;
  std::int64_t glitch_p_ = 0, glitch_theta_ = 0;
  // encoder_stuck: the count held while run time is before *_until_.
  double stuck_p_until_ = -1.0, stuck_theta_until_ = -1.0;
  std::int64_t stuck_p_ = 0, stuck_theta_ = 0;
  bool freeze_p_ = false, freeze_theta_ = false;  // an encoder_stuck acted at this tick
  std::vector<ScenarioEvent> events_;  // sorted by t_s
  size_t next_event_ = 0;
  double plant_t_ = 0.0;
  double duty_time_ = 0.0;  // the duty's integral over time since the last tick
};

}  // namespace nmpc
