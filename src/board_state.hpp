#pragma once
// The board's rules (docs/protocol.md, "The board's state machine") as a
// pure state machine with no clock of its own: the caller passes the board
// time with every input. The simulated board, the rig emulator and the spec
// share it.
//
//   DISARMED --ARM--> ARMED --no applied COMMAND for watchdog_us--> TRIPPED (PWM 0)
//   TRIPPED --ARM (from the peer, newer seq)--> ARMED;  DISARM from any state -> DISARMED
//
// A COMMAND is applied only while ARMED, only from the address that armed
// the board, only with a seq newer than the last accepted one, and only
// with every entry of its plan within the PWM limit; every other one is
// ignored and counted. Datagrams that do not decode, or that only a board
// sends, are rejected and counted. Nothing here allocates after
// construction.
//
// The plan buffer: the board keeps the newest applied COMMAND's plan
// (answering frame a, K entries). Its entry 0 applies on arrival; at tick
// j >= a + 2 (no answer to frame j - 1 has arrived) entry j - a, and from
// j = a + K on PWM 0: the plan has run out. A plan arriving after tick j
// starts at entry j - a (a late answer). The watchdog runs as before: it
// trips T_wd after the last applied COMMAND, whatever the plan holds.
//
// Copies: a controller may send each COMMAND more than once, the same
// datagram. A COMMAND whose seq and contents are those of the COMMAND in
// force (the last applied one, its plan running or run out) is a copy: a
// no-op, counted in BoardCounters::copies and not as ignored; it does not
// restart the watchdog. A copy of a COMMAND that never arrived is newer
// than the last accepted seq and applies as the COMMAND; one arriving
// after a newer COMMAND is stale as before.

#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "src/wire_protocol.hpp"

namespace nmpc {

// A UDP source or destination: IPv4 address (host order) and port.
struct Endpoint {
  std::uint32_t ipv4 = 0;
  std::uint16_t port = 0;
  bool operator==(const Endpoint&) const = default;
};

enum class BoardMode : std::uint8_t { kDisarmed, kArmed, kTripped };
const char* BoardModeName(BoardMode mode);

// What the board's hardware reports at a tick.
struct BoardInputs {
  std::int32_t cart_count = 0;
  std::int32_t pendulum_count = 0;
  bool left_end_switch = false;   // closed: the cart is at the negative end
  bool right_end_switch = false;  // closed: the cart is at the positive end
  bool fault = false;             // the board's own fault input (driver, encoder, supply)
};

// What the board did with one datagram.
enum class Disposition : std::uint8_t {
  kRejected,            // did not decode (see BoardCounters::rejected)
  kWrongDirection,      // a message only a board sends
  kInfoRequested,       // HELLO: reply with BoardInfoReply(seq) to the source
  kArmed,               // ARM accepted
  kDisarmed,            // DISARM (always obeyed)
  kApplied,             // COMMAND applied
  kIgnoredNotArmed,     // COMMAND while DISARMED or TRIPPED
  kIgnoredWrongSource,  // COMMAND, or ARM while armed or tripped, from another address
  kIgnoredStale,        // seq not newer than the last accepted one from this address
  kCopy,                // a copy of the COMMAND in force: a no-op
  kIgnoredOutOfRange,   // |PWM| above the board's limit
  kIgnoredFault,        // ARM while the fault input is active
};
const char* DispositionName(Disposition disposition);

struct BoardCounters {
  std::array<std::uint64_t, wire::kDecodeStatusCount> rejected{};  // indexed by DecodeStatus
  std::uint64_t wrong_direction = 0;
  std::uint64_t not_armed = 0;
  std::uint64_t wrong_source = 0;
  std::uint64_t stale = 0;
  std::uint64_t out_of_range = 0;
  std::uint64_t fault_refused = 0;
  std::uint64_t applied = 0;
  std::uint64_t watchdog_trips = 0;
  std::uint64_t fault_trips = 0;
  std::uint64_t plan_steps = 0;      // ticks that moved to a later entry of the plan in force
  std::uint64_t plans_run_out = 0;   // plans that ran out (PWM 0 until the next COMMAND)
  std::uint64_t older_plans_refused = 0;  // COMMANDs not newer than the last accepted seq (also in stale)
  std::uint64_t copies = 0;  // copies of the COMMAND in force (not ignored: a no-op)
  // What SENSOR_FRAME reports as commands_ignored and packets_rejected.
  std::uint64_t ignored() const { return not_armed + wrong_source + stale + out_of_range + fault_refused; }
  std::uint64_t rejected_total() const;
};

class BoardState {
 public:
  // `info` is what the board announces in BOARD_INFO; the state machine
  // uses its watchdog_us and pwm_limit. Every BOARD_INFO field rule must
  // hold (wire::FieldsValid: a contract).
  explicit BoardState(const wire::BoardInfo& info);

  // One datagram from `source` at board time `now_us`: decodes it and acts.
  Disposition OnDatagram(std::span<const std::uint8_t> datagram, Endpoint source, std::uint64_t now_us);
  // One decoded message. Board times never decrease from call to call.
  Disposition OnMessage(const wire::Message& message, Endpoint source, std::uint64_t now_us);
  // Whether OnMessage(message, source, now_us) would take it as a copy of
  // the COMMAND in force (a no-op: the motor's input stays as it is).
  bool IsCopy(const wire::Message& message, Endpoint source, std::uint64_t now_us) const;
  // Tick k at `now_us`: takes the hardware inputs, runs the watchdog and the
  // fault check, and returns SENSOR_FRAME k (seq k, k = 0, 1, ...) to send to
  // peer().
  wire::Message Tick(std::uint64_t now_us, const BoardInputs& inputs);

  // The reply to the HELLO with this seq.
  wire::Message BoardInfoReply(std::uint32_t hello_seq) const;

  BoardMode mode() const { return mode_; }
  // The PWM the motor gets now: the command in force, held at 0 into a
  // closed end switch.
  std::int32_t pwm_applied() const;
  std::uint32_t status() const;
  // The entry of the plan in force (SensorFrame::plan_index).
  std::uint32_t plan_index() const { return plan_index_; }
  // Where frames go: the last HELLO's source while DISARMED, the address
  // that armed the board after an ARM; none before the first HELLO or ARM.
  const std::optional<Endpoint>& peer() const { return peer_; }
  const BoardCounters& counters() const { return counters_; }
  const wire::BoardInfo& info() const { return info_; }

 private:
  // Trips the board if the watchdog time has passed since the last applied
  // COMMAND (or the ARM).
  void RunWatchdog(std::uint64_t now_us);
  bool WatchdogExpired(std::uint64_t now_us) const;
  // `command` with `seq` from `source` is the COMMAND in force again.
  bool IsCopyOfCommandInForce(std::uint32_t seq, const wire::Command& command, Endpoint source) const;
  void Trip();
  // No command in force: PWM 0, no plan.
  void ClearCommand();
  // Puts the plan's entry for tick j in force (PWM 0 past its end).
  void SelectPlanEntry(std::int64_t j);
  Disposition OnHello(std::uint32_t seq, Endpoint source);
  Disposition OnArm(std::uint32_t seq, Endpoint source, std::uint64_t now_us);
  Disposition OnDisarm(std::uint32_t seq, Endpoint source);
  Disposition OnCommand(std::uint32_t seq, const wire::Command& command, Endpoint source, std::uint64_t now_us);

  wire::BoardInfo info_;
  BoardMode mode_ = BoardMode::kDisarmed;
  std::optional<Endpoint> peer_;
  std::uint32_t last_seq_ = 0;  // the newest seq accepted from peer_ (valid with peer_)
  std::int32_t pwm_ = 0;        // the command in force, before the end-switch interlock
  std::uint32_t applied_command_seq_ = 0;  // 0: no plan in force
  std::uint32_t applied_sensor_seq_ = 0;   // a, the frame the plan answers
  wire::Command plan_;                     // the applied COMMAND's plan
  std::uint32_t plan_index_ = 0;           // its entry in force; plan_.plan_length: run out
  std::uint64_t last_valid_us_ = 0;  // time of the ARM or the last applied COMMAND
  BoardInputs inputs_;
  std::uint32_t next_frame_seq_ = 0;
  BoardCounters counters_;
};

}  // namespace nmpc
