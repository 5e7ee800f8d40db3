// WrapAngle against the exact wrap, computed in long double from the turn
// count the test chose: the range's ends, whole turns far out, signed
// zeros and non-finite input. Distances are between angles (modulo 2 pi):
// an input within rounding of +-pi may come back at either end.

#include "plant/angle.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

namespace nmpc {
namespace {

constexpr double kPi = std::numbers::pi;
// Rounding of theta + pi and of the final subtraction: within one ulp of 2 pi.
const double kUlpOfTwoPi = std::nextafter(2.0 * kPi, 8.0) - 2.0 * kPi;
// The double 2 pi falls short of the real one by this much; a wrap by k
// turns carries k times it.
constexpr long double kTwoPiShortfall =
    2.0L * std::numbers::pi_v<long double> - static_cast<long double>(2.0 * kPi);

// |a - b| modulo 2 pi, in long double.
long double AngularDistance(long double a, long double b) {
  return std::abs(std::remainder(a - b, 2.0L * std::numbers::pi_v<long double>));
}

TEST(WrapAngle, EndsOfTheRange) {
  EXPECT_EQ(WrapAngle(kPi), kPi);
  EXPECT_EQ(WrapAngle(-kPi), kPi);  // (-pi, pi]: -pi is the same angle as pi
  EXPECT_EQ(WrapAngle(3.0 * kPi), kPi);
  EXPECT_EQ(WrapAngle(-3.0 * kPi), kPi);
  // Just inside -pi stays just inside; just beyond pi comes back just
  // above -pi, never onto it.
  const double above_minus_pi = std::nextafter(-kPi, 0.0);
  EXPECT_GT(WrapAngle(above_minus_pi), -kPi);
  EXPECT_NEAR(WrapAngle(above_minus_pi), above_minus_pi, kUlpOfTwoPi);
  // The double after pi lies beyond the real pi; pi + it rounds to 2 pi, so
  // it comes back as pi, an ulp away as an angle.
  const double beyond_pi = std::nextafter(kPi, 4.0);
  EXPECT_LE(WrapAngle(beyond_pi), kPi);
  EXPECT_GT(WrapAngle(beyond_pi), -kPi);
  EXPECT_LE(AngularDistance(WrapAngle(beyond_pi), beyond_pi), kUlpOfTwoPi);
}

TEST(WrapAngle, InsideTheRangeIsTheAngleItself) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-kPi, kPi);
  for (int i = 0; i < 10000; ++i) {
    const double theta = U(rng);
    const double w = WrapAngle(theta);
    EXPECT_NEAR(w, theta, kUlpOfTwoPi) << theta;
    EXPECT_GT(w, -kPi);
    EXPECT_LE(w, kPi);
  }
  EXPECT_EQ(WrapAngle(0.25), 0.25);
  EXPECT_EQ(WrapAngle(-2.0), -2.0);
}

TEST(WrapAngle, WholeTurnsFarOut) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> U(-3.1, 3.1);
  for (long turns : {1L, -1L, 2L, -7L, 1000L, -123456L, 10000000L}) {
    for (int i = 0; i < 100; ++i) {
      const double theta = U(rng) + 2.0 * kPi * static_cast<double>(turns);
      // The exact wrap of the double theta, in long double.
      const long double exact =
          static_cast<long double>(theta) - 2.0L * std::numbers::pi_v<long double> * static_cast<long double>(turns);
      const double w = WrapAngle(theta);
      const long double bound = static_cast<long double>(std::nextafter(std::abs(theta) + kPi, 1e300) -
                                                         (std::abs(theta) + kPi)) +
                                static_cast<long double>(std::abs(turns)) * kTwoPiShortfall +
                                static_cast<long double>(kUlpOfTwoPi);
      EXPECT_LE(AngularDistance(w, exact), bound) << "turns " << turns << " theta " << theta;
      EXPECT_GT(w, -kPi);
      EXPECT_LE(w, kPi);
    }
  }
}

TEST(WrapAngle, SignedZerosAndNonFinite) {
  EXPECT_EQ(WrapAngle(0.0), 0.0);
  EXPECT_FALSE(std::signbit(WrapAngle(0.0)));
  EXPECT_EQ(WrapAngle(-0.0), 0.0);
  EXPECT_FALSE(std::signbit(WrapAngle(-0.0)));
  EXPECT_TRUE(std::isnan(WrapAngle(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_TRUE(std::isnan(WrapAngle(std::numeric_limits<double>::infinity())));
  EXPECT_TRUE(std::isnan(WrapAngle(-std::numeric_limits<double>::infinity())));
}

}  // namespace
}  // namespace nmpc
