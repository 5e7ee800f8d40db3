// The NMPC's QP against its definition (nmpc_qp.hpp), assembled
// independently from the linearisation's own outputs, and its rows against
// finite differences of the rollout: the linear model the QP holds must be
// the first-order change of the constraints it stands for. Both position
// bounds: the paper's |p_k| and the stopping point's |p_k + v_k |v_k| / (2 a_b)|.

#include "controller/nmpc_qp.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "plant/lumped_constants.hpp"
#include "plant/physical_parameters.hpp"

namespace nmpc {
namespace {

NmpcConfig WithBound(PositionBound bound) {
  NmpcConfig c;
  c.position_bound = bound;
  return c;
}

struct Rig {
  explicit Rig(PositionBound bound) : cfg(WithBound(bound)) {}
  NmpcConfig cfg;
  EulerModel model{DeriveLumpedConstants(PhysicalParameters{}), cfg.sample_s, cfg.euler_substeps};
  CostWeights w = CostWeightsOf(cfg, model);
  int n = cfg.horizon;
};

// What the rows bound, from its definition (nmpc_config.hpp) and the rig's
// physical parameters: a_b = braking_fraction u_max F / M, with F the
// drive's force at full PWM and M the cart's (rotor included) and
// pendulum's mass.
double BoundedY(const NmpcConfig& c, const State& x) {
  if (c.position_bound == PositionBound::kPosition) return x[kP];
  const RigidDriveModel m = DeriveRigidDriveModel(PhysicalParameters{});
  const double a_b = c.braking_fraction * c.u_max * m.force_per_pwm_N / (m.equivalent_cart_mass_kg + m.pendulum_mass_kg);
  return x[kP] + x[kV] * std::abs(x[kV]) / (2.0 * a_b);
}

constexpr PositionBound kBounds[] = {PositionBound::kPosition, PositionBound::kStoppingPoint};

class EachBound : public ::testing::TestWithParam<PositionBound> {};
INSTANTIATE_TEST_SUITE_P(NmpcQp, EachBound, ::testing::ValuesIn(kBounds), [](const auto& param_info) {
  return param_info.param == PositionBound::kPosition ? "position" : "stopping_point";
});

// A plan with inputs of both signs and a slack, so that every term is non-zero.
Eigen::VectorXd Plan(int n, double scale) {
  Eigen::VectorXd z = Eigen::VectorXd::LinSpaced(n + 1, -0.4, 0.45) * scale;
  z[n] = 0.01 + 0.02 * scale * scale;
  return z;
}

const State kStates[] = {State(0.6, 0.05, 0.5, 0.0), State(-0.2, 2.2, -1.0, 4.0), State(0.05, 0.02, 0.0, 0.1)};

TEST_P(EachBound, EqualsTheQpAssembledFromTheLinearisation) {
  const Rig s(GetParam());
  const int n = s.n;
  NmpcQp nmpc_qp(s.cfg);
  ShootingWorkspace ws(n, s.cfg.euler_substeps);
  for (const State& x0 : kStates) {
    // Several plans into the same object: nothing of an earlier one may stay.
    for (double scale : {1.0, -0.7, 0.3}) {
      const Eigen::VectorXd z = Plan(n, scale);
      ShootingWorkspace reference(n, s.cfg.euler_substeps);
      Linearize(s.model, s.w, x0, z.head(n), &reference);
      Eigen::MatrixXd S = reference.position_sensitivity;
      S.triangularView<Eigen::StrictlyUpper>().setZero();
      QpProblem expected(n + 1, 2 * n);
      expected.H.setZero();
      expected.H.topLeftCorner(n, n) = reference.hessian;
      expected.H(n, n) = 2.0 * s.cfg.slack_l2;
      expected.g.head(n) = reference.gradient;
      expected.g[n] = s.cfg.slack_l1 + 2.0 * s.cfg.slack_l2 * z[n];
      expected.lb.head(n) = Eigen::VectorXd::Constant(n, -s.cfg.u_max) - z.head(n);
      expected.ub.head(n) = Eigen::VectorXd::Constant(n, s.cfg.u_max) - z.head(n);
      expected.lb[n] = -z[n];
      expected.ub[n] = std::numeric_limits<double>::infinity();
      expected.C.topLeftCorner(n, n) = S;
      expected.C.bottomLeftCorner(n, n) = -S;
      expected.C.col(n).setConstant(-1.0);
      for (int k = 1; k <= n; ++k) {
        const double y = BoundedY(s.cfg, reference.x.col(k));
        expected.d[k - 1] = s.cfg.p_max - y + z[n];
        expected.d[n + k - 1] = s.cfg.p_max + y + z[n];
      }
      // Linearised fresh, and along a rollout already in the workspace.
      for (bool rolled_out : {false, true}) {
        if (rolled_out) Rollout(s.model, s.w, x0, z.head(n), &ws.x, &ws.substeps);
        nmpc_qp.Update(s.model, s.w, x0, z, rolled_out, &ws);
        const QpProblem& qp = nmpc_qp.problem();
        EXPECT_TRUE(qp.H == expected.H) << scale << rolled_out;
        EXPECT_TRUE(qp.g == expected.g) << scale << rolled_out;
        EXPECT_TRUE(qp.lb == expected.lb) << scale << rolled_out;
        EXPECT_TRUE(qp.ub == expected.ub) << scale << rolled_out;
        EXPECT_TRUE(qp.C == expected.C) << scale << rolled_out;
        // The paper's rows to the bit; the stopping point's written out
        // another way (a_b from the physical parameters), to rounding.
        if (GetParam() == PositionBound::kPosition) {
          EXPECT_TRUE(qp.d == expected.d) << scale << rolled_out;
        } else {
          EXPECT_LT((qp.d - expected.d).lpNorm<Eigen::Infinity>(), 1e-14) << scale << rolled_out;
        }
      }
    }
  }
}

TEST_P(EachBound, RowsAreTheFirstOrderChangeOfThePositionConstraints) {
  // Row r of the QP at dz reads d_r - C_r dz >= 0; at dz = (eps du, 0) that
  // is p_max + s -+ y_k(u + eps du) to O(eps^2): central differences of two
  // rollouts give the truth.
  const Rig s(GetParam());
  const int n = s.n;
  NmpcQp nmpc_qp(s.cfg);
  ShootingWorkspace ws(n, s.cfg.euler_substeps);
  const Eigen::VectorXd z = Plan(n, 0.5);
  const Eigen::VectorXd du = Eigen::VectorXd::LinSpaced(n, 1.0, -1.0);
  const double eps = 1e-5;
  for (const State& x0 : kStates) {
    nmpc_qp.Update(s.model, s.w, x0, z, false, &ws);
    const QpProblem& qp = nmpc_qp.problem();
    Trajectory plus(4, n + 1), minus(4, n + 1);
    Rollout(s.model, s.w, x0, z.head(n) + eps * du, &plus);
    Rollout(s.model, s.w, x0, z.head(n) - eps * du, &minus);
    Eigen::VectorXd dz = Eigen::VectorXd::Zero(n + 1);
    dz.head(n) = du;
    const Eigen::VectorXd row_change = -(qp.C * dz);  // d/d eps of d - C (eps dz)
    for (int k = 1; k <= n; ++k) {
      const double dp = (BoundedY(s.cfg, plus.col(k)) - BoundedY(s.cfg, minus.col(k))) / (2.0 * eps);
      const double tol = 1e-6 * (1.0 + std::abs(dp));
      EXPECT_NEAR(row_change[k - 1], -dp, tol) << k;
      EXPECT_NEAR(row_change[n + k - 1], dp, tol) << k;
    }
    Eigen::VectorXd dp(n);
    nmpc_qp.PositionChange(du, &dp);
    EXPECT_TRUE(dp.isApprox(qp.C.topLeftCorner(n, n) * du, 1e-14));
  }
}

TEST(NmpcQp, ShiftedRowsAreRestored) {
  const Rig s(PositionBound::kStoppingPoint);
  const int n = s.n;
  NmpcQp nmpc_qp(s.cfg);
  ShootingWorkspace ws(n, s.cfg.euler_substeps);
  nmpc_qp.Update(s.model, s.w, kStates[1], Plan(n, 1.0), false, &ws);
  const Eigen::VectorXd d = nmpc_qp.problem().d;
  const Eigen::VectorXd e = Eigen::VectorXd::LinSpaced(n, 0.01, -0.02);
  nmpc_qp.ShiftRows(e);
  EXPECT_TRUE(nmpc_qp.problem().d.head(n) == d.head(n) - e);
  EXPECT_TRUE(nmpc_qp.problem().d.tail(n) == d.tail(n) + e);
  nmpc_qp.ShiftRows(2.0 * e);  // from the linearised bounds, not the shifted ones
  EXPECT_TRUE(nmpc_qp.problem().d.head(n) == d.head(n) - 2.0 * e);
  nmpc_qp.RestoreRows();
  EXPECT_TRUE(nmpc_qp.problem().d == d);
}

}  // namespace
}  // namespace nmpc
