#include "tests/controller/nmpc_qp_support.hpp"

#include "controller/nmpc_qp.hpp"
#include "controller/shooting.hpp"

namespace nmpc {

QpProblem NmpcQpAt(const EulerModel& model, const NmpcConfig& config, const State& x0, const Eigen::VectorXd& u) {
  ShootingWorkspace ws(config.horizon, config.euler_substeps);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(config.horizon + 1);
  z.head(config.horizon) = u;
  NmpcQp qp(config);
  qp.Update(model, CostWeightsOf(config, model), x0, z, false, &ws);
  return qp.problem();
}

std::vector<int> ShiftedActiveSet(const std::vector<int>& active, int horizon, int samples) {
  // Numbering (n = N + 1 variables): lower bounds [0, n), upper [n, 2n),
  // rows +p_k at 2n + k - 1 and -p_k at 2n + N + k - 1.
  const int n = horizon + 1;
  std::vector<int> shifted;
  for (const int c : active) {
    if (c < 2 * n) {
      const int v = c % n;
      if (v == horizon) shifted.push_back(c);
      else if (v - samples >= 0) shifted.push_back(c - samples);
    } else {
      const int r = c - 2 * n, half = r / horizon, k = r % horizon;
      if (k - samples >= 0) shifted.push_back(2 * n + half * horizon + k - samples);
    }
  }
  return shifted;
}

}  // namespace nmpc
