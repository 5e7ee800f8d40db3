// The plausibility check against hand-computed speeds and the defaults
// against the rig's numbers worked out by hand from params/rig.yaml.

#include "src/plausibility.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "plant/physical_parameters.hpp"

namespace nmpc {
namespace {

TEST(PlausibilityDefaults, FollowFromTheRigsParameters) {
  const PlausibilityLimits l = DefaultPlausibilityLimits(LoadPhysicalParameters("scenarios/params/rig.yaml"));
  // The end stops at 0.8 m, plus the margin.
  EXPECT_DOUBLE_EQ(l.max_abs_p_m, 0.85);
  // No-load speed at the full supply: 22.5 V / 0.06 V s/rad * 0.03 m.
  EXPECT_DOUBLE_EQ(l.max_speed_m_per_s, 11.25);
  // m_p l_c = 0.12 * 0.175 + 0.03 * 0.35; J_p = 0.12 * 0.35^2 / 3 + 0.03 * 0.35^2.
  const double moment = 0.12 * 0.175 + 0.03 * 0.35;
  const double inertia = 0.12 * 0.35 * 0.35 / 3.0 + 0.03 * 0.35 * 0.35;
  const double expected = std::sqrt(4.0 * 9.81 * moment / inertia) + 1.3 * 11.25 * moment / inertia;
  EXPECT_NEAR(l.max_angular_speed_rad_per_s, expected, 1e-9);
  EXPECT_NEAR(l.max_angular_speed_rad_per_s, 65.7, 0.05);
  EXPECT_EQ(l.max_non_finite_s, 0.1);
}

PlausibilityLimits Limits() {
  PlausibilityLimits l;
  l.max_abs_p_m = 0.85;
  l.max_speed_m_per_s = 10.0;
  l.max_angular_speed_rad_per_s = 50.0;
  l.max_non_finite_s = 0.1;
  return l;
}

TEST(PlausibilityCheck, PassesMotionWithinTheBoundsAndStopsBeyondThem) {
  PlausibilityCheck c(Limits());
  EXPECT_EQ(c.Check(0.0, 0.0, 0).reason, StopReason::kNone);
  EXPECT_EQ(c.Check(0.24, 1.2, 25000).reason, StopReason::kNone);  // 9.6 m/s, 48 rad/s
  const PlausibilityVerdict v = c.Check(0.24 + 0.26, 1.2, 50000);   // 10.4 m/s
  EXPECT_EQ(v.reason, StopReason::kCartSpeed);
  EXPECT_NEAR(v.value, 10.4, 1e-9);
  EXPECT_EQ(v.bound, 10.0);
}

TEST(PlausibilityCheck, PendulumSpeedIsTheUnwrappedDifference) {
  PlausibilityCheck c(Limits());
  c.Check(0.0, 3.1, 0);
  // Across the wrap at pi, counted in whole turns as the encoder does: 2 rad/s.
  EXPECT_EQ(c.Check(0.0, 3.15, 25000).reason, StopReason::kNone);
  const PlausibilityVerdict v = c.Check(0.0, 3.15 - 1.3, 50000);  // 52 rad/s
  EXPECT_EQ(v.reason, StopReason::kPendulumSpeed);
  EXPECT_NEAR(v.value, 52.0, 1e-9);
}

TEST(PlausibilityCheck, ALostFrameLengthensTheSpan) {
  PlausibilityCheck c(Limits());
  c.Check(0.0, 0.0, 0);
  // 0.4 m in 50 ms (a frame lost between) is 8 m/s: within the bound.
  EXPECT_EQ(c.Check(0.4, 0.0, 50000).reason, StopReason::kNone);
}

TEST(PlausibilityCheck, OffTheRailStops) {
  PlausibilityCheck c(Limits());
  const PlausibilityVerdict v = c.Check(-0.86, 0.0, 0);
  EXPECT_EQ(v.reason, StopReason::kCartPosition);
  EXPECT_DOUBLE_EQ(v.value, 0.86);
}

TEST(PlausibilityCheck, NonFiniteIsToleratedForItsTimeThenStops) {
  PlausibilityCheck c(Limits());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  c.Check(0.0, 0.0, 0);
  for (std::uint64_t t = 25000; t <= 100000; t += 25000) EXPECT_EQ(c.Check(nan, 0.0, t).reason, StopReason::kNone);
  const PlausibilityVerdict v = c.Check(0.0, std::numeric_limits<double>::infinity(), 125000);
  EXPECT_EQ(v.reason, StopReason::kNonFinite);
  EXPECT_NEAR(v.value, 0.125, 1e-12);
}

TEST(PlausibilityCheck, SpeedAfterNonFiniteFramesSpansFromTheLastFiniteOne) {
  PlausibilityCheck c(Limits());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  c.Check(0.0, 0.0, 0);
  c.Check(nan, nan, 25000);
  c.Check(nan, nan, 50000);
  // 0.6 m over 75 ms: 8 m/s (over the last 25 ms alone it would be 24 m/s).
  EXPECT_EQ(c.Check(0.6, 0.0, 75000).reason, StopReason::kNone);
}

TEST(PlausibilityCheck, DisabledNeverStops) {
  PlausibilityLimits l = Limits();
  l.enabled = false;
  PlausibilityCheck c(l);
  c.Check(0.0, 0.0, 0);
  EXPECT_EQ(c.Check(5.0, 100.0, 25000).reason, StopReason::kNone);
  EXPECT_EQ(c.Check(std::numeric_limits<double>::quiet_NaN(), 0.0, 1000000).reason, StopReason::kNone);
}

}  // namespace
}  // namespace nmpc
