// Goldfarb-Idnani warm-started with a guess whose bounds fix (eliminate)
// their variables, against independent answers: the exact optimum by
// enumeration on small problems, the cold solve and the KKT conditions on
// NMPC-sized ones, whatever the guess. A wrong fixing must be undone by the
// dual method itself (the variable freed), a right one must cost nothing.

#include "controller/goldfarb_idnani.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "controller/nmpc_config.hpp"
#include "controller/shooting.hpp"
#include "plant/physical_parameters.hpp"
#include "tests/controller/nmpc_qp_support.hpp"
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

// The NMPC's QP at the plan u (slack zero) from x0, as the SQP poses it for
// the paper's formulation: 61 variables, input bounds, the 120 position rows.
QpProblem NmpcQp(const State& x0, const Eigen::VectorXd& u) {
  NmpcConfig cfg;
  cfg.profile = Profile::kPaper;
  ApplyProfile(&cfg);
  const EulerModel model(DeriveLumpedConstants(PhysicalParameters{}), cfg.sample_s, cfg.euler_substeps);
  return NmpcQpAt(model, cfg, x0, u);
}

// The next SQP iterate's plan: the full step, clipped to the bounds.
Eigen::VectorXd Stepped(const Eigen::VectorXd& u, const QpSolution& s) {
  return (u + s.z.head(u.size())).cwiseMax(-NmpcConfig{}.u_max).cwiseMin(NmpcConfig{}.u_max);
}

TEST(GoldfarbIdnaniWarmStart, MatchesEnumerationWhateverTheGuess) {
  std::mt19937 rng(31);
  std::uniform_int_distribution<int> coin(0, 1);
  int freed = 0, moved = 0;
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
    GoldfarbIdnani solver(n, m);
    QpSolution sol(n, m);
    ASSERT_EQ(solver.Solve(qp, &sol, guess.data(), static_cast<int>(guess.size())), QpStatus::kOptimal) << trial;
    EXPECT_LT((sol.z - truth).lpNorm<Eigen::Infinity>(), 1e-8) << trial;
    const Kkt k = KktResiduals(qp, sol);  // the fixed bounds' multipliers included
    EXPECT_LT(k.stationarity, 1e-8 * (1.0 + qp.g.lpNorm<Eigen::Infinity>())) << trial;
    EXPECT_LT(k.dual, 1e-12) << trial;
    EXPECT_LT(k.complementarity, 1e-8) << trial;
    freed += solver.freed() > 0;
    moved += solver.moved() > 0;
  }
  EXPECT_GT(freed, 20) << "the guesses never had to be corrected";
  EXPECT_GT(moved, 20) << "no fixed variable was ever moved to its other bound";
}

// A warm-started answer against the cold one and the KKT conditions (the
// fixed bounds' multipliers included).
void ExpectTheColdAnswer(const QpProblem& qp, const QpSolution& sol, const QpSolution& reference, int label) {
  EXPECT_LT((sol.z - reference.z).lpNorm<Eigen::Infinity>(), 1e-9) << label;
  EXPECT_NEAR(sol.objective, reference.objective, 1e-9 * (1.0 + std::abs(reference.objective))) << label;
  const Kkt k = KktResiduals(qp, sol);
  EXPECT_LT(k.stationarity, 1e-8 * (1.0 + qp.g.lpNorm<Eigen::Infinity>())) << label;
  EXPECT_LT(k.primal, 1e-8) << label;
  EXPECT_LT(k.dual, 1e-12) << label;
}

TEST(GoldfarbIdnaniWarmStart, MatchesTheColdSolveOnNmpcQps) {
  // Mid-swing NMPC QPs, each warm-started with the active set of the QP at
  // the previous SQP iterate (most inputs at a bound, many guessed wrong).
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int corrected = 0;
  for (int trial = 0; trial < 12; ++trial) {
    State x0;
    x0 << 0.3 * U(rng), std::numbers::pi * U(rng), 2.0 * U(rng), 6.0 * U(rng);
    Eigen::VectorXd u(60);
    for (int k = 0; k < 60; ++k) u[k] = 0.5 * U(rng);
    const QpProblem first_qp = NmpcQp(x0, u);
    const int n = first_qp.num_variables(), m = first_qp.num_rows();
    GoldfarbIdnani cold(n, m, {2000, 1e-9}), warm(n, m, {2000, 1e-9});
    QpSolution first(n, m), reference(n, m), sol(n, m);
    ASSERT_EQ(cold.Solve(first_qp, &first), QpStatus::kOptimal);
    const QpProblem qp = NmpcQp(x0, Stepped(u, first));
    ASSERT_EQ(cold.Solve(qp, &reference), QpStatus::kOptimal);
    ASSERT_EQ(warm.Solve(qp, &sol, first.active.data(), first.active_count), QpStatus::kOptimal) << trial;
    EXPECT_GT(warm.fixed_by_guess(), 0) << trial;
    ExpectTheColdAnswer(qp, sol, reference, trial);
    corrected += warm.freed() > 0;
  }
  EXPECT_GT(corrected, 0) << "the test should exercise freeing";
}

TEST(GoldfarbIdnaniWarmStart, AMovedSwitchIsUndoneByMovingTheInputs) {
  // A bang-bang answer whose switches the guess places a sample or two
  // late: the inputs on the wrong side are guessed at their other bound.
  // The warm start moves them over (or frees them) and must still end on
  // the cold answer.
  State x0;
  x0 << 0.36, 2.05, 2.4, -6.0;
  const QpProblem qp = NmpcQp(x0, Eigen::VectorXd::Zero(60));
  const int n = qp.num_variables(), m = qp.num_rows();
  GoldfarbIdnani cold(n, m, {2000, 1e-9}), warm(n, m, {2000, 1e-9});
  QpSolution reference(n, m), sol(n, m);
  ASSERT_EQ(cold.Solve(qp, &reference), QpStatus::kOptimal);
  // Side of each input at the answer: -1 lower, +1 upper, 0 neither.
  std::vector<int> side(static_cast<size_t>(n - 1), 0);
  for (int i = 0; i < reference.active_count; ++i) {
    const int c = reference.active[static_cast<size_t>(i)];
    if (c < n - 1) side[static_cast<size_t>(c)] = -1;
    else if (c >= n && c < 2 * n - 1) side[static_cast<size_t>(c - n)] = 1;
  }
  int switches = 0;
  for (int shift : {1, 2}) {
    // Each input takes the side of the one `shift` samples earlier.
    std::vector<int> guess;
    for (int k = 0; k < n - 1; ++k) {
      const int s = side[static_cast<size_t>(std::max(0, k - shift))];
      if (s < 0) guess.push_back(k);
      if (s > 0) guess.push_back(n + k);
      switches += s != 0 && side[static_cast<size_t>(k)] == -s;
    }
    ASSERT_EQ(warm.Solve(qp, &sol, guess.data(), static_cast<int>(guess.size())), QpStatus::kOptimal) << shift;
    ExpectTheColdAnswer(qp, sol, reference, shift);
    EXPECT_GT(warm.moved(), 0) << shift;
  }
  EXPECT_GT(switches, 2) << "the answer should be bang-bang with switches to move";
}

TEST(GoldfarbIdnaniWarmStart, AChainOfWarmStartsStaysOnTheColdAnswers) {
  // As in the SQP: each QP warm-started with the answer to the one before,
  // so that fixings, freeings and re-fixings pile up.
  State x0;
  x0 << 0.36, 2.05, 2.4, -6.0;
  Eigen::VectorXd u = Eigen::VectorXd::Zero(60);
  GoldfarbIdnani cold(61, 120, {2000, 1e-9}), warm(61, 120, {2000, 1e-9});
  QpSolution reference(61, 120), sol(61, 120);
  std::vector<int> guess;
  int freed = 0;
  for (int step = 0; step < 12; ++step) {
    const QpProblem qp = NmpcQp(x0, u);
    ASSERT_EQ(cold.Solve(qp, &reference), QpStatus::kOptimal);
    ASSERT_EQ(warm.Solve(qp, &sol, guess.data(), static_cast<int>(guess.size())), QpStatus::kOptimal) << step;
    ExpectTheColdAnswer(qp, sol, reference, step);
    freed += warm.freed();
    guess.assign(sol.active.begin(), sol.active.begin() + sol.active_count);
    u = Stepped(u, sol);
  }
  EXPECT_GT(freed, 12);
}

TEST(GoldfarbIdnaniWarmStart, ItsOwnActiveSetNeedsNoChange) {
  std::mt19937 rng(17);
  const int n = 61, m = 10;  // few rows, so that bounds make most of the active set
  QpProblem qp = RandomQp(rng, n, m, 0.95);
  qp.g *= 10.0;
  GoldfarbIdnani solver(n, m);
  QpSolution cold(n, m), warm(n, m);
  ASSERT_EQ(solver.Solve(qp, &cold), QpStatus::kOptimal);
  EXPECT_EQ(solver.fixed_by_guess(), 0);
  int bounds = 0;
  for (int j = 0; j < cold.active_count; ++j) bounds += cold.active[static_cast<size_t>(j)] < 2 * n;
  ASSERT_GT(bounds, 10);
  ASSERT_EQ(solver.Solve(qp, &warm, cold.active.data(), cold.active_count), QpStatus::kOptimal);
  EXPECT_EQ(solver.fixed_by_guess(), bounds);
  EXPECT_EQ(solver.freed(), 0);
  EXPECT_EQ(warm.iterations, cold.active_count);  // one fixing or one add per active constraint, nothing else
  EXPECT_LT((warm.z - cold.z).lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_EQ(warm.active_count, cold.active_count);
}

TEST(GoldfarbIdnaniWarmStart, AFixingThatMakesTheRowsInfeasibleIsUndone) {
  // x in [-1, 1]^2 and x0 + x1 >= 1.5: feasible, but not with x0 fixed at -1.
  QpProblem qp(2, 1);
  qp.H = Eigen::Matrix2d::Identity();
  qp.g << 1.0, 0.0;
  qp.lb << -1.0, -1.0;
  qp.ub << 1.0, 1.0;
  qp.C << -1.0, -1.0;
  qp.d << -1.5;
  GoldfarbIdnani solver(2, 1);
  QpSolution sol(2, 1);
  const int guess[] = {0};  // x0 at its lower bound
  ASSERT_EQ(solver.Solve(qp, &sol, guess, 1), QpStatus::kOptimal);
  EXPECT_EQ(solver.freed(), 1);
  const Eigen::VectorXd truth = SolveByEnumeration(qp);
  EXPECT_LT((sol.z - truth).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(GoldfarbIdnaniWarmStart, ReportsATrulyInfeasibleProblem) {
  QpProblem qp(2, 1);
  qp.H = Eigen::Matrix2d::Identity();
  qp.g << 0.0, 0.0;
  qp.lb << 0.0, 0.0;
  qp.ub << kInf, kInf;
  qp.C << 1.0, 1.0;
  qp.d << -1.0;  // x0 + x1 <= -1 with x >= 0
  GoldfarbIdnani solver(2, 1);
  QpSolution sol(2, 1);
  const int guess[] = {0, 1};  // everything fixed: no free variable at all
  EXPECT_EQ(solver.Solve(qp, &sol, guess, 2), QpStatus::kInfeasible);
  EXPECT_EQ(solver.Solve(qp, &sol), QpStatus::kInfeasible);
}

TEST(GoldfarbIdnaniWarmStart, FreesOnlyTheSlackWhenTheFixingLeavesTheRowsInfeasible) {
  // z = (u0, u1, s): u in [-1, 1], s >= 0, u1 + s >= 2. The guess fixes u0
  // (rightly) and s at zero, which leaves u1 >= 2: infeasible until s is freed.
  QpProblem qp(3, 1);
  qp.H = Eigen::Matrix3d::Identity();
  qp.g << 5.0, 0.0, 10.0;
  qp.lb << -1.0, -1.0, 0.0;
  qp.ub << 1.0, 1.0, kInf;
  qp.C << 0.0, -1.0, -1.0;
  qp.d << -2.0;
  GoldfarbIdnani solver(3, 1);
  QpSolution sol(3, 1);
  const int guess[] = {0, 2};  // u0 and s at their lower bounds
  ASSERT_EQ(solver.Solve(qp, &sol, guess, 2), QpStatus::kOptimal);
  EXPECT_EQ(solver.fixed_by_guess(), 2);
  EXPECT_EQ(solver.freed(), 1);  // s; u0 stayed fixed
  EXPECT_LT((sol.z - SolveByEnumeration(qp)).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_NEAR(sol.z[2], 1.0, 1e-12);
}

TEST(GoldfarbIdnaniWarmStart, AFixedVariableWhoseOtherBoundIsViolatedIsInfeasible) {
  // lb > ub on x0: fixing x0 at either bound leaves the other violated, and
  // no freeing can help.
  QpProblem qp(2, 0);
  qp.H = Eigen::Matrix2d::Identity();
  qp.g << 0.3, -0.2;
  qp.lb << 1.0, -1.0;
  qp.ub << 0.0, 1.0;
  GoldfarbIdnani solver(2, 0);
  QpSolution sol(2, 0);
  for (const int fixed : {0, 2}) {  // x0 at its lower, then at its upper bound
    EXPECT_EQ(solver.Solve(qp, &sol, &fixed, 1), QpStatus::kInfeasible) << fixed;
  }
  EXPECT_EQ(solver.Solve(qp, &sol), QpStatus::kInfeasible);
  // An equality bound (lb = ub) is no contradiction.
  qp.ub[0] = 1.0;
  const int fixed = 2;
  ASSERT_EQ(solver.Solve(qp, &sol, &fixed, 1), QpStatus::kOptimal);
  EXPECT_EQ(sol.z[0], 1.0);
  EXPECT_NEAR(sol.z[1], 0.2, 1e-15);
}

TEST(GoldfarbIdnaniWarmStart, EveryBoundGuessedStillGivesTheOptimum) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 4, m = 3;
    const QpProblem qp = RandomQp(rng, n, m, 0.8);
    GoldfarbIdnani solver(n, m);
    QpSolution sol(n, m);
    const std::vector<int> guess = AllBounds(n);
    ASSERT_EQ(solver.Solve(qp, &sol, guess.data(), static_cast<int>(guess.size())), QpStatus::kOptimal);
    EXPECT_LT((sol.z - SolveByEnumeration(qp)).lpNorm<Eigen::Infinity>(), 1e-8) << trial;
  }
}

TEST(GoldfarbIdnaniWarmStart, StopsAtTheIterationLimitWhateverTheGuess) {
  std::mt19937 rng(9);
  const int n = 61, m = 120;
  QpProblem qp = RandomQp(rng, n, m, 0.95);
  qp.g *= 10.0;
  GoldfarbIdnani solver(n, m, {5, 1e-10});
  QpSolution sol(n, m);
  const std::vector<int> guess = AllBounds(n);
  EXPECT_EQ(solver.Solve(qp, &sol, guess.data(), static_cast<int>(guess.size())), QpStatus::kIterationLimit);
  EXPECT_EQ(solver.Solve(qp, &sol), QpStatus::kIterationLimit);
}

// Resolve: the last problem again with other row right-hand sides, from the
// last answer's factors (as the SQP's second-order correction asks).

TEST(GoldfarbIdnaniResolve, MatchesEnumerationForNewRightHandSides) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> shift(-3.0, 3.0);
  std::uniform_int_distribution<int> coin(0, 1);
  int infeasible = 0, optimal = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + trial % 4, m = 1 + trial % 4;
    QpProblem qp = RandomQp(rng, n, m, 0.7);
    std::vector<int> guess;
    if (trial % 2) guess = AllBounds(n);
    GoldfarbIdnani solver(n, m);
    QpSolution first(n, m), sol(n, m);
    ASSERT_EQ(solver.Solve(qp, &first, guess.data(), static_cast<int>(guess.size())), QpStatus::kOptimal) << trial;
    for (int r = 0; r < m; ++r)
      if (coin(rng)) qp.d[r] += shift(rng);
    const Eigen::VectorXd truth = SolveByEnumeration(qp);
    const QpStatus status = solver.Resolve(qp, &sol);
    if (truth.size() == 0) {
      EXPECT_EQ(status, QpStatus::kInfeasible) << trial;
      ++infeasible;
      continue;
    }
    ASSERT_EQ(status, QpStatus::kOptimal) << trial;
    ++optimal;
    EXPECT_LT((sol.z - truth).lpNorm<Eigen::Infinity>(), 1e-8) << trial;
    const Kkt k = KktResiduals(qp, sol);
    EXPECT_LT(k.stationarity, 1e-8 * (1.0 + qp.g.lpNorm<Eigen::Infinity>())) << trial;
    EXPECT_LT(k.dual, 1e-12) << trial;
    EXPECT_LT(k.complementarity, 1e-8) << trial;
  }
  EXPECT_GT(optimal, 100);
  EXPECT_GT(infeasible, 0) << "some shifts should leave no feasible point";
}

TEST(GoldfarbIdnaniResolve, GoesOnFromTheLastAnswer) {
  // Unchanged right-hand sides: the last answer is the answer, with no
  // active-set change (a fresh solve would add them all again).
  State x0;
  x0 << 0.36, 2.05, 2.4, -6.0;
  const QpProblem qp = NmpcQp(x0, Eigen::VectorXd::Zero(60));
  GoldfarbIdnani solver(61, 120, {2000, 1e-9});
  QpSolution first(61, 120), again(61, 120);
  ASSERT_EQ(solver.Solve(qp, &first), QpStatus::kOptimal);
  ASSERT_GT(first.iterations, 20);
  ASSERT_EQ(solver.Resolve(qp, &again), QpStatus::kOptimal);
  EXPECT_EQ(again.iterations, 0);
  EXPECT_LT((again.z - first.z).lpNorm<Eigen::Infinity>(), 1e-9);  // re-solved from the factors: rounding
  EXPECT_EQ(again.active_count, first.active_count);
}

TEST(GoldfarbIdnaniResolve, MatchesTheColdSolveOnShiftedNmpcRows) {
  // The position rows moved as a second-order correction moves them (by a
  // smooth remainder, the pairs in opposite directions).
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    State x0;
    x0 << 0.3 * U(rng), std::numbers::pi * U(rng), 2.0 * U(rng), 6.0 * U(rng);
    Eigen::VectorXd u(60);
    for (int k = 0; k < 60; ++k) u[k] = 0.5 * U(rng);
    QpProblem qp = NmpcQp(x0, u);
    GoldfarbIdnani cold(61, 120, {2000, 1e-9}), hot(61, 120, {2000, 1e-9});
    QpSolution first(61, 120), reference(61, 120), sol(61, 120);
    ASSERT_EQ(hot.Solve(qp, &first), QpStatus::kOptimal);
    const double a = 0.05 * U(rng);
    for (int k = 0; k < 60; ++k) {
      const double e = a * std::sin(0.1 * k + trial);
      qp.d[k] -= e;
      qp.d[60 + k] += e;
    }
    ASSERT_EQ(cold.Solve(qp, &reference), QpStatus::kOptimal);
    ASSERT_EQ(hot.Resolve(qp, &sol), QpStatus::kOptimal) << trial;
    ExpectTheColdAnswer(qp, sol, reference, trial);
  }
}

TEST(GoldfarbIdnaniResolve, SolvesAfreshWhenTheLastSolveDidNotEndOptimal) {
  std::mt19937 rng(23);
  const int n = 20, m = 30;
  const QpProblem qp = RandomQp(rng, n, m, 0.9);
  GoldfarbIdnani limited(n, m, {2, 1e-9}), solver(n, m);
  QpSolution sol(n, m), reference(n, m);
  ASSERT_EQ(solver.Solve(qp, &reference), QpStatus::kOptimal);
  ASSERT_EQ(limited.Solve(qp, &sol), QpStatus::kIterationLimit);
  limited.set_max_iterations(2000);
  ASSERT_EQ(limited.Resolve(qp, &sol), QpStatus::kOptimal);
  EXPECT_LT((sol.z - reference.z).lpNorm<Eigen::Infinity>(), 1e-9);
  // A problem of another size is solved afresh as well.
  const QpProblem small = RandomQp(rng, 5, 3, 0.9);
  QpSolution small_sol(5, 3);
  ASSERT_EQ(solver.Resolve(small, &small_sol), QpStatus::kOptimal);
  EXPECT_LT((small_sol.z - SolveByEnumeration(small)).lpNorm<Eigen::Infinity>(), 1e-8);
}

}  // namespace
}  // namespace nmpc
