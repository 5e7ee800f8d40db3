// ControllerLoop against a scripted board: what it sends for what it
// receives, checked message by message against the protocol's rules
// (docs/protocol.md) rather than against the loop's own arithmetic.

#include "src/controller_loop.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <initializer_list>
#include <utility>

#include "plant/lumped_constants.hpp"
#include "src/frame_ring.hpp"
#include "tests/plant/contract_expect.hpp"
#include "tests/src/allocation_counter.hpp"

namespace nmpc {
namespace {

// A board that says what the test scripts and records what it is sent.
class ScriptedLink final : public DeviceLink {
 public:
  double Now() override { return now_; }
  ReceiveResult Receive(wire::Message& out, double deadline_s) override {
    if (script_.empty()) {
      now_ = deadline_s;
      return closed_when_done ? ReceiveResult::kClosed : ReceiveResult::kTimeout;
    }
    out = script_.front();
    script_.pop_front();
    now_ += 0.001;
    return ReceiveResult::kMessage;
  }
  void SendVersionProbe(std::uint32_t seq, std::uint32_t) override {
    probes.push_back(seq);
    if (answer_probe_as_version != 0) foreign = answer_probe_as_version;
  }
  std::uint8_t foreign_version() const override { return foreign; }
  void Push(const wire::Message& m) { script_.push_back(m); }
  void Send(const wire::Message& m) override {
    sent.push_back(m);
    // Answer a HELLO with the scripted info.
    if (answer_hello && std::holds_alternative<wire::Hello>(m.payload)) script_.push_front({m.seq, info});
  }
  void Frame(std::uint32_t seq, std::uint64_t t_us, std::int32_t cart, std::int32_t pendulum,
             std::uint32_t status = wire::kStatusArmed) {
    wire::SensorFrame f;
    f.board_time_us = t_us;
    f.cart_count = cart;
    f.pendulum_count = pendulum;
    f.status = status;
    script_.push_back({seq, f});
  }
  template <class T>
  std::vector<wire::Message> SentOf() const {
    std::vector<wire::Message> v;
    for (const wire::Message& m : sent)
      if (std::holds_alternative<T>(m.payload)) v.push_back(m);
    return v;
  }

  wire::BoardInfo info{7, 25000, 100000, 4096, 4096, 10000, 10000, 0};
  bool answer_hello = true;
  bool closed_when_done = true;
  std::vector<wire::Message> sent;
  std::vector<std::uint32_t> probes;
  std::uint8_t answer_probe_as_version = 0;  // a board of that version answers the probe
  std::uint8_t foreign = 0;

 private:
  std::deque<wire::Message> script_;
  double now_ = 0.0;
};

struct Fixture {
  explicit Fixture(const NmpcConfig& config = NmpcConfig{})
      : controller(DeriveLumpedConstants(PhysicalParameters{}), config) {
    options.decoders = {QuadratureEncoder(4096, 0.03), QuadratureEncoder(4096)};
    options.decoders.pendulum.Reset(0.0);
  }
  NmpcController controller;
  ScriptedLink link;
  ControllerLoopOptions options;
};

TEST(ControllerLoopHandshake, RefusesAnEncoderMismatchNamingBothValues) {
  Fixture f;
  f.link.info.pendulum_counts_per_rev = 2000;
  ControllerLoop loop(f.controller, f.link, f.options);
  try {
    loop.Connect();
    FAIL() << "no refusal";
  } catch (const HandshakeError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("2000"), std::string::npos) << what;
    EXPECT_NE(what.find("4096"), std::string::npos) << what;
    EXPECT_NE(what.find("pendulum"), std::string::npos) << what;
  }
  EXPECT_TRUE(f.link.SentOf<wire::Arm>().empty());
}

TEST(ControllerLoopHandshake, RefusesASamplePeriodMismatch) {
  Fixture f;
  f.link.info.sample_period_us = 20000;
  ControllerLoop loop(f.controller, f.link, f.options);
  EXPECT_THROW(loop.Connect(), HandshakeError);
}

TEST(ControllerLoopHandshake, GivesUpAfterItsHellosWhenNoBoardAnswers) {
  Fixture f;
  f.link.answer_hello = false;
  f.link.closed_when_done = false;
  f.options.hello_attempts = 3;
  ControllerLoop loop(f.controller, f.link, f.options);
  EXPECT_THROW(loop.Connect(), HandshakeError);
  const auto hellos = f.link.SentOf<wire::Hello>();
  ASSERT_EQ(hellos.size(), 3u);
  EXPECT_EQ(std::get<wire::Hello>(hellos[0].payload).sample_period_us, 25000u);
}

TEST(ControllerLoopHandshake, RefusesABoardOfThePreviousVersionNamingBoth) {
  Fixture f;
  f.link.answer_hello = false;  // a version-1 board drops version 2's HELLO
  f.link.closed_when_done = false;
  f.link.answer_probe_as_version = 1;
  ControllerLoop loop(f.controller, f.link, f.options);
  try {
    loop.Connect();
    FAIL() << "no refusal";
  } catch (const HandshakeError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("protocol version 1, this controller version 2"), std::string::npos) << what;
  }
  // The probe goes with the second HELLO, under a seq of its own.
  const auto hellos = f.link.SentOf<wire::Hello>();
  ASSERT_EQ(hellos.size(), 2u);
  ASSERT_EQ(f.link.probes.size(), 1u);
  EXPECT_EQ(f.link.probes[0], hellos[1].seq + 1);
  EXPECT_TRUE(f.link.SentOf<wire::Arm>().empty());
}

TEST(ControllerLoopHandshake, ABoardOfThisVersionGetsNoProbe) {
  Fixture f;
  ControllerLoop loop(f.controller, f.link, f.options);
  EXPECT_NO_THROW(loop.Connect());
  EXPECT_TRUE(f.link.probes.empty());
}

// Each COMMAND carries the plan's first K inputs, bounded as the first; the
// controller gets the inputs the board applied, looked up in the plans sent
// and replayed by the board's rules: checked against a twin controller
// stepped by hand with the inputs this test reads off its own schedule.
// A board whose frames arrive at scripted times on a virtual clock that
// honours the loop's deadlines: what the loop sends, and when.
class TimedLink final : public DeviceLink {
 public:
  double Now() override { return now_; }
  ReceiveResult Receive(wire::Message& out, double deadline_s) override {
    if (script_.empty() || script_.front().first > deadline_s) {
      if (script_.empty() && deadline_s >= end_s) return ReceiveResult::kClosed;
      now_ = std::max(now_, deadline_s);
      return ReceiveResult::kTimeout;
    }
    now_ = std::max(now_, script_.front().first);
    out = script_.front().second;
    script_.pop_front();
    return ReceiveResult::kMessage;
  }
  void Send(const wire::Message& m) override {
    // The step takes no time on this clock: the answer leaves on arrival.
    sent.push_back({now_, m});
    if (std::holds_alternative<wire::Hello>(m.payload)) script_.push_front({now_, {m.seq, info}});
  }
  void Frame(double at_s, std::uint32_t seq) {
    wire::SensorFrame f;
    f.board_time_us = 25000ull * seq;
    f.status = wire::kStatusArmed;
    script_.push_back({at_s, {seq, f}});
  }
  std::vector<std::pair<double, wire::Message>> Commands() const {
    std::vector<std::pair<double, wire::Message>> v;
    for (const auto& s : sent)
      if (std::holds_alternative<wire::Command>(s.second.payload)) v.push_back(s);
    return v;
  }
  wire::BoardInfo info{7, 25000, 100000, 4096, 4096, 10000, 10000, 0};
  double end_s = 1.0;  // after the script, the link closes at the first wait past this
  std::vector<std::pair<double, wire::Message>> sent;

 private:
  std::deque<std::pair<double, wire::Message>> script_;
  double now_ = 0.0;
};

std::vector<std::uint8_t> Bytes(const wire::Message& m) {
  wire::DatagramBuffer buf{};
  const std::size_t n = wire::Encode(m, buf);
  return {buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n)};
}

TEST(ControllerLoop, SendsEachCommandsCopiesAtTheirTimesUnlessANewerFrameComesFirst) {
  NmpcConfig config;
  config.command_copies = 3;
  config.command_copy_spacing_s = 0.004;
  NmpcController controller(DeriveLumpedConstants(PhysicalParameters{}), config);
  TimedLink link;
  ControllerLoopOptions options;
  options.decoders = {QuadratureEncoder(4096, 0.03), QuadratureEncoder(4096)};
  ControllerLoop loop(controller, link, options);
  loop.Connect();
  loop.Arm();
  // Frame 0 at 0.101 s: copies at 0.105 and 0.109. Frame 1 at 0.126 s, and
  // frame 2 at 0.128 s, before frame 1's first copy is due at 0.130.
  link.Frame(0.101, 0);
  link.Frame(0.126, 1);
  link.Frame(0.128, 2);
  link.end_s = 0.2;
  VectorFrameSink sink;
  EXPECT_EQ(loop.Run(sink), LoopEnd::kLinkClosed);
  const auto commands = link.Commands();
  ASSERT_EQ(commands.size(), 7u);
  const double expected_times[] = {0.101, 0.105, 0.109, 0.126, 0.128, 0.132, 0.136};
  const std::uint32_t answers[] = {0, 0, 0, 1, 2, 2, 2};
  for (std::size_t i = 0; i < commands.size(); ++i) {
    EXPECT_NEAR(commands[i].first, expected_times[i], 1e-12) << i;
    EXPECT_EQ(std::get<wire::Command>(commands[i].second.payload).answers_sensor_seq, answers[i]) << i;
  }
  // A copy is the same datagram: the same seq and the same bytes.
  for (const std::size_t i : {1u, 2u, 5u, 6u}) {
    EXPECT_EQ(commands[i].second.seq, commands[i - 1].second.seq) << i;
    EXPECT_EQ(Bytes(commands[i].second), Bytes(commands[i - 1].second)) << i;
  }
  EXPECT_LT(commands[2].second.seq, commands[3].second.seq);
  EXPECT_LT(commands[3].second.seq, commands[4].second.seq);
  EXPECT_EQ(loop.counters().commands, 3u);
  EXPECT_EQ(loop.counters().command_copies, 4u);
}

TEST(ControllerLoop, OneCopySendsEachCommandOnce) {
  NmpcConfig config;
  config.command_copies = 1;
  NmpcController controller(DeriveLumpedConstants(PhysicalParameters{}), config);
  TimedLink link;
  ControllerLoopOptions options;
  options.decoders = {QuadratureEncoder(4096, 0.03), QuadratureEncoder(4096)};
  ControllerLoop loop(controller, link, options);
  loop.Connect();
  loop.Arm();
  link.Frame(0.101, 0);
  link.Frame(0.126, 1);
  VectorFrameSink sink;
  loop.Run(sink);
  const auto commands = link.Commands();
  ASSERT_EQ(commands.size(), 2u);
  EXPECT_NEAR(commands[0].first, 0.101, 1e-12);
  EXPECT_NEAR(commands[1].first, 0.126, 1e-12);
  EXPECT_EQ(loop.counters().command_copies, 0u);
}

TEST(ControllerLoop, SendsThePlanAndStepsWithTheInputsTheBoardApplied) {
  NmpcConfig config;
  config.plan_inputs_sent = 5;
  config.delay_compensation_s = 0.005;  // the input now moves the prediction too
  Fixture f(config);
  NmpcController twin(DeriveLumpedConstants(PhysicalParameters{}), config);
  ControllerLoop loop(f.controller, f.link, f.options);
  loop.Connect();
  loop.Arm();
  auto frame = [&](std::uint32_t k, std::uint32_t status, std::uint32_t command, std::uint32_t index,
                   std::int32_t pwm) {
    wire::SensorFrame fr;
    fr.board_time_us = 1000000 + 25000ull * k;
    fr.cart_count = static_cast<std::int32_t>(3 * k);
    fr.pendulum_count = static_cast<std::int32_t>(2 * k) - 5;
    fr.status = status;
    fr.applied_command_seq = command;
    fr.plan_index = index;
    fr.pwm_applied = pwm;
    return wire::Message{k, fr};
  };
  // HELLO 1, ARM 2; then the commands answering frames 10, 11, 13 and 14
  // are seqs 3, 4, 5 and 6.
  f.link.Push(frame(10, wire::kStatusArmed, 0, 0, 0));
  f.link.Push(frame(11, wire::kStatusArmed, 3, 0, 0));
  f.link.Push(frame(13, wire::kStatusArmed, 4, 2, 0));  // 12 lost: entry 2 of plan 4
  f.link.Push(frame(14, wire::kStatusArmed, 5, 5, 0));  // plan 5 has run out
  f.link.Push(frame(15, wire::kStatusTripped, 0, 0, 0));
  f.link.Push(frame(16, wire::kStatusArmed, 77, 0, 2500));  // a plan not sent: the frame's PWM
  VectorFrameSink sink;
  loop.Run(sink);
  ASSERT_EQ(sink.records.size(), 6u);
  const auto commands = f.link.SentOf<wire::Command>();
  ASSERT_EQ(commands.size(), 5u);  // none while TRIPPED

  // The twin, with the plans the loop's controller made, as the test keeps
  // them: p3_0 is plan 3's entry 0, and so on.
  std::vector<std::vector<double>> plans;
  auto bounded = [&](double u) { return std::clamp(u, -config.u_max, config.u_max); };
  auto mean = [&](double held, double arrived) { return MeanInputOverInterval(config, held, arrived); };
  auto inputs = [](std::initializer_list<double> intervals, double now) {
    AppliedInputs a;
    a.intervals = static_cast<int>(intervals.size());
    std::copy(intervals.begin(), intervals.end(), a.interval.begin());
    a.now = now;
    return a;
  };
  const double full_scale = f.link.info.pwm_full_scale;
  double p3_0 = 0.0, p4_0 = 0.0, p4_2 = 0.0, p5_0 = 0.0;
  for (size_t i = 0; i < 6; ++i) {
    const FrameRecord& r = sink.records[i];
    AppliedInputs applied;
    switch (i) {
      case 0: applied = inputs({mean(0.0, 0.0)}, 0.0); break;
      // Plan 3 arrived after tick 10.
      case 1: applied = inputs({mean(0.0, p3_0)}, p3_0); break;
      // Plan 4 arrived after tick 11; at tick 12 it stays at entry 0 (the
      // answer to 12 is not due before 13), at 13 it moves to entry 2.
      case 2: applied = inputs({mean(p3_0, p4_0), mean(p4_0, p4_0)}, p4_2); break;
      // Plan 5 arrived after tick 13; frame 14 reports it run out.
      case 3: applied = inputs({mean(p4_2, p5_0)}, 0.0); break;
      // Tripped at tick 15 with 0 in force before it.
      case 4: applied = inputs({mean(0.0, 0.0)}, 0.0); break;
      // Plan 77 was not sent: the frames' two reports.
      default: applied = inputs({mean(0.0, 0.25)}, 0.25); break;
    }
    const ControlRecord& t = twin.Step(r.p_measured, r.theta_measured, r.dt_s, applied);
    EXPECT_EQ(t.u, r.control.u) << "frame " << r.seq;
    EXPECT_EQ(t.estimate, r.control.estimate) << "frame " << r.seq;
    if (i == 0) p3_0 = t.u;
    if (i == 1) p4_0 = t.u;
    if (i == 1) p4_2 = bounded(twin.plan()[2]);
    if (i == 2) p5_0 = t.u;
    if (!r.command_sent) continue;
    // The command: K entries, each the bounded plan input's PWM, 0 beyond.
    const auto& c = std::get<wire::Command>(commands[plans.size()].payload);
    EXPECT_EQ(c.answers_sensor_seq, r.seq);
    ASSERT_EQ(c.plan_length, 5u);
    EXPECT_EQ(c.pwm[0], loop.ToPwm(t.u));
    for (int j = 1; j < 5; ++j) EXPECT_EQ(c.pwm[static_cast<size_t>(j)], loop.ToPwm(bounded(twin.plan()[j])));
    for (size_t j = 5; j < wire::kMaxPlanInputs; ++j) EXPECT_EQ(c.pwm[j], 0);
    plans.emplace_back();
  }
  EXPECT_EQ(full_scale, 10000.0);  // 2500 is a duty of 0.25
  // The inputs in force mattered: the same frames stepped as if every
  // command had arrived give another estimate at frame 13.
  NmpcController naive(DeriveLumpedConstants(PhysicalParameters{}), config);
  State naive_estimate = State::Zero();
  for (size_t i = 0; i < 3; ++i) {
    const FrameRecord& r = sink.records[i];
    naive_estimate = naive.Step(r.p_measured, r.theta_measured, r.dt_s).estimate;
  }
  EXPECT_NE(naive_estimate, sink.records[2].control.estimate);
}

TEST(ControllerLoop, LossIsTheSeqGapAndDtTheBoardTimeDifference) {
  Fixture f;
  ControllerLoop loop(f.controller, f.link, f.options);
  loop.Connect();
  loop.Arm();
  f.link.Frame(10, 1000000, 0, 0);
  f.link.Frame(11, 1025000, 0, 0);
  f.link.Frame(14, 1100000, 0, 0);  // 12 and 13 lost
  f.link.Frame(13, 1075000, 0, 0);  // late: older than the newest
  f.link.Frame(15, 1125000, 0, 1);
  VectorFrameSink sink;
  EXPECT_EQ(loop.Run(sink), LoopEnd::kLinkClosed);
  ASSERT_EQ(sink.records.size(), 4u);
  EXPECT_EQ(sink.records[0].frames_missed, 0u);
  EXPECT_EQ(sink.records[0].dt_s, 0.0);
  EXPECT_EQ(sink.records[1].dt_s, 0.025);
  EXPECT_EQ(sink.records[2].seq, 14u);
  EXPECT_EQ(sink.records[2].frames_missed, 2u);
  EXPECT_EQ(sink.records[2].dt_s, 0.075);
  EXPECT_EQ(loop.counters().stale_frames, 1u);
  EXPECT_EQ(loop.counters().frames_missed, 2u);
  // One pendulum count decodes to 2 pi / 4096.
  EXPECT_DOUBLE_EQ(sink.records[3].theta_measured, 2.0 * 3.141592653589793 / 4096);
  // Every handled frame is answered once, in order, with a newer seq than
  // the ARM's.
  const auto commands = f.link.SentOf<wire::Command>();
  ASSERT_EQ(commands.size(), 4u);
  const std::uint32_t arm_seq = f.link.SentOf<wire::Arm>().at(0).seq;
  const std::uint32_t answers[] = {10, 11, 14, 15};
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(std::get<wire::Command>(commands[i].payload).answers_sensor_seq, answers[i]);
    EXPECT_GT(commands[i].seq, i == 0 ? arm_seq : commands[i - 1].seq);
  }
}

TEST(ControllerLoop, ThePwmsDutyNeverExceedsUMaxAtAnyFullScale) {
  // Full scales where u_max * full scale is and is not a whole number.
  for (const std::uint32_t full_scale : {1000000u, 10000u, 32767u, 9999u, 12345u, 65535u, 3u}) {
    Fixture f;
    f.link.info.pwm_full_scale = full_scale;
    f.link.info.pwm_limit = full_scale;
    ControllerLoop loop(f.controller, f.link, f.options);
    loop.Connect();
    const double u_max = f.controller.config().u_max;
    for (const double u : {u_max, -u_max, u_max - 1e-12, 0.25, -0.1, 0.0}) {
      const std::int32_t pwm = loop.ToPwm(u);
      const double duty = static_cast<double>(pwm) / full_scale;
      EXPECT_LE(std::abs(duty), u_max) << full_scale << " " << u;
      // Still the nearest PWM within the bound: never more than one step off u.
      EXPECT_LE(std::abs(duty - u), 1.0 / full_scale) << full_scale << " " << u;
    }
  }
}

TEST(ControllerLoop, StopSendsAZeroCommandThenDisarm) {
  Fixture f;
  ControllerLoop loop(f.controller, f.link, f.options);
  loop.Connect();
  loop.Arm();
  f.link.Frame(3, 75000, 0, 50);  // tilted: a nonzero command
  VectorFrameSink sink;
  loop.Run(sink);
  ASSERT_NE(std::get<wire::Command>(f.link.sent.back().payload).pwm[0], 0);
  loop.Stop();
  ASSERT_GE(f.link.sent.size(), 2u);
  const wire::Message& zero = f.link.sent[f.link.sent.size() - 2];
  ASSERT_TRUE(std::holds_alternative<wire::Command>(zero.payload));
  // A plan of one zero input: 0 now and after.
  EXPECT_EQ(std::get<wire::Command>(zero.payload), wire::SingleCommand(3, 0));
  EXPECT_EQ(std::get<wire::Command>(zero.payload).answers_sensor_seq, 3u);
  EXPECT_TRUE(std::holds_alternative<wire::Disarm>(f.link.sent.back().payload));
  EXPECT_GT(f.link.sent.back().seq, zero.seq);
}

// A board that falls silent after the loop's own DISARM (rig-emulator ends
// its run there) ends the run as motor_stopped; silent otherwise, as
// board_silent.
TEST(ControllerLoop, SilenceAfterThePlausibilityStopIsTheEndItAskedFor) {
  for (const bool jump : {false, true}) {
    Fixture f;
    f.link.closed_when_done = false;  // silent once the script is done
    ControllerLoop loop(f.controller, f.link, f.options);
    loop.Connect();
    loop.Arm();
    f.link.Frame(1, 25000, 0, 50);
    // 2000 pendulum counts in 25 ms: 123 rad/s, beyond the rig's 65.7.
    f.link.Frame(2, 50000, 0, jump ? 2050 : 50);
    VectorFrameSink sink;
    EXPECT_EQ(loop.Run(sink), jump ? LoopEnd::kMotorStopped : LoopEnd::kBoardSilent) << jump;
    EXPECT_EQ(loop.stop().verdict.reason, jump ? StopReason::kPendulumSpeed : StopReason::kNone);
  }
}

TEST(ControllerLoop, AnImplausibleJumpStopsTheMotorForGood) {
  Fixture f;
  f.options.rearm_after_frames = 1;  // even a loop that re-arms never does after the stop
  ControllerLoop loop(f.controller, f.link, f.options);
  loop.Connect();
  loop.Arm();
  f.link.Frame(1, 25000, 0, 50);
  f.link.Frame(2, 50000, 0, 50);
  // 400 pendulum counts in 25 ms: 0.61 rad, 24.5 rad/s (plausible); then
  // 2000 more: 3.07 rad, 123 rad/s, beyond the rig's 65.7.
  f.link.Frame(3, 75000, 0, 450);
  f.link.Frame(4, 100000, 0, 2450);
  f.link.Frame(5, 125000, 0, 2450, wire::kStatusTripped);
  f.link.Frame(6, 150000, 0, 2450, 0);
  VectorFrameSink sink;
  loop.Run(sink);
  ASSERT_EQ(sink.records.size(), 6u);
  EXPECT_FALSE(sink.records[2].stopped);
  EXPECT_EQ(sink.records[3].stop.reason, StopReason::kPendulumSpeed);
  EXPECT_NEAR(sink.records[3].stop.value, 2000 * 2.0 * 3.141592653589793 / 4096 / 0.025, 1e-9);
  for (size_t i = 3; i < 6; ++i) EXPECT_TRUE(sink.records[i].stopped) << i;
  EXPECT_EQ(loop.stop().verdict.reason, StopReason::kPendulumSpeed);
  EXPECT_EQ(loop.stop().seq, 4u);
  // After frame 4: a zero COMMAND answering it, then DISARM, then nothing
  // (no command, no ARM) for frames 5 and 6.
  const auto commands = f.link.SentOf<wire::Command>();
  ASSERT_EQ(commands.size(), 4u);
  EXPECT_EQ(std::get<wire::Command>(commands[3].payload).answers_sensor_seq, 4u);
  EXPECT_EQ(std::get<wire::Command>(commands[3].payload), wire::SingleCommand(4, 0));
  ASSERT_TRUE(std::holds_alternative<wire::Disarm>(f.link.sent.back().payload));
  EXPECT_EQ(f.link.sent.back().seq, commands[3].seq + 1);
  EXPECT_EQ(f.link.SentOf<wire::Arm>().size(), 1u);
  EXPECT_EQ(loop.counters().stopped_frames, 3u);
}

// The finite differences have no state without a measurement: each
// non-finite sample falls back. The EKF predicts over it: the plan starts
// from its finite prediction and nothing falls back. Either way the loop
// counts the sample and the command stays finite.
void ExpectNanAnswered(Estimator estimator) {
  NmpcConfig config;
  config.estimator = estimator;
  Fixture f(config);
  ScenarioEvent e;
  e.kind = ScenarioEvent::Kind::kMeasurementNan;
  e.t_s = 0.025;
  e.duration_s = 0.05;
  e.value = ScenarioEvent::BadValue::kMinusInf;
  e.measurement = ScenarioEvent::Measurement::kPendulum;
  f.options.events = {e};
  ControllerLoop loop(f.controller, f.link, f.options);
  loop.Connect();
  loop.Arm();
  for (std::uint32_t k = 0; k < 5; ++k) f.link.Frame(k + 1, 1000000 + 25000 * k, 0, 10);
  VectorFrameSink sink;
  loop.Run(sink);
  ASSERT_EQ(sink.records.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    const bool bad = i == 1 || i == 2;  // board time 25 ms and 50 ms from the first frame
    EXPECT_EQ(std::isinf(sink.records[i].theta_measured), bad) << i;
    EXPECT_TRUE(std::isfinite(sink.records[i].p_measured));
    EXPECT_TRUE(std::isfinite(sink.records[i].control.u));
    const bool falls_back = bad && estimator == Estimator::kFiniteDifference;
    EXPECT_EQ(sink.records[i].control.fallback != Fallback::kNone, falls_back) << i;
    EXPECT_EQ(sink.records[i].control.estimate.allFinite(), !falls_back) << i;
    EXPECT_FALSE(sink.records[i].stopped);
  }
  EXPECT_EQ(loop.counters().non_finite_measurements, 2u);
}

TEST(ControllerLoop, MeasurementNanFallsBackWithTheFiniteDifferences) {
  ExpectNanAnswered(Estimator::kFiniteDifference);
}

TEST(ControllerLoop, MeasurementNanIsPredictedOverByTheEkf) { ExpectNanAnswered(Estimator::kEkf); }

TEST(ControllerLoop, ContractsAtConstruction) {
  Fixture f;
  ControllerLoopOptions o = f.options;
  o.sample_period_us = 0;
  EXPECT_CONTRACT_VIOLATION(ControllerLoop(f.controller, f.link, o), "ControllerLoop: sample period 0 us");
  o = f.options;
  o.rearm_after_frames = -1;
  EXPECT_CONTRACT_VIOLATION(ControllerLoop(f.controller, f.link, o), "re-arm after -1 frames");
  o = f.options;
  o.duration_s = NAN;
  EXPECT_CONTRACT_VIOLATION(ControllerLoop(f.controller, f.link, o), "duration nan s");
  o = f.options;
  o.silence_timeout_s = 0.0;
  EXPECT_CONTRACT_VIOLATION(ControllerLoop(f.controller, f.link, o), "silence timeout 0 s");
  o.silence_timeout_s = INFINITY;  // never silent: a virtual-time board
  o.duration_s = INFINITY;         // until stopped
  EXPECT_NO_THROW(ControllerLoop(f.controller, f.link, o));
  o = f.options;
  o.plausibility.max_speed_m_per_s = 0.0;
  EXPECT_CONTRACT_VIOLATION(ControllerLoop(f.controller, f.link, o), "ControllerLoop: plausibility limits .* 0 m/s");
  o.plausibility.enabled = false;  // limits that are not used are not checked
  EXPECT_NO_THROW(ControllerLoop(f.controller, f.link, o));
  EXPECT_CONTRACT_VIOLATION(FrameRing(0, 61), "FrameRing: capacity 0, must be >= 1");
}

TEST(ControllerLoop, ReArmsAfterItsCountOfTrippedFramesAndNeverWithZero) {
  for (const int policy : {0, 3}) {
    Fixture f;
    f.options.rearm_after_frames = policy;
    ControllerLoop loop(f.controller, f.link, f.options);
    loop.Connect();
    loop.Arm();
    f.link.Frame(0, 0, 0, 0);
    f.link.Frame(1, 25000, 0, 0, wire::kStatusTripped);
    f.link.Frame(2, 50000, 0, 0, wire::kStatusTripped);
    f.link.Frame(4, 100000, 0, 0, wire::kStatusTripped);  // a gap restarts the count
    f.link.Frame(5, 125000, 0, 0, wire::kStatusTripped);
    f.link.Frame(6, 150000, 0, 0, wire::kStatusTripped);  // the third in sequence
    f.link.Frame(7, 175000, 0, 0, wire::kStatusArmed);
    VectorFrameSink sink;
    loop.Run(sink);
    ASSERT_EQ(sink.records.size(), 7u);
    std::vector<std::uint32_t> answered;
    for (const wire::Message& m : f.link.SentOf<wire::Command>()) {
      answered.push_back(std::get<wire::Command>(m.payload).answers_sensor_seq);
    }
    const size_t arms = f.link.SentOf<wire::Arm>().size();
    if (policy == 0) {
      EXPECT_EQ(arms, 1u);  // the first only
      EXPECT_EQ(answered, (std::vector<std::uint32_t>{0, 7}));
    } else {
      EXPECT_EQ(arms, 2u);
      EXPECT_TRUE(sink.records[5].rearmed);
      EXPECT_EQ(answered, (std::vector<std::uint32_t>{0, 6, 7}));
      // The re-ARM goes out before the command it makes count.
      const wire::Message arm = f.link.SentOf<wire::Arm>().at(1);
      const wire::Message cmd6 = f.link.SentOf<wire::Command>().at(1);
      EXPECT_LT(arm.seq, cmd6.seq);
    }
  }
}

// The real-time path: handling a frame into the preallocated ring (the
// step, the decode, the command's encode and send, the record's copy)
// allocates nothing; a full ring drops and counts.
TEST(ControllerLoop, HandlesFramesIntoTheRingWithoutAllocating) {
  Fixture f;
  ControllerLoop loop(f.controller, f.link, f.options);
  loop.Connect();
  loop.Arm();
  for (std::uint32_t k = 0; k < 40; ++k) f.link.Frame(k, 25000ull * k, static_cast<std::int32_t>(k), 30);
  f.link.sent.reserve(f.link.sent.size() + 64);
  FrameRing ring(32, static_cast<std::size_t>(f.controller.config().horizon) + 1);
  const long before = testing::AllocationCount();
  EXPECT_EQ(loop.Run(ring), LoopEnd::kLinkClosed);
  EXPECT_EQ(testing::AllocationCount(), before);
  EXPECT_EQ(loop.counters().frames, 40u);
  EXPECT_EQ(ring.dropped(), 8u);  // 40 records into 32 slots, none taken out
  FrameRecord r;
  ASSERT_TRUE(ring.Pop(r));
  EXPECT_EQ(r.seq, 0u);
  EXPECT_EQ(r.predicted_p.size(), static_cast<std::size_t>(f.controller.config().horizon) + 1);
}

}  // namespace
}  // namespace nmpc
