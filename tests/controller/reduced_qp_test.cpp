// The reduced-space QP solver against independent answers: the exact optimum
// by enumeration on small problems, the full Goldfarb-Idnani solve and the
// KKT conditions on NMPC-sized ones, whatever the guess of fixed bounds.

#include "controller/reduced_qp.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "tests/controller/qp_test_support.hpp"

namespace nmpc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Every bound of the problem, lower then upper: the worst possible guess.
std::vector<int> AllBounds(int n) {
  std::vector<int> g;
  for (int c = 0; c < 2 * n; ++c) g.push_back(c);
  return g;
}

TEST(ReducedQp, MatchesEnumerationWhateverTheGuess) {
  std::mt19937 rng(31);
  std::uniform_int_distribution<int> coin(0, 1);
  int fixed_and_released = 0;
  for (int trial = 0; trial < 150; ++trial) {
    const int n = 2 + trial % 4, m = trial % 5;
    const QpProblem qp = RandomQp(rng, n, m, 0.7);
    const Eigen::VectorXd truth = SolveByEnumeration(qp);
    ASSERT_EQ(truth.size(), n);
    std::vector<int> guess;
    switch (trial % 3) {
      case 0: break;                                  // cold
      case 1: guess = AllBounds(n); break;            // every bound, half of them contradictory
      default:                                        // a random subset, rows included
        for (int c = 0; c < 2 * n + m; ++c) if (coin(rng)) guess.push_back(c);
    }
    ReducedQpSolver solver(n, m, n);
    QpSolution sol(n, m);
    ASSERT_EQ(solver.Solve(qp, &sol, guess.data(), static_cast<int>(guess.size())), QpStatus::kOptimal) << trial;
    EXPECT_LT((sol.z - truth).lpNorm<Eigen::Infinity>(), 1e-8) << trial;
    const Kkt k = KktResiduals(qp, sol);
    EXPECT_LT(k.stationarity, 1e-8 * (1.0 + qp.g.lpNorm<Eigen::Infinity>())) << trial;
    EXPECT_LT(k.dual, 1e-12) << trial;
    EXPECT_LT(k.complementarity, 1e-8) << trial;
    fixed_and_released += solver.rounds() > 1;
  }
  EXPECT_GT(fixed_and_released, 20) << "the guesses never had to be corrected";
}

TEST(ReducedQp, MatchesTheFullSolveOnNmpcSizedQps) {
  std::mt19937 rng(5);
  std::normal_distribution<double> N01;
  int one_round = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 61, m = 120;
    QpProblem qp = RandomQp(rng, n, m, 0.95);
    qp.g *= 10.0;  // a strong pull, so that many bounds are active, as in a swing
    GoldfarbIdnani full(n, m, {2000, 1e-10});
    ReducedQpSolver reduced(n, m, n, {{2000, 1e-10}});
    QpSolution first(n, m), reference(n, m), sol(n, m);
    ASSERT_EQ(full.Solve(qp, &first), QpStatus::kOptimal);
    // The neighbouring QP, warm-started with the first one's active set.
    for (int i = 0; i < n; ++i) qp.g[i] += 0.05 * N01(rng);
    ASSERT_EQ(full.Solve(qp, &reference), QpStatus::kOptimal);
    ASSERT_EQ(reduced.Solve(qp, &sol, first.active.data(), first.active_count), QpStatus::kOptimal) << trial;
    EXPECT_LT((sol.z - reference.z).lpNorm<Eigen::Infinity>(), 1e-8) << trial;
    EXPECT_NEAR(sol.objective, reference.objective, 1e-9 * (1.0 + std::abs(reference.objective))) << trial;
    const Kkt k = KktResiduals(qp, sol);
    EXPECT_LT(k.stationarity, 1e-8 * (1.0 + qp.g.lpNorm<Eigen::Infinity>())) << trial;
    EXPECT_LT(k.primal, 1e-8) << trial;
    EXPECT_LT(k.dual, 1e-12) << trial;
    one_round += reduced.rounds() == 1;
  }
  EXPECT_GT(one_round, 0) << "a good warm start should often need no correction";
}

TEST(ReducedQp, ItsOwnActiveSetTakesOneReducedRound) {
  std::mt19937 rng(17);
  const int n = 61, m = 10;  // few rows, so that bounds make most of the active set
  QpProblem qp = RandomQp(rng, n, m, 0.95);
  qp.g *= 10.0;
  ReducedQpSolver solver(n, m, n);
  QpSolution cold(n, m), warm(n, m);
  ASSERT_EQ(solver.Solve(qp, &cold), QpStatus::kOptimal);
  EXPECT_TRUE(solver.used_full_solve());  // nothing to fix without a guess
  int bounds = 0;
  for (int j = 0; j < cold.active_count; ++j) bounds += cold.active[static_cast<size_t>(j)] < 2 * n;
  ASSERT_GT(bounds, 10);
  ASSERT_EQ(solver.Solve(qp, &warm, cold.active.data(), cold.active_count), QpStatus::kOptimal);
  EXPECT_EQ(solver.rounds(), 1);
  EXPECT_FALSE(solver.used_full_solve());
  EXPECT_LT((warm.z - cold.z).lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_EQ(warm.active_count, cold.active_count);
}

TEST(ReducedQp, TheRoundCapEndsInTheFullSolve) {
  std::mt19937 rng(23);
  const int n = 20, m = 30;
  const QpProblem qp = RandomQp(rng, n, m, 0.9);
  GoldfarbIdnani full(n, m, {2000, 1e-10});
  QpSolution reference(n, m), sol(n, m);
  ASSERT_EQ(full.Solve(qp, &reference), QpStatus::kOptimal);
  ReducedQpOptions options{{2000, 1e-10}};
  options.max_rounds = 1;
  ReducedQpSolver solver(n, m, n, options);
  const std::vector<int> guess = AllBounds(n);
  ASSERT_EQ(solver.Solve(qp, &sol, guess.data(), static_cast<int>(guess.size())), QpStatus::kOptimal);
  EXPECT_EQ(solver.rounds(), 2);
  EXPECT_TRUE(solver.used_full_solve());
  EXPECT_LT((sol.z - reference.z).lpNorm<Eigen::Infinity>(), 1e-8);
}

TEST(ReducedQp, AFixingThatEmptiesTheReducedProblemFallsBackToTheFullOne) {
  // x in [-1, 1]^2 and x0 + x1 >= 1.5: feasible, but not with x0 fixed at -1.
  QpProblem qp(2, 1);
  qp.H = Eigen::Matrix2d::Identity();
  qp.g << 1.0, 0.0;
  qp.lb << -1.0, -1.0;
  qp.ub << 1.0, 1.0;
  qp.C << -1.0, -1.0;
  qp.d << -1.5;
  ReducedQpSolver solver(2, 1, 2);
  QpSolution sol(2, 1);
  const int guess[] = {0};  // x0 at its lower bound
  ASSERT_EQ(solver.Solve(qp, &sol, guess, 1), QpStatus::kOptimal);
  EXPECT_TRUE(solver.used_full_solve());
  const Eigen::VectorXd truth = SolveByEnumeration(qp);
  EXPECT_LT((sol.z - truth).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(ReducedQp, ReportsATrulyInfeasibleProblem) {
  QpProblem qp(2, 1);
  qp.H = Eigen::Matrix2d::Identity();
  qp.g << 0.0, 0.0;
  qp.lb << 0.0, 0.0;
  qp.ub << kInf, kInf;
  qp.C << 1.0, 1.0;
  qp.d << -1.0;  // x0 + x1 <= -1 with x >= 0
  ReducedQpSolver solver(2, 1, 2);
  QpSolution sol(2, 1);
  const int guess[] = {0, 1};
  EXPECT_EQ(solver.Solve(qp, &sol, guess, 2), QpStatus::kInfeasible);
  EXPECT_EQ(solver.Solve(qp, &sol), QpStatus::kInfeasible);
}

TEST(ReducedQp, FreesTheSlackFirstWhenTheFixingLeavesTheRowsInfeasible) {
  // z = (u0, u1, s): u in [-1, 1], s >= 0, u1 + s >= 2. The guess fixes u0
  // (rightly) and s at zero, which leaves u1 >= 2: infeasible until s is freed.
  QpProblem qp(3, 1);
  qp.H = Eigen::Matrix3d::Identity();
  qp.g << 5.0, 0.0, 10.0;
  qp.lb << -1.0, -1.0, 0.0;
  qp.ub << 1.0, 1.0, kInf;
  qp.C << 0.0, -1.0, -1.0;
  qp.d << -2.0;
  ReducedQpSolver solver(3, 1, 2);
  QpSolution sol(3, 1);
  const int guess[] = {0, 2};  // u0 and s at their lower bounds
  ASSERT_EQ(solver.Solve(qp, &sol, guess, 2), QpStatus::kOptimal);
  EXPECT_EQ(solver.rounds(), 2);
  EXPECT_FALSE(solver.used_full_solve());  // u0 stayed fixed
  EXPECT_LT((sol.z - SolveByEnumeration(qp)).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_NEAR(sol.z[2], 1.0, 1e-12);
}

TEST(ReducedQp, AGuessedSlackIsReleasedLikeAnyVariable) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 4, m = 3;
    const QpProblem qp = RandomQp(rng, n, m, 0.8);
    ReducedQpSolver solver(n, m, n - 1);
    QpSolution sol(n, m);
    const std::vector<int> guess = AllBounds(n);
    ASSERT_EQ(solver.Solve(qp, &sol, guess.data(), static_cast<int>(guess.size())), QpStatus::kOptimal);
    EXPECT_LT((sol.z - SolveByEnumeration(qp)).lpNorm<Eigen::Infinity>(), 1e-8) << trial;
  }
}

}  // namespace
}  // namespace nmpc
