// The board's rules (docs/protocol.md, "The board's state machine") against
// hand-made schedules of datagrams and ticks, all sent as encoded bytes
// through OnDatagram: ownership by source address, stale seqs, the watchdog
// time plus at most one tick, no resume without ARM, DISARM from every
// state, the counters, the PWM limit, the end switches and the fault input,
// the plan buffer against hand-made schedules of arrivals and losses, copies
// of a COMMAND against one; then
// invariants over random schedules, and no allocation.

#include "src/board_state.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "tests/src/allocation_counter.hpp"
#include "tests/plant/contract_expect.hpp"

namespace nmpc {
namespace {

using wire::Message;

constexpr std::uint64_t kPeriodUs = 25000;
constexpr std::uint32_t kWatchdogUs = 100000;
constexpr std::uint32_t kPwmLimit = 8000;

wire::BoardInfo Info(std::uint32_t watchdog_us = kWatchdogUs, std::uint32_t period_us = kPeriodUs) {
  return wire::BoardInfo{0x10, period_us, watchdog_us, 4096, 4096, 10000, kPwmLimit, 60000};
}

const Endpoint kController{0x0A000001u, 5000};
const Endpoint kOtherHost{0x0A000002u, 5000};
const Endpoint kOtherPort{0x0A000001u, 5001};

// Sends `m` as the bytes a network would carry.
Disposition Send(BoardState& b, const Message& m, Endpoint from, std::uint64_t now_us) {
  wire::DatagramBuffer buf{};
  const std::size_t n = wire::Encode(m, buf);
  EXPECT_GT(n, 0u);
  return b.OnDatagram(std::span<const std::uint8_t>(buf.data(), n), from, now_us);
}
Message Hello(std::uint32_t seq) { return {seq, wire::Hello{wire::kVersion, kPeriodUs}}; }
Message Arm(std::uint32_t seq) { return {seq, wire::Arm{}}; }
Message Disarm(std::uint32_t seq) { return {seq, wire::Disarm{}}; }
Message Cmd(std::uint32_t seq, std::int32_t pwm, std::uint32_t answers = 0) {
  return {seq, wire::SingleCommand(answers, pwm)};
}
const wire::SensorFrame& FrameOf(const Message& m) { return std::get<wire::SensorFrame>(m.payload); }
// A COMMAND answering frame `answers` with the plan first, first + 1, ...
Message PlanCmd(std::uint32_t seq, std::uint32_t answers, std::uint32_t length, std::int32_t first) {
  wire::Command c;
  c.answers_sensor_seq = answers;
  c.plan_length = length;
  for (std::uint32_t i = 0; i < length; ++i) c.pwm[i] = first + static_cast<std::int32_t>(i);
  return {seq, c};
}

// A board armed by kController with ARM seq 1 at t = 0.
BoardState ArmedBoard() {
  BoardState b(Info());
  EXPECT_EQ(Send(b, Hello(0), kController, 0), Disposition::kInfoRequested);
  EXPECT_EQ(Send(b, Arm(1), kController, 0), Disposition::kArmed);
  return b;
}

TEST(BoardState, StartsDisarmedWithNoPeerAndPwmZero) {
  BoardState b(Info());
  EXPECT_EQ(b.mode(), BoardMode::kDisarmed);
  EXPECT_FALSE(b.peer().has_value());
  const Message f0 = b.Tick(0, {});
  const Message f1 = b.Tick(kPeriodUs, {12, -34, false, false, false});
  EXPECT_EQ(f0.seq, 0u);
  EXPECT_EQ(f1.seq, 1u);
  EXPECT_EQ(FrameOf(f1).board_time_us, kPeriodUs);
  EXPECT_EQ(FrameOf(f1).cart_count, 12);
  EXPECT_EQ(FrameOf(f1).pendulum_count, -34);
  EXPECT_EQ(FrameOf(f1).status, 0u);
  EXPECT_EQ(FrameOf(f1).pwm_applied, 0);
}

TEST(BoardState, HelloGetsTheBoardInfoAndBecomesThePeer) {
  BoardState b(Info());
  EXPECT_EQ(Send(b, Hello(77), kController, 0), Disposition::kInfoRequested);
  ASSERT_TRUE(b.peer().has_value());
  EXPECT_EQ(*b.peer(), kController);
  const Message reply = b.BoardInfoReply(77);
  EXPECT_EQ(reply.seq, 77u);
  EXPECT_EQ(std::get<wire::BoardInfo>(reply.payload), Info());
  EXPECT_EQ(b.mode(), BoardMode::kDisarmed);  // HELLO never arms
}

TEST(BoardState, AppliesCommandsFromThePeerAndReportsThem) {
  BoardState b = ArmedBoard();
  EXPECT_EQ(b.mode(), BoardMode::kArmed);
  EXPECT_EQ(b.pwm_applied(), 0);  // ARM alone applies nothing
  EXPECT_EQ(FrameOf(b.Tick(0, {})).status, wire::kStatusArmed);
  EXPECT_EQ(Send(b, Cmd(2, -1234, 0), kController, 3000), Disposition::kApplied);
  EXPECT_EQ(b.pwm_applied(), -1234);
  const wire::SensorFrame f = FrameOf(b.Tick(kPeriodUs, {}));
  EXPECT_EQ(f.pwm_applied, -1234);
  EXPECT_EQ(f.applied_command_seq, 2u);
  EXPECT_EQ(f.applied_sensor_seq, 0u);
  EXPECT_EQ(Send(b, Cmd(3, 500, 1), kController, kPeriodUs + 3000), Disposition::kApplied);
  const wire::SensorFrame g = FrameOf(b.Tick(2 * kPeriodUs, {}));
  EXPECT_EQ(g.applied_command_seq, 3u);
  EXPECT_EQ(g.applied_sensor_seq, 1u);
  EXPECT_EQ(b.counters().applied, 2u);
}

TEST(BoardState, IgnoresCommandsFromAnotherHostOrPort) {
  BoardState b = ArmedBoard();
  ASSERT_EQ(Send(b, Cmd(2, 100), kController, 1000), Disposition::kApplied);
  EXPECT_EQ(Send(b, Cmd(3, 7000), kOtherHost, 2000), Disposition::kIgnoredWrongSource);
  EXPECT_EQ(Send(b, Cmd(4, 7000), kOtherPort, 3000), Disposition::kIgnoredWrongSource);
  EXPECT_EQ(b.pwm_applied(), 100);
  EXPECT_EQ(b.counters().wrong_source, 2u);
  EXPECT_EQ(FrameOf(b.Tick(kPeriodUs, {})).commands_ignored, 2u);
  // An ignored command does not feed the watchdog; nor does another
  // source's ARM take the board over.
  EXPECT_EQ(Send(b, Arm(50), kOtherHost, 40000), Disposition::kIgnoredWrongSource);
  EXPECT_EQ(*b.peer(), kController);
  for (std::uint64_t t = 50000; t <= 100000; t += 10000) Send(b, Cmd(100 + static_cast<std::uint32_t>(t), 1, 0), kOtherPort, t);
  b.Tick(1000 + kWatchdogUs, {});
  EXPECT_EQ(b.mode(), BoardMode::kTripped);
}

TEST(BoardState, IgnoresStaleSeqs) {
  BoardState b(Info());
  Send(b, Hello(9), kController, 0);
  ASSERT_EQ(Send(b, Arm(10), kController, 0), Disposition::kArmed);
  // Commands sent before the ARM (a delayed queue) never apply after it.
  EXPECT_EQ(Send(b, Cmd(10, 1), kController, 1000), Disposition::kIgnoredStale);
  EXPECT_EQ(Send(b, Cmd(5, 1), kController, 1000), Disposition::kIgnoredStale);
  EXPECT_EQ(Send(b, Cmd(12, 300), kController, 2000), Disposition::kApplied);
  EXPECT_EQ(Send(b, Cmd(12, 400), kController, 3000), Disposition::kIgnoredStale);  // duplicate
  EXPECT_EQ(Send(b, Cmd(11, 500), kController, 4000), Disposition::kIgnoredStale);  // overtaken
  EXPECT_EQ(b.pwm_applied(), 300);
  EXPECT_EQ(Send(b, Cmd(20, 600), kController, 5000), Disposition::kApplied);  // gaps are fine
  EXPECT_EQ(b.pwm_applied(), 600);
  EXPECT_EQ(b.counters().stale, 4u);
  EXPECT_EQ(b.counters().older_plans_refused, 4u);
  // An ARM not newer than the last accepted seq is stale too, but no plan.
  EXPECT_EQ(Send(b, Arm(20), kController, 6000), Disposition::kIgnoredStale);
  EXPECT_EQ(b.pwm_applied(), 600);
  EXPECT_EQ(b.counters().stale, 5u);
  EXPECT_EQ(b.counters().older_plans_refused, 4u);
}

// The watchdog over schedules of ticks and commands arriving mid-interval:
// the board trips at the first tick at least watchdog_us after the last
// applied command, that is within watchdog_us plus one period.
struct WatchdogCase {
  std::uint32_t watchdog_us;
  std::uint32_t period_us;
  std::uint64_t arrival_offset_us;  // commands arrive this long after their frame's tick
  int commanded_ticks;              // ticks answered before the controller falls silent
};

class Watchdog : public ::testing::TestWithParam<WatchdogCase> {};

TEST_P(Watchdog, TripsWithinItsTimePlusOneTickAndStaysAtZeroUntilArm) {
  const WatchdogCase c = GetParam();
  BoardState b(Info(c.watchdog_us, c.period_us));
  Send(b, Hello(1), kController, 0);
  ASSERT_EQ(Send(b, Arm(2), kController, 0), Disposition::kArmed);
  std::uint32_t seq = 3;
  std::uint64_t last_applied = 0;
  std::uint64_t trip_time = 0;
  std::uint32_t last_frame = 0;
  for (int k = 0; k < 200; ++k) {
    const std::uint64_t t = static_cast<std::uint64_t>(k) * c.period_us;
    const Message frame = b.Tick(t, {});
    if (b.mode() == BoardMode::kTripped) {
      trip_time = t;
      EXPECT_EQ(FrameOf(frame).status, wire::kStatusTripped);
      EXPECT_EQ(FrameOf(frame).pwm_applied, 0);
      break;
    }
    // Not tripped: the watchdog time has not passed.
    ASSERT_LT(t - last_applied, c.watchdog_us) << "k " << k;
    if (k < c.commanded_ticks) {
      ASSERT_EQ(Send(b, Cmd(seq++, 2000, static_cast<std::uint32_t>(k)), kController, t + c.arrival_offset_us),
                Disposition::kApplied);
      last_applied = t + c.arrival_offset_us;
    }
  }
  ASSERT_GT(trip_time, 0u) << "never tripped";
  EXPECT_GE(trip_time - last_applied, c.watchdog_us);
  EXPECT_LE(trip_time - last_applied, static_cast<std::uint64_t>(c.watchdog_us) + c.period_us);
  EXPECT_EQ(b.counters().watchdog_trips, 1u);

  // No automatic resume: the peer's newer commands are ignored and counted.
  for (int k = 1; k <= 50; ++k) {
    const std::uint64_t t = trip_time + static_cast<std::uint64_t>(k) * c.period_us;
    EXPECT_EQ(Send(b, Cmd(seq++, 2000), kController, t - 1), Disposition::kIgnoredNotArmed);
    const Message frame = b.Tick(t, {});
    last_frame = frame.seq;
    ASSERT_EQ(FrameOf(frame).pwm_applied, 0);
    ASSERT_EQ(FrameOf(frame).status, wire::kStatusTripped);
  }
  EXPECT_EQ(b.counters().not_armed, 50u);
  // Only a new ARM from the peer resumes, and at PWM 0.
  const std::uint64_t t_arm = trip_time + 51 * static_cast<std::uint64_t>(c.period_us);
  EXPECT_EQ(Send(b, Arm(seq++), kController, t_arm), Disposition::kArmed);
  EXPECT_EQ(b.pwm_applied(), 0);
  EXPECT_EQ(Send(b, Cmd(seq++, -2500, last_frame), kController, t_arm + 10), Disposition::kApplied);
  EXPECT_EQ(b.pwm_applied(), -2500);
}

INSTANTIATE_TEST_SUITE_P(Schedules, Watchdog,
                         ::testing::Values(WatchdogCase{100000, 25000, 0, 10},      // a multiple of the period
                                           WatchdogCase{100000, 25000, 3000, 10},   // commands mid-interval
                                           WatchdogCase{110000, 25000, 24999, 10},  // not a multiple
                                           WatchdogCase{1500, 1000, 500, 10},       // a 1 kHz board
                                           WatchdogCase{600, 1000, 100, 1}));       // shorter than a tick

TEST(BoardState, ACommandAfterTheWatchdogTimeFindsTheBoardTripped) {
  BoardState b = ArmedBoard();
  ASSERT_EQ(Send(b, Cmd(2, 900), kController, 1000), Disposition::kApplied);
  // No tick in between: the arrival itself runs the watchdog.
  EXPECT_EQ(Send(b, Cmd(3, 900), kController, 1000 + kWatchdogUs - 1), Disposition::kApplied);
  EXPECT_EQ(Send(b, Cmd(4, 900), kController, 1000 + 2 * kWatchdogUs - 1), Disposition::kIgnoredNotArmed);
  EXPECT_EQ(b.mode(), BoardMode::kTripped);
  EXPECT_EQ(b.pwm_applied(), 0);
}

TEST(BoardState, ArmWithoutCommandsTripsAfterTheWatchdogTime) {
  BoardState b = ArmedBoard();
  b.Tick(kWatchdogUs - 1, {});
  EXPECT_EQ(b.mode(), BoardMode::kArmed);
  b.Tick(kWatchdogUs, {});
  EXPECT_EQ(b.mode(), BoardMode::kTripped);
}

TEST(BoardState, DisarmFromEveryStateAndEverySource) {
  for (const Endpoint from : {kController, kOtherHost}) {
    // DISARMED -> DISARMED
    BoardState d(Info());
    EXPECT_EQ(Send(d, Disarm(1), from, 0), Disposition::kDisarmed);
    EXPECT_EQ(d.mode(), BoardMode::kDisarmed);
    // ARMED, with a PWM in force -> DISARMED at PWM 0
    BoardState a = ArmedBoard();
    ASSERT_EQ(Send(a, Cmd(2, 4000), kController, 1000), Disposition::kApplied);
    EXPECT_EQ(Send(a, Disarm(3), from, 2000), Disposition::kDisarmed);
    EXPECT_EQ(a.mode(), BoardMode::kDisarmed);
    EXPECT_EQ(a.pwm_applied(), 0);
    const wire::SensorFrame f = FrameOf(a.Tick(kPeriodUs, {}));
    EXPECT_EQ(f.status, 0u);
    EXPECT_EQ(f.pwm_applied, 0);
    EXPECT_EQ(f.applied_command_seq, 0u);
    // TRIPPED -> DISARMED
    BoardState t = ArmedBoard();
    t.Tick(kWatchdogUs, {});
    ASSERT_EQ(t.mode(), BoardMode::kTripped);
    EXPECT_EQ(Send(t, Disarm(3), from, kWatchdogUs + 1), Disposition::kDisarmed);
    EXPECT_EQ(t.mode(), BoardMode::kDisarmed);
    EXPECT_EQ(FrameOf(t.Tick(kWatchdogUs + kPeriodUs, {})).status, 0u);
  }
}

TEST(BoardState, CountsCommandsWhileDisarmedOrTripped) {
  BoardState b(Info());
  for (std::uint32_t s = 1; s <= 3; ++s) EXPECT_EQ(Send(b, Cmd(s, 100), kController, s), Disposition::kIgnoredNotArmed);
  EXPECT_EQ(b.pwm_applied(), 0);
  Send(b, Hello(4), kController, 10);
  Send(b, Arm(5), kController, 10);
  b.Tick(10 + kWatchdogUs, {});
  ASSERT_EQ(b.mode(), BoardMode::kTripped);
  for (std::uint32_t s = 6; s <= 9; ++s) {
    EXPECT_EQ(Send(b, Cmd(s, 100), kController, 20 + kWatchdogUs), Disposition::kIgnoredNotArmed);
  }
  Send(b, Disarm(10), kController, 30 + kWatchdogUs);
  EXPECT_EQ(Send(b, Cmd(11, 100), kController, 40 + kWatchdogUs), Disposition::kIgnoredNotArmed);
  EXPECT_EQ(b.counters().not_armed, 8u);
  EXPECT_EQ(FrameOf(b.Tick(50 + kWatchdogUs, {})).commands_ignored, 8u);
  EXPECT_EQ(b.pwm_applied(), 0);
}

TEST(BoardState, ArmOwnershipAcrossSessions) {
  BoardState b = ArmedBoard();
  // While TRIPPED only the peer re-arms.
  b.Tick(kWatchdogUs, {});
  ASSERT_EQ(b.mode(), BoardMode::kTripped);
  EXPECT_EQ(Send(b, Arm(100), kOtherHost, kWatchdogUs + 1), Disposition::kIgnoredWrongSource);
  EXPECT_EQ(b.mode(), BoardMode::kTripped);
  // After a DISARM, a delayed copy of the old ARM is stale...
  Send(b, Disarm(7), kController, kWatchdogUs + 2);
  EXPECT_EQ(Send(b, Arm(1), kController, kWatchdogUs + 3), Disposition::kIgnoredStale);
  EXPECT_EQ(b.mode(), BoardMode::kDisarmed);
  // ...another host may take the board over...
  EXPECT_EQ(Send(b, Arm(3), kOtherHost, kWatchdogUs + 4), Disposition::kArmed);
  EXPECT_EQ(*b.peer(), kOtherHost);
  EXPECT_EQ(Send(b, Cmd(4, 10), kController, kWatchdogUs + 5), Disposition::kIgnoredWrongSource);
  EXPECT_EQ(Send(b, Cmd(4, 10), kOtherHost, kWatchdogUs + 6), Disposition::kApplied);
  // ...and a restarted controller, whose seq starts again at 1, opens a new
  // session with HELLO once the board is DISARMED.
  Send(b, Disarm(5), kOtherHost, kWatchdogUs + 7);
  EXPECT_EQ(Send(b, Hello(1), kController, kWatchdogUs + 8), Disposition::kInfoRequested);
  EXPECT_EQ(*b.peer(), kController);
  EXPECT_EQ(Send(b, Arm(2), kController, kWatchdogUs + 9), Disposition::kArmed);
  // A HELLO while ARMED changes nothing.
  EXPECT_EQ(Send(b, Hello(1), kOtherHost, kWatchdogUs + 10), Disposition::kInfoRequested);
  EXPECT_EQ(*b.peer(), kController);
  EXPECT_EQ(Send(b, Cmd(2, 10), kController, kWatchdogUs + 11), Disposition::kIgnoredStale);
  EXPECT_EQ(Send(b, Cmd(3, 10), kController, kWatchdogUs + 11), Disposition::kApplied);
}

TEST(BoardState, AppliesOnlyWithinThePwmLimit) {
  BoardState b = ArmedBoard();
  const std::int32_t limit = static_cast<std::int32_t>(kPwmLimit);
  EXPECT_EQ(Send(b, Cmd(2, limit), kController, 1), Disposition::kApplied);
  EXPECT_EQ(Send(b, Cmd(3, -limit), kController, 2), Disposition::kApplied);
  EXPECT_EQ(Send(b, Cmd(4, limit + 1), kController, 3), Disposition::kIgnoredOutOfRange);
  EXPECT_EQ(Send(b, Cmd(5, -limit - 1), kController, 4), Disposition::kIgnoredOutOfRange);
  EXPECT_EQ(Send(b, Cmd(6, std::numeric_limits<std::int32_t>::max()), kController, 5),
            Disposition::kIgnoredOutOfRange);
  // A message built in memory, bypassing the decoder's rule, is refused too.
  EXPECT_EQ(b.OnMessage(Cmd(7, std::numeric_limits<std::int32_t>::min()), kController, 6),
            Disposition::kIgnoredOutOfRange);
  EXPECT_EQ(b.pwm_applied(), -limit);
  EXPECT_EQ(b.counters().out_of_range, 4u);
}

TEST(BoardState, EndSwitchesHoldThePwmIntoThemAtZero) {
  BoardState b = ArmedBoard();
  BoardInputs at_left{0, 0, true, false, false};
  BoardInputs at_right{0, 0, false, true, false};
  Send(b, Cmd(2, -3000), kController, 1);
  wire::SensorFrame f = FrameOf(b.Tick(kPeriodUs, at_left));
  EXPECT_EQ(f.pwm_applied, 0);
  EXPECT_EQ(f.status, wire::kStatusArmed | wire::kStatusLeftEndSwitch);
  Send(b, Cmd(3, 3000), kController, kPeriodUs + 1);  // away from the left switch
  EXPECT_EQ(b.pwm_applied(), 3000);
  f = FrameOf(b.Tick(2 * kPeriodUs, at_right));
  EXPECT_EQ(f.pwm_applied, 0);
  EXPECT_EQ(f.status, wire::kStatusArmed | wire::kStatusRightEndSwitch);
  Send(b, Cmd(4, -3000, 1), kController, 2 * kPeriodUs + 1);  // away from the right switch
  EXPECT_EQ(FrameOf(b.Tick(3 * kPeriodUs, at_right)).pwm_applied, -3000);
  EXPECT_EQ(b.mode(), BoardMode::kArmed);  // a switch alone does not trip
}

TEST(BoardState, FaultTripsAndRefusesArm) {
  BoardState b = ArmedBoard();
  Send(b, Cmd(2, 1500), kController, 1);
  const BoardInputs fault{0, 0, false, false, true};
  const wire::SensorFrame f = FrameOf(b.Tick(kPeriodUs, fault));
  EXPECT_EQ(b.mode(), BoardMode::kTripped);
  EXPECT_EQ(f.pwm_applied, 0);
  EXPECT_EQ(f.status, wire::kStatusTripped | wire::kStatusFault);
  EXPECT_EQ(b.counters().fault_trips, 1u);
  EXPECT_EQ(Send(b, Arm(3), kController, kPeriodUs + 1), Disposition::kIgnoredFault);
  EXPECT_EQ(b.mode(), BoardMode::kTripped);
  b.Tick(2 * kPeriodUs, {});  // the fault clears; the board stays tripped
  EXPECT_EQ(b.mode(), BoardMode::kTripped);
  EXPECT_EQ(Send(b, Arm(4), kController, 2 * kPeriodUs + 1), Disposition::kArmed);
}

TEST(BoardState, RejectsBadDatagramsAndMessagesOnlyABoardSends) {
  BoardState b = ArmedBoard();
  ASSERT_EQ(Send(b, Cmd(2, 700), kController, 1), Disposition::kApplied);
  wire::DatagramBuffer buf{};
  const std::size_t n = wire::Encode(Cmd(3, -7000), buf);
  std::uint64_t t = 2;
  // Every single-bit flip of a valid COMMAND from the peer.
  for (std::size_t bit = 0; bit < 8 * n; ++bit) {
    wire::DatagramBuffer bad = buf;
    bad[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    ASSERT_EQ(b.OnDatagram(std::span<const std::uint8_t>(bad.data(), n), kController, t++), Disposition::kRejected);
  }
  EXPECT_EQ(b.OnDatagram(std::span<const std::uint8_t>(buf.data(), n - 1), kController, t++), Disposition::kRejected);
  EXPECT_EQ(b.OnDatagram({}, kController, t++), Disposition::kRejected);
  EXPECT_EQ(Send(b, Message{9, wire::SensorFrame{}}, kController, t++), Disposition::kWrongDirection);
  EXPECT_EQ(Send(b, Message{9, Info()}, kController, t++), Disposition::kWrongDirection);
  EXPECT_EQ(b.pwm_applied(), 700);
  EXPECT_EQ(b.mode(), BoardMode::kArmed);
  EXPECT_EQ(b.counters().rejected_total(), 8 * n + 2 + 2);
  EXPECT_EQ(b.counters().rejected[static_cast<std::size_t>(wire::DecodeStatus::kTooShort)], 1u);
  EXPECT_EQ(b.counters().wrong_direction, 2u);
  EXPECT_EQ(FrameOf(b.Tick(kPeriodUs, {})).packets_rejected, 8 * n + 4);
  // Garbage does not feed the watchdog.
  for (std::uint64_t s = kPeriodUs; s < 2 * kWatchdogUs; s += 5000) b.OnDatagram(buf, kController, s);
  EXPECT_EQ(b.mode(), BoardMode::kTripped);
}

TEST(BoardState, RefusesAnInvalidBoardInfo) {
  wire::BoardInfo bad = Info();
  bad.watchdog_us = 0;
  EXPECT_CONTRACT_VIOLATION(BoardState{bad}, "BoardState: board info: .* watchdog 0 us");
  bad = Info();
  bad.pwm_limit = bad.pwm_full_scale + 1;
  EXPECT_CONTRACT_VIOLATION(BoardState{bad}, "BoardState: board info: .*PWM limit");
}

// Random schedules of every kind of datagram from three sources, with the
// invariants checked after every step: a non-zero PWM only while ARMED and
// within the limit, never ARMED past the watchdog time at a tick, TRIPPED
// left only by ARM or DISARM, the counters accounting for every datagram.
// What the board applies at each tick of a hand-made schedule: which
// commands arrive (on time, late, stale) and which are lost.
struct Expected {
  std::int32_t pwm;
  std::uint32_t command_seq;
  std::uint32_t plan_index;
};
void ExpectFrame(BoardState& b, std::uint64_t k, const Expected& e, std::uint32_t watchdog_trips = 0) {
  const wire::SensorFrame f = FrameOf(b.Tick(k * kPeriodUs, {}));
  EXPECT_EQ(f.pwm_applied, e.pwm) << "tick " << k;
  EXPECT_EQ(f.applied_command_seq, e.command_seq) << "tick " << k;
  EXPECT_EQ(f.plan_index, e.plan_index) << "tick " << k;
  EXPECT_EQ(b.counters().watchdog_trips, watchdog_trips) << "tick " << k;
}

TEST(BoardState, PlanBufferRidesOutLostCommandsThenHoldsZero) {
  // A watchdog long enough for the whole plan of 4.
  BoardState b(Info(300000));
  Send(b, Hello(0), kController, 0);
  ASSERT_EQ(Send(b, Arm(1), kController, 0), Disposition::kArmed);
  ExpectFrame(b, 0, {0, 0, 0});
  ASSERT_EQ(Send(b, PlanCmd(2, 0, 4, 100), kController, 3000), Disposition::kApplied);  // answers frame 0
  EXPECT_EQ(b.pwm_applied(), 100);
  ExpectFrame(b, 1, {100, 2, 0});  // the answer to frame 1 is not due yet
  ASSERT_EQ(Send(b, PlanCmd(3, 1, 4, 200), kController, kPeriodUs + 3000), Disposition::kApplied);
  ExpectFrame(b, 2, {200, 3, 0});
  // The answers to frames 2 and 3 are lost: entries 2 and 3 of plan 3.
  ExpectFrame(b, 3, {202, 3, 2});
  ExpectFrame(b, 4, {203, 3, 3});
  // The plan has run out: zero, still reported as plan 3, past its end.
  ExpectFrame(b, 5, {0, 3, 4});
  EXPECT_EQ(b.mode(), BoardMode::kArmed);
  ExpectFrame(b, 6, {0, 3, 4});
  EXPECT_EQ(b.counters().plan_steps, 2u);
  EXPECT_EQ(b.counters().plans_run_out, 1u);
  // A new plan answering frame 6 takes over at once.
  ASSERT_EQ(Send(b, PlanCmd(8, 6, 4, 600), kController, 6 * kPeriodUs + 3000), Disposition::kApplied);
  ExpectFrame(b, 7, {600, 8, 0});
  // The answer to frame 7 is late: at tick 8 plan 8's entry 2, then the late
  // plan (answering 7) from its entry for tick 8, 1.
  ExpectFrame(b, 8, {602, 8, 2});
  ASSERT_EQ(Send(b, PlanCmd(9, 7, 4, 700), kController, 8 * kPeriodUs + 1000), Disposition::kApplied);
  EXPECT_EQ(b.pwm_applied(), 701);
  ExpectFrame(b, 9, {702, 9, 2});
  // An older plan (a delayed copy, a smaller seq) never replaces it.
  EXPECT_EQ(Send(b, PlanCmd(7, 6, 4, 900), kController, 9 * kPeriodUs + 2000), Disposition::kIgnoredStale);
  EXPECT_EQ(Send(b, PlanCmd(9, 7, 4, 900), kController, 9 * kPeriodUs + 2000), Disposition::kIgnoredStale);
  ExpectFrame(b, 10, {703, 9, 3});
  ExpectFrame(b, 11, {0, 9, 4});
  // The watchdog counts from the last applied COMMAND (t = 201 ms): it trips
  // at the first tick 300 ms after it, whatever the plan held.
  for (std::uint64_t k = 12; k <= 20; ++k) ExpectFrame(b, k, {0, 9, 4});
  ExpectFrame(b, 21, {0, 0, 0}, 1);
  EXPECT_EQ(b.mode(), BoardMode::kTripped);
}

TEST(BoardState, ACopyOfTheCommandInForceIsANoOpAndAnOlderOneIsStale) {
  // Each COMMAND sent twice, the copy 2 ms after the first; the watchdog
  // long enough for the whole plan of 4.
  BoardState b(Info(300000));
  Send(b, Hello(0), kController, 0);
  ASSERT_EQ(Send(b, Arm(1), kController, 0), Disposition::kArmed);
  ExpectFrame(b, 0, {0, 0, 0});
  // Both copies arrive: the second changes nothing and is no stale seq.
  ASSERT_EQ(Send(b, PlanCmd(2, 0, 4, 100), kController, 3000), Disposition::kApplied);
  EXPECT_EQ(Send(b, PlanCmd(2, 0, 4, 100), kController, 5000), Disposition::kCopy);
  EXPECT_EQ(b.pwm_applied(), 100);
  ExpectFrame(b, 1, {100, 2, 0});
  // The first of COMMAND 3 is lost, its copy arrives and applies.
  ASSERT_EQ(Send(b, PlanCmd(3, 1, 4, 200), kController, kPeriodUs + 5000), Disposition::kApplied);
  ExpectFrame(b, 2, {200, 3, 0});
  // Both copies of the answer to frame 2 lost: the plan moves on, and a
  // copy of plan 3 arriving late (after tick 3) leaves its entry 2 alone.
  ExpectFrame(b, 3, {202, 3, 2});
  EXPECT_EQ(Send(b, PlanCmd(3, 1, 4, 200), kController, 3 * kPeriodUs + 9000), Disposition::kCopy);
  EXPECT_EQ(b.pwm_applied(), 202);
  ExpectFrame(b, 4, {203, 3, 3});
  ExpectFrame(b, 5, {0, 3, 4});
  // A copy of a plan that has run out is still a copy: 0 stays.
  EXPECT_EQ(Send(b, PlanCmd(3, 1, 4, 200), kController, 5 * kPeriodUs + 1000), Disposition::kCopy);
  EXPECT_EQ(b.pwm_applied(), 0);
  // COMMAND 5 (answering frame 5) arrives before a late copy of COMMAND 4
  // (answering frame 4, its first lost): a copy arriving after a newer
  // COMMAND is stale, as is one of COMMAND 3 now.
  ASSERT_EQ(Send(b, PlanCmd(5, 5, 4, 500), kController, 5 * kPeriodUs + 3000), Disposition::kApplied);
  EXPECT_EQ(Send(b, PlanCmd(4, 4, 4, 400), kController, 5 * kPeriodUs + 4000), Disposition::kIgnoredStale);
  EXPECT_EQ(Send(b, PlanCmd(3, 1, 4, 200), kController, 5 * kPeriodUs + 4500), Disposition::kIgnoredStale);
  // The same seq with other contents is no copy of it.
  EXPECT_EQ(Send(b, PlanCmd(5, 5, 4, 501), kController, 5 * kPeriodUs + 5000), Disposition::kIgnoredStale);
  EXPECT_EQ(b.pwm_applied(), 500);
  ExpectFrame(b, 6, {500, 5, 0});
  EXPECT_EQ(b.counters().copies, 3u);
  EXPECT_EQ(b.counters().applied, 3u);
  EXPECT_EQ(b.counters().stale, 3u);
  EXPECT_EQ(b.counters().older_plans_refused, 3u);
  EXPECT_EQ(b.counters().ignored(), 3u);  // copies are not ignored commands
  // A copy does not restart the watchdog: 300 ms after COMMAND 5's arrival
  // (t = 128 ms) the board trips however many copies came since.
  for (std::uint64_t k = 7; k <= 17; ++k) {
    EXPECT_EQ(Send(b, PlanCmd(5, 5, 4, 500), kController, k * kPeriodUs + 1000), Disposition::kCopy) << k;
    // The plan moves on as if no copy had come: entries 2 and 3, then 0.
    const auto entry = static_cast<std::uint32_t>(std::min<std::uint64_t>(k - 5, 4));
    ExpectFrame(b, k, {entry < 4 ? 500 + static_cast<std::int32_t>(entry) : 0, 5, entry});
  }
  ExpectFrame(b, 18, {0, 0, 0}, 1);
  EXPECT_EQ(b.mode(), BoardMode::kTripped);
  // Tripped, a copy is a COMMAND while not armed; after the re-ARM (a newer
  // seq) it is stale.
  EXPECT_EQ(Send(b, PlanCmd(5, 5, 4, 500), kController, 18 * kPeriodUs + 1000), Disposition::kIgnoredNotArmed);
  ASSERT_EQ(Send(b, Arm(6), kController, 18 * kPeriodUs + 2000), Disposition::kArmed);
  EXPECT_EQ(Send(b, PlanCmd(5, 5, 4, 500), kController, 18 * kPeriodUs + 3000), Disposition::kIgnoredStale);
  EXPECT_EQ(b.pwm_applied(), 0);
}

TEST(BoardState, IsCopyPredictsWhatOnMessageDoes) {
  BoardState b(Info(300000));
  Send(b, Hello(0), kController, 0);
  ASSERT_EQ(Send(b, Arm(1), kController, 0), Disposition::kArmed);
  b.Tick(0, {});
  const Message plan = PlanCmd(2, 0, 4, 100);
  EXPECT_FALSE(b.IsCopy(plan, kController, 3000));  // not applied yet
  ASSERT_EQ(b.OnMessage(plan, kController, 3000), Disposition::kApplied);
  EXPECT_TRUE(b.IsCopy(plan, kController, 5000));
  EXPECT_FALSE(b.IsCopy(plan, kOtherPort, 5000));  // another source
  EXPECT_FALSE(b.IsCopy(PlanCmd(2, 0, 4, 101), kController, 5000));
  EXPECT_FALSE(b.IsCopy(Arm(2), kController, 5000));
  // Once the watchdog time has passed, OnMessage trips first.
  EXPECT_FALSE(b.IsCopy(plan, kController, 303000));
  EXPECT_EQ(b.OnMessage(plan, kController, 303000), Disposition::kIgnoredNotArmed);
}

TEST(BoardState, APlanOfOneInputHoldsZeroAfterOneMissedAnswer) {
  BoardState b = ArmedBoard();
  ExpectFrame(b, 0, {0, 0, 0});
  ASSERT_EQ(Send(b, PlanCmd(2, 0, 1, 50), kController, 3000), Disposition::kApplied);
  ExpectFrame(b, 1, {50, 2, 0});
  ExpectFrame(b, 2, {0, 2, 1});  // the answer to frame 1 did not come
  // A late answer (to frame 1, after tick 2) starts at its entry for tick 2.
  ASSERT_EQ(Send(b, PlanCmd(3, 1, 2, 60), kController, 2 * kPeriodUs + 500), Disposition::kApplied);
  EXPECT_EQ(b.pwm_applied(), 61);
  // One whose plan has already run out (answering frame 0 after tick 2:
  // entry 2 of 2) is applied as 0.
  ASSERT_EQ(Send(b, PlanCmd(4, 0, 2, 70), kController, 2 * kPeriodUs + 900), Disposition::kApplied);
  EXPECT_EQ(b.pwm_applied(), 0);
  ExpectFrame(b, 3, {0, 4, 2});
}

TEST(BoardState, RefusesAPlanWithAnyEntryAboveTheLimit) {
  BoardState b = ArmedBoard();
  ExpectFrame(b, 0, {0, 0, 0});
  Message m = PlanCmd(2, 0, 5, 10);
  std::get<wire::Command>(m.payload).pwm[4] = static_cast<std::int32_t>(kPwmLimit) + 1;
  EXPECT_EQ(Send(b, m, kController, 1000), Disposition::kIgnoredOutOfRange);
  std::get<wire::Command>(m.payload).pwm[4] = -static_cast<std::int32_t>(kPwmLimit);
  EXPECT_EQ(Send(b, m, kController, 2000), Disposition::kApplied);
  EXPECT_EQ(b.counters().out_of_range, 1u);
}

TEST(BoardState, ArmDisarmAndTripClearThePlan) {
  BoardState b = ArmedBoard();
  ExpectFrame(b, 0, {0, 0, 0});
  ASSERT_EQ(Send(b, PlanCmd(2, 0, 8, 10), kController, 1000), Disposition::kApplied);
  ExpectFrame(b, 1, {10, 2, 0});
  ExpectFrame(b, 2, {12, 2, 2});
  ASSERT_EQ(Send(b, Arm(3), kController, 2 * kPeriodUs + 10), Disposition::kArmed);
  ExpectFrame(b, 3, {0, 0, 0});
  ExpectFrame(b, 4, {0, 0, 0});
  ASSERT_EQ(Send(b, PlanCmd(4, 4, 8, 40), kController, 4 * kPeriodUs + 10), Disposition::kApplied);
  ASSERT_EQ(Send(b, Disarm(5), kController, 4 * kPeriodUs + 20), Disposition::kDisarmed);
  for (std::uint64_t k = 5; k <= 8; ++k) ExpectFrame(b, k, {0, 0, 0});
}

TEST(BoardState, KeepsItsInvariantsOverRandomSchedules) {
  std::mt19937_64 rng(18);
  const Endpoint sources[] = {kController, kOtherHost, kOtherPort};
  for (int run = 0; run < 200; ++run) {
    BoardState b(Info());
    std::uint64_t t = 0, next_tick = 0, last_armed_or_applied = 0;
    std::uint32_t seq[3] = {1, 1, 1};
    std::uint64_t datagrams = 0, accepted = 0, copies = 0;
    Message last_applied;
    std::uint32_t frames = 0;
    for (int step = 0; step < 400; ++step) {
      t += rng() % 20000;
      while (next_tick <= t) {
        const BoardMode before = b.mode();
        const bool fault = rng() % 200 == 0;
        const wire::SensorFrame f = FrameOf(b.Tick(next_tick, {0, 0, rng() % 50 == 0, rng() % 50 == 0, fault}));
        ++frames;
        if (b.mode() == BoardMode::kArmed) {
          ASSERT_LT(next_tick - last_armed_or_applied, kWatchdogUs);
        }
        if (before == BoardMode::kTripped) {
          ASSERT_EQ(b.mode(), BoardMode::kTripped);
        }
        if (b.mode() != BoardMode::kArmed) {
          ASSERT_EQ(f.pwm_applied, 0);
          ASSERT_EQ(f.applied_command_seq, 0u);
        }
        if (f.applied_command_seq != 0) {
          // The plan in force is the last applied COMMAND's; past its end, 0.
          ASSERT_EQ(f.applied_command_seq, last_applied.seq);
          const auto& c = std::get<wire::Command>(last_applied.payload);
          ASSERT_LE(f.plan_index, c.plan_length);
          if (!(f.status & (wire::kStatusLeftEndSwitch | wire::kStatusRightEndSwitch))) {
            ASSERT_EQ(f.pwm_applied, f.plan_index < c.plan_length ? c.pwm[f.plan_index] : 0);
          }
        }
        ASSERT_LE(std::abs(static_cast<std::int64_t>(f.pwm_applied)), std::int64_t{kPwmLimit});
        next_tick += kPeriodUs;
      }
      const std::size_t who = static_cast<std::size_t>(rng() % 3);
      // Mostly fresh seqs, sometimes replays and reorderings.
      const std::uint32_t s = rng() % 8 == 0 && seq[who] > 3 ? seq[who] - static_cast<std::uint32_t>(rng() % 3) : seq[who]++;
      const int kind = static_cast<int>(rng() % 10);
      const BoardMode before = b.mode();
      Disposition d = Disposition::kRejected;
      if (kind == 0) d = Send(b, Hello(s), sources[who], t);
      else if (kind == 1) d = Send(b, Arm(s), sources[who], t);
      else if (kind == 2 && rng() % 4 == 0) d = Send(b, Disarm(s), sources[who], t);
      else if (kind == 3) {
        wire::DatagramBuffer buf{};
        const std::size_t n = wire::Encode(Cmd(s, 5), buf);
        buf[rng() % n] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        d = b.OnDatagram(std::span<const std::uint8_t>(buf.data(), n), sources[who], t);
      } else {
        // Plans of 1 to 16 entries answering a recent frame, some entries
        // above the limit.
        const auto length = static_cast<std::uint32_t>(1 + rng() % 16);
        wire::Command c;
        c.answers_sensor_seq = frames > 0 ? frames - 1 - static_cast<std::uint32_t>(rng() % std::min(frames, 3u)) : 0;
        c.plan_length = length;
        for (std::uint32_t i = 0; i < length; ++i)
          c.pwm[i] = static_cast<std::int32_t>(rng() % (i == 0 ? 20001 : 16401)) - (i == 0 ? 10000 : 8200);
        // Sometimes a copy of the last applied COMMAND instead.
        const bool again = rng() % 6 == 0 && last_applied.seq != 0;
        const Message m = again ? last_applied : Message{s, c};
        d = Send(b, m, sources[who], t);
        if (d == Disposition::kApplied) last_applied = m;
        if (d == Disposition::kCopy) {
          ASSERT_TRUE(again);
          ++copies;
        }
      }
      ++datagrams;
      if (d == Disposition::kArmed || d == Disposition::kApplied) last_armed_or_applied = t;
      if (d == Disposition::kArmed || d == Disposition::kApplied || d == Disposition::kDisarmed ||
          d == Disposition::kInfoRequested) {
        ++accepted;
      }
      if (before == BoardMode::kTripped && b.mode() != BoardMode::kTripped) {
        ASSERT_TRUE(d == Disposition::kArmed || d == Disposition::kDisarmed) << DispositionName(d);
      }
      if (b.mode() != BoardMode::kArmed) {
        ASSERT_EQ(b.pwm_applied(), 0);
      }
      ASSERT_LE(std::abs(static_cast<std::int64_t>(b.pwm_applied())), std::int64_t{kPwmLimit});
    }
    const BoardCounters& c = b.counters();
    ASSERT_EQ(c.copies, copies);
    ASSERT_EQ(accepted + c.ignored() + c.rejected_total() + c.copies, datagrams);
  }
}

TEST(BoardState, AllocatesNothingAfterConstruction) {
  BoardState b(Info());
  std::vector<wire::DatagramBuffer> datagrams(6);
  const std::size_t sizes[] = {
      wire::Encode(Hello(1), datagrams[0]), wire::Encode(Arm(2), datagrams[1]),
      wire::Encode(Cmd(3, 10), datagrams[2]), wire::Encode(Cmd(4, 20), datagrams[3]),
      wire::Encode(Disarm(5), datagrams[4]), wire::Encode(Cmd(6, 30), datagrams[5])};
  const long before = testing::AllocationCount();
  std::uint64_t t = 0;
  for (int i = 0; i < 6; ++i) {
    b.OnDatagram(std::span<const std::uint8_t>(datagrams[static_cast<std::size_t>(i)].data(), sizes[i]),
                 kController, t);
    const Message frame = b.Tick(t, {});
    (void)frame;
    t += kPeriodUs;
  }
  EXPECT_EQ(testing::AllocationCount() - before, 0);
  EXPECT_EQ(b.counters().applied, 2u);
}

}  // namespace
}  // namespace nmpc
