#pragma once
// The QP of one SQP iteration of the NMPC, posed in the step dz = (du, ds)
// from the plan z = (u_0..u_{N-1}, s):
//   minimise  1/2 dz^T H dz + g^T dz
//   s.t.      -u_max - u_k <= du_k <= u_max - u_k,   ds >= -s,
//             +-(y_k + S_k du) - (s + ds) <= p_max     (k = 1..N),
// with the Gauss-Newton Hessian and gradient of V (shooting.hpp), y_k the
// bounded position of x_k (p_k, or its stopping point: BoundedPosition) and
// S_k = d y_k / du, so that
//   H = [H_V 0; 0 2 l2],  g = [grad V; l1 + 2 l2 s],  C = [S -1; -S -1],
//   rows k-1 (+p_k) and N+k-1 (-p_k).
// S is lower triangular (x_k does not depend on u_j, j >= k).
//
// The class owns this layout: the entries that never change are written at
// construction, and Update writes the rest, linearising straight into H and
// C. What the solver sees is a plain QpProblem.

#include <Eigen/Core>

#include "controller/euler_model.hpp"
#include "controller/nmpc_config.hpp"
#include "controller/qp_problem.hpp"
#include "controller/shooting.hpp"

namespace nmpc {

class NmpcQp {
 public:
  explicit NmpcQp(const NmpcConfig& config);

  // The QP at the plan z from x0. `rolled_out`: ws already holds z's
  // rollout (its x and substeps), which is then linearised along instead of
  // rolled out again. ws keeps the rollout, cost, gradient and Jacobians.
  // Allocates nothing.
  void Update(const EulerModel& model, const CostWeights& weights, const State& x0, const Eigen::VectorXd& z,
              bool rolled_out, ShootingWorkspace* ws);

  // S du, the linearised change of y_1..y_N (into dp, N entries).
  void PositionChange(const Eigen::Ref<const Eigen::VectorXd>& du, Eigen::VectorXd* dp) const;

  // The position rows moved by e (N entries): +y_k's bound down by e_k and
  // -y_k's up by e_k, as a second-order correction asks; RestoreRows puts
  // back the bounds of the last Update.
  void ShiftRows(const Eigen::VectorXd& e);
  void RestoreRows();

  const QpProblem& problem() const { return qp_; }
  int horizon() const { return n_; }

 private:
  NmpcConfig config_;
  int n_;
  QpProblem qp_;
  Eigen::VectorXd d_linearised_;  // the rows' bounds of the last Update
};

}  // namespace nmpc
