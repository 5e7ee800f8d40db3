#pragma once
// The NMPC's QP solved in the space of its free variables.
//
// During a swing most inputs sit at a bound (about 55 of 61). Goldfarb-Idnani
// on the whole problem re-enters every one of those bounds into n x n factors
// at each solve, O(n^3) even from a perfect warm start. Here the variables
// whose bounds the warm start names are fixed at those bounds and eliminated;
// Goldfarb-Idnani runs on the free variables alone (their own bounds and all
// the rows, shifted by the fixed part). The multipliers of the fixed bounds,
// which the reduced problem cannot see, follow from stationarity,
//   lambda_i = +-(H z + g + C^T lambda_rows)_i,
// and every fixed variable whose multiplier is negative is freed before the
// next round. The fixed set only shrinks, so each round solves a relaxation
// of the last and the rounds end; after max_rounds the last round frees
// everything and is the full Goldfarb-Idnani solve, warm-started with all
// that was learnt. A reduced problem made infeasible by the fixing (the full
// one need not be) frees its slacks, or, with none fixed, falls through to
// the full solve.
//
// Variables from `slack_begin` on are slacks (the NMPC's one): fixed like the
// others when guessed, but freed first when the fixing leaves the reduced
// rows infeasible, which freeing the slack always cures in the NMPC. Fixing
// it matters: with the slack at zero and no input at a bound, a balancing QP
// is the unconstrained minimum of the inputs, one Cholesky factorisation.
//
// The answer is the full problem's optimum with its multipliers and active
// set, as GoldfarbIdnani::Solve gives it. All storage is sized at
// construction; Solve allocates nothing.

#include <vector>

#include <Eigen/Core>

#include "controller/goldfarb_idnani.hpp"
#include "controller/qp_problem.hpp"

namespace nmpc {

struct ReducedQpOptions {
  GoldfarbIdnaniOptions inner;  // max_iterations caps the active-set changes of all rounds together
  int max_rounds = 4;           // reduced rounds before the full solve
  // A fixed bound is released when its multiplier is below -release_tol x
  // (1 + the size of the terms it is computed from).
  double release_tol = 1e-13;
};

class ReducedQpSolver {
 public:
  ReducedQpSolver(int num_variables, int num_rows, int slack_begin, ReducedQpOptions options = {});

  // Same contract as GoldfarbIdnani::Solve: `guess` lists the constraints
  // believed active (the bounds among them are fixed), in the numbering of
  // QpSolution::active.
  QpStatus Solve(const QpProblem& qp, QpSolution* out, const int* guess = nullptr, int guess_count = 0);

  // Rounds of the last Solve (1 when the guess was right; includes the full
  // solve when it was needed) and whether the full solve was needed.
  int rounds() const { return rounds_; }
  bool used_full_solve() const { return used_full_solve_; }

 private:
  int BuildReduced(const QpProblem& qp);  // returns the number of free variables
  // The inner warm start: `active_full_` mapped to the reduced numbering.
  int MapGuess(int n_free);

  int n_, m_, slack_begin_;
  ReducedQpOptions options_;
  GoldfarbIdnani inner_solver_;
  QpSolution inner_;
  std::vector<signed char> fixed_;  // per variable: 0 free, -1 at its lower, +1 at its upper bound
  std::vector<int> free_;           // reduced index -> variable
  std::vector<int> position_;       // variable -> reduced index, or -1 when fixed
  std::vector<int> active_full_;    // constraints believed active, full numbering
  int active_full_count_ = 0;
  std::vector<int> inner_guess_;
  // The reduced problem's storage (leading blocks used).
  Eigen::MatrixXd H_r_, C_r_;
  Eigen::VectorXd g_r_, lb_r_, ub_r_, d_r_;
  Eigen::VectorXd z_, hz_, ctl_;
  int rounds_ = 0;
  bool used_full_solve_ = false;
};

}  // namespace nmpc
