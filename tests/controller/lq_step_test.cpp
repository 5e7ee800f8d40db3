// The Riccati solution of the Gauss-Newton QP without its inequalities
// against the condensed problem solved densely: du = -H^{-1} g from the
// Hessian and gradient that Linearize forms, dp = S du from its position
// sensitivities.

#include "controller/lq_step.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <numbers>
#include <limits>
#include <random>

#include "plant/physical_parameters.hpp"
#include "tests/plant/contract_expect.hpp"

namespace nmpc {
namespace {

TEST(LqStep, IsTheCondensedQpsUnconstrainedMinimiser) {
  const NmpcConfig cfg;
  const EulerModel model(DeriveLumpedConstants(PhysicalParameters{}), cfg.sample_s, cfg.euler_substeps);
  ShootingWorkspace ws(cfg.horizon, cfg.euler_substeps);
  LqStep lq(cfg.horizon);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Eigen::VectorXd du(cfg.horizon), dp(cfg.horizon);
  NmpcConfig robust = cfg;  // the periodic theta, energy and terminal terms
  robust.theta_cost = ThetaCost::kPeriodic;
  robust.q_energy = 20.0;
  robust.terminal_cost = TerminalCost::kLqr;
  for (int trial = 0; trial < 40; ++trial) {
    CostWeights w = CostWeightsOf(trial < 20 ? cfg : robust, model);
    if (trial % 2) w.reference[kP] = 0.3 * U(rng);  // a cart set-point
    State x0;
    // Upright and balancing, then anywhere (swinging, hanging).
    const double spread = trial % 20 < 10 ? 0.1 : std::numbers::pi;
    x0 << 0.3 * U(rng), spread * U(rng), 1.0 * U(rng), 3.0 * U(rng);
    Eigen::VectorXd u(cfg.horizon);
    for (int k = 0; k < cfg.horizon; ++k) u[k] = 0.5 * U(rng);
    Linearize(model, w, x0, u, &ws);
    ASSERT_TRUE(lq.Solve(ws, w, u, &du, &dp)) << trial;
    const Eigen::VectorXd dense = -ws.hessian.llt().solve(ws.gradient);
    const double scale = 1.0 + dense.lpNorm<Eigen::Infinity>();
    EXPECT_LT((du - dense).lpNorm<Eigen::Infinity>(), 1e-8 * scale) << trial;
    const Eigen::VectorXd sdu = ws.position_sensitivity * du;
    EXPECT_LT((dp - sdu).lpNorm<Eigen::Infinity>(), 1e-10 * (1.0 + sdu.lpNorm<Eigen::Infinity>())) << trial;
  }
}

TEST(LqStep, RefusesANonFiniteLinearisation) {
  const NmpcConfig cfg;
  const EulerModel model(DeriveLumpedConstants(PhysicalParameters{}), cfg.sample_s, cfg.euler_substeps);
  ShootingWorkspace ws(cfg.horizon, cfg.euler_substeps);
  const CostWeights w = CostWeightsOf(cfg, model);
  State x0;
  x0 << 0.0, 0.1, 0.0, 0.0;
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(cfg.horizon);
  Linearize(model, w, x0, u, &ws);
  ws.B[7][kOmega] = std::numeric_limits<double>::quiet_NaN();
  LqStep lq(cfg.horizon);
  Eigen::VectorXd du(cfg.horizon), dp(cfg.horizon);
  EXPECT_FALSE(lq.Solve(ws, w, u, &du, &dp));
}

TEST(LqStep, ContractsAtConstruction) {
  EXPECT_CONTRACT_VIOLATION(LqStep(0), "LqStep: horizon = 0, must be >= 1");
  EXPECT_CONTRACT_VIOLATION(ShootingWorkspace(-2, 4), "ShootingWorkspace: horizon = -2, must be >= 1");
  EXPECT_CONTRACT_VIOLATION(ShootingWorkspace(60, 0), "ShootingWorkspace: substeps = 0, must be >= 1");
}

}  // namespace
}  // namespace nmpc
