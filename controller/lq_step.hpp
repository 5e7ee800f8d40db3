#pragma once
// The Gauss-Newton QP's minimiser when none of its inequalities binds, by
// the Riccati recursion on the linearisation instead of a factorisation of
// the condensed N x N Hessian.
//
// The condensed QP in du (shooting.hpp) is the linear-quadratic problem
//   min  sum_{k=1..N} (e_k + dx_k)^T Q (e_k + dx_k) + sum_{k=0..N-1} r (u_k + du_k)^2,
//   dx_{k+1} = A_k dx_k + B_k du_k,  dx_0 = 0,  e_k = x_k - reference,
// written out, so both have one minimiser: du_k = K_k dx_k + kappa_k along
// the forward recursion, with the gains and feedforward of the Riccati
// recursion (RiccatiRecursion in shooting.hpp, shared with the warm start's
// LqrGains).
// O(N n^3) flops against the Cholesky factorisation's N^3 / 3 (timings in
// docs/controller.md). The SQP uses it when the QP's warm start predicts
// that nothing but the slack's bound is active, and keeps the result only if it
// satisfies every bound and row; otherwise Goldfarb-Idnani solves the QP.
// Sized at construction; Solve allocates nothing.

#include <vector>

#include <Eigen/Core>

#include "controller/shooting.hpp"

namespace nmpc {

class LqStep {
 public:
  explicit LqStep(int horizon);

  // du (N) minimises the QP without its inequalities; dp (N) holds the
  // predicted change of the bounded position y_k (BoundedPosition, p_k
  // without a stopping gain), k = 1..N (entry k-1). u is the current plan
  // (N inputs). False when a curvature s_k is not positive or a value is not
  // finite: the caller then solves the QP in full.
  bool Solve(const ShootingWorkspace& ws, const CostWeights& w, const Eigen::Ref<const Eigen::VectorXd>& u,
             Eigen::VectorXd* du, Eigen::VectorXd* dp);

 private:
  int n_;
  std::vector<Eigen::RowVector4d> gain_;  // K_k
  Eigen::VectorXd feedforward_;           // kappa_k
};

}  // namespace nmpc
