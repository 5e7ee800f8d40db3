#include "reference/dense_sensitivities.hpp"

namespace nmpc {

Eigen::MatrixXd DenseSensitivities(const EulerModel& model, const State& x0, const Eigen::VectorXd& u) {
  const int n = static_cast<int>(u.size());
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(4 * n, n);
  State x = x0;
  for (int k = 0; k < n; ++k) {
    State next, b;
    StateMatrix a;
    model.StepWithJacobians(x, u[k], &next, &a, &b);
    // x_{k+1}: d/du_j = A_k dx_k/du_j for j < k, and B_k for j = k.
    for (int j = 0; j < k; ++j) S.block<4, 1>(4 * k, j) = a * S.block<4, 1>(4 * (k - 1), j);
    S.block<4, 1>(4 * k, k) = b;
    x = next;
  }
  return S;
}

}  // namespace nmpc
