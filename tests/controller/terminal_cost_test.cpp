// The upright LQR's Riccati matrix against its definition: x^T P x is the
// cost of the LQR's closed loop from x, summed along a simulation of the
// linearised sample map, and P satisfies the algebraic Riccati equation.

#include "controller/terminal_cost.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "plant/physical_parameters.hpp"
#include "tests/plant/contract_expect.hpp"

namespace nmpc {
namespace {

struct Fixture {
  EulerModel model{DeriveLumpedConstants(PhysicalParameters{}), 0.025, 10};
  State q = (State() << 1.0, 10.0, 1e-4, 1e-4).finished();
  double r = 0.1;
  StateMatrix a;
  State b;
  Fixture() {
    State next;
    model.StepWithJacobians(State::Zero(), 0.0, &next, &a, &b);
  }
};

TEST(TerminalCost, SolvesTheAlgebraicRiccatiEquation) {
  Fixture f;
  const StateMatrix p = UprightRiccatiMatrix(f.model, f.q, f.r);
  const State pb = p * f.b;
  const StateMatrix rhs = StateMatrix(f.q.asDiagonal()) + f.a.transpose() * p * f.a -
                          (f.a.transpose() * pb) * (pb.transpose() * f.a) / (f.r + f.b.dot(pb));
  EXPECT_LT((p - rhs).lpNorm<Eigen::Infinity>(), 1e-10 * p.lpNorm<Eigen::Infinity>());
  EXPECT_LT((p - p.transpose()).lpNorm<Eigen::Infinity>(), 1e-12 * p.lpNorm<Eigen::Infinity>());
  // P - Q is the terminal weight: positive definite.
  const Eigen::SelfAdjointEigenSolver<StateMatrix> eig(p - StateMatrix(f.q.asDiagonal()));
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  // The upright is open-loop unstable and the LQR stabilises it.
  const Eigen::RowVector4d k = UprightLqrGain(f.model, p, f.r);
  EXPECT_GT(f.a.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  EXPECT_LT((f.a + f.b * k).eigenvalues().cwiseAbs().maxCoeff(), 1.0);
}

TEST(TerminalCost, IsTheClosedLoopCostToGo) {
  Fixture f;
  const StateMatrix p = UprightRiccatiMatrix(f.model, f.q, f.r);
  const Eigen::RowVector4d k = UprightLqrGain(f.model, p, f.r);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 5; ++trial) {
    State x0;
    x0 << 0.2 * U(rng), 0.1 * U(rng), 0.3 * U(rng), 0.5 * U(rng);
    State x = x0;
    double sum = 0.0;
    for (int step = 0; step < 20000; ++step) {  // 500 s: the closed loop has long decayed
      const double u = k.dot(x);
      sum += x.dot(f.q.asDiagonal() * x) + f.r * u * u;
      x = f.a * x + f.b * u;
    }
    const double v = x0.dot(p * x0);
    EXPECT_NEAR(sum, v, 1e-9 * v) << trial;
  }
}

TEST(TerminalCost, Contracts) {
  const LumpedConstants lc = DeriveLumpedConstants(PhysicalParameters{});
  const EulerModel model(lc, 0.025, 4);
  const State q(1.0, 1.0, 0.1, 0.1);
  EXPECT_CONTRACT_VIOLATION(UprightRiccatiMatrix(model, q, 0.0), "UprightRiccatiMatrix: .* r = 0 finite and > 0");
  EXPECT_CONTRACT_VIOLATION(UprightRiccatiMatrix(model, -q, 1.0), "UprightRiccatiMatrix: q = \\(-1");
  EXPECT_CONTRACT_VIOLATION(UprightLqrGain(model, StateMatrix::Identity(), -1.0), "UprightLqrGain: .* r = -1");
}

}  // namespace
}  // namespace nmpc
