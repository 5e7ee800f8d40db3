// Sensitivities and the condensed Gauss-Newton quantities against central
// finite differences of the rollout, and the structured Hessian against the
// dense product S^T Qbar S that it replaces.

#include "controller/shooting.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "plant/physical_parameters.hpp"
#include "reference/dense_sensitivities.hpp"

namespace nmpc {
namespace {

struct Fixture {
  LumpedConstants c = DeriveLumpedConstants(PhysicalParameters{});
  EulerModel model{c, 0.025, 10};
  CostWeights w;
  int n = 60;
  State x0;
  Eigen::VectorXd u;
  Fixture() {
    w.q << 1.0, 10.0, 1e-4, 1e-4;  // the paper's Q and R, written out
    w.r = 0.1;
    x0 << 0.1, 2.5, -0.3, 1.5;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> U(-0.5, 0.5);
    u.resize(n);
    for (int k = 0; k < n; ++k) u[k] = U(rng);
  }
  Eigen::VectorXd States(const Eigen::VectorXd& uu) const {
    Trajectory x(4, n + 1);
    Rollout(model, w, x0, uu, &x);
    Eigen::VectorXd flat(4 * n);
    for (int k = 1; k <= n; ++k) flat.segment<4>(4 * (k - 1)) = x.col(k);
    return flat;
  }
};

TEST(Shooting, DenseSensitivitiesMatchCentralDifferences) {
  Fixture f;
  const Eigen::MatrixXd S = DenseSensitivities(f.model, f.x0, f.u);
  const double h = 1e-6;
  Eigen::MatrixXd fd(4 * f.n, f.n);
  for (int j = 0; j < f.n; ++j) {
    Eigen::VectorXd up = f.u, um = f.u;
    up[j] += h;
    um[j] -= h;
    fd.col(j) = (f.States(up) - f.States(um)) / (2 * h);
  }
  const double err = (S - fd).lpNorm<Eigen::Infinity>();
  EXPECT_LT(err, 1e-6 * (1.0 + S.lpNorm<Eigen::Infinity>())) << "max |S - FD| = " << err;
  // Causality: x_k does not depend on u_j for j >= k.
  for (int k = 1; k <= f.n; ++k)
    for (int j = k; j < f.n; ++j) EXPECT_EQ((S.block<4, 1>(4 * (k - 1), j).norm()), 0.0);
}

TEST(Shooting, GradientMatchesCentralDifferencesOfTheCost) {
  Fixture f;
  f.w.reference[kP] = 0.3;  // with a cart set-point
  ShootingWorkspace ws(f.n, f.model.substeps());
  Linearize(f.model, f.w, f.x0, f.u, &ws);
  Trajectory x(4, f.n + 1);
  EXPECT_DOUBLE_EQ(ws.cost, Rollout(f.model, f.w, f.x0, f.u, &x));
  const double h = 1e-6;
  for (int j = 0; j < f.n; ++j) {
    Eigen::VectorXd up = f.u, um = f.u;
    up[j] += h;
    um[j] -= h;
    const double fd = (Rollout(f.model, f.w, f.x0, up, &x) - Rollout(f.model, f.w, f.x0, um, &x)) / (2 * h);
    EXPECT_NEAR(ws.gradient[j], fd, 1e-5 * (1.0 + std::abs(fd))) << "j = " << j;
  }
}

TEST(Shooting, StructuredHessianEqualsDenseGaussNewtonProduct) {
  Fixture f;
  ShootingWorkspace ws(f.n, f.model.substeps());
  Linearize(f.model, f.w, f.x0, f.u, &ws);
  const Eigen::MatrixXd S = DenseSensitivities(f.model, f.x0, f.u);
  Eigen::VectorXd qbar(4 * f.n);
  for (int k = 0; k < f.n; ++k) qbar.segment<4>(4 * k) = f.w.q;
  const Eigen::MatrixXd H = 2.0 * (S.transpose() * qbar.asDiagonal() * S +
                                   f.w.r * Eigen::MatrixXd::Identity(f.n, f.n));
  EXPECT_LT((ws.hessian - H).lpNorm<Eigen::Infinity>(), 1e-9 * H.lpNorm<Eigen::Infinity>());
  EXPECT_LT((ws.hessian - ws.hessian.transpose()).lpNorm<Eigen::Infinity>(), 1e-12 * H.lpNorm<Eigen::Infinity>());
  // Position rows are rows 0, 4, 8, ... of S.
  for (int k = 0; k < f.n; ++k)
    EXPECT_LT((ws.position_sensitivity.row(k) - S.row(4 * k)).lpNorm<Eigen::Infinity>(), 1e-12);
  // Gauss-Newton gradient 2 J^T e equals the exact gradient of V: check it too.
  Eigen::VectorXd xs(4 * f.n);
  for (int k = 1; k <= f.n; ++k) xs.segment<4>(4 * (k - 1)) = ws.x.col(k);
  const Eigen::VectorXd g = 2.0 * (S.transpose() * qbar.asDiagonal() * xs + f.w.r * f.u);
  EXPECT_LT((ws.gradient - g).lpNorm<Eigen::Infinity>(), 1e-9 * (1.0 + g.lpNorm<Eigen::Infinity>()));
}

TEST(Shooting, StoppingPointSensitivitiesMatchCentralDifferences) {
  // With a stopping gain c the position rows bound y_k = p_k + c v_k |v_k|:
  // row k-1 of position_sensitivity is d y_k / du, against central
  // differences of y written out from two rollouts.
  Fixture f;
  f.w.stopping_gain = 0.07;  // about the rig's 1 / (2 a_b), a_b = 7.4 m/s^2
  ShootingWorkspace ws(f.n, f.model.substeps());
  Linearize(f.model, f.w, f.x0, f.u, &ws);
  auto y = [&](const Eigen::VectorXd& uu) {
    const Eigen::VectorXd x = f.States(uu);
    Eigen::VectorXd out(f.n);
    for (int k = 0; k < f.n; ++k) {
      const double v = x[4 * k + kV];
      out[k] = x[4 * k + kP] + 0.07 * v * std::abs(v);
    }
    return out;
  };
  const double h = 1e-6;
  Eigen::MatrixXd fd(f.n, f.n);
  for (int j = 0; j < f.n; ++j) {
    Eigen::VectorXd up = f.u, um = f.u;
    up[j] += h;
    um[j] -= h;
    fd.col(j) = (y(up) - y(um)) / (2 * h);
  }
  const Eigen::MatrixXd& S = ws.position_sensitivity;
  const double err = (S - fd).lpNorm<Eigen::Infinity>();
  EXPECT_LT(err, 1e-6 * (1.0 + S.lpNorm<Eigen::Infinity>())) << "max |S - FD| = " << err;
  // The velocity's share is there: the rows differ from p's alone.
  const Eigen::MatrixXd dense = DenseSensitivities(f.model, f.x0, f.u);
  double velocity_share = 0.0;
  for (int k = 0; k < f.n; ++k) velocity_share = std::max(velocity_share, (S.row(k) - dense.row(4 * k)).lpNorm<Eigen::Infinity>());
  EXPECT_GT(velocity_share, 0.01);
  // And the bounded quantity itself, from the same definition.
  for (int k = 1; k <= f.n; ++k) {
    const double v = ws.x(kV, k);
    EXPECT_DOUBLE_EQ(BoundedPosition(f.w, ws.x.col(k)), ws.x(kP, k) + 0.07 * v * std::abs(v)) << k;
  }
  // Without a gain, y is p to the bit.
  f.w.stopping_gain = 0.0;
  for (int k = 1; k <= f.n; ++k) EXPECT_EQ(BoundedPosition(f.w, ws.x.col(k)), ws.x(kP, k)) << k;
}

// The robust formulation's weights: the periodic theta term, the energy
// term and the upright LQR's terminal term, with a cart set-point.
CostWeights RobustWeights(const Fixture& f) {
  NmpcConfig c;
  c.theta_cost = ThetaCost::kPeriodic;
  c.q_energy = 20.0;
  c.terminal_cost = TerminalCost::kLqr;
  CostWeights w = CostWeightsOf(c, f.model);
  w.reference[kP] = 0.3;
  return w;
}

// The state cost of x written out from its definition (nmpc_config.hpp):
// q_p (p - p_ref)^2 + q_theta 2 (1 - cos theta) + q_v v^2 + q_omega omega^2
// + q_e (a1 omega^2 / (2 g) + cos theta - 1)^2, plus the terminal term.
double StateCostWrittenOut(const Fixture& f, const CostWeights& w, const State& x, bool last) {
  const double e = f.c.a1 * x[kOmega] * x[kOmega] / (2.0 * f.c.g) + std::cos(x[kTheta]) - 1.0;
  double v = w.q[kP] * (x[kP] - w.reference[kP]) * (x[kP] - w.reference[kP]) +
             w.q[kTheta] * 2.0 * (1.0 - std::cos(x[kTheta])) + w.q[kV] * x[kV] * x[kV] +
             w.q[kOmega] * x[kOmega] * x[kOmega] + w.energy_weight * e * e;
  if (last) {
    State phi = x - w.reference;
    phi[kTheta] = 2.0 * std::sin(0.5 * std::remainder(x[kTheta], 2.0 * std::numbers::pi));
    v += phi.dot(w.terminal * phi);
  }
  return v;
}

TEST(Shooting, RobustCostIsTheWrittenOutCost) {
  Fixture f;
  const CostWeights w = RobustWeights(f);
  Trajectory x(4, f.n + 1);
  const double cost = Rollout(f.model, w, f.x0, f.u, &x);
  double expected = 0.0;
  for (int k = 1; k <= f.n; ++k) expected += StateCostWrittenOut(f, w, x.col(k), k == f.n) + w.r * f.u[k - 1] * f.u[k - 1];
  EXPECT_NEAR(cost, expected, 1e-12 * expected);
  // 2 pi-periodic in theta: the same rollout a whole turn on costs the same.
  State turned = f.x0;
  turned[kTheta] += 2.0 * std::numbers::pi;
  EXPECT_NEAR(Rollout(f.model, w, turned, f.u, &x), cost, 1e-9 * cost);
}

TEST(Shooting, RobustGradientMatchesCentralDifferencesOfTheCost) {
  Fixture f;
  const CostWeights w = RobustWeights(f);
  ShootingWorkspace ws(f.n, f.model.substeps());
  Linearize(f.model, w, f.x0, f.u, &ws);
  Trajectory x(4, f.n + 1);
  EXPECT_DOUBLE_EQ(ws.cost, Rollout(f.model, w, f.x0, f.u, &x));
  const double h = 1e-6;
  for (int j = 0; j < f.n; ++j) {
    Eigen::VectorXd up = f.u, um = f.u;
    up[j] += h;
    um[j] -= h;
    const double fd = (Rollout(f.model, w, f.x0, up, &x) - Rollout(f.model, w, f.x0, um, &x)) / (2 * h);
    EXPECT_NEAR(ws.gradient[j], fd, 1e-5 * (1.0 + std::abs(fd))) << "j = " << j;
  }
}

TEST(Shooting, RobustHessianIsTheGaussNewtonProductOfTheResiduals) {
  // The stacked residual r(u) = [W^1/2 phi(x_k); sqrt(q_e) e(x_k); T^1/2
  // phi(x_N); sqrt(r) u], its Jacobian by central differences of the
  // rollout; the Gauss-Newton Hessian is 2 J^T J and the gradient 2 J^T r.
  Fixture f;
  const CostWeights w = RobustWeights(f);
  ShootingWorkspace ws(f.n, f.model.substeps());
  Linearize(f.model, w, f.x0, f.u, &ws);
  const Eigen::LLT<Eigen::Matrix4d> t(w.terminal);
  ASSERT_EQ(t.info(), Eigen::Success) << "T = P - Q should be positive definite";
  const Eigen::Matrix4d tu = t.matrixU();  // T = U^T U
  auto residual = [&](const Eigen::VectorXd& uu) {
    Trajectory x(4, f.n + 1);
    Rollout(f.model, w, f.x0, uu, &x);
    Eigen::VectorXd r(5 * f.n + 4 + f.n);
    for (int k = 1; k <= f.n; ++k) {
      const State xk = x.col(k);
      State phi = xk - w.reference;
      phi[kTheta] = 2.0 * std::sin(0.5 * xk[kTheta]);
      r.segment<4>(5 * (k - 1)) = w.q.cwiseSqrt().cwiseProduct(phi);
      r[5 * (k - 1) + 4] = std::sqrt(w.energy_weight) *
                           (f.c.a1 * xk[kOmega] * xk[kOmega] / (2.0 * f.c.g) + std::cos(xk[kTheta]) - 1.0);
      phi[kTheta] = 2.0 * std::sin(0.5 * std::remainder(xk[kTheta], 2.0 * std::numbers::pi));
      if (k == f.n) r.segment<4>(5 * f.n) = tu * phi;
    }
    r.tail(f.n) = std::sqrt(w.r) * uu;
    return r;
  };
  const Eigen::VectorXd r0 = residual(f.u);
  EXPECT_NEAR(r0.squaredNorm(), ws.cost, 1e-10 * ws.cost);
  Eigen::MatrixXd J(r0.size(), f.n);
  const double h = 1e-6;
  for (int j = 0; j < f.n; ++j) {
    Eigen::VectorXd up = f.u, um = f.u;
    up[j] += h;
    um[j] -= h;
    J.col(j) = (residual(up) - residual(um)) / (2 * h);
  }
  const Eigen::MatrixXd H = 2.0 * J.transpose() * J;
  EXPECT_LT((ws.hessian - H).lpNorm<Eigen::Infinity>(), 1e-6 * H.lpNorm<Eigen::Infinity>());
  const Eigen::VectorXd g = 2.0 * J.transpose() * r0;
  EXPECT_LT((ws.gradient - g).lpNorm<Eigen::Infinity>(), 1e-6 * (1.0 + g.lpNorm<Eigen::Infinity>()));
}

TEST(Shooting, LinearizingAlongARecordedRolloutEqualsAFreshLinearization) {
  // The SQP linearises the accepted trial point along the rollout its line
  // search already made; that must be the linearisation of the same point.
  Fixture f;
  ShootingWorkspace fresh(f.n, f.model.substeps()), along(f.n, f.model.substeps());
  Linearize(f.model, f.w, f.x0, f.u, &fresh);
  const double cost = Rollout(f.model, f.w, f.x0, f.u, &along.x, &along.substeps);
  LinearizeAlong(f.model, f.w, f.u, &along);
  EXPECT_EQ(along.cost, cost);
  EXPECT_EQ(along.x, fresh.x);
  EXPECT_EQ(along.substeps, fresh.substeps);
  const double hs = fresh.hessian.lpNorm<Eigen::Infinity>();
  EXPECT_LT((along.hessian - fresh.hessian).lpNorm<Eigen::Infinity>(), 1e-13 * hs);
  EXPECT_LT((along.gradient - fresh.gradient).lpNorm<Eigen::Infinity>(),
            1e-13 * (1.0 + fresh.gradient.lpNorm<Eigen::Infinity>()));
  EXPECT_LT((along.position_sensitivity - fresh.position_sensitivity).lpNorm<Eigen::Infinity>(), 1e-13);
}

TEST(Shooting, LqrGainsMatchTheBatchLeastSquaresSolution) {
  // Independent truth: the linear-quadratic problem from stage k0 written as
  // one least-squares problem in all its inputs (dx_j = Phi_j dx_k0 + sum_i
  // G_ji u_i, stacked with sqrt(r) u) and solved by QR for each unit dx_k0;
  // the first input's answer is K_k0's column.
  Fixture f;
  ShootingWorkspace ws(f.n, f.model.substeps());
  Linearize(f.model, f.w, f.x0, f.u, &ws);
  std::vector<Eigen::RowVector4d> gains(static_cast<size_t>(f.n));
  LqrGains(ws, f.w, &gains);
  for (int k0 : {0, 20, 45, f.n - 1}) {
    const int nu = f.n - k0;
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(4 * nu + nu, nu);
    Eigen::MatrixXd Phi = Eigen::MatrixXd::Zero(4 * nu + nu, 4);
    const State sq = f.w.q.cwiseSqrt();
    StateMatrix phi = StateMatrix::Identity();
    std::vector<Eigen::Matrix<double, 4, Eigen::Dynamic>> g(static_cast<size_t>(nu));
    Eigen::Matrix<double, 4, Eigen::Dynamic> cols = Eigen::Matrix<double, 4, Eigen::Dynamic>::Zero(4, nu);
    for (int j = k0; j < f.n; ++j) {  // dx_{j+1} = A_j dx_j + B_j u_j
      const int row = 4 * (j - k0);
      phi = ws.A[static_cast<size_t>(j)] * phi;
      cols = ws.A[static_cast<size_t>(j)] * cols;
      cols.col(j - k0) = ws.B[static_cast<size_t>(j)];
      Phi.middleRows(row, 4) = sq.asDiagonal() * phi;
      G.middleRows(row, 4) = sq.asDiagonal() * cols;
    }
    G.bottomRows(nu) = std::sqrt(f.w.r) * Eigen::MatrixXd::Identity(nu, nu);
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(G);
    Eigen::RowVector4d K;
    for (int c = 0; c < 4; ++c) K[c] = qr.solve(-Phi.col(c))[0];
    const Eigen::RowVector4d& Kr = gains[static_cast<size_t>(k0)];
    EXPECT_LT((Kr - K).lpNorm<Eigen::Infinity>(), 1e-10 * K.lpNorm<Eigen::Infinity>())
        << "k0 " << k0 << "\nRiccati " << Kr << "\nbatch   " << K;
  }
}

TEST(Shooting, RolloutCarriesTheAngleAsThePlainSubstepsWouldEvaluateIt) {
  // A rollout carries sin and cos of theta by angle addition through all
  // N M = 600 substeps. Against Euler substeps that call sin and cos every
  // time, written out here, and the records against the library at their
  // own angles; a swing through a whole turn and more.
  Fixture f;
  f.x0 << 0.0, 3.0, 0.0, 16.0;
  ShootingWorkspace ws(f.n, f.model.substeps());
  Rollout(f.model, f.w, f.x0, f.u, &ws.x, &ws.substeps);
  State y = f.x0;
  const double delta = 0.025 / 10;
  double worst_state = 0.0, worst_angle = 0.0;
  for (int k = 0; k < f.n; ++k) {
    for (int i = 0; i < 10; ++i) {
      const auto record = ws.substeps.col(10 * k + i);
      worst_angle = std::max({worst_angle, std::abs(record[4] - std::sin(record[kTheta])),
                              std::abs(record[5] - std::cos(record[kTheta]))});
      y += delta * CartPoleRhs(f.c, y, f.u[k]);
    }
    worst_state = std::max(worst_state, (ws.x.col(k + 1) - y).lpNorm<Eigen::Infinity>() / (1.0 + y.lpNorm<Eigen::Infinity>()));
  }
  EXPECT_GT(std::abs(ws.x(kTheta, f.n) - f.x0[kTheta]), 2.0 * std::numbers::pi) << "the swing should pass a whole turn";
  EXPECT_LT(worst_angle, 1e-13);
  EXPECT_LT(worst_state, 1e-11);
}

}  // namespace
}  // namespace nmpc
