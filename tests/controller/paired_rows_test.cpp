// The paired-rows kernel against the plain products it replaces, on random
// matrices with and without the NMPC's lower-triangular zeros; its
// detection against matrices whose rows do not pair; and the row norms it
// computes on the way against the plain ones.

#include "controller/paired_rows.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>
#include "tests/plant/contract_expect.hpp"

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

// Detect, checking the squared row norms it writes against the plain ones.
bool Detect(PairedRows& kernel, const Eigen::MatrixXd& C) {
  Eigen::VectorXd norms = Eigen::VectorXd::Constant(C.rows(), -1.0);
  const bool paired = kernel.Detect(C, norms);
  const Eigen::VectorXd plain = C.rowwise().squaredNorm();
  for (Eigen::Index r = 0; r < C.rows(); ++r) {
    if (std::isfinite(plain[r])) {
      EXPECT_NEAR(norms[r], plain[r], 1e-14 * plain[r]) << "row " << r;
    } else {
      EXPECT_FALSE(std::isfinite(norms[r])) << "row " << r;  // what the QP's finiteness check relies on
    }
  }
  return paired;
}

TEST(PairedRows, ProductsMatchThePlainOnes) {
  std::mt19937 rng(7);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int pairs = 1 + trial % 30, cols = 1 + (trial * 7) % 31;
    const Eigen::MatrixXd C = PairedMatrix(rng, pairs, cols, trial % 2 == 0);
    PairedRows kernel(2 * pairs, cols);
    ASSERT_TRUE(Detect(kernel, C)) << trial;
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
  ASSERT_TRUE(Detect(kernel, C));
  C(7, 2) += 1e-12;  // one entry off its pair
  EXPECT_FALSE(Detect(kernel, C));
  EXPECT_FALSE(kernel.paired());
  C = PairedMatrix(rng, 5, 4, true);
  C(9, 3) = 1.0;  // a non-zero below one of the upper half's leading zeros
  EXPECT_FALSE(Detect(kernel, C));
  EXPECT_FALSE(Detect(kernel, Eigen::MatrixXd::Ones(3, 4)));   // an odd number of rows
  EXPECT_FALSE(Detect(kernel, Eigen::MatrixXd::Ones(0, 4)));   // none
  EXPECT_FALSE(Detect(kernel, Eigen::MatrixXd::Ones(14, 4)));  // more than it was sized for
  EXPECT_TRUE(Detect(kernel, Eigen::MatrixXd::Zero(4, 4)));    // zero columns pair both ways
}

TEST(PairedRows, NonFiniteEntriesShowInTheNorms) {
  std::mt19937 rng(5);
  const double inf = std::numeric_limits<double>::infinity();
  PairedRows kernel(10, 4);
  for (const double bad : {inf, -inf, std::numeric_limits<double>::quiet_NaN()}) {
    Eigen::MatrixXd C = PairedMatrix(rng, 5, 4, false);
    C.col(2).tail(5) = -C.col(2).head(5);  // an opposite column
    C(1, 2) = bad;  // in both rows of a pair, as a pair would have it
    C(6, 2) = -bad;
    EXPECT_FALSE(Detect(kernel, C));  // and Detect checks that rows 1 and 6 have no finite norm
    C = PairedMatrix(rng, 5, 4, false);
    C(8, 1) = bad;  // in one row only
    EXPECT_FALSE(Detect(kernel, C));
  }
}

TEST(PairedRows, ContractsAtConstruction) {
  EXPECT_CONTRACT_VIOLATION(PairedRows(4, 0), "PairedRows: max_variables = 0, must be >= 1");
  EXPECT_CONTRACT_VIOLATION(PairedRows(-4, 3), "PairedRows: max_rows = -4, must be >= 0");
}

}  // namespace
}  // namespace nmpc
