// The replay (src/replay.hpp): a fresh controller fed a run's recorded
// measurements and interval inputs reproduces the run's commands to the
// bit, through lost frames and commands, measurement faults and a
// plausibility stop; without the interval inputs only up to the first
// loss; another controller setting does not reproduce them.

#include "src/replay.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "plant/lumped_constants.hpp"
#include "src/run_scenario.hpp"

namespace nmpc {
namespace {

// log.csv's view of the rows (src/run_report.cpp writes these columns).
std::vector<LoggedSample> Logged(const std::vector<LoopSample>& log) {
  std::vector<LoggedSample> out;
  for (const LoopSample& s : log) {
    const ControlRecord& c = s.control;
    out.push_back({s.t, s.stopped ? "stopped" : s.controlled ? ToString(c.status) : "no_frame", s.p_measured,
                   s.theta_measured, s.set_point_m, c.u, c.u_in_force,
                   std::vector<double>(c.u_intervals.begin(), c.u_intervals.begin() + c.intervals),
                   s.controlled ? ToString(c.deadline) : "none"});
  }
  return out;
}

// The same without u_intervals, as a folder of the format before that
// column reads.
std::vector<LoggedSample> LoggedWithoutIntervalInputs(const std::vector<LoopSample>& log) {
  std::vector<LoggedSample> out = Logged(log);
  for (LoggedSample& s : out) s.u_intervals.reset();
  return out;
}

struct Recorded {
  Scenario sc;
  std::vector<LoopSample> log;
};

Recorded Record(const std::string& file) {
  Recorded r{LoadScenario(file), {}};
  NmpcController controller(DeriveLumpedConstants(r.sc.parameters), r.sc.controller);
  r.log = RunScenarioLoop(r.sc, controller);
  return r;
}

TEST(Replay, ReproducesEveryCommandToTheBit) {
  // packet_loss: lost frames (dt of 2 Delta); independent_loss and
  // burst_loss: lost commands ridden out on plan entries (u_in_force and
  // the interval inputs); measurement_nan: faults applied to the
  // measurement; model_mismatch: a set-point move; stuck_then_jump: the
  // plausibility stop. All from log.csv's columns.
  for (const std::string file :
       {"scenarios/tip_disturbance.yaml", "scenarios/packet_loss.yaml", "scenarios/independent_loss.yaml",
        "scenarios/burst_loss.yaml", "scenarios/model_mismatch.yaml", "scenarios/faults/measurement_nan_ekf.yaml",
        "scenarios/faults/stuck_then_jump.yaml"}) {
    SCOPED_TRACE(file);
    const Recorded rec = Record(file);
    const std::vector<ReplayFrame> frames = ReplayFramesOf(Logged(rec.log), rec.sc);
    const ReplayResult r = Replay(rec.sc, frames, 0.0, DeadlineOnModelledClock(rec.sc, false));
    long stepped = 0, lost = 0, stopped = 0;
    for (const LoopSample& s : rec.log) {
      stepped += s.controlled && !s.stopped;
      lost += !s.controlled;
      stopped += s.stopped;
    }
    EXPECT_EQ(r.compared, stepped);
    EXPECT_EQ(r.max_abs_diff, 0.0);
    EXPECT_EQ(r.first_beyond, -1);
    EXPECT_TRUE(r.pass());
    for (size_t i = 0; i < rec.log.size(); ++i) {
      if (!frames[i].stepped) continue;
      ASSERT_EQ(r.u_replayed[i], rec.log[i].control.u) << "sample " << i;
    }
    if (file.find("packet_loss") != std::string::npos) {
      EXPECT_GT(lost, 0);
    }
    if (file.find("stuck_then_jump") != std::string::npos) {
      EXPECT_GT(stopped, 0);
    }
  }
}

// Without the interval inputs (a folder of the format before u_intervals)
// the replay rebuilds them as the loop has them while every frame and
// command arrives in time: a run without a loss still replays to the bit,
// a run with losses agrees up to its first loss and differs after it.
TEST(Replay, WithoutTheIntervalInputsItAgreesUpToTheFirstLoss) {
  for (const std::string file : {"scenarios/tip_disturbance.yaml", "scenarios/packet_loss.yaml",
                                 "scenarios/independent_loss.yaml", "scenarios/burst_loss.yaml"}) {
    SCOPED_TRACE(file);
    const Recorded rec = Record(file);
    long first_loss = -1;
    for (size_t i = 0; i < rec.log.size() && first_loss < 0; ++i) {
      if (rec.log[i].frame_lost || rec.log[i].command_lost) first_loss = static_cast<long>(i);
    }
    const ReplayResult r =
        Replay(rec.sc, ReplayFramesOf(LoggedWithoutIntervalInputs(rec.log), rec.sc), 0.0, false);
    if (first_loss < 0) {
      EXPECT_TRUE(r.pass());
      continue;
    }
    EXPECT_FALSE(r.pass());
    EXPECT_GT(r.first_beyond, first_loss);
  }
}

// A run whose step deadline (on the modelled clock, as a fixed compute
// delay has it) stopped and cut off steps replays to the bit on that
// clock, and the steps it touched are counted; replayed without the
// deadline, as a wall-clock recording must be, the same steps are
// reported and the commands differ from the first of them on.
TEST(Replay, ReproducesAModelledDeadlineAndReportsItsSteps) {
  Recorded rec{LoadScenario("scenarios/swing_up.yaml"), {}};
  rec.sc.duration_s = 3.0;
  rec.sc.controller.step_deadline_s = 2e-4;
  ASSERT_TRUE(DeadlineOnModelledClock(rec.sc, false));
  NmpcController controller(DeriveLumpedConstants(rec.sc.parameters), rec.sc.controller);
  rec.log = RunScenarioLoop(rec.sc, controller);
  long stopped = 0, hit = 0, first = -1;
  for (size_t i = 0; i < rec.log.size(); ++i) {
    const ControlRecord& c = rec.log[i].control;
    if (!rec.log[i].controlled || c.deadline == DeadlineOutcome::kNone) continue;
    stopped += c.deadline == DeadlineOutcome::kStopped;
    hit += c.deadline == DeadlineOutcome::kHit;
    if (first < 0) first = static_cast<long>(i);
  }
  ASSERT_GT(stopped, 0);
  ASSERT_GT(hit, 0);
  const std::vector<ReplayFrame> frames = ReplayFramesOf(Logged(rec.log), rec.sc);

  const ReplayResult r = Replay(rec.sc, frames, 0.0, true);
  EXPECT_TRUE(r.pass());
  EXPECT_EQ(r.max_abs_diff, 0.0);
  EXPECT_TRUE(r.deadline_modelled);
  EXPECT_EQ(r.deadline_stopped, stopped);
  EXPECT_EQ(r.deadline_hit, hit);
  EXPECT_EQ(r.first_deadline, first);

  const ReplayResult without = Replay(rec.sc, frames, 0.0, false);
  EXPECT_FALSE(without.deadline_modelled);
  EXPECT_EQ(without.deadline_stopped, stopped);
  EXPECT_EQ(without.deadline_hit, hit);
  EXPECT_EQ(without.first_deadline, first);
  EXPECT_FALSE(without.pass());
  EXPECT_GE(without.first_beyond, first) << "the commands agree until the deadline first acted";
}

TEST(Replay, AnotherHorizonDiffers) {
  const Recorded rec = Record("scenarios/tip_disturbance.yaml");
  Scenario other = rec.sc;
  other.controller.horizon = 40;
  const ReplayResult r = Replay(other, ReplayFramesOf(Logged(rec.log), rec.sc), 1e-9, false);
  EXPECT_FALSE(r.pass());
  EXPECT_GE(r.first_beyond, 0);
  EXPECT_GT(r.max_abs_diff, 1e-3);
}

TEST(Replay, WithoutTheMeasurementFaultsItDiffers) {
  // The faults are part of what the controller saw: replaying the board's
  // readings without them gives other commands from the fault on.
  const Recorded rec = Record("scenarios/faults/measurement_nan_ekf.yaml");
  Scenario without = rec.sc;
  without.events.clear();
  const ReplayResult r = Replay(rec.sc, ReplayFramesOf(Logged(rec.log), without), 0.0, false);
  ASSERT_GE(r.first_beyond, 0);
  EXPECT_NEAR(rec.log[static_cast<size_t>(r.first_beyond)].t, 1.5, 1e-9);
}

}  // namespace
}  // namespace nmpc
