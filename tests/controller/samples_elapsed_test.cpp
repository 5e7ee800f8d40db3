#include "controller/samples_elapsed.hpp"

#include <limits>

#include <gtest/gtest.h>

namespace nmpc {
namespace {

constexpr double kSample = 0.025;

TEST(SamplesElapsed, RoundsToWholeSamples) {
  EXPECT_EQ(SamplesElapsed(0.025, kSample, 60), 1);
  EXPECT_EQ(SamplesElapsed(0.05, kSample, 60), 2);
  EXPECT_EQ(SamplesElapsed(0.0374, kSample, 60), 1);  // 1.496 samples
  EXPECT_EQ(SamplesElapsed(0.0376, kSample, 60), 2);  // 1.504
  EXPECT_EQ(SamplesElapsed(0.001, kSample, 60), 1);   // never fewer than one
}

TEST(SamplesElapsed, NonPositiveOrNonFiniteIsOneSample) {
  EXPECT_EQ(SamplesElapsed(0.0, kSample, 60), 1);
  EXPECT_EQ(SamplesElapsed(-3.0, kSample, 60), 1);
  EXPECT_EQ(SamplesElapsed(std::numeric_limits<double>::quiet_NaN(), kSample, 60), 1);
  EXPECT_EQ(SamplesElapsed(std::numeric_limits<double>::infinity(), kSample, 60), 1);
}

TEST(SamplesElapsed, AnyLongIntervalIsTheCapNotAWrappedCount) {
  // 5.4e10 s is 2.16e12 samples, beyond int: rounded before the clamp, the
  // conversion would wrap; these are a board's clock jumping or a corrupt dt.
  for (double dt : {60 * kSample, 1e3, 5.4e10, 1e300, std::numeric_limits<double>::max()}) {
    EXPECT_EQ(SamplesElapsed(dt, kSample, 60), 60) << dt;
    EXPECT_EQ(SamplesElapsed(dt, kSample, 8), 8) << dt;
  }
}

}  // namespace
}  // namespace nmpc
