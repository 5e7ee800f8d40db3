// SQP against an independent solution of the same 61-variable NLP (Ipopt),
// and the line search's contract: the l1 merit decreases on accepted steps.

#include "controller/sqp.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "plant/physical_parameters.hpp"
#include "reference/ipopt_reference.hpp"
#include "tests/controller/fake_step_clock.hpp"
#include "tests/plant/contract_expect.hpp"

namespace nmpc {
namespace {

struct Case {
  const char* name;
  State x0;
};

std::vector<Case> Cases() {
  State at_limit, tilted, swinging, balancing;
  at_limit << 0.6, 0.05, 0.5, 0.0;  // upright near the rail end: the soft limit binds, slack > 0
  tilted << 0.1, 0.1, 0.0, 0.0;     // upright, tilted: the input saturates at first
  swinging << -0.2, 2.2, -1.0, 4.0;  // mid-swing
  balancing << 0.05, 0.02, 0.0, 0.1;  // nothing binds: the QPs go by the Riccati recursion
  return {{"at_limit", at_limit}, {"tilted", tilted}, {"swinging", swinging}, {"balancing", balancing}};
}

// The paper's NLP, run to convergence, with room for it.
NmpcConfig ConvergedConfig(double kkt_tolerance, int max_iterations) {
  NmpcConfig c;
  c.profile = Profile::kPaper;
  ApplyProfile(&c);
  c.max_sqp_iterations = max_iterations;
  c.kkt_tolerance = kkt_tolerance;
  c.max_qp_iterations = 2000;
  return c;
}

TEST(Sqp, ReportsThePapersDimensions) {
  NmpcConfig c;
  EXPECT_EQ(c.num_variables(), 61);
  EXPECT_EQ(c.num_constraints(), 241);
  const EulerModel model(DeriveLumpedConstants(PhysicalParameters{}), c.sample_s, c.euler_substeps);
  const Sqp sqp(model, c);
  EXPECT_EQ(sqp.num_variables(), 61);
  EXPECT_EQ(sqp.num_constraints(), 241);
}

TEST(Sqp, ConvergedSolutionMatchesIpopt) {
  const LumpedConstants lc = DeriveLumpedConstants(PhysicalParameters{});
  const NmpcConfig c = ConvergedConfig(1e-9, 300);
  const EulerModel model(lc, c.sample_s, c.euler_substeps);
  int active_position = 0, unconstrained = 0;
  const std::vector<Case> cases = Cases();
  for (const Case& cs : cases) {
    Sqp sqp(model, c);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(c.num_variables());
    const SqpResult r = sqp.Solve(cs.x0, &z);
    // Converged, or stopped by the line search this close to the solution
    // (the l1 merit's Maratos effect on the curved position constraint).
    ASSERT_LT(r.kkt_residual, 1e-9) << cs.name << " " << ToString(r.status);
    for (int i = 0; i < r.iterations; ++i) unconstrained += sqp.trace()[static_cast<size_t>(i)].unconstrained_qp;
    const IpoptReferenceResult ref = SolveWithIpopt(model, c, cs.x0, z);
    ASSERT_TRUE(ref.solved) << cs.name << " Ipopt status " << ref.status;
    EXPECT_LT((z.head(c.horizon) - ref.z.head(c.horizon)).lpNorm<Eigen::Infinity>(), 1e-5) << cs.name;
    // The objective carries slack_l1 * s with slack_l1 = 1e5, so compare it at
    // the precision the slack is known to (1e-6 below): 1e5 * 1e-6 = 0.1.
    EXPECT_NEAR(r.objective, ref.objective, 1e-5 * std::abs(ref.objective) + c.slack_l1 * 1e-6) << cs.name;
    // Ipopt from a cold start must find the same point too (same local minimum).
    const IpoptReferenceResult cold =
        SolveWithIpopt(model, c, cs.x0, Eigen::VectorXd::Zero(c.num_variables()));
    if (cold.solved && std::abs(cold.objective - r.objective) < 1e-6 * std::abs(r.objective)) {
      EXPECT_LT((z.head(c.horizon) - cold.z.head(c.horizon)).lpNorm<Eigen::Infinity>(), 1e-5);
    }
    Trajectory x(4, c.horizon + 1);
    CostWeights w;
    Rollout(model, w, cs.x0, z.head(c.horizon), &x);
    if (x.row(kP).cwiseAbs().maxCoeff() > c.p_max - 1e-6 && z[c.horizon] > 1e-4) ++active_position;
    EXPECT_NEAR(z[c.horizon], ref.z[c.horizon], 1e-6) << cs.name << ": slack";
  }
  EXPECT_GE(active_position, 1) << "no case made the soft position constraint bind";
  EXPECT_GE(unconstrained, 3) << "the unconstrained QP path was not exercised";
}

TEST(Sqp, ConvergedRobustSolutionMatchesIpopt) {
  // The periodic theta term, the energy term and the terminal term: the
  // Gauss-Newton SQP's converged point against Ipopt's Newton steps on the
  // exact Hessian of the same NLP, from the SQP's answer and from cold.
  const LumpedConstants lc = DeriveLumpedConstants(PhysicalParameters{});
  NmpcConfig c = ConvergedConfig(1e-9, 300);
  c.theta_cost = ThetaCost::kPeriodic;
  c.q_energy = 20.0;
  c.terminal_cost = TerminalCost::kLqr;
  const EulerModel model(lc, c.sample_s, c.euler_substeps);
  // Swinging states: from upright ones a zero start falls into the plans
  // that go round again, whose large energy residuals make Gauss-Newton
  // converge only linearly (docs/controller.md); the controller's LQR guess
  // is what finds the balancing plan there.
  State hanging, rising;
  hanging << 0.0, 3.0, 0.0, 0.5;
  rising << 0.2, -1.8, 0.5, -6.0;
  const std::vector<Case> cases = {Cases()[2], {"near_hanging", hanging}, {"rising", rising}};
  for (const Case& cs : cases) {
    Sqp sqp(model, c);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(c.num_variables());
    const SqpResult r = sqp.Solve(cs.x0, &z);
    // Converged, or stopped by the line search at rounding level of the merit.
    ASSERT_LT(r.kkt_residual, 1e-8) << cs.name << " " << ToString(r.status);
    const IpoptReferenceResult ref = SolveWithIpopt(model, c, cs.x0, z);
    ASSERT_TRUE(ref.solved) << cs.name << " Ipopt status " << ref.status;
    EXPECT_LT((z.head(c.horizon) - ref.z.head(c.horizon)).lpNorm<Eigen::Infinity>(), 1e-4) << cs.name;
    EXPECT_NEAR(r.objective, ref.objective, 1e-7 * std::abs(ref.objective) + c.slack_l1 * 1e-6) << cs.name;
  }
}

TEST(Sqp, ConvergedStoppingPointSolutionMatchesIpopt) {
  // The rows on the stopping point p + v |v| / (2 a_b) instead of p: the
  // SQP's converged point against Ipopt's on the same NLP (its rows and
  // their Jacobian written out from the definition, reference/ipopt_reference.cpp).
  const LumpedConstants lc = DeriveLumpedConstants(PhysicalParameters{});
  NmpcConfig c = ConvergedConfig(1e-9, 300);
  c.position_bound = PositionBound::kStoppingPoint;
  // A fraction and states at which the two solvers reach one point. At the
  // default 0.85 Ipopt, started at the SQP's converged point from `fast`,
  // leaves it for one 0.8 lower in objective (of 4038): a Gauss-Newton KKT
  // point need not be a minimum of the exact-Hessian NLP
  // (docs/controller.md, "Position bound"). The rows' definition, which
  // this test checks, does not depend on the fraction.
  c.braking_fraction = 0.8;
  const EulerModel model(lc, c.sample_s, c.euler_substeps);
  const CostWeights w = CostWeightsOf(c, model);
  // Upright, moving at 1.5 m/s towards the limit: the stopping point binds
  // where p does not.
  State fast;
  fast << 0.3, 0.05, 1.5, 0.0;
  const std::vector<Case> cases = {Cases()[1], {"fast", fast}};
  int binding = 0;
  for (const Case& cs : cases) {
    Sqp sqp(model, c);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(c.num_variables());
    const SqpResult r = sqp.Solve(cs.x0, &z);
    ASSERT_LT(r.kkt_residual, 1e-9) << cs.name << " " << ToString(r.status);
    const IpoptReferenceResult ref = SolveWithIpopt(model, c, cs.x0, z);
    ASSERT_TRUE(ref.solved) << cs.name << " Ipopt status " << ref.status;
    EXPECT_LT((z.head(c.horizon) - ref.z.head(c.horizon)).lpNorm<Eigen::Infinity>(), 1e-5) << cs.name;
    EXPECT_NEAR(r.objective, ref.objective, 1e-5 * std::abs(ref.objective) + c.slack_l1 * 1e-6) << cs.name;
    EXPECT_NEAR(z[c.horizon], ref.z[c.horizon], 1e-6) << cs.name << ": slack";
    double y_max = 0.0;
    for (int k = 1; k <= c.horizon; ++k) y_max = std::max(y_max, std::abs(BoundedPosition(w, sqp.predicted().col(k))));
    binding += y_max > c.p_max + z[c.horizon] - 1e-6;
  }
  EXPECT_GE(binding, 1) << "the stopping point's rows did not bind";
}

TEST(Sqp, MeritDecreasesOnAcceptedSteps) {
  const LumpedConstants lc = DeriveLumpedConstants(PhysicalParameters{});
  const NmpcConfig c = ConvergedConfig(1e-10, 30);
  const EulerModel model(lc, c.sample_s, c.euler_substeps);
  int accepted = 0;
  for (const Case& cs : Cases()) {
    Sqp sqp(model, c);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(c.num_variables());
    const SqpResult r = sqp.Solve(cs.x0, &z);
    for (int i = 0; i < r.iterations; ++i) {
      const SqpIterate& it = sqp.trace()[static_cast<size_t>(i)];
      if (it.step_length > 0.0) {
        ++accepted;
        EXPECT_LT(it.directional_derivative, 0.0);
        EXPECT_LE(it.merit_after, it.merit_before + c.armijo_c1 * it.step_length * it.directional_derivative)
            << cs.name << " iteration " << i;
        // Strictly lower unless the predicted decrease is at rounding level.
        if (it.step_length * it.directional_derivative < -1e-9 * std::abs(it.merit_before)) {
          EXPECT_LT(it.merit_after, it.merit_before);
        }
      }
    }
  }
  EXPECT_GE(accepted, 4);
}

TEST(Sqp, RespectsTheIterationCap) {
  const LumpedConstants lc = DeriveLumpedConstants(PhysicalParameters{});
  for (int cap : {1, 2, 4}) {
    NmpcConfig c;
    c.max_sqp_iterations = cap;
    const EulerModel model(lc, c.sample_s, c.euler_substeps);
    Sqp sqp(model, c);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(c.num_variables());
    const SqpResult r = sqp.Solve(Cases()[1].x0, &z);
    EXPECT_LE(r.iterations, cap);
    EXPECT_TRUE(z.allFinite());
    EXPECT_LE(z.head(c.horizon).cwiseAbs().maxCoeff(), c.u_max);
    // The reported objective and prediction belong to the returned plan.
    Trajectory x(4, c.horizon + 1);
    const double v = Rollout(model, CostWeightsOf(c, model), Cases()[1].x0, z.head(c.horizon), &x);
    const double s = z[c.horizon];
    EXPECT_EQ(sqp.predicted(), x);
    EXPECT_EQ(r.objective, v + c.slack_l1 * s + c.slack_l2 * s * s);
  }
}

// The deadline between SQP iterations: on a clock that counts
// linearisations (one unit an iteration), a deadline of 2.5 leaves 0.5
// after two iterations, less than the longest iteration (1): the third is
// not begun, and the plan is the second accepted iterate, the same to the
// bit as a solve capped at two iterations.
TEST(Sqp, DeadlineBetweenIterationsReturnsTheLastAcceptedIterate) {
  const LumpedConstants lc = DeriveLumpedConstants(PhysicalParameters{});
  NmpcConfig c;
  c.max_sqp_iterations = 4;
  c.kkt_tolerance = 0.0;  // no early end: the iterations the deadline allows are the ones run
  const EulerModel model(lc, c.sample_s, c.euler_substeps);
  for (const Case& cs : Cases()) {
    SCOPED_TRACE(cs.name);
    NmpcConfig capped = c;
    capped.max_sqp_iterations = 2;
    Sqp reference(model, capped);
    Eigen::VectorXd expected = Eigen::VectorXd::Zero(c.num_variables());
    const SqpResult ref = reference.Solve(cs.x0, &expected);
    ASSERT_EQ(ref.accepted_steps, 2) << "the case must take two steps for the comparison to say anything";

    Sqp sqp(model, c);
    testing::CountingClock clock(StepWork::kLinearisation);
    StepDeadline deadline(&clock, 2.5);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(c.num_variables());
    const SqpResult r = sqp.Solve(cs.x0, &z, &deadline);
    EXPECT_EQ(r.status, SqpStatus::kDeadline);
    EXPECT_EQ(r.iterations, 2);
    EXPECT_EQ(r.accepted_steps, 2);
    EXPECT_TRUE(deadline.stopped());
    EXPECT_FALSE(deadline.hit());
    EXPECT_EQ(deadline.longest_iteration_s(), 1.0);
    EXPECT_EQ(z, expected);
    EXPECT_EQ(r.objective, ref.objective);
    EXPECT_EQ(sqp.predicted(), reference.predicted());
  }
}

// The deadline inside a QP: on a clock that counts the active-set changes
// made after the (k+1)-th linearisation (the iterations before take no
// time, so each next one fits), a deadline of one change falls in
// iteration k's QP, which is abandoned; the plan is the k-th accepted
// iterate, the same to the bit as a solve capped at k iterations (k = 0:
// the start, untouched), and its prediction and objective are that plan's.
TEST(Sqp, DeadlineInTheQpAbandonsItForTheLastAcceptedIterate) {
  const LumpedConstants lc = DeriveLumpedConstants(PhysicalParameters{});
  NmpcConfig c;
  c.max_sqp_iterations = 4;
  c.kkt_tolerance = 0.0;
  const EulerModel model(lc, c.sample_s, c.euler_substeps);
  const State x0 = Cases()[2].x0;  // mid-swing: every QP goes by Goldfarb-Idnani, with changes
  Eigen::VectorXd start = Eigen::VectorXd::Zero(c.num_variables());
  start.head(c.horizon).setConstant(0.2);
  for (int k = 0; k < 4; ++k) {
    SCOPED_TRACE(k);
    Sqp sqp(model, c);
    testing::CountingClock clock(StepWork::kActiveSetChange, k + 1);
    StepDeadline deadline(&clock, 1.0);
    Eigen::VectorXd z = start;
    const SqpResult r = sqp.Solve(x0, &z, &deadline);
    EXPECT_EQ(r.status, SqpStatus::kDeadline);
    EXPECT_TRUE(deadline.hit());
    EXPECT_EQ(r.iterations, k + 1);
    EXPECT_EQ(r.accepted_steps, k);
    EXPECT_EQ(sqp.trace()[static_cast<size_t>(k)].qp_status, QpStatus::kDeadline) << "abandoned in the QP";

    Eigen::VectorXd expected = start;
    if (k > 0) {
      NmpcConfig capped = c;
      capped.max_sqp_iterations = k;
      Sqp reference(model, capped);
      const SqpResult ref = reference.Solve(x0, &expected);
      ASSERT_EQ(ref.accepted_steps, k);
      EXPECT_EQ(sqp.predicted(), reference.predicted());
      EXPECT_EQ(r.objective, ref.objective);
    }
    EXPECT_EQ(z, expected);
    Trajectory x(4, c.horizon + 1);
    const double v = Rollout(model, CostWeightsOf(c, model), x0, expected.head(c.horizon), &x);
    const double s = expected[c.horizon];
    EXPECT_NEAR((sqp.predicted() - x).cwiseAbs().maxCoeff(), 0.0, 1e-12);
    EXPECT_NEAR(r.objective, v + c.slack_l1 * s + c.slack_l2 * s * s, 1e-9 * std::abs(v));
  }
}

// A plan of the wrong size, or a non-finite start or guess, is the caller's
// bug: reported as its own status, before anything is read or written.
TEST(Sqp, ReportsInvalidInputAndLeavesThePlanAlone) {
  const NmpcConfig c;
  const EulerModel model(DeriveLumpedConstants(PhysicalParameters{}), c.sample_s, c.euler_substeps);
  Sqp sqp(model, c);
  const State x0 = Cases()[1].x0;
  Eigen::VectorXd too_short = Eigen::VectorXd::Constant(c.num_variables() - 1, 0.25);
  const Eigen::VectorXd short_before = too_short;
  EXPECT_EQ(sqp.Solve(x0, &too_short).status, SqpStatus::kInvalidInput);
  EXPECT_EQ(too_short, short_before);

  Eigen::VectorXd z = Eigen::VectorXd::Constant(c.num_variables(), 0.25);
  const Eigen::VectorXd before = z;
  State bad = x0;
  bad[kOmega] = std::numeric_limits<double>::quiet_NaN();
  const SqpResult r = sqp.Solve(bad, &z);
  EXPECT_EQ(r.status, SqpStatus::kInvalidInput);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(z, before);
  z[3] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(sqp.Solve(x0, &z).status, SqpStatus::kInvalidInput);
  EXPECT_STREQ(ToString(SqpStatus::kInvalidInput), "invalid_input");

  // The same solver then solves a valid problem as if nothing had happened.
  Eigen::VectorXd fresh = Eigen::VectorXd::Zero(c.num_variables());
  Sqp other(model, c);
  Eigen::VectorXd other_z = fresh;
  EXPECT_EQ(sqp.Solve(x0, &fresh).status, other.Solve(x0, &other_z).status);
  EXPECT_EQ(fresh, other_z);
}

TEST(Sqp, ContractsAtConstruction) {
  const LumpedConstants lc = DeriveLumpedConstants(PhysicalParameters{});
  NmpcConfig c;
  const EulerModel model(lc, c.sample_s, c.euler_substeps);
  c.horizon = 0;
  EXPECT_CONTRACT_VIOLATION(Sqp(model, c), "Sqp: the configuration: horizon 0 outside");
  NmpcConfig d;
  const EulerModel coarser(lc, d.sample_s, d.euler_substeps + 1);  // its substeps would overrun the workspace
  EXPECT_CONTRACT_VIOLATION(Sqp(coarser, d), "Sqp: the model's sample time .* differ from the configuration's");
}

}  // namespace
}  // namespace nmpc
