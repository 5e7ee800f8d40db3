#include "controller/lq_step.hpp"

#include <cmath>

namespace nmpc {

LqStep::LqStep(int horizon)
    : n_(horizon), gain_(static_cast<size_t>(horizon)), feedforward_(horizon) {}

bool LqStep::Solve(const ShootingWorkspace& ws, const CostWeights& w, const Eigen::Ref<const Eigen::VectorXd>& u,
                   Eigen::VectorXd* du, Eigen::VectorXd* dp) {
  const auto Q = w.q.asDiagonal();
  StateMatrix P = Q;
  State p = Q * (ws.x.col(n_) - w.reference);
  for (int k = n_ - 1; k >= 0; --k) {
    const StateMatrix& A = ws.A[static_cast<size_t>(k)];
    const State& B = ws.B[static_cast<size_t>(k)];
    const State pb = P * B;
    const double s = w.r + B.dot(pb);
    if (!(s > 0.0) || !std::isfinite(s)) return false;
    const Eigen::RowVector4d bpa = pb.transpose() * A;
    const double kappa = -(w.r * u[k] + B.dot(p)) / s;
    gain_[static_cast<size_t>(k)] = -bpa / s;
    feedforward_[k] = kappa;
    if (k == 0) break;  // x_0 is given: P_0, p_0 are not needed
    const State next_p = Q * (ws.x.col(k) - w.reference) + A.transpose() * (p + pb * kappa);
    StateMatrix next_P = A.transpose() * P * A - bpa.transpose() * bpa / s;
    next_P.diagonal() += w.q;
    P = 0.5 * (next_P + next_P.transpose());  // symmetric against rounding
    p = next_p;
  }
  State dx = State::Zero();
  for (int k = 0; k < n_; ++k) {
    const double step = gain_[static_cast<size_t>(k)].dot(dx) + feedforward_[k];
    (*du)[k] = step;
    dx = ws.A[static_cast<size_t>(k)] * dx + ws.B[static_cast<size_t>(k)] * step;
    (*dp)[k] = dx[kP];
  }
  return std::isfinite(dx.squaredNorm()) && std::isfinite(du->head(n_).squaredNorm());
}

}  // namespace nmpc
