// The vectorised finiteness check against std::isfinite entry by entry.

#include "controller/all_finite.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace nmpc {
namespace {

bool EntryByEntry(const Eigen::MatrixXd& m) {
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (!std::isfinite(m(i, j))) return false;
  return true;
}

TEST(AllFinite, AgreesWithIsfiniteOnEveryKindOfEntry) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double specials[] = {kInf, -kInf, std::numeric_limits<double>::quiet_NaN(),
                             std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(),
                             std::numeric_limits<double>::denorm_min(), -0.0, 0.0};
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> pick(0, 7);
  int non_finite = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = 1 + trial % 120, cols = 1 + (trial * 7) % 61;
    Eigen::MatrixXd m = Eigen::MatrixXd::Random(rows, cols) * 1e3;
    // Huge finite entries whose sum would overflow, and a few specials.
    if (trial % 4 == 0) m.setConstant(std::numeric_limits<double>::max());
    const int count = trial % 3;
    for (int k = 0; k < count; ++k) {
      std::uniform_int_distribution<int> r(0, rows - 1), c(0, cols - 1);
      m(r(rng), c(rng)) = specials[pick(rng)];
    }
    const bool expected = EntryByEntry(m);
    non_finite += !expected;
    EXPECT_EQ(AllFinite(m), expected) << trial;
    EXPECT_EQ(AllFinite(m.col(0)), EntryByEntry(m.col(0))) << trial;
    // A view into larger storage (columns with an outer stride), as the
    // solver's QpView holds them.
    if (rows > 2 && cols > 2) {
      const Eigen::Ref<const Eigen::MatrixXd> view = m.bottomRightCorner(rows - 1, cols - 2);
      EXPECT_EQ(AllFinite(view), EntryByEntry(view)) << trial;
    }
  }
  EXPECT_GT(non_finite, 50);
  EXPECT_TRUE(AllFinite(Eigen::MatrixXd(0, 0)));
}

}  // namespace
}  // namespace nmpc
