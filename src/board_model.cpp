#include "src/board_model.hpp"

#include <algorithm>
#include <cmath>

#include "plant/contract.hpp"
#include "src/scenario_events.hpp"

namespace nmpc {
namespace {

std::uint32_t Microseconds32(double t) { return static_cast<std::uint32_t>(std::llround(t * 1e6)); }

// A board's 32-bit counter: it wraps.
std::int32_t Counter32(std::int64_t count) { return static_cast<std::int32_t>(static_cast<std::uint32_t>(count)); }

}  // namespace

wire::BoardInfo MakeBoardInfo(const EncoderPair& encoders, const BoardModelOptions& options) {
  wire::BoardInfo info;
  info.firmware_id = options.firmware_id;
  info.sample_period_us = Microseconds32(options.sample_s);
  info.watchdog_us = Microseconds32(options.watchdog_timeout_s);
  info.cart_counts_per_rev = static_cast<std::uint32_t>(encoders.cart.counts_per_rev());
  info.pendulum_counts_per_rev = static_cast<std::uint32_t>(encoders.pendulum.counts_per_rev());
  info.pwm_full_scale = static_cast<std::uint32_t>(options.pwm_full_scale);
  info.pwm_limit = info.pwm_full_scale;
  info.cart_travel_counts =
      std::isfinite(options.end_switch_m)
          ? static_cast<std::uint32_t>(std::llround(2.0 * options.end_switch_m / encoders.cart.step()))
          : 0;
  return info;
}

namespace {
const BoardModelOptions& Checked(const BoardModelOptions& o) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto counts = [](double v) { return std::isfinite(v) && v >= 0.0; };
  NMPC_DEMAND(positive(o.sample_s) && positive(o.watchdog_timeout_s) && o.pwm_full_scale >= 1 &&
                  o.end_switch_m > 0.0 && counts(o.sensor_noise_p_counts) && counts(o.sensor_noise_theta_counts),
              "BoardModel: sample {} s and watchdog {} s (finite, > 0), PWM full scale {} (>= 1), end switch {} m "
              "(> 0), sensor noise {} and {} counts (finite, >= 0)",
              o.sample_s, o.watchdog_timeout_s, o.pwm_full_scale, o.end_switch_m, o.sensor_noise_p_counts,
              o.sensor_noise_theta_counts);
  return o;
}
}  // namespace

BoardModel::BoardModel(Plant& plant, const EncoderPair& encoders, const BoardModelOptions& options)
    : plant_(plant),
      encoders_(encoders),
      options_(Checked(options)),
      board_(MakeBoardInfo(encoders, options)),
      noise_rng_(options.seed ^ 0x9e3779b97f4a7c15ULL),
      noise_p_(options.sensor_noise_p_counts),
      noise_theta_(options.sensor_noise_theta_counts),
      events_(options.events) {
  std::stable_sort(events_.begin(), events_.end(),
                   [](const ScenarioEvent& a, const ScenarioEvent& b) { return a.t_s < b.t_s; });
}

double BoardModel::Boundary(long k) const {
  return k == 0 ? 0.0 : static_cast<double>(k - 1) * options_.sample_s + options_.sample_s;
}

double BoardModel::duty() const {
  return static_cast<double>(board_.pwm_applied()) / static_cast<double>(options_.pwm_full_scale);
}

void BoardModel::AdvancePlantTo(double t) {
  if (t > plant_t_) {
    plant_.Advance(t - plant_t_, duty());
    duty_time_ += duty() * (t - plant_t_);
  }
  plant_t_ = std::max(plant_t_, t);
}

TruthRecord BoardModel::Tick(long k, std::uint64_t now_us, wire::Message& frame) {
  const double t_k = static_cast<double>(k) * options_.sample_s;
  AdvancePlantTo(Boundary(k));
  const double mean_before = k > 0 ? duty_time_ / options_.sample_s : 0.0;
  duty_time_ = 0.0;
  plant_t_ = t_k;
  // The board's events due by t_k act before the encoders are read.
  struct Effects final : EventEffects {
    BoardModel& b;
    explicit Effects(BoardModel& board) : b(board) {}
    void SetSensorNoise(bool on, double p_counts, double theta_counts) override {
      b.noise_p_ = on ? p_counts : 0.0;
      b.noise_theta_ = on ? theta_counts : 0.0;
    }
    void GlitchEncoder(bool cart_axis, int counts) override { (cart_axis ? b.glitch_p_ : b.glitch_theta_) += counts; }
    void StickEncoder(bool cart_axis, double until_s) override {
      double& until = cart_axis ? b.stuck_p_until_ : b.stuck_theta_until_;
      // An axis already stuck stays at its first count.
      if (until < b.plant_t_ - 1e-12) (cart_axis ? b.freeze_p_ : b.freeze_theta_) = true;
      until = std::max(until, until_s);
    }
  } effects(*this);
  freeze_p_ = freeze_theta_ = false;
  while (next_event_ < events_.size() && events_[next_event_].t_s <= t_k + 1e-12) {
    Dispatch(events_[next_event_++], effects);
  }

  TruthRecord r;
  r.t = t_k;
  r.x = plant_.state();
  std::normal_distribution<double> n01(0.0, 1.0);
  // Draw both always: switching noise on and off keeps the stream aligned.
  const double np = n01(noise_rng_), nt = n01(noise_rng_);
  std::int64_t cp = encoders_.cart.Count(plant_.cart_encoder_position()) + glitch_p_ + std::llround(noise_p_ * np);
  std::int64_t ct = encoders_.pendulum.Count(r.x[kTheta]) + glitch_theta_ + std::llround(noise_theta_ * nt);
  // encoder_stuck: the reading of its first tick, held; the true count after.
  if (freeze_p_) stuck_p_ = cp;
  if (freeze_theta_) stuck_theta_ = ct;
  if (t_k + 1e-12 < stuck_p_until_) cp = stuck_p_;
  if (t_k + 1e-12 < stuck_theta_until_) ct = stuck_theta_;
  r.cart_count = Counter32(cp);
  r.pendulum_count = Counter32(ct);
  r.p_measured = encoders_.cart.Decode(cp);
  r.theta_measured = encoders_.pendulum.Decode(ct);
  BoardInputs inputs;
  inputs.cart_count = r.cart_count;
  inputs.pendulum_count = r.pendulum_count;
  inputs.left_end_switch = r.x[kP] <= -options_.end_switch_m;
  inputs.right_end_switch = r.x[kP] >= options_.end_switch_m;
  frame = board_.Tick(now_us, inputs);
  r.seq = frame.seq;
  r.u_applied = duty();
  r.u_mean_before = mean_before;
  r.tripped = board_.mode() == BoardMode::kTripped;
  r.end_stop_hits = plant_.end_stop_impacts();
  return r;
}

Disposition BoardModel::Deliver(std::span<const std::uint8_t> datagram, Endpoint source, double t,
                                std::uint64_t now_us) {
  AdvancePlantTo(t);
  return board_.OnDatagram(datagram, source, now_us);
}

Disposition BoardModel::Deliver(const wire::Message& message, Endpoint source, double t, std::uint64_t now_us) {
  // A copy of the COMMAND in force leaves the motor's input as it is: the
  // plant's interval is not split at its arrival, so that a run whose
  // copies all find their COMMAND applied integrates as one without copies.
  if (board_.IsCopy(message, source, now_us)) return board_.OnMessage(message, source, now_us);
  AdvancePlantTo(t);
  return board_.OnMessage(message, source, now_us);
}

}  // namespace nmpc
