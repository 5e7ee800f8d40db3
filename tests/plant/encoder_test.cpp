#include "plant/encoder.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include "tests/plant/contract_expect.hpp"

namespace nmpc {
namespace {

TEST(QuadratureEncoder, StepIsOneCountOfTheConfiguredResolution) {
  const QuadratureEncoder angle(2000);
  EXPECT_DOUBLE_EQ(angle.step(), 2.0 * std::numbers::pi / 2000.0);
  const QuadratureEncoder cart(1024, 0.015);
  EXPECT_DOUBLE_EQ(cart.step(), 2.0 * std::numbers::pi * 0.015 / 1024.0);
}

TEST(QuadratureEncoder, QuantisesByFloorAndKeepsTheSignThroughAFullTurn) {
  QuadratureEncoder e(400);
  e.Reset(0.0);
  const double step = e.step();
  EXPECT_EQ(e.Count(0.0), 0);
  EXPECT_EQ(e.Count(0.99 * step), 0);
  EXPECT_EQ(e.Count(1.01 * step), 1);
  EXPECT_EQ(e.Count(-0.01 * step), -1);
  // A full turn each way is exactly +-counts_per_rev.
  EXPECT_EQ(e.Count(2.0 * std::numbers::pi + 1e-9), 400);
  EXPECT_EQ(e.Count(-2.0 * std::numbers::pi + 1e-9), -400);
  long prev = e.Count(0.0);
  for (int i = 1; i <= 4000; ++i) {  // monotone up through a whole turn
    const long c = e.Count(i * 2.0 * std::numbers::pi / 4000.0);
    EXPECT_GE(c, prev);
    prev = c;
  }
  EXPECT_LE(std::abs(e.Measure(1.2345) - 1.2345), step);
}

TEST(QuadratureEncoder, MeasuresRelativeToTheResetPosition) {
  QuadratureEncoder e(4096);
  e.Reset(std::numbers::pi);
  EXPECT_DOUBLE_EQ(e.Measure(std::numbers::pi), std::numbers::pi);
  EXPECT_NEAR(e.Measure(std::numbers::pi + 0.1), std::numbers::pi + 0.1, e.step());
}

TEST(QuadratureEncoder, ContractsAtConstruction) {
  EXPECT_CONTRACT_VIOLATION(QuadratureEncoder(0), "QuadratureEncoder: 0 counts per revolution");
  EXPECT_CONTRACT_VIOLATION(QuadratureEncoder(4096, -0.01), "QuadratureEncoder: 4096 counts per revolution and -0.01 m/rad");
  EXPECT_CONTRACT_VIOLATION(QuadratureEncoder(4096, INFINITY), "and inf m/rad");
}

}  // namespace
}  // namespace nmpc
