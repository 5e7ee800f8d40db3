// The CVODE plant against an independent integrator (classical RK4 with a
// tiny step) under a piecewise-constant input, and against a conservation law:
// without friction and input, E = a2 v^2 / 2 - cos(th) v w + a1 w^2 / 2 + g cos(th)
// (the mechanical energy over m_p l_c) stays constant.

#include "plant/reference_plant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include "tests/plant/contract_expect.hpp"

namespace nmpc {
namespace {

State Rk4(const LumpedConstants& c, State x, double u, double dt, int steps) {
  const double h = dt / steps;
  for (int i = 0; i < steps; ++i) {
    const State k1 = CartPoleRhs(c, x, u);
    const State k2 = CartPoleRhs(c, x + 0.5 * h * k1, u);
    const State k3 = CartPoleRhs(c, x + 0.5 * h * k2, u);
    const State k4 = CartPoleRhs(c, x + h * k3, u);
    x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return x;
}

TEST(ReferencePlant, AgreesWithFineRk4UnderZeroOrderHold) {
  const LumpedConstants c = DeriveLumpedConstants(PhysicalParameters{});
  ReferencePlant plant(c);
  State x0;
  x0 << 0.0, M_PI - 0.1, 0.0, 0.0;
  plant.Reset(x0);
  State ref = x0;
  for (int k = 0; k < 80; ++k) {  // 2 s of a square-ish input
    const double u = 0.4 * std::sin(0.3 * k) * (k % 7 < 4 ? 1.0 : -0.5);
    plant.Advance(0.025, u);
    ref = Rk4(c, ref, u, 0.025, 250);
  }
  EXPECT_NEAR(plant.time(), 2.0, 1e-12);
  EXPECT_LT((plant.state() - ref).lpNorm<Eigen::Infinity>(), 1e-7)
      << plant.state().transpose() << "\n" << ref.transpose();
}

TEST(ReferencePlant, ConservesEnergyWithoutFrictionOrInput) {
  LumpedConstants c = DeriveLumpedConstants(PhysicalParameters{});
  c.k2 = 0.0;
  c.k3 = 0.0;
  auto energy = [&](const State& x) {
    return 0.5 * c.a2 * x[kV] * x[kV] - std::cos(x[kTheta]) * x[kV] * x[kOmega] +
           0.5 * c.a1 * x[kOmega] * x[kOmega] + c.g * std::cos(x[kTheta]);
  };
  ReferencePlant plant(c);
  State x0;
  x0 << 0.0, 0.5, 0.3, 2.0;
  plant.Reset(x0);
  const double e0 = energy(x0);
  double worst = 0.0;
  for (int k = 0; k < 400; ++k) {
    plant.Advance(0.025, 0.0);
    worst = std::max(worst, std::abs(energy(plant.state()) - e0));
  }
  EXPECT_LT(worst, 1e-7 * std::abs(e0)) << "energy drift over 10 s";
}

TEST(ReferencePlant, Contracts) {
  const LumpedConstants lc = DeriveLumpedConstants(PhysicalParameters{});
  ReferencePlantOptions bad;
  bad.relative_tolerance = 0.0;
  EXPECT_CONTRACT_VIOLATION(ReferencePlant(lc, bad), "ReferencePlant: tolerances 0 \\(relative\\)");
  ReferencePlant plant(lc);
  plant.Reset(State::Zero());
  EXPECT_CONTRACT_VIOLATION(plant.Advance(std::nan(""), 0.1), "ReferencePlant::Advance: dt = nan s");
  EXPECT_CONTRACT_VIOLATION(plant.Advance(0.025, INFINITY), "ReferencePlant::Advance: dt = 0.025 s, u = inf");
  State x = State::Zero();
  x[kV] = NAN;
  EXPECT_CONTRACT_VIOLATION(plant.Reset(x), "ReferencePlant::Reset: the state .* is not finite");
  // dt <= 0 is no time at all.
  plant.Advance(0.0, 0.3);
  plant.Advance(-1.0, 0.3);
  EXPECT_EQ(plant.time(), 0.0);
  EXPECT_EQ(plant.state(), State::Zero());
}

}  // namespace
}  // namespace nmpc
