#pragma once
// The dual active-set method of Goldfarb and Idnani (1983) for strictly
// convex QPs, in the numerically stable form that Powell (1985) analysed.
//
// Notation (the paper's, with the QP of qp_problem.hpp written as
// minimise 1/2 x^T G x + a^T x subject to n_c^T x >= b_c for every c):
//   G = H, a = g       the QP's Hessian and gradient
//   n_c, b_c           constraint c: a lower bound e_v^T x >= lb_v, an upper
//                      bound -e_v^T x >= -ub_v, or a row -C_r x >= -d_r
//   s_c(x)             its slack n_c^T x - b_c (violated when negative)
//   A, q               the active set and its size; N = [n_c, c in A]
//   L                  Cholesky factor, G = L L^T
//   L^{-1} N = Q [R; 0]  Q orthogonal, R upper triangular (q x q)
//   J = L^{-T} Q       = [J_1 J_2], J_1 its first q columns; J^T G J = I
//   p, n+              the constraint being added, its normal
//   d = J^T n+         = [d_1; d_2] (jt_n_ here: qp.d is the rows' bound)
//   z = J_2 d_2        the primal step direction (the paper's z = H n+)
//   r = R^{-1} d_1     the dual step direction (the paper's r = N* n+)
//   u, u+              the active set's multipliers, and with p's appended
//   t_1, t_2           the partial (dual) and full (primal) step lengths
//
// The factors J and R are only ever updated by orthogonal transformations
// (a Householder reflection to add a constraint, Givens rotations to drop
// one), never re-formed or inverted.
//
// Active bounds are not columns of N: a bound is made active by fixing its
// variable at the bound and eliminating it, so the factors cover only the
// free variables F (G_FF = L L^T, n_F x n_F). Its multiplier, known from
// stationarity, takes part in the dual ratio test like a row's; when it
// would turn negative the variable is freed again by appending it to the
// factors. The iterates, and so the answer, are those of the method on the
// whole problem; a bound costs O(n_F) where a row costs O(n_F^2), which is
// what makes the NMPC's QPs cheap when most inputs are saturated.
//
// A warm start names the constraints believed active: its bounds fix their
// variables, its rows enter the factors, and the multipliers of that start
// that are negative are dropped (rows), or their variable moved to its other
// bound once and freed if that is wrong as well, until none is. The dual
// method goes on from that dual-feasible point to the same optimum. A guess
// so wrong that this runs out of iterations is dropped for the cold start.
//
// The answer keeps a stated accuracy (GoldfarbIdnaniOptions): when it
// misses it, a step or two of iterative refinement on the final active set
// follow, and if the factors, updated many times, have drifted too far for
// that, the final active set is factored afresh and refined again.
//
// All storage is sized at construction for at most (n, m); Solve takes any
// problem up to that size (a QpView of blocks) and allocates nothing.

#include <Eigen/Core>
#include <limits>
#include <vector>

#include "controller/paired_rows.hpp"
#include "controller/qp_problem.hpp"
#include "controller/step_clock.hpp"

namespace nmpc {

struct GoldfarbIdnaniOptions {
  int max_iterations = 400;       // active-set changes (adds, drops, fixings, freeings)
  double feasibility_tol = 1e-9;  // violation that counts as satisfied, relative to 1 + |b_c|
  // The answer's promise: |G x + a - N u|_inf <= kkt_tolerance (1 + |a|_inf),
  // with u >= 0 and every constraint within feasibility_tol.
  double kkt_tolerance = 1e-10;
};

class GoldfarbIdnani {
 public:
  // max_variables >= 1, max_rows >= 0, and options within their ranges (a
  // contract).
  GoldfarbIdnani(int max_variables, int max_rows, GoldfarbIdnaniOptions options = {});

  // `guess` (optional): constraints believed active, e.g. the previous QP's,
  // in the numbering of QpSolution::active. The problem may be smaller than
  // the solver's capacity; `out` must hold at least its (n, m), and only the
  // leading n (m) entries are written. `deadline` (optional): the solve
  // is abandoned (kDeadline, no answer) before the first active-set change
  // at or after it, and its clock is charged each step 0 and each change.
  QpStatus Solve(const QpView& qp, QpSolution* out, const int* guess = nullptr, int guess_count = 0,
                 StepDeadline* deadline = nullptr);

  // The problem of the last Solve (or Resolve) again with other row
  // right-hand sides d, everything else equal (the caller's promise; a
  // second-order correction is such a problem): it goes on from the last
  // answer's active set and factors instead of starting over, to the same
  // optimum. When the last solve did not end optimal, or the size differs,
  // a plain Solve with the guess.
  QpStatus Resolve(const QpView& qp, QpSolution* out, const int* guess = nullptr, int guess_count = 0,
                   StepDeadline* deadline = nullptr);

  const GoldfarbIdnaniOptions& options() const { return options_; }
  void set_max_iterations(int n) { options_.max_iterations = n < 0 ? 0 : n; }

  // Of the last Solve: variables fixed by the guess, how many of them had to
  // be freed on the way (0 when the guess's bounds were right), and how many
  // the warm start moved to their other bound instead.
  int fixed_by_guess() const { return fixed_by_guess_; }
  int freed() const { return freed_; }
  int moved() const { return moved_; }
  // Whether the last answer missed the accuracy promise and was finished
  // from freshly factored constraints.
  bool refactored() const { return refactored_; }
  // Whether the warm start of the last solve ran out of iterations and the
  // cold start was taken instead (each with max_iterations: a solve makes at
  // most 2 max_iterations active-set changes, 3 with a refactoring).
  bool restarted_cold() const { return restarted_cold_; }

 private:
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  // Constraint c: [0, n) lower bound on x_c; [n, 2n) upper bound on x_{c-n};
  // [2n, 2n+m) row c-2n.
  bool IsBound(int c) const { return c < 2 * n_; }
  int BoundVariable(int c) const { return c < n_ ? c : c - n_; }
  int Row(int c) const { return c - 2 * n_; }
  double Slack(const QpView& qp, int c) const;             // s_c(x)
  double NormalOn(const QpView& qp, int c, int v) const;   // (n_c)_v
  bool Admissible(const QpView& qp, int c) const;          // a constraint index, inactive, with a finite bound
  int FixedBound(int b) const;                             // the constraint that fixes fixed_[b]

  // The method's phases.
  QpStatus Start(const QpView& qp, QpSolution* out, const int* guess, int guess_count);  // step 0
  bool WarmStart(const QpView& qp, const int* guess, int count, int* changes);  // false: G_FF not positive definite
  QpStatus DualLoop(const QpView& qp, QpSolution* out);                         // steps 1 and 2
  int MostViolated(const QpView& qp) const;                                     // step 1
  void StepDirections(const QpView& qp, int p);                                 // step 2(a)
  void FixedDualDirection(const QpView& qp, int p);                             // ... its fixed bounds' part
  void Thresholds(const QpView& qp);           // threshold_ from the bounds and row scales
  void ExactRowSlacks(const QpView& qp);       // row_slack_ = d - C x
  void StepRowSlacks(const QpView& qp, double t);  // row_slack_ after x_F += t z
  struct Blocking {
    double t1 = kInf;
    int row = -1;    // active position of the blocking row, or
    int bound = -1;  // place in fixed_ of the blocking bound
  };
  Blocking PartialStep() const;                // step 2(b): t_1
  double FullStep(const QpView& qp, int p) const;  // step 2(b): t_2
  QpStatus Finish(const QpView& qp, QpSolution* out, QpStatus status);
  // An optimal answer that misses the accuracy promise is solved again
  // from its own active set, freshly factored.
  QpStatus Verified(const QpView& qp, QpSolution* out);
  bool Refined(const QpView& qp, QpSolution* out);  // refinement steps until the promise holds; false: it does not
  void RefineOnActiveSet(const QpView& qp);
  QpStatus RestartCold(const QpView& qp, QpSolution* out);  // after a warm start ran out of iterations
  QpStatus ResolveFromLast(const QpView& qp, QpSolution* out);  // Resolve's own path
  void ChargeChanges(int changes);  // a warm start's changes, to the deadline's clock
  bool KeepsPromise(const QpView& qp, const QpSolution& out);

  // Equality-constrained minimum on the current active set, and its multipliers.
  void MinimumOnActiveSet(const QpView& qp);
  void UpdateGradient(const QpView& qp);    // gradient_ = G x + a, from the last round's where it pays
  void FixedMultipliers(const QpView& qp);  // u of the fixed bounds, from stationarity at x
  // sum_b -= sum over active rows c of weights_j (n_c)_v at each fixed
  // variable v = fixed_[b]; and values_b *= s_v, the sign of v's bound.
  void AddActiveRowsAtFixed(const QpView& qp, const Eigen::VectorXd& weights, Eigen::Ref<Eigen::VectorXd> sum) const;
  void SignByBoundSide(Eigen::Ref<Eigen::VectorXd> values) const;
  void FreeMinimum(const QpView& qp);       // x_base_: the minimum with only the fixed bounds active

  // The factors (goldfarb_idnani_factors.cpp).
  bool FactorFreeHessian(const QpView& qp);  // G_FF = L L^T; false: not positive definite
  void FormJ();                              // J = L^{-T}, on first need
  void MultiplyNormalByJ(const QpView& qp, int c);  // jt_n_ = J^T n_c (on the free variables)
  void AddNormal();  // R and J updated for the normal whose J^T n is in jt_n_ (R's column q_)
  void AddRow(int c, double u_c);  // row c becomes active position q_ (jt_n_ = J^T n_c)
  void DropRow(int k);                       // active position k leaves; R, J updated
  void FixVariable(const QpView& qp, int c, double u_c);  // bound c of a free variable becomes active
  bool FreeVariable(const QpView& qp, int b);  // fixed_[b] is freed; false: G_FF not positive definite

  int max_n_;
  int max_m_;
  GoldfarbIdnaniOptions options_;
  int n_ = 0;  // the current problem's size
  int m_ = 0;

  // Factors, in the leading n_F x n_F (q x q) blocks.
  Eigen::MatrixXd L_;  // Cholesky factor of G_FF (lower triangle), until J is formed
  Eigen::MatrixXd L_inverse_;  // L^{-1}, whose transpose J starts as
  Eigen::MatrixXd J_;  // J = L^{-T} Q; row i belongs to free variable free_[i]
  Eigen::MatrixXd R_;  // upper triangular
  bool j_formed_ = false;

  // Iterates and directions.
  Eigen::VectorXd x_;         // the iterate
  Eigen::VectorXd x_base_;    // fixed variables at their bounds, the free ones minimising with no row active
  Eigen::VectorXd jt_n_;      // d = J^T n+
  Eigen::VectorXd z_;         // primal direction, on the free variables
  Eigen::VectorXd r_;         // dual direction of the active rows
  Eigen::VectorXd u_;         // multipliers of the active rows
  Eigen::VectorXd r_fixed_;   // dual direction of the fixed bounds
  Eigen::VectorXd u_fixed_;   // multipliers of the fixed bounds
  Eigen::VectorXd row_scale_;  // 1 / |C_r|
  Eigen::VectorXd row_slack_;  // d - C x (carried along the primal steps)
  Eigen::VectorXd threshold_;  // per constraint: the normalised slack below which it is violated
  Eigen::VectorXd g_times_z_;  // G z, read at the fixed variables
  Eigen::VectorXd gradient_;   // G x + a (and the answer's stationarity residual)
  Eigen::VectorXd x_previous_;  // the x of gradient_ in the warm start's rounds
  bool gradient_of_previous_ = false;  // whether gradient_ = G x_previous_ + a
  Eigen::VectorXd gradient_free_;     // G x + a on the free variables
  Eigen::VectorXd equality_rhs_;      // w of the equality solve on the active set
  Eigen::VectorXd reduced_gradient_;  // a_F + G_FB x_B
  Eigen::VectorXd projected_;         // J^T (a_F + G_FB x_B)
  // Scratch of the factor updates, each for one use.
  Eigen::VectorXd householder_;    // the reflection's vector
  Eigen::VectorXd j_times_v_;      // J_2 v, of the reflection
  Eigen::VectorXd normal_free_;    // n_c on the free variables
  Eigen::VectorXd h_column_;       // G_Fv of a variable being freed
  Eigen::VectorXd jt_h_;           // J^T G_Fv
  Eigen::VectorXd new_row_;        // the row a freed variable adds below [R; 0]
  Eigen::VectorXd free_solution_;  // x_F of the free minimum, or J_1 w of the equality solve

  // The active set: rows in the factors, bounds as fixed variables.
  std::vector<int> active_;      // constraint of each active position (rows only)
  std::vector<char> is_active_;  // per constraint
  std::vector<int> free_;        // free variables, in the factors' order
  std::vector<int> position_;    // per variable: its place in free_, or -1 when fixed
  std::vector<int> fixed_;       // fixed variables
  std::vector<signed char> side_;  // per variable: -1 at its lower bound, +1 at its upper, 0 free
  std::vector<char> moved_before_;  // per variable: already moved to its other bound by the warm start
  PairedRows paired_rows_;  // the row products' kernel when C's rows pair
  int q_ = 0;   // active rows
  int nf_ = 0;  // free variables
  int nb_ = 0;  // fixed variables

  int fixed_by_guess_ = 0;
  int freed_ = 0;
  int moved_ = 0;
  bool refactored_ = false;
  bool restarted_cold_ = false;
  bool resolvable_ = false;  // the last solve ended optimal: Resolve may go on from it
  StepDeadline* deadline_ = nullptr;  // the running Solve's or Resolve's (none outside them)
  std::vector<int> refactor_guess_;  // the active set a refactoring starts from
};

}  // namespace nmpc
