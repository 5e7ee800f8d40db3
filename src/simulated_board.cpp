#include "src/simulated_board.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "src/scenario_events.hpp"

namespace nmpc {
namespace {

// The controller's address on the simulated network, and the board's.
constexpr Endpoint kControllerEndpoint{0x7F000001u, 40001};

std::uint64_t Microseconds(double t) { return static_cast<std::uint64_t>(std::llround(t * 1e6)); }

// A board's 32-bit counter: it wraps.
std::int32_t Counter32(std::int64_t count) { return static_cast<std::int32_t>(static_cast<std::uint32_t>(count)); }

}  // namespace

wire::BoardInfo SimulatedBoardInfo(const EncoderPair& encoders, double sample_s, const LoopOptions& options) {
  wire::BoardInfo info;
  info.firmware_id = 0x53494D31u;  // "SIM1"
  info.sample_period_us = static_cast<std::uint32_t>(Microseconds(sample_s));
  info.watchdog_us = static_cast<std::uint32_t>(Microseconds(options.watchdog_timeout_s));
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

SimulatedBoard::SimulatedBoard(Plant& plant, const EncoderPair& encoders, double sample_s,
                               const LoopOptions& options, const ProgressFn& progress)
    : plant_(plant),
      encoders_(encoders),
      options_(options),
      progress_(progress),
      sample_s_(sample_s),
      steps_(std::lround(std::floor(options.duration_s / sample_s + 1e-9))),
      board_(SimulatedBoardInfo(encoders, sample_s, options)),
      link_(options.link, options.seed),
      noise_rng_(options.seed ^ 0x9e3779b97f4a7c15ULL),
      noise_p_(options.sensor_noise_p_counts),
      noise_theta_(options.sensor_noise_theta_counts),
      events_(options.events) {
  std::stable_sort(events_.begin(), events_.end(),
                   [](const ScenarioEvent& a, const ScenarioEvent& b) { return a.t_s < b.t_s; });
  truth_.reserve(static_cast<size_t>(std::max(steps_, 0L)));
  uplink_.reserve(truth_.capacity());
  downlink_.reserve(truth_.capacity());
}

std::vector<SimulatedBoard::InFlight>::iterator SimulatedBoard::Earliest(std::vector<InFlight>& q) {
  return std::min_element(q.begin(), q.end(), [](const InFlight& a, const InFlight& b) {
    return a.arrival < b.arrival || (a.arrival == b.arrival && a.order < b.order);
  });
}

double SimulatedBoard::TickBoundary() const {
  if (next_tick_ == 0) return 0.0;
  return static_cast<double>(next_tick_ - 1) * sample_s_ + sample_s_;
}

double SimulatedBoard::AppliedDuty() const {
  return static_cast<double>(board_.pwm_applied()) / static_cast<double>(options_.pwm_full_scale);
}

void SimulatedBoard::AdvancePlantTo(double t) {
  if (t > plant_t_) plant_.Advance(t - plant_t_, AppliedDuty());
  plant_t_ = std::max(plant_t_, t);
}

ReceiveResult SimulatedBoard::Receive(wire::Message& out, double deadline_s) {
  for (;;) {
    if (closed_) return ReceiveResult::kClosed;
    // The next board event: tick next_tick_, or an arrival before its
    // boundary (an arrival at the boundary itself comes after the tick).
    // Once every tick is done, the boundary is the run's end.
    const bool tick_due = next_tick_ < steps_;
    const double boundary = TickBoundary();
    const auto b = Earliest(to_board_);
    const bool arrival_first = b != to_board_.end() && b->arrival < boundary;
    const bool board_pending = tick_due || arrival_first;
    const double board_next = arrival_first ? b->arrival : boundary;
    // The controller's next message: before the board's next event (a tie
    // goes to the controller, whose answer cannot act before it anyway), and
    // before the run's end.
    const auto c = Earliest(to_controller_);
    const bool deliverable =
        c != to_controller_.end() && (board_pending ? c->arrival <= board_next : c->arrival < boundary);
    if (deliverable) {
      if (c->arrival > deadline_s) {
        now_ = std::max(now_, deadline_s);
        return ReceiveResult::kTimeout;
      }
      now_ = std::max(now_, c->arrival);
      out = c->message;
      delivered_ = std::holds_alternative<wire::SensorFrame>(out.payload) ? static_cast<long>(out.seq) : -1;
      delivered_wall_ = std::chrono::steady_clock::now();
      to_controller_.erase(c);
      return ReceiveResult::kMessage;
    }
    if (!board_pending) {
      // The run is over: the plant finishes the last interval, and what is
      // still in flight is dropped.
      AdvancePlantTo(boundary);
      closed_ = true;
      return ReceiveResult::kClosed;
    }
    if (board_next > deadline_s) {
      now_ = std::max(now_, deadline_s);
      return ReceiveResult::kTimeout;
    }
    if (arrival_first) {
      const InFlight arrival = *b;
      to_board_.erase(b);
      DeliverToBoard(arrival.message, arrival.arrival);
    } else {
      Tick();
    }
  }
}

void SimulatedBoard::DeliverToBoard(const wire::Message& message, double t) {
  AdvancePlantTo(t);
  const Disposition d = board_.OnMessage(message, kControllerEndpoint, Microseconds(std::max(t, 0.0)));
  if (d == Disposition::kInfoRequested) {
    // The reply takes the uplink's fixed latency: no draw, so that a late
    // HELLO does not reshuffle the run's random choices.
    to_controller_.push_back({t + options_.link.uplink.latency_s, order_++, board_.BoardInfoReply(message.seq)});
  }
}

void SimulatedBoard::Tick() {
  const long k = next_tick_;
  const double t_k = static_cast<double>(k) * sample_s_;
  // The plant finishes interval k-1 (which ends at t_{k-1} + Delta) and
  // interval k starts at t_k.
  AdvancePlantTo(TickBoundary());
  plant_t_ = t_k;
  // The board's events due by t_k act before the encoders are read.
  struct BoardEffects final : EventEffects {
    SimulatedBoard& b;
    explicit BoardEffects(SimulatedBoard& board) : b(board) {}
    void SetSensorNoise(bool on, double p_counts, double theta_counts) override {
      b.noise_p_ = on ? p_counts : 0.0;
      b.noise_theta_ = on ? theta_counts : 0.0;
    }
    void GlitchEncoder(bool cart_axis, int counts) override { (cart_axis ? b.glitch_p_ : b.glitch_theta_) += counts; }
  } effects(*this);
  while (next_event_ < events_.size() && events_[next_event_].t_s <= t_k + 1e-12) {
    Dispatch(events_[next_event_++], effects);
  }

  TruthRecord r;
  r.seq = static_cast<std::uint32_t>(k);
  r.t = t_k;
  r.x = plant_.state();
  std::normal_distribution<double> n01(0.0, 1.0);
  // Draw both always: switching noise on and off keeps the stream aligned.
  const double np = n01(noise_rng_), nt = n01(noise_rng_);
  const std::int64_t cp =
      encoders_.cart.Count(plant_.cart_encoder_position()) + glitch_p_ + std::llround(noise_p_ * np);
  const std::int64_t ct = encoders_.pendulum.Count(r.x[kTheta]) + glitch_theta_ + std::llround(noise_theta_ * nt);
  r.cart_count = Counter32(cp);
  r.pendulum_count = Counter32(ct);
  r.p_measured = encoders_.cart.Decode(cp);
  r.theta_measured = encoders_.pendulum.Decode(ct);
  BoardInputs inputs;
  inputs.cart_count = r.cart_count;
  inputs.pendulum_count = r.pendulum_count;
  inputs.left_end_switch = r.x[kP] <= -options_.end_switch_m;
  inputs.right_end_switch = r.x[kP] >= options_.end_switch_m;
  const wire::Message frame = board_.Tick(Microseconds(t_k), inputs);
  r.u_applied = AppliedDuty();
  r.tripped = board_.mode() == BoardMode::kTripped;

  const double up = link_.Uplink();
  const double down = link_.Downlink();
  uplink_.push_back(up);
  downlink_.push_back(down);
  r.frame_lost = up < 0.0;
  if (!r.frame_lost && board_.peer().has_value()) to_controller_.push_back({t_k + up, order_++, frame});
  truth_.push_back(r);
  ++next_tick_;
  if (progress_ && (k % 20 == 0 || k + 1 == steps_)) {
    progress_(static_cast<double>(k + 1) / static_cast<double>(steps_));
  }
}

void SimulatedBoard::Send(const wire::Message& message) {
  if (closed_) return;
  if (next_tick_ == 0) {
    // The handshake, before the run's clock starts.
    DeliverToBoard(message, 0.0);
    return;
  }
  if (delivered_ < 0 || delivered_ >= static_cast<long>(truth_.size())) {
    // Nothing to travel with (no frame handled yet): the downlink's fixed latency.
    to_board_.push_back({now_ + options_.link.downlink.latency_s, order_++, message});
    return;
  }
  const size_t k = static_cast<size_t>(delivered_);
  const double compute = options_.delay_mode == DelayMode::kFixed
                             ? options_.fixed_delay_s
                             : std::chrono::duration<double>(std::chrono::steady_clock::now() - delivered_wall_).count();
  const double up = uplink_[k], down = downlink_[k];
  TruthRecord& r = truth_[k];
  const bool answer = std::holds_alternative<wire::Command>(message.payload) &&
                      std::get<wire::Command>(message.payload).answers_sensor_seq == k;
  if (answer) r.compute_delay_s = compute;
  now_ = std::max(now_, r.t + up + compute);
  if (down < 0.0) {
    if (answer) r.command_lost = true;
    return;
  }
  const double loop = up + compute + down;
  if (answer) {
    r.loop_delay_s = loop;
    r.deadline_miss = loop > sample_s_;
  }
  to_board_.push_back({r.t + loop, order_++, message});
}

}  // namespace nmpc
