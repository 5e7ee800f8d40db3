#include "controller/lq_step.hpp"

#include <cmath>

#include "plant/contract.hpp"

namespace nmpc {

LqStep::LqStep(int horizon)
    : n_(NMPC_DEMAND_SIZE(horizon, 1, "LqStep: horizon")), gain_(static_cast<size_t>(horizon)), feedforward_(horizon) {}

bool LqStep::Solve(const ShootingWorkspace& ws, const CostWeights& w, const Eigen::Ref<const Eigen::VectorXd>& u,
                   Eigen::VectorXd* du, Eigen::VectorXd* dp) {
  if (!RiccatiRecursion(ws, w, u.data(), &gain_, feedforward_.data())) return false;
  State dx = State::Zero();
  for (int k = 0; k < n_; ++k) {
    const double step = gain_[static_cast<size_t>(k)].dot(dx) + feedforward_[k];
    (*du)[k] = step;
    dx = ws.A[static_cast<size_t>(k)] * dx + ws.B[static_cast<size_t>(k)] * step;
    (*dp)[k] = w.stopping_gain == 0.0 ? dx[kP] : dx[kP] + BoundedPositionSlope(w, ws.x.col(k + 1)) * dx[kV];
  }
  return std::isfinite(dx.squaredNorm()) && std::isfinite(du->head(n_).squaredNorm());
}

}  // namespace nmpc
