#include "controller/state_estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include "tests/plant/contract_expect.hpp"

namespace nmpc {
namespace {

TEST(StateEstimator, FiniteDifferencesOfEquation19) {
  StateEstimator est(0.025);
  const State x0 = est.Update(0.1, 0.2);
  EXPECT_EQ(x0[kV], 0.0);
  EXPECT_EQ(x0[kOmega], 0.0);
  const State x1 = est.Update(0.15, 0.1);
  EXPECT_DOUBLE_EQ(x1[kP], 0.15);
  EXPECT_NEAR(x1[kV], 0.05 / 0.025, 1e-12);
  EXPECT_NEAR(x1[kOmega], -0.1 / 0.025, 1e-12);
}

TEST(StateEstimator, WrapsTheAngleWithoutVelocitySpikes) {
  StateEstimator est(0.025);
  // The pendulum turns through +pi to a whole turn and beyond.
  const double pi = std::numbers::pi;
  est.Update(0.0, pi - 0.05);
  const State a = est.Update(0.0, pi + 0.05);
  EXPECT_NEAR(a[kTheta], -pi + 0.05, 1e-12);
  EXPECT_NEAR(a[kOmega], 0.1 / 0.025, 1e-9);
  const State b = est.Update(0.0, 2.0 * pi + 0.02);
  EXPECT_NEAR(b[kTheta], 0.02, 1e-12);
  // Wrapped measurements give the same velocity as unwrapped ones.
  StateEstimator w(0.025);
  w.Update(0.0, WrapAngle(pi - 0.05));
  EXPECT_NEAR(w.Update(0.0, WrapAngle(pi + 0.05))[kOmega], 0.1 / 0.025, 1e-9);
}

TEST(StateEstimator, BadSampleDoesNotPoisonTheNext) {
  StateEstimator est(0.025);
  est.Update(0.0, 0.0);
  EXPECT_FALSE(est.Update(NAN, 0.0).allFinite());
  const State x = est.Update(0.025, 0.0);
  EXPECT_NEAR(x[kV], 1.0, 1e-12);
}

TEST(StateEstimator, ContractsAtConstruction) {
  EXPECT_CONTRACT_VIOLATION(StateEstimator(0.0), "StateEstimator: sample_s = 0 s");
  EXPECT_CONTRACT_VIOLATION(StateEstimator(-0.025), "StateEstimator: sample_s = -0.025 s");
}

}  // namespace
}  // namespace nmpc
