#include "src/board_state.hpp"

#include <cstdlib>
#include <limits>
#include <type_traits>

#include "plant/contract.hpp"

namespace nmpc {
namespace {

std::uint32_t Saturate32(std::uint64_t v) {
  constexpr std::uint64_t kMax = std::numeric_limits<std::uint32_t>::max();
  return static_cast<std::uint32_t>(v < kMax ? v : kMax);
}

}  // namespace

const char* BoardModeName(BoardMode mode) {
  switch (mode) {
    case BoardMode::kDisarmed: return "DISARMED";
    case BoardMode::kArmed: return "ARMED";
    case BoardMode::kTripped: return "TRIPPED";
  }
  return "unknown";
}

const char* DispositionName(Disposition disposition) {
  switch (disposition) {
    case Disposition::kRejected: return "rejected";
    case Disposition::kWrongDirection: return "wrong_direction";
    case Disposition::kInfoRequested: return "info_requested";
    case Disposition::kArmed: return "armed";
    case Disposition::kDisarmed: return "disarmed";
    case Disposition::kApplied: return "applied";
    case Disposition::kIgnoredNotArmed: return "ignored_not_armed";
    case Disposition::kIgnoredWrongSource: return "ignored_wrong_source";
    case Disposition::kIgnoredStale: return "ignored_stale";
    case Disposition::kCopy: return "copy";
    case Disposition::kIgnoredOutOfRange: return "ignored_out_of_range";
    case Disposition::kIgnoredFault: return "ignored_fault";
  }
  return "unknown";
}

std::uint64_t BoardCounters::rejected_total() const {
  std::uint64_t n = wrong_direction;
  for (const std::uint64_t r : rejected) n += r;
  return n;
}

BoardState::BoardState(const wire::BoardInfo& info) : info_(info) {
  NMPC_DEMAND(wire::FieldsValid(info),
              "BoardState: board info: sample period {} us, watchdog {} us, counts per revolution {} and {}, and "
              "PWM full scale {} must be positive, and the PWM limit {} within 1 .. full scale",
              info.sample_period_us, info.watchdog_us, info.cart_counts_per_rev, info.pendulum_counts_per_rev,
              info.pwm_full_scale, info.pwm_limit);
}

Disposition BoardState::OnDatagram(std::span<const std::uint8_t> datagram, Endpoint source,
                                   std::uint64_t now_us) {
  wire::Message message;
  const wire::DecodeStatus status = wire::Decode(datagram, message);
  if (status != wire::DecodeStatus::kOk) {
    // The watchdog runs at every arrival, whatever the datagram holds.
    RunWatchdog(now_us);
    ++counters_.rejected[static_cast<std::size_t>(status)];
    return Disposition::kRejected;
  }
  return OnMessage(message, source, now_us);
}

Disposition BoardState::OnMessage(const wire::Message& message, Endpoint source, std::uint64_t now_us) {
  // An expired watchdog trips before the message acts: a COMMAND arriving
  // after the watchdog time finds the board TRIPPED.
  RunWatchdog(now_us);
  return std::visit(
      [&](const auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, wire::Hello>) {
          return OnHello(message.seq, source);
        } else if constexpr (std::is_same_v<T, wire::Arm>) {
          return OnArm(message.seq, source, now_us);
        } else if constexpr (std::is_same_v<T, wire::Disarm>) {
          return OnDisarm(message.seq, source);
        } else if constexpr (std::is_same_v<T, wire::Command>) {
          return OnCommand(message.seq, m, source, now_us);
        } else {
          ++counters_.wrong_direction;
          return Disposition::kWrongDirection;
        }
      },
      message.payload);
}

wire::Message BoardState::Tick(std::uint64_t now_us, const BoardInputs& inputs) {
  inputs_ = inputs;
  RunWatchdog(now_us);
  if (inputs_.fault && mode_ == BoardMode::kArmed) {
    Trip();
    ++counters_.fault_trips;
  }
  // The plan buffer: no answer to frame k - 1 has arrived when the plan in
  // force answers an older one, and its entry for k takes over.
  if (mode_ == BoardMode::kArmed && applied_command_seq_ != 0) SelectPlanEntry(next_frame_seq_);
  wire::SensorFrame f;
  f.applied_command_seq = applied_command_seq_;
  f.board_time_us = now_us;
  f.cart_count = inputs_.cart_count;
  f.pendulum_count = inputs_.pendulum_count;
  f.pwm_applied = pwm_applied();
  f.applied_sensor_seq = applied_sensor_seq_;
  f.status = status();
  f.commands_ignored = Saturate32(counters_.ignored());
  f.packets_rejected = Saturate32(counters_.rejected_total());
  f.plan_index = plan_index_;
  return wire::Message{next_frame_seq_++, f};
}

wire::Message BoardState::BoardInfoReply(std::uint32_t hello_seq) const {
  return wire::Message{hello_seq, info_};
}

std::int32_t BoardState::pwm_applied() const {
  if (inputs_.left_end_switch && pwm_ < 0) return 0;
  if (inputs_.right_end_switch && pwm_ > 0) return 0;
  return pwm_;
}

std::uint32_t BoardState::status() const {
  std::uint32_t s = 0;
  if (mode_ == BoardMode::kArmed) s |= wire::kStatusArmed;
  if (mode_ == BoardMode::kTripped) s |= wire::kStatusTripped;
  if (inputs_.left_end_switch) s |= wire::kStatusLeftEndSwitch;
  if (inputs_.right_end_switch) s |= wire::kStatusRightEndSwitch;
  if (inputs_.fault) s |= wire::kStatusFault;
  return s;
}

bool BoardState::WatchdogExpired(std::uint64_t now_us) const {
  const std::uint64_t elapsed = now_us > last_valid_us_ ? now_us - last_valid_us_ : 0;
  return mode_ == BoardMode::kArmed && elapsed >= info_.watchdog_us;
}

void BoardState::RunWatchdog(std::uint64_t now_us) {
  if (WatchdogExpired(now_us)) {
    Trip();
    ++counters_.watchdog_trips;
  }
}

bool BoardState::IsCopyOfCommandInForce(std::uint32_t seq, const wire::Command& command, Endpoint source) const {
  return mode_ == BoardMode::kArmed && peer_.has_value() && *peer_ == source && applied_command_seq_ != 0 &&
         seq == applied_command_seq_ && seq == last_seq_ && command == plan_;
}

bool BoardState::IsCopy(const wire::Message& message, Endpoint source, std::uint64_t now_us) const {
  const auto* command = std::get_if<wire::Command>(&message.payload);
  // An expired watchdog trips first (OnMessage), and the copy finds the
  // board TRIPPED.
  return command != nullptr && !WatchdogExpired(now_us) && IsCopyOfCommandInForce(message.seq, *command, source);
}

void BoardState::Trip() {
  mode_ = BoardMode::kTripped;
  ClearCommand();
}

void BoardState::ClearCommand() {
  pwm_ = 0;
  applied_command_seq_ = 0;
  applied_sensor_seq_ = 0;
  plan_ = wire::Command{};
  plan_index_ = 0;
}

void BoardState::SelectPlanEntry(std::int64_t j) {
  const std::int64_t i = j - static_cast<std::int64_t>(applied_sensor_seq_);
  // Entry 0 stays in force through tick a + 1: the answer to frame a + 1
  // is not due before tick a + 2.
  if (i < 2 || i <= static_cast<std::int64_t>(plan_index_)) return;
  const auto length = static_cast<std::int64_t>(plan_.plan_length);
  if (plan_index_ == plan_.plan_length) return;  // already run out
  if (i < length) {
    plan_index_ = static_cast<std::uint32_t>(i);
    pwm_ = plan_.pwm[plan_index_];
    ++counters_.plan_steps;
  } else {
    plan_index_ = plan_.plan_length;
    pwm_ = 0;
    ++counters_.plans_run_out;
  }
}

Disposition BoardState::OnHello(std::uint32_t seq, Endpoint source) {
  // While DISARMED a HELLO opens a session: frames go to its source, and
  // that source's seq restarts from the HELLO's (a restarted controller).
  if (mode_ == BoardMode::kDisarmed) {
    peer_ = source;
    last_seq_ = seq;
  }
  return Disposition::kInfoRequested;
}

Disposition BoardState::OnArm(std::uint32_t seq, Endpoint source, std::uint64_t now_us) {
  const bool from_peer = peer_.has_value() && *peer_ == source;
  if (mode_ != BoardMode::kDisarmed && !from_peer) {
    ++counters_.wrong_source;
    return Disposition::kIgnoredWrongSource;
  }
  if (from_peer && seq <= last_seq_) {
    ++counters_.stale;
    return Disposition::kIgnoredStale;
  }
  if (inputs_.fault) {
    ++counters_.fault_refused;
    return Disposition::kIgnoredFault;
  }
  mode_ = BoardMode::kArmed;
  peer_ = source;
  last_seq_ = seq;
  ClearCommand();
  last_valid_us_ = now_us;
  return Disposition::kArmed;
}

Disposition BoardState::OnDisarm(std::uint32_t seq, Endpoint source) {
  // Obeyed from any source in any state: stopping never needs ownership.
  mode_ = BoardMode::kDisarmed;
  ClearCommand();
  if (peer_.has_value() && *peer_ == source && seq > last_seq_) last_seq_ = seq;
  return Disposition::kDisarmed;
}

Disposition BoardState::OnCommand(std::uint32_t seq, const wire::Command& command, Endpoint source,
                                  std::uint64_t now_us) {
  if (mode_ != BoardMode::kArmed) {
    ++counters_.not_armed;
    return Disposition::kIgnoredNotArmed;
  }
  if (!peer_.has_value() || !(*peer_ == source)) {
    ++counters_.wrong_source;
    return Disposition::kIgnoredWrongSource;
  }
  if (IsCopyOfCommandInForce(seq, command, source)) {
    ++counters_.copies;
    return Disposition::kCopy;
  }
  if (seq <= last_seq_) {
    ++counters_.stale;
    ++counters_.older_plans_refused;
    return Disposition::kIgnoredStale;
  }
  for (std::uint32_t i = 0; i < command.plan_length; ++i) {
    const std::int64_t magnitude = std::abs(static_cast<std::int64_t>(command.pwm[i]));
    if (magnitude > static_cast<std::int64_t>(info_.pwm_limit)) {
      ++counters_.out_of_range;
      return Disposition::kIgnoredOutOfRange;
    }
  }
  last_seq_ = seq;
  plan_ = command;
  plan_index_ = 0;
  pwm_ = command.pwm[0];
  applied_command_seq_ = seq;
  applied_sensor_seq_ = command.answers_sensor_seq;
  last_valid_us_ = now_us;
  // A late answer: after tick j (the last frame sent) it starts at its
  // entry for j.
  if (next_frame_seq_ > 0) {
    const std::int64_t j = static_cast<std::int64_t>(next_frame_seq_) - 1;
    const std::int64_t i = j - static_cast<std::int64_t>(command.answers_sensor_seq);
    if (i >= static_cast<std::int64_t>(command.plan_length)) {
      plan_index_ = command.plan_length;
      pwm_ = 0;
      ++counters_.plans_run_out;
    } else if (i > 0) {
      plan_index_ = static_cast<std::uint32_t>(i);
      pwm_ = command.pwm[plan_index_];
    }
  }
  ++counters_.applied;
  return Disposition::kApplied;
}

}  // namespace nmpc
