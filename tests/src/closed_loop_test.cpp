// The closed loop on the CVODE reference plant: the shipped swing-up
// scenario must bring the pendulum up and hold it within the bounds, and a
// fixed compute delay makes the run reproducible to the bit.

#include "src/closed_loop.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "plant/reference_plant.hpp"
#include "src/run_report.hpp"
#include "src/run_scenario.hpp"

namespace nmpc {
namespace {

std::vector<LoopSample> RunSwingUp(const Scenario& sc) {
  NmpcController ctl(DeriveLumpedConstants(sc.parameters), sc.controller);
  ReferencePlant plant(DeriveLumpedConstants(sc.parameters));
  plant.Reset(sc.initial_state);
  EncoderPair enc{QuadratureEncoder(sc.parameters.encoders.cart_counts_per_rev,
                                    sc.parameters.drive.pulley_radius_m),
                  QuadratureEncoder(sc.parameters.encoders.pendulum_counts_per_rev)};
  enc.cart.Reset(plant.cart_encoder_position());
  enc.pendulum.Reset(sc.initial_state[kTheta]);
  LoopOptions o;
  o.duration_s = sc.duration_s;
  o.delay_mode = sc.delay_mode;
  o.fixed_delay_s = sc.compute_delay_s;
  return RunClosedLoop(plant, enc, ctl, o);
}

TEST(ClosedLoop, ReferenceSwingUpSucceeds) {
  // The paper's formulation, whose Fig. 5 this reproduces (the default's
  // swing-up is the scenario test's, scenarios/reference_swing_up.yaml).
  Scenario sc = LoadScenario("scenarios/reference_swing_up.yaml");
  sc.controller.profile = Profile::kPaper;
  ApplyProfile(&sc.controller);
  ASSERT_EQ(sc.delay_mode, DelayMode::kFixed);
  const std::vector<LoopSample> log = RunSwingUp(sc);
  ASSERT_EQ(log.size(), 400u);
  const RunMetrics m = ComputeMetrics(log, sc);
  EXPECT_GE(m.upright_hold_s, 3.0) << "upright since " << m.upright_since_s;
  EXPECT_LE(m.max_abs_u, 0.5);
  // Soft position limit 0.7 m plus the written-down slack of 0.02 m.
  EXPECT_LE(m.max_abs_p, 0.72);
  EXPECT_EQ(m.fallbacks, 0);
  // Both bounds become active during the swing, as in the paper's Fig. 5:
  // the input saturates and the cart reaches the soft limit.
  EXPECT_DOUBLE_EQ(m.max_abs_u, 0.5);
  EXPECT_GT(m.max_abs_p, 0.69);
  // Ground truth for "upright": the plant's own angle, not the estimate.
  for (size_t i = log.size() - 120; i < log.size(); ++i) {
    EXPECT_LT(std::abs(WrapAngle(log[i].x_true[kTheta])), 0.05) << "t = " << log[i].t;
  }
}

// What the estimator predicts with is what the motor had: over every
// sample interval since the previous frame, the input the EKF took equals
// the board's own record of the mean duty over that interval (the
// simulated board's truth), through lost frames (gaps of several samples),
// lost commands (the plan's later entries, its end), watchdog trips and
// re-arms. The loop delays are fixed and equal to delay_compensation_s, so
// that the arrival the controller assumes is the arrival; what is left is
// the PWM's quantisation.
TEST(ClosedLoop, TheEstimatorPredictsWithTheInputsTheMotorHad) {
  Scenario sc = LoadScenario("scenarios/swing_up.yaml");
  sc.duration_s = 8.0;
  sc.seed = 3;
  sc.controller.plan_inputs_sent = 4;
  sc.controller.delay_compensation_s = 0.005;
  sc.compute_delay_s = 0.001;
  sc.link.uplink.latency_s = 0.002;
  sc.link.uplink.loss_probability = 0.25;
  sc.link.downlink.latency_s = 0.002;
  sc.link.downlink.burst = BurstLoss{true, 0.0625, 0.25, 1.0};
  sc.watchdog_timeout_s = 0.15;
  sc.rearm_after_frames = 1;
  // Each COMMAND once: a copy applied in place of its lost first arrives a
  // spacing later than the controller assumes (it cannot tell which copy
  // came), and this test's truth is the arrival the controller assumes.
  sc.controller.command_copies = 1;
  NmpcController controller(DeriveLumpedConstants(sc.parameters), sc.controller);
  const std::vector<LoopSample> log = RunScenarioLoop(sc, controller);
  ASSERT_EQ(log.size(), 320u);
  // The board applies round(u * full scale) / full scale.
  const double quantisation = 0.5 / sc.pwm_full_scale + 1e-12;
  long checked = 0, gaps = 0, after_lost_command = 0, trips = 0, compared = 0;
  long previous = -1;
  for (long k = 0; k < static_cast<long>(log.size()); ++k) {
    trips += log[static_cast<size_t>(k)].watchdog;
    if (!log[static_cast<size_t>(k)].controlled) continue;
    const ControlRecord& c = log[static_cast<size_t>(k)].control;
    if (previous >= 0) {
      SCOPED_TRACE(testing::Message() << "frame " << k << ", previous " << previous);
      ASSERT_EQ(c.samples_predicted, std::min<long>(k - previous, kEkfMaxSamplesPredicted));
      gaps += k - previous > 1;
      after_lost_command += log[static_cast<size_t>(previous)].command_lost;
      for (int s = 0; s < c.samples_predicted; ++s) {
        const double truth = log[static_cast<size_t>(previous + 1 + s)].u_mean_before;
        EXPECT_NEAR(c.u_predicted[static_cast<size_t>(s)], truth, quantisation) << "interval " << s;
        ++compared;
      }
      ++checked;
    }
    previous = k;
  }
  // The run has every case in it.
  EXPECT_GT(checked, 150);
  EXPECT_GT(gaps, 20);
  EXPECT_GT(after_lost_command, 20);
  EXPECT_GT(trips, 0);
  EXPECT_GT(compared, checked);
}

// A copy of a COMMAND whose first was lost reaches the board and is
// applied; copies that find their COMMAND applied change nothing. The first
// COMMAND answering frame 20 (t = 0.5 s) leaves at 0.503 s (2 ms up, 1 ms
// compute) into a 1 ms blackout (no tick in it); its copy leaves 2 ms
// later, after it, and arrives 2 ms after that.
TEST(ClosedLoop, ACopyArrivingWhenTheFirstWasLostIsApplied) {
  Scenario sc = LoadScenario("scenarios/tip_disturbance.yaml");
  sc.duration_s = 1.0;
  sc.initial_state[kTheta] = 0.15;  // the motor is driven: each sample's input differs
  sc.compute_delay_s = 0.001;
  sc.link = LinkConfig{};
  sc.link.uplink.latency_s = 0.002;
  sc.link.downlink.latency_s = 0.002;
  ScenarioEvent blackout;
  blackout.kind = ScenarioEvent::Kind::kBlackout;
  blackout.t_s = 0.5025;
  blackout.duration_s = 0.001;
  sc.events.push_back(blackout);
  sc.controller.command_copy_spacing_s = 0.002;
  auto run = [&](int copies) {
    sc.controller.command_copies = copies;
    NmpcController controller(DeriveLumpedConstants(sc.parameters), sc.controller);
    return RunScenarioLoop(sc, controller);
  };
  const std::vector<LoopSample> once = run(1), twice = run(2);
  ASSERT_EQ(once.size(), 40u);
  ASSERT_EQ(twice.size(), 40u);
  EXPECT_TRUE(once[20].command_lost);
  EXPECT_FALSE(once[20].command_arrived);
  EXPECT_FALSE(twice[20].command_lost);
  ASSERT_TRUE(twice[20].command_arrived);
  EXPECT_NEAR(twice[20].loop_delay_s, 0.007, 1e-9);
  // Before the loss the two runs are the same to the bit: every copy found
  // its COMMAND applied and did not split the plant's interval.
  for (size_t k = 0; k <= 20; ++k) {
    EXPECT_EQ(once[k].x_true, twice[k].x_true) << "sample " << k;
    EXPECT_EQ(once[k].control.u, twice[k].control.u) << "sample " << k;
  }
  // With one copy the board rode out the loss on plan 19's entry 1, with
  // two it applied the answer to frame 20: the motors differ from then on.
  EXPECT_NE(once[21].x_true, twice[21].x_true);
  for (size_t k = 0; k < 40; ++k) {
    if (k != 20) {
      EXPECT_FALSE(once[k].command_lost) << "sample " << k;
    }
    EXPECT_FALSE(twice[k].command_lost) << "sample " << k;
  }
}

TEST(ClosedLoop, FixedDelayRunsAreBitIdentical) {
  Scenario sc = LoadScenario("scenarios/reference_swing_up.yaml");
  sc.duration_s = 2.0;
  const std::vector<LoopSample> a = RunSwingUp(sc);
  const std::vector<LoopSample> b = RunSwingUp(sc);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].x_true, b[i].x_true) << i;
    ASSERT_EQ(a[i].control.u, b[i].control.u) << i;
  }
}

}  // namespace
}  // namespace nmpc

namespace nmpc {
namespace {

TEST(ClosedLoop, CartFollowsASetPointChange) {
  Scenario sc = LoadScenario("scenarios/reference_swing_up.yaml");
  sc.initial_state = State::Zero();  // balancing upright
  sc.duration_s = 5.0;
  NmpcController ctl(DeriveLumpedConstants(sc.parameters), sc.controller);
  ReferencePlant plant(DeriveLumpedConstants(sc.parameters));
  plant.Reset(sc.initial_state);
  EncoderPair enc{QuadratureEncoder(4096, sc.parameters.drive.pulley_radius_m), QuadratureEncoder(4096)};
  enc.cart.Reset(0.0);
  enc.pendulum.Reset(0.0);
  LoopOptions o;
  o.duration_s = sc.duration_s;
  ScenarioEvent e;
  e.kind = ScenarioEvent::Kind::kSetPoint;
  e.t_s = 0.5;
  e.p_m = 0.3;
  o.events = {e};
  const std::vector<LoopSample> log = RunClosedLoop(plant, enc, ctl, o);
  EXPECT_NEAR(log.back().x_true[kP], 0.3, 0.02);
  EXPECT_LT(std::abs(WrapAngle(log.back().x_true[kTheta])), 0.02);
  EXPECT_NEAR(log[10].x_true[kP], 0.0, 1e-3);  // before the event nothing moves
  EXPECT_DOUBLE_EQ(log.back().set_point_m, 0.3);
}

}  // namespace
}  // namespace nmpc
