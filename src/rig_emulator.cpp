#include "src/rig_emulator.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include <fmt/format.h>

#include "plant/lumped_constants.hpp"
#include "src/cpu_keep_awake.hpp"
#include "src/run_scenario.hpp"

namespace nmpc {
namespace {

// Polls CLOCK_MONOTONIC until it reaches t (an absolute deadline); returns
// the time it read last.
double SpinUntil(double t) {
  double now = MonotonicSeconds();
  while (now < t) {
    CpuRelax();
    now = MonotonicSeconds();
  }
  return now;
}

template <class Q>
auto Earliest(Q& q) {
  return std::min_element(q.begin(), q.end(), [](const auto& a, const auto& b) {
    return a.due < b.due || (a.due == b.due && a.order < b.order);
  });
}

template <class Bytes>
void FlipBit(Bytes& bytes, std::size_t size, std::uint32_t bit) {
  const std::uint32_t b = bit % static_cast<std::uint32_t>(8 * size);
  bytes[b / 8] = static_cast<std::uint8_t>(bytes[b / 8] ^ (1u << (b % 8)));
}

BoardModelOptions ModelOptions(const Scenario& sc) {
  BoardModelOptions o;
  o.sample_s = sc.controller.sample_s;
  o.watchdog_timeout_s = sc.watchdog_timeout_s;
  o.pwm_full_scale = sc.pwm_full_scale;
  o.end_switch_m = sc.plant_parameters.rail.end_stop_m;
  o.seed = sc.seed;
  o.sensor_noise_p_counts = sc.sensor_noise ? sc.p_noise_counts : 0.0;
  o.sensor_noise_theta_counts = sc.sensor_noise ? sc.theta_noise_counts : 0.0;
  o.events = sc.events;
  o.firmware_id = 0x454D5531u;  // "EMU1"
  return o;
}

}  // namespace

const char* ToString(RigEmulatorReport::End end) {
  switch (end) {
    case RigEmulatorReport::End::kDisarmed: return "disarmed";
    case RigEmulatorReport::End::kGraceOver: return "grace_over";
    case RigEmulatorReport::End::kStopRequested: return "stop_requested";
    case RigEmulatorReport::End::kNeverArmed: return "never_armed";
  }
  return "unknown";
}

RigEmulator::RigEmulator(const Scenario& sc, const RigEmulatorOptions& options)
    : sc_(sc),
      options_(options),
      plant_(MakeScenarioPlant(sc)),
      encoders_{QuadratureEncoder(sc.plant_parameters.encoders.cart_counts_per_rev,
                                  sc.plant_parameters.drive.pulley_radius_m),
                QuadratureEncoder(sc.plant_parameters.encoders.pendulum_counts_per_rev)},
      link_(sc.link, sc.seed),
      socket_(options.bind) {
  plant_->Reset(sc.initial_state);
  encoders_.cart.Reset(plant_->cart_encoder_position());
  encoders_.pendulum.Reset(sc.initial_state[kTheta]);
  model_ = std::make_unique<BoardModel>(*plant_, encoders_, ModelOptions(sc));
  steps_ = std::lround(std::floor(options.duration_s / sc.controller.sample_s + 1e-9));
  report_.truth.reserve(static_cast<size_t>(steps_));
  report_.tick_late_s.reserve(static_cast<size_t>(steps_));
  report_.all_tick_late_s.reserve(static_cast<size_t>(steps_) + 4096);
  frame_sent_.reserve(static_cast<size_t>(steps_));
  to_board_.reserve(256);
  to_controller_.reserve(256);
}

RigEmulator::~RigEmulator() = default;

double RigEmulator::RunTime(double t) const { return started_ ? std::max(0.0, t - run_t0_) : 0.0; }

std::uint64_t RigEmulator::BoardMicros(double t) const {
  return static_cast<std::uint64_t>(std::llround(std::max(0.0, t - t0_) * 1e6));
}

void RigEmulator::ReadSocket(double now) {
  std::array<std::uint8_t, 2048> buffer{};
  Endpoint from;
  while (const auto n = socket_.ReceiveFrom(buffer, from)) {
    ++report_.datagrams_in;
    const double delay = link_.Downlink();
    const Impairment extra = link_.DownlinkImpairment();
    if (delay < 0.0) {
      ++report_.dropped_in;
      MarkCommandLost({buffer.data(), *n});
      continue;
    }
    Pending p;
    p.size = std::min(*n, p.bytes.size());
    std::copy_n(buffer.begin(), p.size, p.bytes.begin());
    p.peer = from;
    if (extra.corrupt && p.size > 0) {
      FlipBit(p.bytes, p.size, extra.bit);
      ++report_.corrupted;
    }
    if (extra.extra_delay_s > 0.0) ++report_.held_back;
    p.due = now + delay + extra.extra_delay_s;
    p.received = now;
    p.order = order_++;
    to_board_.push_back(p);
    if (extra.duplicate) {
      ++report_.duplicated;
      p.order = order_++;
      to_board_.push_back(p);
    }
  }
}

bool RigEmulator::SendToController(const wire::Message& m, Endpoint to, double now) {
  Pending p;
  p.size = wire::Encode(m, p.bytes);
  p.peer = to;
  const double delay = link_.Uplink();
  const Impairment extra = link_.UplinkImpairment();
  if (delay < 0.0) {
    ++report_.dropped_out;
    return false;
  }
  if (extra.corrupt) {
    FlipBit(p.bytes, p.size, extra.bit);
    ++report_.corrupted;
  }
  if (extra.extra_delay_s > 0.0) ++report_.held_back;
  p.due = now + delay + extra.extra_delay_s;
  p.order = order_++;
  to_controller_.push_back(p);
  if (extra.duplicate) {
    ++report_.duplicated;
    p.order = order_++;
    to_controller_.push_back(p);
  }
  return !extra.corrupt;
}

void RigEmulator::Deliver(const Pending& p) {
  const std::span<const std::uint8_t> bytes(p.bytes.data(), p.size);
  wire::Message m;
  const bool decoded = wire::Decode(bytes, m) == wire::DecodeStatus::kOk;
  const Disposition d = model_->Deliver(bytes, p.peer, RunTime(p.due), BoardMicros(p.due));
  if (d == Disposition::kInfoRequested) SendToController(model_->board().BoardInfoReply(m.seq), p.peer, p.due);
  // The truth of the frame this command answers: when its answer came.
  if (!decoded || !started_ || !std::holds_alternative<wire::Command>(m.payload)) return;
  const std::uint32_t answers = std::get<wire::Command>(m.payload).answers_sensor_seq;
  const std::uint32_t i = answers - run_first_seq_;
  if (i >= report_.truth.size()) return;
  TruthRecord& r = report_.truth[i];
  if (r.loop_delay_s != 0.0) return;  // a copy
  r.command_lost = false;             // a copy of one the link dropped
  const double tick = run_t0_ + r.t;
  r.loop_delay_s = p.due - tick;
  r.deadline_miss = r.loop_delay_s > sc_.controller.sample_s;
  if (frame_sent_[i] >= 0.0) r.compute_delay_s = p.received - frame_sent_[i];
}

void RigEmulator::MarkCommandLost(std::span<const std::uint8_t> bytes) {
  // The truth of the frame a dropped COMMAND answers, as in virtual time:
  // lost until a copy of it reaches the board (Deliver).
  wire::Message m;
  if (!started_ || wire::Decode(bytes, m) != wire::DecodeStatus::kOk) return;
  if (!std::holds_alternative<wire::Command>(m.payload)) return;
  const std::uint32_t i = std::get<wire::Command>(m.payload).answers_sensor_seq - run_first_seq_;
  if (i >= report_.truth.size()) return;
  TruthRecord& r = report_.truth[i];
  if (r.loop_delay_s == 0.0) r.command_lost = true;
}

void RigEmulator::Tick(double deadline, double now) {
  report_.all_tick_late_s.push_back(now - deadline);
  if (!started_ && model_->board().mode() == BoardMode::kArmed) {
    started_ = true;
    run_t0_ = deadline;
  }
  wire::Message frame;
  const long k = started_ ? run_ticks_ : 0;  // k = 0 again and again holds the plant
  TruthRecord r = model_->Tick(k, BoardMicros(deadline), frame);
  ++ticks_;
  const std::optional<Endpoint>& peer = model_->board().peer();
  const std::size_t before = to_controller_.size();
  const bool sent = peer.has_value() && SendToController(frame, *peer, deadline);
  if (!started_) return;
  if (run_ticks_ == 0) run_first_seq_ = frame.seq;
  ++run_ticks_;
  if (static_cast<long>(report_.truth.size()) >= steps_) return;
  r.frame_lost = !sent;
  frame_sent_.push_back(sent ? to_controller_[before].due : -1.0);
  report_.truth.push_back(r);
  report_.tick_late_s.push_back(now - deadline);
}

RigEmulatorReport RigEmulator::Run(const std::atomic<bool>& stop) {
  const double period = sc_.controller.sample_s;
  t0_ = MonotonicSeconds();
  bool was_armed = false;
  for (;;) {
    if (stop.load(std::memory_order_relaxed)) {
      report_.end = RigEmulatorReport::End::kStopRequested;
      break;
    }
    if (model_->board().mode() != BoardMode::kDisarmed) was_armed = true;
    if (started_ && static_cast<double>(run_ticks_) * period > options_.duration_s + options_.grace_s) {
      report_.end = RigEmulatorReport::End::kGraceOver;
      break;
    }
    if (!started_ && static_cast<double>(ticks_) * period > options_.idle_timeout_s) {
      report_.end = RigEmulatorReport::End::kNeverArmed;
      break;
    }
    // The next thing due: the tick, a datagram to send, one to deliver.
    const double tick = t0_ + static_cast<double>(ticks_) * period;
    const auto out = Earliest(to_controller_);
    const auto in = Earliest(to_board_);
    double next = tick;
    if (out != to_controller_.end()) next = std::min(next, out->due);
    if (in != to_board_.end()) next = std::min(next, in->due);
    double now = MonotonicSeconds();
    if (now < next) {
      // Datagrams until spin_margin_s before the deadline, then the clock
      // polled up to it: the sleep's wake-up latency falls in the margin.
      const UdpSocket::Wait w = socket_.WaitReadable(next - options_.spin_margin_s, &stop);
      if (w == UdpSocket::Wait::kError) {
        throw std::runtime_error(
            fmt::format("cannot wait on the UDP socket: {}", std::strerror(socket_.error())));
      }
      if (w != UdpSocket::Wait::kTimeout) {
        ReadSocket(MonotonicSeconds());
        continue;
      }
      now = SpinUntil(next);
    }
    // One thing, the earliest; at equal times a datagram before the tick.
    if (out != to_controller_.end() && out->due == next && (in == to_board_.end() || out->due <= in->due)) {
      ++report_.datagrams_out;
      socket_.SendTo({out->bytes.data(), out->size}, out->peer);
      to_controller_.erase(out);
    } else if (in != to_board_.end() && in->due == next) {
      const Pending p = *in;
      to_board_.erase(in);
      Deliver(p);
    } else {
      Tick(tick, now);
      // Disarmed by the controller: the run ends at the first tick after
      // the DISARM, recorded (the motor at 0 in the truth) when the run
      // has ticks left.
      if (was_armed && started_ && model_->board().mode() == BoardMode::kDisarmed) {
        report_.end = RigEmulatorReport::End::kDisarmed;
        break;
      }
    }
    ReadSocket(MonotonicSeconds());
  }
  report_.board = model_->board().counters();
  return report_;
}

}  // namespace nmpc
