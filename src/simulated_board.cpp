#include "src/simulated_board.hpp"

#include <algorithm>
#include <cmath>

#include "plant/contract.hpp"

namespace nmpc {
namespace {

// The controller's address on the simulated network.
constexpr Endpoint kControllerEndpoint{0x7F000001u, 40001};

std::uint64_t Microseconds(double t) { return static_cast<std::uint64_t>(std::llround(t * 1e6)); }

}  // namespace

BoardModelOptions BoardModelOptionsFor(double sample_s, const LoopOptions& options) {
  BoardModelOptions o;
  o.sample_s = sample_s;
  o.watchdog_timeout_s = options.watchdog_timeout_s;
  o.pwm_full_scale = options.pwm_full_scale;
  o.end_switch_m = options.end_switch_m;
  o.seed = options.seed;
  o.sensor_noise_p_counts = options.sensor_noise_p_counts;
  o.sensor_noise_theta_counts = options.sensor_noise_theta_counts;
  o.events = options.events;
  return o;
}

namespace {
long StepsOf(double duration_s, double sample_s) {
  NMPC_DEMAND(std::isfinite(duration_s) && duration_s >= 0.0 && duration_s / sample_s < 1e9,
              "SimulatedBoard: duration {} s must be finite, >= 0 and under 10^9 samples of {} s", duration_s, sample_s);
  return std::lround(std::floor(duration_s / sample_s + 1e-9));
}
}  // namespace

SimulatedBoard::SimulatedBoard(Plant& plant, const EncoderPair& encoders, double sample_s,
                               const LoopOptions& options, const ProgressFn& progress)
    : model_(plant, encoders, BoardModelOptionsFor(sample_s, options)),
      options_(options),
      progress_(progress),
      sample_s_(sample_s),
      steps_(StepsOf(options.duration_s, sample_s)),
      link_(options.link, options.seed) {
  truth_.reserve(static_cast<size_t>(std::max(steps_, 0L)));
  uplink_.reserve(truth_.capacity());
  downlink_.reserve(truth_.capacity());
  downlink_impairments_.reserve(truth_.capacity());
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
      model_.AdvancePlantTo(boundary);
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
      DeliverToBoard(arrival);
    } else {
      Tick();
    }
  }
}

void SimulatedBoard::DeliverToBoard(const InFlight& datagram) {
  const wire::Message& message = datagram.message;
  const double t = datagram.arrival;
  Disposition d;
  if (datagram.corrupt) {
    wire::DatagramBuffer bytes{};
    const std::size_t n = wire::Encode(message, bytes);
    const std::uint32_t bit = datagram.bit % static_cast<std::uint32_t>(8 * n);
    bytes[bit / 8] = static_cast<std::uint8_t>(bytes[bit / 8] ^ (1u << (bit % 8)));
    d = model_.Deliver(std::span<const std::uint8_t>(bytes.data(), n), kControllerEndpoint, t,
                       Microseconds(std::max(t, 0.0)));
  } else {
    d = model_.Deliver(message, kControllerEndpoint, t, Microseconds(std::max(t, 0.0)));
  }
  if (d == Disposition::kInfoRequested) {
    // The reply is at once during the handshake; later it takes the
    // uplink's fixed latency: no draw, so that a late HELLO does not
    // reshuffle the run's random choices.
    const double delay = next_tick_ == 0 ? 0.0 : options_.link.uplink.latency_s;
    to_controller_.push_back({t + delay, order_++, model_.board().BoardInfoReply(message.seq)});
  }
}

void SimulatedBoard::Tick() {
  const long k = next_tick_;
  wire::Message frame;
  TruthRecord r = model_.Tick(k, Microseconds(static_cast<double>(k) * sample_s_), frame);
  const double up = link_.Uplink();
  const double down = link_.Downlink();
  const Impairment up_extra = link_.UplinkImpairment();
  downlink_impairments_.push_back(link_.DownlinkImpairment());
  uplink_.push_back(up);
  downlink_.push_back(down);
  r.frame_lost = up < 0.0 || up_extra.corrupt || InBlackout(r.t);
  if (!r.frame_lost && model_.board().peer().has_value()) {
    const double arrival = r.t + up + up_extra.extra_delay_s;
    to_controller_.push_back({arrival, order_++, frame});
    if (up_extra.duplicate) to_controller_.push_back({arrival, order_++, frame});
  }
  truth_.push_back(r);
  ++next_tick_;
  if (progress_ && (k % 20 == 0 || k + 1 == steps_)) {
    progress_(static_cast<double>(k + 1) / static_cast<double>(steps_));
  }
}

bool SimulatedBoard::InBlackout(double t) const {
  for (const ScenarioEvent& e : options_.events)
    if (e.kind == ScenarioEvent::Kind::kBlackout && e.Covers(t)) return true;
  return false;
}

double SimulatedBoard::ComputeDelay(double t_k) const {
  for (const ScenarioEvent& e : options_.events)
    if (e.kind == ScenarioEvent::Kind::kComputeOverrun && e.Covers(t_k)) return e.compute_delay_s;
  return options_.delay_mode == DelayMode::kFixed
             ? options_.fixed_delay_s
             : std::chrono::duration<double>(std::chrono::steady_clock::now() - delivered_wall_).count();
}

void SimulatedBoard::Send(const wire::Message& message) {
  if (closed_) return;
  // The controller's seq only grows: a message with the last one's seq is
  // a copy of it.
  const bool copy = have_sent_ && message.seq == last_sent_seq_;
  have_sent_ = true;
  last_sent_seq_ = message.seq;
  if (copy && next_tick_ > 0 && std::holds_alternative<wire::Command>(message.payload)) {
    SendCopy(message);
    return;
  }
  if (next_tick_ == 0) {
    // The handshake, before the run's clock starts.
    DeliverToBoard(InFlight{0.0, order_++, message});
    return;
  }
  if (delivered_ < 0 || delivered_ >= static_cast<long>(truth_.size())) {
    // Nothing to travel with (no frame handled yet): the downlink's fixed latency.
    if (!InBlackout(now_)) to_board_.push_back({now_ + options_.link.downlink.latency_s, order_++, message});
    return;
  }
  const size_t k = static_cast<size_t>(delivered_);
  const double up = uplink_[k], down = downlink_[k];
  TruthRecord& r = truth_[k];
  const double compute = ComputeDelay(r.t);
  const bool answer = std::holds_alternative<wire::Command>(message.payload) &&
                      std::get<wire::Command>(message.payload).answers_sensor_seq == k;
  if (answer) r.compute_delay_s = compute;
  now_ = std::max(now_, r.t + up + compute);
  // A message sent in a blackout is lost, as one the downlink drops.
  if (down < 0.0 || InBlackout(r.t + up + compute)) {
    if (answer) r.command_lost = true;
    return;
  }
  const Impairment& extra = downlink_impairments_[k];
  const double loop = up + compute + down + extra.extra_delay_s;
  if (answer) {
    r.loop_delay_s = loop;
    r.deadline_miss = loop > sample_s_;
    r.command_arrived = true;
  }
  to_board_.push_back({r.t + loop, order_++, message, extra.corrupt, extra.bit});
  if (extra.duplicate) to_board_.push_back({r.t + loop, order_++, message, extra.corrupt, extra.bit});
}

void SimulatedBoard::SendCopy(const wire::Message& message) {
  // It leaves at the controller's clock (the copy's time), with draws of
  // its own (SimulatedLink::DownlinkCopy).
  const double down = link_.DownlinkCopy();
  const Impairment extra = link_.DownlinkCopyImpairment();
  if (down < 0.0 || InBlackout(now_)) return;
  const double arrival = now_ + down + extra.extra_delay_s;
  to_board_.push_back({arrival, order_++, message, extra.corrupt, extra.bit});
  if (extra.duplicate) to_board_.push_back({arrival, order_++, message, extra.corrupt, extra.bit});
  // The truth of the frame it answers: the command reached the board when
  // its first copy did (a corrupted one is rejected there).
  const auto k = static_cast<size_t>(std::get<wire::Command>(message.payload).answers_sensor_seq);
  if (extra.corrupt || k >= truth_.size()) return;
  TruthRecord& r = truth_[k];
  const double loop = arrival - r.t;
  if (r.command_arrived && r.loop_delay_s <= loop) return;
  r.command_lost = false;
  r.command_arrived = true;
  r.loop_delay_s = loop;
  r.deadline_miss = loop > sample_s_;
}

}  // namespace nmpc
