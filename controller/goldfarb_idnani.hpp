#pragma once
// The dual active-set method of Goldfarb and Idnani (1983) for strictly convex
// QPs, in the numerically stable form that Powell (1985) analysed: the
// factors J = L^{-T} Q and the upper-triangular R of the active normals
// (L L^T = H, L^{-1} N = Q [R; 0]) are only ever updated by orthogonal
// transformations (a Householder reflection to add a constraint, Givens
// rotations to drop one), never re-formed or inverted; the step to a constraint is computed from its
// freshly evaluated slack; linear dependence is decided on |z^T n| against the
// scale of the data.
//
// It starts from the unconstrained minimum, adds the most violated constraint
// (normalised by its row norm), and drops constraints whose multiplier would
// turn negative. Bounds cost O(n) per step (a row of J), not O(n^2).
//
// All storage is sized at construction for at most (n, m); Solve takes any
// problem up to that size (a QpView of blocks) and allocates nothing.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

#include "controller/qp_problem.hpp"

namespace nmpc {

struct GoldfarbIdnaniOptions {
  int max_iterations = 400;        // active-set changes
  double feasibility_tol = 1e-9;   // relative violation that counts as satisfied
};

class GoldfarbIdnani {
 public:
  GoldfarbIdnani(int max_variables, int max_rows, GoldfarbIdnaniOptions options = {});

  // `guess` (optional): constraints believed active, e.g. the previous QP's.
  // They are put into the factors first and the multipliers of the resulting
  // equality-constrained minimum made non-negative by dropping; the dual
  // method then goes on from that dual-feasible point, so the result is the
  // same optimum, reached in fewer active-set changes.
  // The problem may be smaller than the solver's capacity; `out` must hold at
  // least its (n, m), and only the leading n (m) entries are written.
  QpStatus Solve(const QpView& qp, QpSolution* out, const int* guess = nullptr, int guess_count = 0);

  const GoldfarbIdnaniOptions& options() const { return options_; }
  void set_max_iterations(int n) { options_.max_iterations = n; }

 private:
  // Constraint index c: [0, n) lower bound on z_c; [n, 2n) upper bound on
  // z_{c-n}; [2n, 2n+m) general row c-2n. Each is written n_c^T z >= b_c.
  // n_ and m_ are the current problem's size; storage is for the capacity.
  double Slack(const QpView& qp, int c) const;  // n_c^T z - b_c
  void NormalTimesJ(const QpView& qp, int c);   // d_ = J^T n_c
  void FormJ();                 // J = L^{-T}, once per solve, on first need
  void AddToFactors();          // append the constraint whose J^T n is in d_
  void DropFromFactors(int k);  // remove active position k
  bool Admissible(const QpView& qp, int c) const;
  int WarmStart(const QpView& qp, const int* guess, int count);  // returns changes made
  Eigen::Block<Eigen::MatrixXd> J() { return J_.topLeftCorner(n_, n_); }

  int max_n_, max_m_;
  int n_ = 0, m_ = 0;
  GoldfarbIdnaniOptions options_;
  Eigen::MatrixXd L_;       // Cholesky factor of H, in place (leading n x n)
  Eigen::MatrixXd M_;       // scratch for L^{-1}
  Eigen::MatrixXd J_;       // leading n x n used
  bool j_formed_ = false;
  Eigen::MatrixXd R_;       // leading q x q upper triangle used
  Eigen::VectorXd x_, x_unconstrained_, d_, step_, r_, u_, row_norm_, row_slack_, pair_opposite_, pair_equal_, householder_, jv_, tmp_;
  std::vector<int> active_;  // constraint index of each active position
  std::vector<char> is_active_;
  int q_ = 0;
};

}  // namespace nmpc
