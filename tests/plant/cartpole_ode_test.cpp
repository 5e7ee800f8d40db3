// Eq. (17) against the textbook cart-pole: the Lagrangian equations
//   (M + m) p'' - m l cos(th) th'' + m l sin(th) th'^2 = F - f_c v
//   -m l cos(th) p'' + J_p th'' - m g l sin(th) = -f_p w
// solved as a 2x2 linear system at random states; and the Jacobians of (17)
// against central differences; the partials in array lanes against the
// scalar ones.

#include "plant/cartpole_ode.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

namespace nmpc {
namespace {

TEST(CartPoleOde, MatchesTheLagrangianMassMatrixSolve) {
  PhysicalParameters p;
  const LumpedConstants c = DeriveLumpedConstants(p);
  const RigidDriveModel m = DeriveRigidDriveModel(p);
  const double M = m.equivalent_cart_mass_kg, mp = m.pendulum_mass_kg, l = m.com_distance_m;
  const double Jp = m.pivot_inertia_kgm2, g = p.gravity_m_per_s2;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    State x;
    x << U(rng), 3.5 * U(rng), 2.0 * U(rng), 8.0 * U(rng);
    const double u = 0.5 * U(rng);
    const double th = x[kTheta], v = x[kV], w = x[kOmega];
    const double F = m.force_per_pwm_N * u - m.back_emf_damping_Ns_per_m * v;
    Eigen::Matrix2d A;
    A << M + mp, -mp * l * std::cos(th), -mp * l * std::cos(th), Jp;
    Eigen::Vector2d rhs(F - p.cart.viscous_friction_Ns_per_m * v - mp * l * std::sin(th) * w * w,
                        mp * g * l * std::sin(th) - p.pendulum.viscous_friction_Nms_per_rad * w);
    const Eigen::Vector2d acc = A.fullPivLu().solve(rhs);
    const State xdot = CartPoleRhs(c, x, u);
    EXPECT_DOUBLE_EQ(xdot[kP], v);
    EXPECT_DOUBLE_EQ(xdot[kTheta], w);
    EXPECT_NEAR(xdot[kV], acc[0], 1e-10 * (1.0 + std::abs(acc[0])));
    EXPECT_NEAR(xdot[kOmega], acc[1], 1e-10 * (1.0 + std::abs(acc[1])));
  }
}

TEST(CartPoleOde, JacobiansMatchCentralDifferences) {
  const LumpedConstants c = DeriveLumpedConstants(PhysicalParameters{});
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    State x;
    x << U(rng), 3.5 * U(rng), 2.0 * U(rng), 8.0 * U(rng);
    const double u = 0.5 * U(rng);
    State xdot, gu;
    StateMatrix gx;
    CartPoleRhsJacobians(c, x, u, &xdot, &gx, &gu);
    EXPECT_LT((xdot - CartPoleRhs(c, x, u)).norm(), 1e-14 * (1.0 + xdot.norm()));
    const double h = 1e-6;
    for (int j = 0; j < 4; ++j) {
      State xp = x, xm = x;
      xp[j] += h;
      xm[j] -= h;
      const State fd = (CartPoleRhs(c, xp, u) - CartPoleRhs(c, xm, u)) / (2 * h);
      EXPECT_LT((gx.col(j) - fd).lpNorm<Eigen::Infinity>(), 1e-6 * (1.0 + fd.norm())) << j;
    }
    const State fdu = (CartPoleRhs(c, x, u + 1e-6) - CartPoleRhs(c, x, u - 1e-6)) / 2e-6;
    EXPECT_LT((gu - fdu).lpNorm<Eigen::Infinity>(), 1e-6 * (1.0 + fdu.norm()));
  }
}

TEST(CartPoleOde, UprightIsAnUnstableEquilibriumAndHangingAStableOne) {
  const LumpedConstants c = DeriveLumpedConstants(PhysicalParameters{});
  State up = State::Zero(), down = State::Zero();
  down[kTheta] = M_PI;
  EXPECT_LT(CartPoleRhs(c, up, 0.0).norm(), 1e-15);
  EXPECT_LT(CartPoleRhs(c, down, 0.0).norm(), 1e-14);
  State xdot, gu;
  StateMatrix gx;
  CartPoleRhsJacobians(c, up, 0.0, &xdot, &gx, &gu);
  EXPECT_GT(gx(kOmega, kTheta), 0.0);  // gravity pushes a tilted pendulum further
  CartPoleRhsJacobians(c, down, 0.0, &xdot, &gx, &gu);
  EXPECT_LT(gx(kOmega, kTheta), 0.0);
}

TEST(CartPoleOde, PartialsInArrayLanesAreTheScalarOnesToTheBit) {
  // Four states in the lanes of an Eigen array against each alone (the
  // Jacobians of the linearisation rely on it); the scalar partials are
  // CartPoleRhsJacobians' entries.
  const LumpedConstants c = DeriveLumpedConstants(PhysicalParameters{});
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Array4d v, w, s, co, u;
    for (int l = 0; l < 4; ++l) {
      const double theta = 3.5 * U(rng);
      v[l] = 2.0 * U(rng);
      w[l] = 8.0 * U(rng);
      s[l] = std::sin(theta);
      co[l] = std::cos(theta);
      u[l] = 0.5 * U(rng);
    }
    const RhsPartials<Eigen::Array4d> lanes = CartPoleRhsPartials(c, v, w, s, co, u);
    for (int l = 0; l < 4; ++l) {
      const RhsPartials<double> one = CartPoleRhsPartials(c, v[l], w[l], s[l], co[l], u[l]);
      EXPECT_EQ(lanes.v_theta[l], one.v_theta);
      EXPECT_EQ(lanes.v_v[l], one.v_v);
      EXPECT_EQ(lanes.v_omega[l], one.v_omega);
      EXPECT_EQ(lanes.v_u[l], one.v_u);
      EXPECT_EQ(lanes.omega_theta[l], one.omega_theta);
      EXPECT_EQ(lanes.omega_v[l], one.omega_v);
      EXPECT_EQ(lanes.omega_omega[l], one.omega_omega);
      EXPECT_EQ(lanes.omega_u[l], one.omega_u);
      State x, xdot, gu;
      StateMatrix gx;
      x << 0.0, std::atan2(s[l], co[l]), v[l], w[l];
      CartPoleRhsJacobians(c, x, s[l], co[l], u[l], &xdot, &gx, &gu);
      EXPECT_EQ(gx(kV, kTheta), one.v_theta);
      EXPECT_EQ(gx(kOmega, kOmega), one.omega_omega);
      EXPECT_EQ(gu[kOmega], one.omega_u);
    }
  }
}

}  // namespace
}  // namespace nmpc
