// The step's deadline (controller/step_clock.hpp): when it counts as
// reached, when the next iteration counts as not fitting, and the modelled
// clock's time as the work charged to it.

#include "controller/step_clock.hpp"

#include <gtest/gtest.h>

namespace nmpc {
namespace {

// A clock set by hand.
class ManualClock final : public StepClock {
 public:
  double Now() noexcept override { return now; }
  double now = 0.0;
};

TEST(StepDeadline, IsReachedAtItsEndAndNotBefore) {
  ManualClock clock;
  clock.now = 10.0;
  StepDeadline d(&clock, 0.5);
  EXPECT_TRUE(d.active());
  clock.now = 10.49;
  EXPECT_FALSE(d.Reached());
  EXPECT_FALSE(d.hit());
  clock.now = 10.5;
  EXPECT_TRUE(d.Reached());
  EXPECT_TRUE(d.hit());
  EXPECT_FALSE(d.stopped());
}

TEST(StepDeadline, TheNextIterationFitsWhileTheLongestDoes) {
  ManualClock clock;
  StepDeadline d(&clock, 1.0);
  EXPECT_TRUE(d.NextIterationFits());  // nothing measured yet, time left
  d.EndIteration(0.0);
  clock.now = 0.3;
  d.EndIteration(0.0);  // one of 0.3
  clock.now = 0.4;
  d.EndIteration(0.3);  // one of 0.1: the longest stays 0.3
  EXPECT_DOUBLE_EQ(d.longest_iteration_s(), 0.3);
  clock.now = 0.69;
  EXPECT_TRUE(d.NextIterationFits());  // 0.69 + 0.3 < 1
  clock.now = 0.7;
  EXPECT_FALSE(d.NextIterationFits());  // would end at the deadline
  EXPECT_TRUE(d.stopped());
  EXPECT_FALSE(d.hit());
}

TEST(StepDeadline, WithoutAClockIsNeverReached) {
  StepDeadline d;
  EXPECT_FALSE(d.active());
  d.Charge(StepWork::kRollout);
  EXPECT_FALSE(d.Reached());
  EXPECT_TRUE(d.NextIterationFits());
  EXPECT_FALSE(d.hit() || d.stopped());
}

TEST(ModelledStepClock, AdvancesByTheCostOfEachUnit) {
  StepWorkCosts costs;
  costs.linearisation_s = 1.0;
  costs.riccati_step_s = 10.0;
  costs.qp_start_s = 100.0;
  costs.active_set_change_s = 1000.0;
  costs.rollout_s = 10000.0;
  ModelledStepClock clock(costs);
  EXPECT_EQ(clock.Now(), 0.0);
  for (StepWork w : {StepWork::kLinearisation, StepWork::kRiccatiStep, StepWork::kQpStart,
                     StepWork::kActiveSetChange, StepWork::kActiveSetChange, StepWork::kRollout})
    clock.Charge(w);
  EXPECT_EQ(clock.Now(), 12111.0);
  // A deadline on it is reached by the work charged, whatever the wall clock does.
  StepDeadline d(&clock, 1500.0);
  d.Charge(StepWork::kActiveSetChange);
  EXPECT_FALSE(d.Reached());
  d.Charge(StepWork::kRollout);
  EXPECT_TRUE(d.Reached());
}

TEST(SteadyStepClock, IsMonotonic) {
  SteadyStepClock clock;
  const double a = clock.Now();
  const double b = clock.Now();
  EXPECT_LE(a, b);
}

}  // namespace
}  // namespace nmpc
