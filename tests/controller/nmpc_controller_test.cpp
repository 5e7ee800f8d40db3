// The control step's contracts: no heap allocation after construction (the
// global operator new is counted), a command that is always finite and
// bounded whatever comes in, and the fallback chain when a solve fails.

#include "controller/nmpc_controller.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>

#include "plant/physical_parameters.hpp"
#include "tests/controller/fake_step_clock.hpp"
#include "tests/src/allocation_counter.hpp"
#include "tests/plant/contract_expect.hpp"

namespace nmpc {
namespace {

LumpedConstants Model() { return DeriveLumpedConstants(PhysicalParameters{}); }

NmpcConfig WithEstimator(Estimator e) {
  NmpcConfig c;
  c.estimator = e;
  return c;
}

constexpr Estimator kEstimators[] = {Estimator::kFiniteDifference, Estimator::kEkf};

class EachEstimator : public ::testing::TestWithParam<Estimator> {};
INSTANTIATE_TEST_SUITE_P(NmpcController, EachEstimator, ::testing::ValuesIn(kEstimators),
                         [](const auto& param_info) { return param_info.param == Estimator::kEkf ? "ekf" : "finite_difference"; });

TEST_P(EachEstimator, ControlStepAllocatesNothing) {
  NmpcController ctl(Model(), WithEstimator(GetParam()));
  ctl.Reset();
  // Measurements along a plausible swing, plus bad ones.
  const double samples[][2] = {{0.0, std::numbers::pi},  {0.01, 3.1}, {0.05, 2.9}, {0.1, 2.5},
                               {0.3, 1.5},   {0.6, 0.4},  {0.69, 0.1}, {0.5, 0.02},
                               {NAN, 0.0},   {0.2, INFINITY}, {0.1, 0.0}};
  long total = 0;
  int corrected = 0, warm = 0, unconstrained = 0, paired = 0, biased = 0;
  auto step = [&](double p, double th) {
    const long before = testing::AllocationCount();
    const ControlRecord& r = ctl.Step(p, th);
    total += testing::AllocationCount() - before;
    EXPECT_TRUE(std::isfinite(r.u));
    for (int i = 0; i < r.sqp_iterations; ++i) {
      const SqpIterate& it = ctl.sqp().trace()[static_cast<size_t>(i)];
      corrected += it.second_order_correction;
      unconstrained += it.unconstrained_qp;
      paired += it.step_length > 0.0 && it.step_length < 1.0;  // a backtrack: rollouts in pairs
    }
    warm += r.sqp_iterations > 1;
    biased += r.input_bias != 0.0;
    return r.u;
  };
  for (const auto& s : samples) step(s[0], s[1]);
  // And a closed loop on the controller's own model, started upright and
  // moving fast towards the soft limit, where the position rows bind: on
  // the stopping point (the default's position bound), which is at p_max
  // in some step's plan while the cart is still short of it.
  ASSERT_EQ(ctl.config().position_bound, PositionBound::kStoppingPoint);
  ctl.Reset();
  const EulerModel model(Model(), 0.025, 10);
  const CostWeights weights = CostWeightsOf(ctl.config(), model);
  State x;
  x << 0.45, 0.05, 1.2, 0.0;
  int stopping_point_at_bound = 0;
  for (int k = 0; k < 60; ++k) {
    x = model.Step(x, step(x[kP], x[kTheta]));
    const Trajectory& plan = ctl.predicted();
    for (int j = 1; j < plan.cols(); ++j) {
      if (std::abs(BoundedPosition(weights, plan.col(j))) > ctl.config().p_max - 1e-3 &&
          std::abs(plan(kP, j)) < ctl.config().p_max - 0.02) {
        ++stopping_point_at_bound;
        break;
      }
    }
  }
  EXPECT_GT(stopping_point_at_bound, 0) << "the stopping point's rows never bound";
  // Faster and closer: the stopping point starts beyond p_max (the slack
  // takes it up) and the full steps overshoot the curved rows.
  ctl.Reset();
  x << 0.5, 0.05, 1.6, 0.0;
  for (int k = 0; k < 40; ++k) x = model.Step(x, step(x[kP], x[kTheta]));
  // And balancing near the centre, where nothing binds.
  ctl.Reset();
  x << 0.02, 0.03, 0.0, 0.0;
  for (int k = 0; k < 40; ++k) x = model.Step(x, step(x[kP], x[kTheta]));
  EXPECT_EQ(total, 0) << "heap allocations inside Step()";
  // The paths that only some steps take were taken: the second-order
  // correction, the Riccati step, paired rollouts, and warm-started QPs
  // (every iteration after the first). These frames were chosen to reach
  // them through the finite differences; the EKF sees the same frames
  // filtered, so which solver paths its x_0 reach depends on its tuning.
  // What it adds, the models driven by a non-zero input offset, was taken.
  if (GetParam() == Estimator::kFiniteDifference) {
    EXPECT_GT(corrected, 0);
    EXPECT_GT(unconstrained, 0) << "no QP went by the Riccati step";
    EXPECT_GT(paired, 0) << "no line search backtracked";
    EXPECT_GT(warm, 0);
  } else {
    EXPECT_GT(biased, 0) << "no step planned with an input offset";
  }
  // The counter works: a vector allocates.
  const long before = testing::AllocationCount();
  std::vector<double> v(10);
  EXPECT_GT(testing::AllocationCount() - before, 0);
}

TEST(NmpcController, PaperProfileStepAllocatesNothingAndKeepsOneSqp) {
  // The paper's formulation (one SQP from the warm start) along the same
  // kind of swing and balance; and the default keeps the LQR guess's plan
  // on some steps of a balance, which that path's allocation count covers.
  for (Profile profile : {Profile::kPaper, Profile::kDefault}) {
    NmpcConfig c;
    c.profile = profile;
    ApplyProfile(&c);
    NmpcController ctl(Model(), c);
    const EulerModel model(Model(), c.sample_s, c.euler_substeps);
    long total = 0;
    int kept_guess = 0;
    State x;
    x << 0.1, 0.3, 0.0, 0.0;
    for (int k = 0; k < 80; ++k) {
      const long before = testing::AllocationCount();
      const ControlRecord& r = ctl.Step(x[kP], x[kTheta]);
      total += testing::AllocationCount() - before;
      ASSERT_TRUE(std::isfinite(r.u));
      ASSERT_LE(std::abs(r.u), c.u_max);
      ASSERT_LE(r.sqp_iterations, c.max_sqp_iterations);
      kept_guess += ctl.kept_lqr_guess();
      x = model.Step(x, r.u);
    }
    EXPECT_EQ(total, 0) << "heap allocations inside Step()";
    EXPECT_LT(std::abs(x[kTheta]), 0.05) << "balanced";
    if (profile == Profile::kPaper) {
      EXPECT_EQ(kept_guess, 0);
    } else {
      EXPECT_GT(kept_guess, 0) << "the LQR guess's plan was never kept";
    }
  }
}

TEST_P(EachEstimator, ControlStepAllocatesNothingOnItsOtherPaths) {
  // The phases the test above does not reach: the prediction over a loop
  // delay, lost frames (the warm start shifted by two samples), and the
  // fallback to zero when there is no plan to shift. (The EKF predicts
  // over a bad measurement instead of falling back to the shifted plan.)
  NmpcConfig c = WithEstimator(GetParam());
  c.delay_compensation_s = 0.009;
  NmpcController ctl(Model(), c);
  const EulerModel model(Model(), c.sample_s, c.euler_substeps);
  long total = 0;
  int lost = 0, zero = 0, shifted = 0;
  auto step = [&](double p, double th, double dt) {
    const long before = testing::AllocationCount();
    const ControlRecord& r = ctl.Step(p, th, dt);
    total += testing::AllocationCount() - before;
    EXPECT_TRUE(std::isfinite(r.u));
    zero += r.fallback == Fallback::kZero;
    shifted += r.fallback == Fallback::kShiftedPlan;
    return r.u;
  };
  ctl.Reset();
  step(NAN, 0.0, 0.0);  // no plan yet: zero
  ctl.Reset();
  State x;
  x << 0.02, 0.05, 0.0, 0.0;
  for (int k = 0; k < 40; ++k) {
    const double u = step(x[kP], x[kTheta], k % 5 == 4 ? 2.0 * c.sample_s : 0.0);
    x = model.Step(x, u);
    if (k % 5 == 3) {  // the next frame is lost: the pendulum moves on under the same command
      x = model.Step(x, u);
      ++lost;
    }
  }
  step(0.1, NAN, 0.0);  // a plan to shift
  EXPECT_EQ(total, 0) << "heap allocations inside Step()";
  EXPECT_EQ(zero, 1);
  EXPECT_EQ(shifted, GetParam() == Estimator::kEkf ? 0 : 1);
  EXPECT_GT(lost, 0);
}

TEST_P(EachEstimator, CommandIsFiniteAndBoundedWhateverTheInput) {
  NmpcConfig c = WithEstimator(GetParam());
  NmpcController ctl(Model(), c);
  const double nasty[] = {0.0, 1e300, -1e300, NAN, INFINITY, -INFINITY, 0.7, -5.0, 1e-300};
  for (double p : nasty) {
    for (double th : nasty) {
      const ControlRecord& r = ctl.Step(p, th);
      ASSERT_TRUE(std::isfinite(r.u)) << p << " " << th;
      ASSERT_LE(std::abs(r.u), c.u_max) << p << " " << th;
    }
  }
}

TEST(NmpcController, FallsBackToTheShiftedPlanThenToZero) {
  NmpcConfig c = WithEstimator(Estimator::kFiniteDifference);
  NmpcController ctl(Model(), c);
  // No plan yet and a bad measurement: zero.
  const ControlRecord& first = ctl.Step(NAN, 0.0);
  EXPECT_EQ(first.fallback, Fallback::kZero);
  EXPECT_EQ(first.u, 0.0);
  // Build a plan from good measurements, then feed a bad one: the command is
  // the previous plan's second input.
  ctl.Reset();
  ctl.Step(0.0, 0.3);
  ctl.Step(0.01, 0.32);
  const double expected = ctl.plan()[1];
  const ControlRecord& r = ctl.Step(0.02, NAN);
  EXPECT_EQ(r.fallback, Fallback::kShiftedPlan);
  EXPECT_DOUBLE_EQ(r.u, expected);
  EXPECT_EQ(ctl.counters().fallbacks_to_shifted_plan, 1);
}

TEST(NmpcController, ZeroQpBudgetFallsBackAndStaysBounded) {
  NmpcConfig c;
  c.max_qp_iterations = 1;  // every QP of a constrained step fails
  NmpcController ctl(Model(), c);
  for (int k = 0; k < 5; ++k) {
    const ControlRecord& r = ctl.Step(0.6 + 0.01 * k, 0.3);
    EXPECT_TRUE(std::isfinite(r.u));
    EXPECT_LE(std::abs(r.u), c.u_max);
  }
  EXPECT_GT(ctl.counters().qp_failures, 0);
}

// The step's deadline, on fake clocks (tests/controller/fake_step_clock.hpp)
// whose time is a count of one kind of work, so that it falls at a chosen
// point of the step.

// Measurements of a swing, the pendulum falling from near upright.
constexpr double kSwing[][2] = {{0.0, 0.6}, {0.01, 0.7}, {0.03, 0.85}, {0.06, 1.0}, {0.1, 1.2}, {0.15, 1.4}};

// Between SQP iterations: with the paper's one SQP, a deadline of 2.5
// linearisations lets two iterations run and stops the third, so that
// every command is the one a controller capped at two iterations gives.
TEST(NmpcController, DeadlineBetweenIterationsGivesTheCommandOfFewerIterations) {
  NmpcConfig c;
  c.profile = Profile::kPaper;
  ApplyProfile(&c);
  c.kkt_tolerance = 0.0;
  NmpcConfig capped = c;
  capped.max_sqp_iterations = 2;
  c.step_deadline_s = 2.5;
  NmpcController ctl(Model(), c);
  NmpcController reference(Model(), capped);
  testing::CountingClock clock(StepWork::kLinearisation);
  ctl.set_step_clock(&clock);
  int stopped = 0;
  for (const auto& m : kSwing) {
    const ControlRecord& r = ctl.Step(m[0], m[1]);
    const ControlRecord& expected = reference.Step(m[0], m[1]);
    ASSERT_EQ(expected.sqp_iterations, 2);
    EXPECT_EQ(r.u, expected.u);
    EXPECT_EQ(ctl.plan(), reference.plan());
    EXPECT_EQ(r.sqp_iterations, 2);
    EXPECT_EQ(r.status, SqpStatus::kDeadline);
    EXPECT_EQ(r.fallback, Fallback::kNone);
    stopped += r.deadline == DeadlineOutcome::kStopped;
  }
  EXPECT_EQ(stopped, static_cast<int>(std::size(kSwing)));
  EXPECT_EQ(ctl.counters().deadline_stops, static_cast<long>(std::size(kSwing)));
  EXPECT_EQ(ctl.counters().deadline_hits, 0);
}

// In the first QP of the step: nothing was accepted, so the command comes
// from the shifted previous plan (the warm start), counted as a fallback;
// the LQR guess's SQP is not begun.
TEST(NmpcController, DeadlineInTheFirstQpFallsBackToTheShiftedPlan) {
  NmpcConfig c;  // the default, with the LQR guess's second SQP
  c.step_deadline_s = 1.0;  // one active-set change
  NmpcController ctl(Model(), c);
  NmpcConfig free_config = c;
  free_config.step_deadline_s = 0.0;
  // Plans from two frames without a deadline, the same in both.
  NmpcController reference(Model(), free_config);
  for (int k = 0; k < 2; ++k) {
    ctl.Step(kSwing[k][0], kSwing[k][1]);
    reference.Step(kSwing[k][0], kSwing[k][1]);
  }
  ASSERT_EQ(ctl.plan(), reference.plan());
  testing::CountingClock clock(StepWork::kActiveSetChange);
  ctl.set_step_clock(&clock);
  const ControlRecord& r = ctl.Step(kSwing[2][0], kSwing[2][1]);
  EXPECT_EQ(r.deadline, DeadlineOutcome::kHit);
  EXPECT_EQ(r.status, SqpStatus::kDeadline);
  EXPECT_EQ(r.fallback, Fallback::kShiftedPlan);
  EXPECT_FALSE(ctl.kept_lqr_guess());
  EXPECT_EQ(ctl.plan(), ctl.warm_start());
  EXPECT_EQ(r.u, std::clamp(ctl.warm_start()[0], -c.u_max, c.u_max));
  // The warm start is the previous plan moved on by a sample, under its
  // feedback or shifted: what the reference's next step starts from.
  reference.Step(kSwing[2][0], kSwing[2][1]);
  EXPECT_EQ(ctl.warm_start(), reference.warm_start());
  EXPECT_EQ(ctl.counters().deadline_hits, 1);
  EXPECT_EQ(ctl.counters().fallbacks_to_shifted_plan, 1);
}

// In the QP of the LQR guess's SQP: the first SQP's plan was complete, the
// guess's is abandoned before any step, so the command is the first SQP's:
// the same as a controller without the LQR guess gives.
TEST(NmpcController, DeadlineInTheGuessSqpKeepsTheFirstSqpsPlan) {
  NmpcConfig c;
  c.kkt_tolerance = 0.0;
  NmpcConfig single = c;
  single.lqr_guess = false;
  NmpcController reference(Model(), single);
  // Only the changes after the guess's SQP has linearised count (the first
  // SQP's max_sqp_iterations linearisations come before): the first SQP
  // takes no time, and the deadline falls after the guess QP's first change.
  c.step_deadline_s = 1.0;
  NmpcController ctl(Model(), c);
  testing::CountingClock clock(StepWork::kActiveSetChange, c.max_sqp_iterations + 1);
  ctl.set_step_clock(&clock);
  const ControlRecord& r = ctl.Step(kSwing[0][0], kSwing[0][1]);
  const ControlRecord& expected = reference.Step(kSwing[0][0], kSwing[0][1]);
  EXPECT_EQ(r.deadline, DeadlineOutcome::kHit);
  EXPECT_EQ(clock.linearisations(), c.max_sqp_iterations + 1);
  EXPECT_EQ(ctl.counters().deadline_hits, 1);
  EXPECT_FALSE(ctl.kept_lqr_guess());
  EXPECT_EQ(r.fallback, Fallback::kNone);
  EXPECT_EQ(r.status, expected.status);
  EXPECT_EQ(ctl.plan(), reference.plan());
  EXPECT_EQ(r.u, expected.u);
}

TEST_P(EachEstimator, DeadlinePathAllocatesNothingAndBoundsTheCommand) {
  // Budgets of 0 to 40 active-set changes: the deadline falls before the
  // first iteration, in QPs, line searches and between iterations, of
  // both SQPs, along a swing, a balance near the soft limit and bad input.
  NmpcConfig c = WithEstimator(GetParam());
  c.step_deadline_s = 1.0;
  long total = 0, hits = 0, stops = 0;
  for (double budget : {0.5, 3.0, 12.0, 40.0}) {
    c.step_deadline_s = budget;
    NmpcController ctl(Model(), c);
    testing::CountingClock clock(StepWork::kActiveSetChange);
    ctl.set_step_clock(&clock);
    const EulerModel model(Model(), c.sample_s, c.euler_substeps);
    auto step = [&](double p, double th) {
      const long before = testing::AllocationCount();
      const ControlRecord& r = ctl.Step(p, th);
      total += testing::AllocationCount() - before;
      EXPECT_TRUE(std::isfinite(r.u));
      EXPECT_LE(std::abs(r.u), c.u_max);
      hits += r.deadline == DeadlineOutcome::kHit;
      stops += r.deadline == DeadlineOutcome::kStopped;
      return r.u;
    };
    State x;
    x << 0.0, std::numbers::pi - 0.1, 0.0, 0.0;
    for (int k = 0; k < 30; ++k) x = model.Step(x, step(x[kP], x[kTheta]));
    x << 0.45, 0.05, 1.2, 0.0;
    for (int k = 0; k < 20; ++k) x = model.Step(x, step(x[kP], x[kTheta]));
    const double nasty[] = {0.0, 1e300, NAN, INFINITY, -5.0};
    for (double p : nasty)
      for (double th : nasty) step(p, th);
  }
  EXPECT_EQ(total, 0) << "heap allocations inside Step() on the deadline's paths";
  EXPECT_GT(hits, 0);
  EXPECT_GT(stops, 0);
}

// How far the warm start's rollout from the step's estimate strays from the
// previous plan's prediction, in theta.
double WarmStartDrift(WarmStart mode) {
  // The finite differences: the rollout below is on the model without an
  // input offset, which the EKF's bias estimate would give the plan.
  NmpcConfig c = WithEstimator(Estimator::kFiniteDifference);
  c.warm_start = mode;
  NmpcController ctl(Model(), c);
  const EulerModel model(Model(), c.sample_s, c.euler_substeps);
  ctl.Step(0.0, 0.02);
  ctl.Step(0.001, 0.021);
  const Trajectory before = ctl.predicted();
  // The next frame, off the prediction by about two encoder counts.
  State x = ctl.Step(before(kP, 1), before(kTheta, 1) + 3e-3).estimate;
  double drift = 0.0;
  for (int k = 0; k + 1 < c.horizon; ++k) {
    x = model.Step(x, ctl.warm_start()[k]);
    drift = std::max(drift, std::abs(x[kTheta] - before(kTheta, k + 2)));
  }
  return drift;
}

TEST(NmpcController, FeedbackWarmStartFollowsThePreviousPlan) {
  // Balancing is unstable: the paper's open-loop shift, rolled out from an
  // estimate a few millirad off the prediction, drifts away from the plan it
  // came from; under the plan's LQR gains the rollout stays near it.
  const double open = WarmStartDrift(WarmStart::kShift);
  const double feedback = WarmStartDrift(WarmStart::kFeedback);
  EXPECT_LT(feedback, 0.02);
  EXPECT_GT(open, 10.0 * feedback) << "open " << open << " feedback " << feedback;
}

TEST_P(EachEstimator, ResetLeavesNothingOfEarlierSteps) {
  // What the constructor's warm-up relies on: after Reset, a controller that
  // has run a swing and a balance commands exactly what a new one does.
  const double frames[][2] = {{0.0, std::numbers::pi}, {0.01, 3.0}, {0.03, 2.7}, {0.1, 0.2}, {0.12, 0.18}};
  NmpcController used(Model(), WithEstimator(GetParam()));
  for (const auto& f : frames) used.Step(f[0], f[1]);
  used.Reset();
  NmpcController fresh(Model(), WithEstimator(GetParam()));
  for (const auto& f : frames) {
    const ControlRecord a = used.Step(f[0], f[1]);
    const ControlRecord b = fresh.Step(f[0], f[1]);
    EXPECT_EQ(a.u, b.u);
    EXPECT_EQ(a.qp_iterations, b.qp_iterations);
    EXPECT_TRUE(used.plan() == fresh.plan());
    EXPECT_TRUE(used.predicted() == fresh.predicted());
  }
}

// The record keeps the interval inputs the step took (log.csv's
// u_intervals): those given, clamped to the estimator's most; without any,
// the step's own last two commands' mean (MeanInputOverInterval); and fed
// back to a fresh controller with the same measurements they give the same
// commands, which is what `testbench replay` relies on.
TEST(NmpcController, TheRecordKeepsTheIntervalInputsItWasGiven) {
  const NmpcConfig c = WithEstimator(Estimator::kEkf);
  NmpcController ctl(Model(), c);
  const ControlRecord first = ctl.Step(0.0, std::numbers::pi, 0.0);
  ASSERT_EQ(first.intervals, 1);
  EXPECT_EQ(first.u_intervals[0], MeanInputOverInterval(c, 0.0, 0.0));
  const ControlRecord second = ctl.Step(0.001, 3.13, 0.0);
  ASSERT_EQ(second.intervals, 1);
  EXPECT_EQ(second.u_intervals[0], MeanInputOverInterval(c, 0.0, first.u));
  AppliedInputs applied;
  applied.intervals = kEkfMaxSamplesPredicted + 3;
  for (int i = 0; i < kEkfMaxSamplesPredicted; ++i) applied.interval[static_cast<size_t>(i)] = 0.05 * i - 0.2;
  applied.now = 0.1;
  const ControlRecord third = ctl.Step(0.004, 3.1, 3 * c.sample_s, applied);
  ASSERT_EQ(third.intervals, kEkfMaxSamplesPredicted);
  EXPECT_TRUE(third.u_intervals == applied.interval);
  EXPECT_EQ(third.u_in_force, applied.now);

  NmpcController fresh(Model(), c);
  const ControlRecord* records[] = {&first, &second, &third};
  const double frames[][3] = {{0.0, std::numbers::pi, 0.0}, {0.001, 3.13, 0.0}, {0.004, 3.1, 3 * c.sample_s}};
  for (size_t k = 0; k < 3; ++k) {
    AppliedInputs given;
    given.interval = records[k]->u_intervals;
    given.intervals = records[k]->intervals;
    given.now = records[k]->u_in_force;
    EXPECT_EQ(fresh.Step(frames[k][0], frames[k][1], frames[k][2], given).u, records[k]->u) << k;
  }
}

// The mean cart position and estimated bias over the last 2 s of 8 s of
// balancing on the controller's own model driven by u + bias (the truth:
// an input disturbance the controller is not told of), from a small tilt.
struct Balance {
  double mean_p = 0.0, mean_bias = 0.0, max_theta = 0.0;
};
Balance BalanceUnderBias(Estimator e, double bias) {
  const NmpcConfig c = WithEstimator(e);
  NmpcController ctl(Model(), c);
  EulerModel plant(Model(), c.sample_s, c.euler_substeps);
  plant.set_input_offset(bias);
  State x;
  x << 0.0, 0.03, 0.0, 0.0;
  Balance b;
  const int steps = 320, averaged = 80;
  for (int k = 0; k < steps; ++k) {
    const ControlRecord& r = ctl.Step(x[kP], x[kTheta]);
    EXPECT_LE(std::abs(r.u), c.u_max);
    x = plant.Step(x, r.u);
    if (k >= steps - averaged) {
      b.mean_p += x[kP] / averaged;
      b.mean_bias += r.input_bias / averaged;
      b.max_theta = std::max(b.max_theta, std::abs(x[kTheta]));
    }
  }
  return b;
}

TEST(NmpcController, TheEkfRemovesTheSteadyOffsetOfAnInputBias) {
  // A constant input disturbance: the paper's estimate (19) knows nothing
  // of it, and the closed loop settles where the plan's first input cancels
  // it, off the set-point; with the EKF the plan compensates the estimated
  // bias and the cart returns to the set-point.
  for (double bias : {0.08, -0.05}) {
    const Balance fd = BalanceUnderBias(Estimator::kFiniteDifference, bias);
    const Balance ekf = BalanceUnderBias(Estimator::kEkf, bias);
    EXPECT_GT(std::abs(fd.mean_p), 0.01) << "bias " << bias;
    EXPECT_LT(std::abs(ekf.mean_p), 1e-3) << "bias " << bias;
    EXPECT_NEAR(ekf.mean_bias, bias, 1e-3);
    EXPECT_EQ(fd.mean_bias, 0.0);
    EXPECT_LT(ekf.max_theta, 0.01);
  }
}

TEST(NmpcController, ThePaperProfileKeepsTheFiniteDifferences) {
  NmpcConfig c = WithEstimator(Estimator::kEkf);
  c.profile = Profile::kPaper;
  ApplyProfile(&c);
  EXPECT_EQ(c.estimator, Estimator::kFiniteDifference);
}

TEST(NmpcController, RejectsUnusableConfiguration) {
  NmpcConfig c;
  c.r = 0.0;
  EXPECT_CONTRACT_VIOLATION(NmpcController(Model(), c), "NMPC configuration: R must be positive");
  NmpcConfig d;
  d.feedback_angle_rad = 0.0;
  EXPECT_CONTRACT_VIOLATION(NmpcController(Model(), d), "NMPC configuration: feedback_angle_rad outside");
  NmpcConfig e = WithEstimator(Estimator::kEkf);
  e.ekf.bias_max = e.u_max;  // the bias could use up the whole actuator range
  EXPECT_CONTRACT_VIOLATION(NmpcController(Model(), e), "NMPC configuration: .*bias_max");
  e.ekf.bias_max = 0.1;
  e.ekf.angle_std_rad = 0.0;
  EXPECT_CONTRACT_VIOLATION(NmpcController(Model(), e),
                            "NMPC configuration: the EKF.s measurement standard deviations must be positive");
}

}  // namespace
}  // namespace nmpc
