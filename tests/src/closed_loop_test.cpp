// The closed loop on the CVODE reference plant: the shipped swing-up
// scenario must bring the pendulum up and hold it within the bounds, and a
// fixed compute delay makes the run reproducible to the bit.

#include "src/closed_loop.hpp"

#include <gtest/gtest.h>

#include "plant/reference_plant.hpp"
#include "src/run_report.hpp"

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
