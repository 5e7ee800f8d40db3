// The QP solver against an independent truth: on small problems, the exact
// solution by enumeration of every active set (each an equality-constrained
// QP solved by a dense KKT system); on larger ones, the KKT conditions
// themselves. Degenerate and infeasible problems must report a status, fast.

#include "controller/goldfarb_idnani.hpp"
#include "tests/controller/qp_test_support.hpp"
#include "tests/plant/contract_expect.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace nmpc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(GoldfarbIdnani, MatchesActiveSetEnumerationOnSmallRandomQps) {
  std::mt19937 rng(12345);
  int with_active = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + trial % 4;
    const int m = trial % 5;
    const QpProblem qp = RandomQp(rng, n, m, 0.6);
    GoldfarbIdnani solver(n, m);
    QpSolution sol(n, m);
    ASSERT_EQ(solver.Solve(qp, &sol), QpStatus::kOptimal) << "trial " << trial;
    const Eigen::VectorXd ref = SolveByEnumeration(qp);
    ASSERT_EQ(ref.size(), n) << "trial " << trial;
    EXPECT_LT((sol.z - ref).lpNorm<Eigen::Infinity>(), 1e-8) << "trial " << trial;
    with_active += sol.active_count > 0;
  }
  EXPECT_GT(with_active, 100);  // the test exercises constraints, not just the unconstrained minimum
}

TEST(GoldfarbIdnani, SatisfiesKktOnLargerRandomQps) {
  std::mt19937 rng(777);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 61;
    const int m = 120;
    const QpProblem qp = RandomQp(rng, n, m, 0.9);
    GoldfarbIdnani solver(n, m, {1000, 1e-10});
    QpSolution sol(n, m);
    ASSERT_EQ(solver.Solve(qp, &sol), QpStatus::kOptimal) << "trial " << trial;
    const Kkt k = KktResiduals(qp, sol);
    const double scale = 1.0 + qp.g.lpNorm<Eigen::Infinity>();
    EXPECT_LT(k.stationarity, 1e-8 * scale) << trial;
    EXPECT_LT(k.primal, 1e-8) << trial;
    EXPECT_LT(k.dual, 1e-12) << trial;
    EXPECT_LT(k.complementarity, 1e-7 * scale) << trial;
    EXPECT_GT(sol.active_count, 0);
    // H z comes with the answer (the SQP takes it from there).
    const Eigen::VectorXd hz = qp.H * sol.z;
    EXPECT_LT((sol.hz - hz).lpNorm<Eigen::Infinity>(), 1e-13 * (1.0 + hz.lpNorm<Eigen::Infinity>())) << trial;
  }
}

TEST(GoldfarbIdnani, ReportsInfeasibleBounds) {
  QpProblem qp(2, 1);
  qp.H = Eigen::Matrix2d::Identity();
  qp.g << 1.0, -1.0;
  qp.lb << 0.0, 0.0;
  qp.ub << kInf, kInf;
  // x0 + x1 <= -1 with x >= 0: empty.
  qp.C << 1.0, 1.0;
  qp.d << -1.0;
  GoldfarbIdnani solver(2, 1);
  QpSolution sol(2, 1);
  EXPECT_EQ(solver.Solve(qp, &sol), QpStatus::kInfeasible);
}

TEST(GoldfarbIdnani, ReportsCrossedBoundsAsInfeasible) {
  QpProblem qp(2, 0);
  qp.H = Eigen::Matrix2d::Identity();
  qp.g << 1.0, -1.0;
  qp.lb << 0.0, 1.0;
  qp.ub << 1.0, 0.5;  // x1 in [1, 0.5]: empty
  GoldfarbIdnani solver(2, 0);
  QpSolution sol(2, 0);
  EXPECT_EQ(solver.Solve(qp, &sol), QpStatus::kInfeasible);
  const int guess[] = {1, 3};  // x1 fixed at either bound: still empty
  EXPECT_EQ(solver.Solve(qp, &sol, guess, 1), QpStatus::kInfeasible);
  EXPECT_EQ(solver.Solve(qp, &sol, guess + 1, 1), QpStatus::kInfeasible);
}

TEST(GoldfarbIdnani, ReportsInfeasibleContradictoryRows) {
  const int n = 5;
  QpProblem qp(n, 2);
  qp.H = Eigen::MatrixXd::Identity(n, n);
  qp.g.setConstant(0.3);
  qp.lb.setConstant(-kInf);
  qp.ub.setConstant(kInf);
  qp.C.row(0).setOnes();
  qp.d[0] = -1.0;  // sum x <= -1
  qp.C.row(1) = -qp.C.row(0);
  qp.d[1] = -1.0;  // sum x >= 1
  GoldfarbIdnani solver(n, 2);
  QpSolution sol(n, 2);
  EXPECT_EQ(solver.Solve(qp, &sol), QpStatus::kInfeasible);
}

TEST(GoldfarbIdnani, HandlesDegenerateDuplicatedConstraints) {
  // The same active constraint three times plus a redundant bound: the
  // normals are linearly dependent at the solution.
  const int n = 3;
  QpProblem qp(n, 3);
  qp.H = Eigen::MatrixXd::Identity(n, n);
  qp.g << -1.0, -1.0, -1.0;
  qp.lb.setConstant(-kInf);
  qp.ub << 0.2, kInf, kInf;
  qp.C.setZero();
  qp.C.row(0) << 1.0, 0.0, 0.0;
  qp.C.row(1) << 2.0, 0.0, 0.0;
  qp.C.row(2) << 1.0, 1.0, 0.0;
  qp.d << 0.2, 0.4, 0.5;
  GoldfarbIdnani solver(n, 3);
  QpSolution sol(n, 3);
  ASSERT_EQ(solver.Solve(qp, &sol), QpStatus::kOptimal);
  EXPECT_NEAR(sol.z[0], 0.2, 1e-12);
  EXPECT_NEAR(sol.z[1], 0.3, 1e-12);
  EXPECT_NEAR(sol.z[2], 1.0, 1e-12);
  const Kkt k = KktResiduals(qp, sol);
  EXPECT_LT(k.stationarity, 1e-12);
  EXPECT_LT(k.dual, 1e-15);
}

TEST(GoldfarbIdnani, StopsAtTheIterationLimit) {
  std::mt19937 rng(99);
  const QpProblem qp = RandomQp(rng, 30, 60, 0.9);
  GoldfarbIdnani solver(30, 60, {3, 1e-9});
  QpSolution sol(30, 60);
  EXPECT_EQ(solver.Solve(qp, &sol), QpStatus::kIterationLimit);
  EXPECT_LE(sol.iterations, 3);
}

TEST(GoldfarbIdnani, RejectsIndefiniteAndNonFiniteData) {
  QpProblem qp(2, 0);
  qp.H << 1.0, 0.0, 0.0, -1.0;
  qp.g << 0.0, 0.0;
  qp.lb.setConstant(-1.0);
  qp.ub.setConstant(1.0);
  GoldfarbIdnani solver(2, 0);
  QpSolution sol(2, 0);
  EXPECT_EQ(solver.Solve(qp, &sol), QpStatus::kNotConvex);
  qp.H.setIdentity();
  qp.g[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solver.Solve(qp, &sol), QpStatus::kNonFinite);
}

TEST(GoldfarbIdnani, RefusesNonFiniteBoundsAndRows) {
  // A NaN bound or right-hand side is refused; +-inf means an absent one.
  QpProblem qp(2, 1);
  qp.H.setIdentity();
  qp.g << -2.0, -2.0;
  qp.lb.setConstant(-1.0);
  qp.ub.setConstant(1.0);
  qp.C << 1.0, 1.0;
  qp.d << 1.0;
  GoldfarbIdnani solver(2, 1);
  QpSolution sol(2, 1);
  ASSERT_EQ(solver.Solve(qp, &sol), QpStatus::kOptimal);
  EXPECT_NEAR(sol.z[0], 0.5, 1e-12);  // the analytic answer: the row active, z0 = z1
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (double* entry : {&qp.lb[1], &qp.ub[0], &qp.d[0], &qp.C(0, 1), &qp.H(1, 0)}) {
    const double kept = *entry;
    *entry = nan;
    EXPECT_EQ(solver.Solve(qp, &sol), QpStatus::kNonFinite);
    *entry = kept;
  }
  qp.d[0] = std::numeric_limits<double>::infinity();  // the row absent: the unconstrained minimum (1, 1), clipped
  ASSERT_EQ(solver.Solve(qp, &sol), QpStatus::kOptimal);
  EXPECT_NEAR(sol.z[0], 1.0, 1e-12);
}

TEST(GoldfarbIdnani, ReportsSizesThatDoNotFitAsInvalidInput) {
  QpProblem qp(3, 2);
  qp.H.setIdentity();
  qp.g.setZero();
  qp.lb.setConstant(-1.0);
  qp.ub.setConstant(1.0);
  qp.C.setOnes();
  qp.d.setOnes();
  GoldfarbIdnani small(2, 2), few_rows(3, 1), fits(3, 2);
  QpSolution sol(3, 2), short_out(2, 2);
  EXPECT_EQ(small.Solve(qp, &sol), QpStatus::kInvalidInput);
  EXPECT_EQ(few_rows.Solve(qp, &sol), QpStatus::kInvalidInput);
  EXPECT_EQ(fits.Solve(qp, &short_out), QpStatus::kInvalidInput);
  EXPECT_EQ(fits.Solve(qp, &sol), QpStatus::kOptimal);
  const int negative_count = -1;
  EXPECT_EQ(fits.Solve(qp, &sol, nullptr, negative_count), QpStatus::kInvalidInput);
}

TEST(GoldfarbIdnani, ContractsAtConstruction) {
  EXPECT_CONTRACT_VIOLATION(GoldfarbIdnani(0, 2), "GoldfarbIdnani: max_variables = 0, must be >= 1");
  EXPECT_CONTRACT_VIOLATION(GoldfarbIdnani(3, -1), "GoldfarbIdnani: max_rows = -1, must be >= 0");
  GoldfarbIdnaniOptions o;
  o.kkt_tolerance = 0.0;
  EXPECT_CONTRACT_VIOLATION(GoldfarbIdnani(3, 2, o), "GoldfarbIdnani: max_iterations .* kkt_tolerance 0");
  o = GoldfarbIdnaniOptions{};
  o.feasibility_tol = std::numeric_limits<double>::quiet_NaN();
  EXPECT_CONTRACT_VIOLATION(GoldfarbIdnani(3, 2, o), "feasibility_tol nan");
  EXPECT_NO_THROW(GoldfarbIdnani(1, 0));
}

}  // namespace
}  // namespace nmpc

namespace nmpc {
namespace {

TEST(GoldfarbIdnani, WarmStartReachesTheSameOptimumInFewerChanges) {
  std::mt19937 rng(2024);
  std::normal_distribution<double> N01;
  long cold_total = 0, warm_total = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 61, m = 120;
    QpProblem qp = RandomQp(rng, n, m, 0.9);
    GoldfarbIdnani solver(n, m, {2000, 1e-10});
    QpSolution first(n, m), cold(n, m), warm(n, m);
    ASSERT_EQ(solver.Solve(qp, &first), QpStatus::kOptimal);
    // A neighbouring QP, as the next SQP iteration or sample poses.
    for (int i = 0; i < n; ++i) qp.g[i] += 0.05 * N01(rng);
    ASSERT_EQ(solver.Solve(qp, &cold), QpStatus::kOptimal);
    ASSERT_EQ(solver.Solve(qp, &warm, first.active.data(), first.active_count), QpStatus::kOptimal);
    EXPECT_LT((warm.z - cold.z).lpNorm<Eigen::Infinity>(), 1e-9) << trial;
    const Kkt k = KktResiduals(qp, warm);
    EXPECT_LT(k.primal, 1e-8);
    EXPECT_LT(k.dual, 1e-12);
    EXPECT_LT(k.stationarity, 1e-8 * (1.0 + qp.g.lpNorm<Eigen::Infinity>()));
    cold_total += cold.iterations;
    warm_total += warm.iterations;
  }
  EXPECT_LT(warm_total, cold_total) << "warm " << warm_total << " cold " << cold_total;
}

TEST(GoldfarbIdnani, AWrongGuessStillGivesTheOptimum) {
  std::mt19937 rng(8);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 2 + trial % 4, m = trial % 5;
    const QpProblem qp = RandomQp(rng, n, m, 0.6);
    GoldfarbIdnani solver(n, m);
    QpSolution sol(n, m);
    std::vector<int> guess;
    for (int c = 0; c < 2 * n + m; ++c) guess.push_back(c);  // every constraint, many dependent or wrong
    guess.push_back(-3);
    guess.push_back(1000);  // out of range: ignored
    ASSERT_EQ(solver.Solve(qp, &sol, guess.data(), static_cast<int>(guess.size())), QpStatus::kOptimal) << trial;
    EXPECT_LT((sol.z - SolveByEnumeration(qp)).lpNorm<Eigen::Infinity>(), 1e-8) << trial;
  }
}

}  // namespace
}  // namespace nmpc

namespace nmpc {
namespace {

TEST(GoldfarbIdnani, SolvesAProblemSmallerThanItsCapacityThroughAView) {
  // A QP held in the leading blocks of larger storage (a horizon shorter than
  // the one the solver was sized for), solved without allocating.
  std::mt19937 rng(41);
  const int cap_n = 12, cap_m = 9;
  GoldfarbIdnani big(cap_n, cap_m);
  QpSolution big_sol(cap_n, cap_m);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 2 + trial % 4, m = trial % 5;
    const QpProblem qp = RandomQp(rng, n, m, 0.6);
    QpProblem storage(cap_n, cap_m);
    storage.H.setConstant(7.0);  // junk outside the view must not matter
    storage.C.setConstant(-3.0);
    storage.H.topLeftCorner(n, n) = qp.H;
    storage.g.head(n) = qp.g;
    storage.lb.head(n) = qp.lb;
    storage.ub.head(n) = qp.ub;
    storage.C.topLeftCorner(m, n) = qp.C;
    storage.d.head(m) = qp.d;
    const QpView view(storage.H.topLeftCorner(n, n), storage.g.head(n), storage.lb.head(n),
                      storage.ub.head(n), storage.C.topLeftCorner(m, n), storage.d.head(m));
    ASSERT_EQ(big.Solve(view, &big_sol), QpStatus::kOptimal) << trial;
    EXPECT_LT((big_sol.z.head(n) - SolveByEnumeration(qp)).lpNorm<Eigen::Infinity>(), 1e-8) << trial;
  }
  QpProblem too_big(cap_n + 1, 0);
  EXPECT_EQ(big.Solve(too_big, &big_sol), QpStatus::kInvalidInput);  // reported, nothing written out of range
}

}  // namespace
}  // namespace nmpc

namespace nmpc {
namespace {

}  // namespace
}  // namespace nmpc
