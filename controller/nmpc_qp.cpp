#include "controller/nmpc_qp.hpp"

#include <limits>

#include "plant/contract.hpp"

namespace nmpc {

NmpcQp::NmpcQp(const NmpcConfig& config)
    : config_(config),
      n_(NMPC_DEMAND_SIZE(config.horizon, 1, "NmpcQp: horizon")),
      qp_(config.horizon + 1, 2 * config.horizon),
      d_linearised_(2 * config.horizon) {
  const int n = n_;
  qp_.H.setZero();
  qp_.H(n, n) = 2.0 * config_.slack_l2;
  // S's zeros above the diagonal, in both halves, stay zero: Update writes
  // the lower triangles only.
  qp_.C.setZero();
  qp_.C.col(n).setConstant(-1.0);
  qp_.g.setZero();
  qp_.lb.setZero();
  qp_.ub.setZero();
  qp_.ub[n] = std::numeric_limits<double>::infinity();
  qp_.d.setZero();
  d_linearised_.setZero();
}

void NmpcQp::Update(const EulerModel& model, const CostWeights& weights, const State& x0, const Eigen::VectorXd& z,
                    bool rolled_out, ShootingWorkspace* ws) {
  const int n = n_;
  auto hessian = qp_.H.topLeftCorner(n, n);
  auto sensitivity = qp_.C.topLeftCorner(n, n);
  if (rolled_out) {
    LinearizeAlong(model, weights, z.head(n), ws, hessian, sensitivity);
  } else {
    Linearize(model, weights, x0, z.head(n), ws, hessian, sensitivity);
  }
  const double s = z[n];
  qp_.g.head(n) = ws->gradient;
  qp_.g[n] = config_.slack_l1 + 2.0 * config_.slack_l2 * s;
  for (int k = 0; k < n; ++k) {
    qp_.lb[k] = -config_.u_max - z[k];
    qp_.ub[k] = config_.u_max - z[k];
  }
  qp_.lb[n] = -s;
  // -S below S, from the diagonal down.
  for (int j = 0; j < n; ++j) qp_.C.col(j).segment(n + j, n - j) = -qp_.C.col(j).segment(j, n - j);
  for (int k = 1; k <= n; ++k) {
    const double p = BoundedPosition(weights, ws->x.col(k));
    qp_.d[k - 1] = config_.p_max - p + s;
    qp_.d[n + k - 1] = config_.p_max + p + s;
  }
  d_linearised_ = qp_.d;
}

void NmpcQp::PositionChange(const Eigen::Ref<const Eigen::VectorXd>& du, Eigen::VectorXd* dp) const {
  dp->noalias() = qp_.C.topLeftCorner(n_, n_) * du;
}

void NmpcQp::ShiftRows(const Eigen::VectorXd& e) {
  qp_.d.head(n_) = d_linearised_.head(n_) - e;
  qp_.d.tail(n_) = d_linearised_.tail(n_) + e;
}

void NmpcQp::RestoreRows() { qp_.d = d_linearised_; }

}  // namespace nmpc
