// The Euler-substep map and its Jacobians against central finite differences,
// and the map itself against M explicit Euler steps written out.

#include "controller/euler_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "plant/physical_parameters.hpp"
#include "tests/plant/contract_expect.hpp"

namespace nmpc {
namespace {

TEST(EulerModel, JacobiansMatchCentralDifferences) {
  const LumpedConstants c = DeriveLumpedConstants(PhysicalParameters{});
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int substeps : {1, 3, 10}) {
    const EulerModel model(c, 0.025, substeps);
    for (int trial = 0; trial < 20; ++trial) {
      State x;
      x << 0.5 * U(rng), 3.2 * U(rng), 2.0 * U(rng), 8.0 * U(rng);
      const double u = 0.5 * U(rng);
      State next, B;
      StateMatrix A;
      model.StepWithJacobians(x, u, &next, &A, &B);
      EXPECT_EQ(next, model.Step(x, u));
      const double h = 1e-6;
      for (int j = 0; j < 4; ++j) {
        State xp = x, xm = x;
        xp[j] += h;
        xm[j] -= h;
        const State fd = (model.Step(xp, u) - model.Step(xm, u)) / (2 * h);
        EXPECT_LT((A.col(j) - fd).lpNorm<Eigen::Infinity>(), 1e-7 * (1.0 + fd.norm()))
            << "M=" << substeps << " column " << j;
      }
      const State fdu = (model.Step(x, u + h) - model.Step(x, u - h)) / (2 * h);
      EXPECT_LT((B - fdu).lpNorm<Eigen::Infinity>(), 1e-7 * (1.0 + fdu.norm()));
    }
  }
}

TEST(EulerModel, IsMExplicitEulerSubsteps) {
  // The model advances sin and cos by angle addition (a series for the
  // increment up to |omega delta| = 0.1, the library beyond); the plain
  // substeps call sin and cos every time. Angular rates on both sides of
  // the switch (40 rad/s at delta = 2.5 ms).
  const LumpedConstants c = DeriveLumpedConstants(PhysicalParameters{});
  const EulerModel model(c, 0.025, 10);
  for (double omega : {-1.0, 12.0, -35.0, 39.9, 45.0, -70.0}) {
    State x;
    x << 0.1, 3.0, 0.2, omega;
    State y = x;
    for (int i = 0; i < 10; ++i) y = y + 0.0025 * CartPoleRhs(c, y, 0.3);
    EXPECT_LT((model.Step(x, 0.3) - y).lpNorm<Eigen::Infinity>(), 1e-15 * (1.0 + y.lpNorm<Eigen::Infinity>()))
        << "omega " << omega;
  }
}

TEST(EulerModel, RecordsTheSineAndCosineOfEachSubstepsAngle) {
  const LumpedConstants c = DeriveLumpedConstants(PhysicalParameters{});
  const EulerModel model(c, 0.025, 10);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Eigen::Matrix<double, EulerModel::kRecord, Eigen::Dynamic> record(EulerModel::kRecord, 10);
  for (int trial = 0; trial < 200; ++trial) {
    State x;
    x << 0.5 * U(rng), 20.0 * U(rng), 3.0 * U(rng), 50.0 * U(rng);
    model.Step(x, 0.5 * U(rng), record.data());
    for (int i = 0; i < 10; ++i) {
      const double theta = record(kTheta, i);
      EXPECT_NEAR(record(4, i), std::sin(theta), 4e-15) << "trial " << trial << " substep " << i;
      EXPECT_NEAR(record(5, i), std::cos(theta), 4e-15) << "trial " << trial << " substep " << i;
    }
  }
}

TEST(EulerModel, JacobiansAlongRecordedSubstepsMatchTheChainedOnes) {
  // Two ways to one answer: Jacobians chained while stepping, and Jacobians
  // from the substep states a recording Step left behind. Both are checked
  // against finite differences above; here they must agree to rounding, and
  // the recording Step must be the plain Step.
  const LumpedConstants c = DeriveLumpedConstants(PhysicalParameters{});
  for (int substeps : {1, 4, 10}) {
    const EulerModel model(c, 0.025, substeps);
    State x;
    x << -0.2, 2.5, 1.1, -4.0;
    const double u = -0.35;
    State next, B, B_along;
    StateMatrix A, A_along;
    model.StepWithJacobians(x, u, &next, &A, &B);
    Eigen::Matrix<double, EulerModel::kRecord, Eigen::Dynamic> entering(EulerModel::kRecord, substeps);
    EXPECT_EQ(model.Step(x, u, entering.data()), model.Step(x, u));
    EXPECT_TRUE(entering.col(0).head<4>() == x);
    model.JacobiansAlong(entering.data(), u, &A_along, &B_along);
    EXPECT_LT((A_along - A).lpNorm<Eigen::Infinity>(), 1e-14 * (1.0 + A.lpNorm<Eigen::Infinity>())) << substeps;
    EXPECT_LT((B_along - B).lpNorm<Eigen::Infinity>(), 1e-14 * (1.0 + B.lpNorm<Eigen::Infinity>())) << substeps;
    EXPECT_LT((next - model.Step(x, u)).lpNorm<Eigen::Infinity>(), 1e-14);
  }
}

TEST(EulerModel, StepTogetherIsEachStepToTheBit) {
  // The line search's rollouts side by side against one at a time: states
  // whose angle increments take the short series, the long one and the
  // library (|omega| 10 and 40 rad/s at delta = 2.5 ms), mixed across the
  // states, with and without records and carried angles, over three samples.
  const EulerModel model(DeriveLumpedConstants(PhysicalParameters{}), 0.025, 10);
  const double rates[] = {-3.0, 9.99, 10.01, -25.0, 39.9, -45.0};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 60; ++trial) {
    for (int count = 1; count <= EulerModel::kMaxTogether; ++count) {
      for (bool carry : {false, true}) {
        State x[4], alone[4];
        double u[4];
        EulerModel::SinCos angle[4], angle_alone[4];
        Eigen::Matrix<double, EulerModel::kRecord, Eigen::Dynamic> rec[4], rec_alone[4];
        double* records[4];
        for (int b = 0; b < count; ++b) {
          x[b] << 0.3 * U(rng), 3.0 * U(rng), 2.0 * U(rng), rates[(trial + 2 * b) % 6] + 0.1 * U(rng);
          alone[b] = x[b];
          u[b] = 0.5 * U(rng);
          angle[b] = angle_alone[b] = EulerModel::SinCosOf(x[b]);
          rec[b] = rec_alone[b] = Eigen::MatrixXd::Zero(EulerModel::kRecord, 10);
          records[b] = b % 2 == 0 ? rec[b].data() : nullptr;  // some states unrecorded
        }
        for (int sample = 0; sample < 3; ++sample) {
          model.StepTogether(count, x, u, records, carry ? angle : nullptr);
          for (int b = 0; b < count; ++b) {
            alone[b] = model.Step(alone[b], u[b], b % 2 == 0 ? rec_alone[b].data() : nullptr,
                                  carry ? &angle_alone[b] : nullptr);
            EXPECT_TRUE(x[b] == alone[b]) << "trial " << trial << " count " << count << " state " << b;
            EXPECT_TRUE(rec[b] == rec_alone[b]) << "trial " << trial << " count " << count << " state " << b;
            if (carry) {
              EXPECT_EQ(angle[b].s, angle_alone[b].s);
              EXPECT_EQ(angle[b].c, angle_alone[b].c);
            }
          }
        }
      }
    }
  }
}

TEST(EulerModel, JacobiansAlongTogetherAreEachAlonesToTheBit) {
  const EulerModel model(DeriveLumpedConstants(PhysicalParameters{}), 0.025, 10);
  const State states[4] = {State(0.1, 2.5, 1.1, -4.0), State(-0.3, 0.2, -0.5, 2.0), State(0.0, std::numbers::pi, 0.0, 0.0),
                           State(0.6, -1.0, 2.0, 9.0)};
  const double u[4] = {-0.35, 0.5, 0.0, -0.5};
  Eigen::Matrix<double, EulerModel::kRecord, Eigen::Dynamic> entering[4];
  for (int b = 0; b < 4; ++b) {
    entering[b].resize(EulerModel::kRecord, 10);
    model.Step(states[b], u[b], entering[b].data());
  }
  for (int count = 1; count <= EulerModel::kMaxTogether; ++count) {
    const double* e[4];
    StateMatrix A[4];
    State B[4];
    StateMatrix* pa[4];
    State* pb[4];
    for (int b = 0; b < count; ++b) {
      e[b] = entering[b].data();
      pa[b] = &A[b];
      pb[b] = &B[b];
    }
    model.JacobiansAlongTogether(count, e, u, pa, pb);
    for (int b = 0; b < count; ++b) {
      StateMatrix A_alone;
      State B_alone;
      model.JacobiansAlong(e[b], u[b], &A_alone, &B_alone);
      EXPECT_TRUE(A[b] == A_alone) << count << " " << b;
      EXPECT_TRUE(B[b] == B_alone) << count << " " << b;
    }
  }
}

TEST(EulerModel, AnInputOffsetIsTheInputShiftedToTheBit) {
  // Every entry point drives the model by u + offset: the same numbers as
  // a model without offset given u + offset.
  const LumpedConstants c = DeriveLumpedConstants(PhysicalParameters{});
  const EulerModel plain(c, 0.025, 10);
  EulerModel offset(c, 0.025, 10);
  const double d = 0.0731;
  offset.set_input_offset(d);
  const State states[4] = {State(0.1, 2.5, 1.1, -4.0), State(-0.3, 0.2, -0.5, 2.0), State(0.0, std::numbers::pi, 0.0, 0.0),
                           State(0.6, -1.0, 2.0, 9.0)};
  const double u[4] = {-0.35, 0.5, 0.0, -0.5};
  double shifted[4];
  for (int b = 0; b < 4; ++b) shifted[b] = u[b] + d;
  for (int b = 0; b < 4; ++b) {
    EXPECT_TRUE(offset.Step(states[b], u[b]) == plain.Step(states[b], shifted[b])) << b;
    EXPECT_TRUE(offset.Advance(states[b], u[b], 0.013) == plain.Advance(states[b], shifted[b], 0.013)) << b;
    State n1, n2, b1, b2;
    StateMatrix a1, a2;
    offset.StepWithJacobians(states[b], u[b], &n1, &a1, &b1);
    plain.StepWithJacobians(states[b], shifted[b], &n2, &a2, &b2);
    EXPECT_TRUE(n1 == n2 && a1 == a2 && b1 == b2) << b;
    Eigen::Matrix<double, EulerModel::kRecord, 10> record;
    offset.Step(states[b], u[b], record.data());
    offset.JacobiansAlong(record.data(), u[b], &a1, &b1);
    plain.JacobiansAlong(record.data(), shifted[b], &a2, &b2);
    EXPECT_TRUE(a1 == a2 && b1 == b2) << b;
  }
  State together[4], alone[4];
  for (int b = 0; b < 4; ++b) together[b] = alone[b] = states[b];
  offset.StepTogether(4, together, u, nullptr);
  plain.StepTogether(4, alone, shifted, nullptr);
  for (int b = 0; b < 4; ++b) EXPECT_TRUE(together[b] == alone[b]) << b;
  // A zero offset leaves the input as it is, the sign of a zero included.
  offset.set_input_offset(0.0);
  const State x(0.0, std::numbers::pi, 0.0, 0.0);
  const State a = offset.Step(x, -0.0), b = plain.Step(x, -0.0);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(std::signbit(a[i]), std::signbit(b[i]));
  EXPECT_TRUE(a == b);
}

// x advanced over t by classical Runge-Kutta in n steps: the truth that
// Advance's first-order steps converge to.
State Rk4(const LumpedConstants& c, State x, double u, double t, int n) {
  const double h = t / n;
  for (int i = 0; i < n; ++i) {
    const State k1 = CartPoleRhs(c, x, u);
    const State k2 = CartPoleRhs(c, x + 0.5 * h * k1, u);
    const State k3 = CartPoleRhs(c, x + 0.5 * h * k2, u);
    const State k4 = CartPoleRhs(c, x + h * k3, u);
    x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return x;
}

TEST(EulerModel, AdvanceOverAWholeSampleIsStep) {
  // Step's regrouped substeps and carried sines against Advance's plain
  // ones: the same map, to the tolerance IsMExplicitEulerSubsteps allows.
  const LumpedConstants c = DeriveLumpedConstants(PhysicalParameters{});
  for (int substeps : {1, 3, 7, 10}) {
    const EulerModel model(c, 0.025, substeps);
    for (double omega : {-1.0, 12.0, -35.0}) {
      State x;
      x << 0.1, 3.0, 0.2, omega;
      const State y = model.Advance(x, 0.3, model.sample_s());
      EXPECT_LT((model.Step(x, 0.3) - y).lpNorm<Eigen::Infinity>(), 1e-15 * (1.0 + y.lpNorm<Eigen::Infinity>()))
          << "M " << substeps << " omega " << omega;
    }
  }
}

TEST(EulerModel, AdvanceIsFirstOrderInTheStep) {
  // Over 9 ms (not a whole substep at any M below) against a fine RK4: M =
  // 10, 20, 40 give ceil(3.6), ceil(7.2), ceil(14.4) = 4, 8, 15 steps, and a
  // first-order method's error falls as the steps' count rises (to within
  // the next order's share, under 5 % here).
  const LumpedConstants c = DeriveLumpedConstants(PhysicalParameters{});
  const double t = 0.009;
  const int substeps[3] = {10, 20, 40};
  const double steps[3] = {4.0, 8.0, 15.0};
  for (double omega : {0.5, -6.0, 15.0}) {
    State x;
    x << 0.1, 0.4, -0.3, omega;
    const State truth = Rk4(c, x, -0.2, t, 9000);
    double error[3];
    for (int i = 0; i < 3; ++i) {
      const EulerModel model(c, 0.025, substeps[i]);
      error[i] = (model.Advance(x, -0.2, t) - truth).lpNorm<Eigen::Infinity>();
    }
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(error[i] / error[i + 1], steps[i + 1] / steps[i], 0.05 * steps[i + 1] / steps[i])
          << "omega " << omega << " M " << substeps[i];
    }
  }
}

TEST(EulerModel, AdvanceTakesEqualStepsNoLongerThanDelta) {
  // 9 ms at delta = 2.5 ms: four steps of 2.25 ms, written out.
  const LumpedConstants c = DeriveLumpedConstants(PhysicalParameters{});
  const EulerModel model(c, 0.025, 10);
  State x;
  x << 0.1, 0.4, -0.3, 2.0;
  State y = x;
  for (int i = 0; i < 4; ++i) y += (0.009 / 4) * CartPoleRhs(c, y, 0.1);
  EXPECT_TRUE(model.Advance(x, 0.1, 0.009) == y);
  EXPECT_TRUE(model.Advance(x, 0.1, 0.0) == x);
}

TEST(EulerModel, ContractsAtConstruction) {
  const LumpedConstants lc = DeriveLumpedConstants(PhysicalParameters{});
  EXPECT_CONTRACT_VIOLATION(EulerModel(lc, 0.0, 4), "EulerModel: sample_s = 0 s, must be finite and > 0");
  EXPECT_CONTRACT_VIOLATION(EulerModel(lc, std::nan(""), 4), "EulerModel: sample_s = nan s");
  EXPECT_CONTRACT_VIOLATION(EulerModel(lc, 0.025, 0), "EulerModel: substeps = 0, must be >= 1");
}

}  // namespace
}  // namespace nmpc
