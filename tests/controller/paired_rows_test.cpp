// The paired-rows kernel against the plain products it replaces, on random
// matrices with and without the NMPC's lower-triangular zeros, and its
// detection against matrices whose rows do not pair.

#include "controller/paired_rows.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace nmpc {
namespace {

// [A_o A_e; -A_o A_e] with the columns of both kinds interleaved; with
// `triangular`, column j's upper half zero above row j.
Eigen::MatrixXd PairedMatrix(std::mt19937& rng, int pairs, int cols, bool triangular) {
  std::normal_distribution<double> N(0.0, 1.0);
  std::bernoulli_distribution opposite(0.7);
  Eigen::MatrixXd C(2 * pairs, cols);
  for (int j = 0; j < cols; ++j) {
    const bool opp = opposite(rng);
    for (int r = 0; r < pairs; ++r) {
      const double c = triangular && r < j ? 0.0 : N(rng);
      C(r, j) = c;
      C(pairs + r, j) = opp ? -c : c;
    }
  }
  return C;
}

TEST(PairedRows, ProductsMatchThePlainOnes) {
  std::mt19937 rng(7);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int pairs = 1 + trial % 30, cols = 1 + (trial * 7) % 31;
    const Eigen::MatrixXd C = PairedMatrix(rng, pairs, cols, trial % 2 == 0);
    PairedRows kernel(2 * pairs, cols);
    ASSERT_TRUE(kernel.Detect(C)) << trial;
    const Eigen::VectorXd x = Eigen::VectorXd::NullaryExpr(cols, [&] { return N(rng); });
    Eigen::VectorXd out(2 * pairs);
    kernel.Product(C, x, out);
    const Eigen::VectorXd plain = C * x;
    EXPECT_LT((out - plain).lpNorm<Eigen::Infinity>(), 1e-12 * (1.0 + plain.lpNorm<Eigen::Infinity>())) << trial;

    std::vector<int> columns;
    for (int j = 0; j < cols; ++j)
      if (std::bernoulli_distribution(0.5)(rng)) columns.push_back(j);
    const Eigen::VectorXd z = Eigen::VectorXd::NullaryExpr(static_cast<Eigen::Index>(columns.size()), [&] { return N(rng); });
    const double t = 0.3 + 0.1 * (trial % 5);
    Eigen::VectorXd carried = Eigen::VectorXd::NullaryExpr(2 * pairs, [&] { return N(rng); });
    Eigen::VectorXd expected = carried;
    for (size_t i = 0; i < columns.size(); ++i) expected -= (t * z[static_cast<Eigen::Index>(i)]) * C.col(columns[i]);
    kernel.SubtractColumns(C, columns.data(), z.data(), t, static_cast<int>(columns.size()), carried);
    EXPECT_LT((carried - expected).lpNorm<Eigen::Infinity>(), 1e-12 * (1.0 + expected.lpNorm<Eigen::Infinity>()))
        << trial;
  }
}

TEST(PairedRows, RefusesRowsThatDoNotPair) {
  std::mt19937 rng(3);
  Eigen::MatrixXd C = PairedMatrix(rng, 5, 4, true);
  PairedRows kernel(12, 4);
  ASSERT_TRUE(kernel.Detect(C));
  C(7, 2) += 1e-12;  // one entry off its pair
  EXPECT_FALSE(kernel.Detect(C));
  EXPECT_FALSE(kernel.paired());
  EXPECT_FALSE(kernel.Detect(Eigen::MatrixXd::Ones(3, 4)));   // an odd number of rows
  EXPECT_FALSE(kernel.Detect(Eigen::MatrixXd::Ones(0, 4)));   // none
  EXPECT_FALSE(kernel.Detect(Eigen::MatrixXd::Ones(14, 4)));  // more than it was sized for
  EXPECT_TRUE(kernel.Detect(Eigen::MatrixXd::Zero(4, 4)));    // zero columns pair both ways
}

}  // namespace
}  // namespace nmpc
