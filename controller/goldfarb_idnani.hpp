#pragma once
// The dual active-set method of Goldfarb and Idnani (1983) for strictly convex
// QPs, in the numerically stable form that Powell (1985) analysed: the
// factors J = L^{-T} Q and the upper-triangular R of the active normals
// (L L^T = H, L^{-1} N = Q [R; 0]) are only ever updated by orthogonal
// transformations (a Householder reflection to add a constraint, Givens
// rotations to drop one), never re-formed or inverted; the step to a
// constraint is computed from its freshly evaluated slack; linear dependence
// is decided on |z^T n| against the scale of the data.
//
// It starts from the unconstrained minimum, adds the most violated constraint
// (normalised by its row norm), and drops constraints whose multiplier would
// turn negative. Bounds cost O(n) per step (a row of J), not O(n^2).
//
// Bounds named by the warm-start guess are not put into the factors: their
// variables are fixed and eliminated, and the factors cover only the free
// variables (n_F x n_F), which is what makes a warm-started solve cheap when
// most variables sit at a bound, as the NMPC's inputs do during a swing. A
// fixed bound is an active constraint like any other: its multiplier, known
// from stationarity, takes part in the dual ratio test, and when it would
// turn negative the variable is freed by appending it to the factors
// (O(n_F^2 + q n_F): one row and column of J, R re-triangularised by Givens
// rotations). The iterates, and so the answer, are those of the dual method
// on the whole problem.
//
// All storage is sized at construction for at most (n, m); Solve takes any
// problem up to that size (a QpView of blocks) and allocates nothing.

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "controller/qp_problem.hpp"

namespace nmpc {

struct GoldfarbIdnaniOptions {
  int max_iterations = 400;        // active-set changes (adds, drops, fixings, freeings)
  double feasibility_tol = 1e-9;   // relative violation that counts as satisfied
};

class GoldfarbIdnani {
 public:
  GoldfarbIdnani(int max_variables, int max_rows, GoldfarbIdnaniOptions options = {});

  // `guess` (optional): constraints believed active, e.g. the previous QP's,
  // in the numbering of QpSolution::active. Its finite bounds fix their
  // variables; its rows are put into the factors. Multipliers of this start
  // that are negative are dropped (rows) or, for bounds, the variable moved
  // to its other bound once and freed if that is wrong as well, a few at a
  // time, until none is; the dual method then goes on from that
  // dual-feasible point, so the result is the same optimum, reached in
  // fewer active-set changes.
  // The problem may be smaller than the solver's capacity; `out` must hold at
  // least its (n, m), and only the leading n (m) entries are written.
  QpStatus Solve(const QpView& qp, QpSolution* out, const int* guess = nullptr, int guess_count = 0);

  // The problem of the last Solve (or Resolve) again with other row
  // right-hand sides d, everything else equal (the caller's promise; a
  // second-order correction is such a problem): it goes on from the last
  // answer's active set and factors instead of starting over, to the same
  // optimum. When the last solve did not end optimal, or the size differs,
  // a plain Solve with the guess.
  QpStatus Resolve(const QpView& qp, QpSolution* out, const int* guess = nullptr, int guess_count = 0);

  const GoldfarbIdnaniOptions& options() const { return options_; }
  void set_max_iterations(int n) { options_.max_iterations = n; }

  // Of the last Solve: variables fixed by the guess, and how many of them
  // had to be freed on the way (0 when the guess's bounds were right).
  int fixed_by_guess() const { return fixed_by_guess_; }
  int freed() const { return freed_; }
  // ... and how many the warm start moved to their other bound instead.
  int moved() const { return moved_; }

 private:
  // Constraint index c: [0, n) lower bound on z_c; [n, 2n) upper bound on
  // z_{c-n}; [2n, 2n+m) general row c-2n. Each is written n_c^T z >= b_c.
  // n_ and m_ are the current problem's size; storage is for the capacity.
  // The factors' rows follow the free variables in the order free_ lists them.
  double Slack(const QpView& qp, int c) const;             // n_c^T z - b_c
  double NormalOn(const QpView& qp, int c, int v) const;   // (n_c)_v
  void NormalTimesJ(const QpView& qp, int c);              // d_ = J^T (n_c on the free variables)
  void FormJ();                 // J = L^{-T}, once per solve, on first need
  void AddToFactors();          // append the constraint whose J^T n is in d_
  void DropFromFactors(int k);  // remove active position k
  bool FreeVariable(const QpView& qp, int b);  // free fixed_list_[b]; false: H not positive definite
  // Add bound p of a free variable (J^T n_p in d_) by fixing the variable:
  // it leaves the factors, and its multiplier u_p joins the fixed bounds'.
  void FixVariable(const QpView& qp, int p, double u_p);
  // r_fixed_ = the fixed bounds' part of the dual direction for adding p
  // (their multipliers change by -t r_fixed_), given step_ and r_; returns
  // the first smallest step at which a fixed bound's multiplier reaches 0.
  struct Blocking {
    double ratio = std::numeric_limits<double>::infinity();
    int bound = -1;  // in fixed_list_, or -1
  };
  Blocking FixedDualDirection(const QpView& qp, int p);
  // The fixed bounds' multipliers at x_ (no constraint half-added) from
  // stationarity, given H x_ in hz_.
  void FixedMultipliers(const QpView& qp);
  // Row r of C, contiguous (copied once per solve and row, as long as it is
  // the row asked for).
  const double* CopiedRow(const QpView& qp, int r);
  // Row constraint c becomes active position q_ (after AddToFactors; its
  // row is the one just copied for its J^T n).
  void AppendActiveRow(const QpView& qp, int c);
  // g_F + H_FB x_B (the fixed values taken from x_unconstrained_), into out.
  void ReducedGradient(const QpView& qp, Eigen::Ref<Eigen::VectorXd> out) const;
  void UnconstrainedMinimum(const QpView& qp);  // x_unconstrained_ on the free variables, by J
  bool Admissible(const QpView& qp, int c) const;
  bool Mirrored(const QpView& qp) const;   // the rows' mirrored-pair promise is usable
  void ExactRowSlacks(const QpView& qp);   // row_slack_ = d - C x
  void RowThresholds(const QpView& qp);    // row_threshold_ (and row_limit_) from d and row_norm_
  int MostViolatedRow(double worst) const;  // the row the dual step adds, if any beats `worst`
  void CarryRowSlacks(const QpView& qp, double t);  // after x_F += t z: row_slack_ -= t C_F z
  int WarmStart(const QpView& qp, const int* guess, int count, bool* not_convex);  // returns changes made
  QpStatus DualLoop(const QpView& qp, QpSolution* out);  // from a dual-feasible start to the end
  QpStatus Finish(const QpView& qp, QpSolution* out, QpStatus status);  // the answer into out
  Eigen::Block<Eigen::MatrixXd> J() { return J_.topLeftCorner(nf_, nf_); }
  int FixedBound(int b) const;  // constraint index of fixed_list_[b]'s bound

  int max_n_, max_m_;
  int n_ = 0, m_ = 0;
  GoldfarbIdnaniOptions options_;
  Eigen::MatrixXd L_;       // Cholesky factor of H_FF, in place (leading nf x nf)
  Eigen::MatrixXd M_;       // scratch for L^{-1}
  Eigen::MatrixXd J_;       // leading nf x nf used
  bool j_formed_ = false;
  bool resolvable_ = false;  // the last solve ended optimal: Resolve may go on from it
  Eigen::MatrixXd R_;       // leading q x q upper triangle used
  // Column j: the coefficients of active position j's row on every variable
  // (the active set holds rows only: bounds are fixed, not factored).
  Eigen::MatrixXd active_rows_;
  // row_norm_ holds 1 / |row| during a solve. row_limit_ is row_threshold_
  // for an inactive row and -inf for an active one: what the scan compares
  // with, so that it reads no flags.
  Eigen::VectorXd x_, x_unconstrained_, d_, step_, r_, u_, row_norm_, row_threshold_, row_limit_, bound_threshold_, row_slack_, pair_opposite_, pair_equal_,
      householder_, jv_, tmp_, u_fixed_, r_fixed_, hz_, x_previous_, row_copy_, fixed_rhs_, cz_opposite_, cz_equal_;
  std::vector<int> active_;  // constraint index of each active position
  std::vector<char> is_active_;  // per constraint: in the factors or fixed
  // Free variables (the factors' order) and each variable's position there
  // (-1 when fixed); fixed variables and the side of their bound (-1 lower,
  // +1 upper; 0 free).
  std::vector<int> free_, position_, fixed_list_;
  std::vector<signed char> side_;
  std::vector<char> moved_before_;  // per variable: already moved to its other bound by the warm start
  int copied_row_ = -1;  // the row in row_copy_
  int nf_ = 0, nb_ = 0;
  int q_ = 0;
  int fixed_by_guess_ = 0, freed_ = 0, moved_ = 0;
};

}  // namespace nmpc
