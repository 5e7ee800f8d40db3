// The simulated link against its distributions, and the device watchdog in
// the closed loop.

#include "src/sim_link.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "plant/reference_plant.hpp"
#include "src/closed_loop.hpp"
#include "tests/plant/contract_expect.hpp"

namespace nmpc {
namespace {

TEST(SimulatedLink, LossRateAndLatencyDistributionsMatchTheirDefinitions) {
  LinkConfig c;
  c.uplink = {0.003, LinkDirection::Jitter::kUniform, 0.002, 0.1};
  c.downlink = {0.001, LinkDirection::Jitter::kExponential, 0.0005, 0.0};
  SimulatedLink link(c, 42);
  const int n = 200000;
  int lost = 0;
  double up_sum = 0.0, up_min = 1.0, up_max = 0.0, down_sum = 0.0;
  int up_n = 0;
  for (int i = 0; i < n; ++i) {
    const double u = link.Uplink();
    const double d = link.Downlink();
    ASSERT_GE(d, 0.001);  // never lost, never faster than the fixed part
    down_sum += d;
    if (u < 0.0) { ++lost; continue; }
    up_sum += u; ++up_n;
    up_min = std::min(up_min, u);
    up_max = std::max(up_max, u);
  }
  // Binomial: sd of the rate is sqrt(0.1 * 0.9 / n) = 6.7e-4; allow 5 sd.
  EXPECT_NEAR(static_cast<double>(lost) / n, 0.1, 5 * 6.7e-4);
  EXPECT_GE(up_min, 0.003);
  EXPECT_LE(up_max, 0.005);
  EXPECT_NEAR(up_sum / up_n, 0.004, 2e-5);               // uniform mean
  EXPECT_NEAR(down_sum / n, 0.001 + 0.0005, 1e-5);       // exponential mean
}

// The Gilbert-Elliott channel against its own definition: the chain's
// stationary share of the bad state p_gb / (p_gb + p_bg), geometric bursts of
// mean 1 / p_bg, and the good state's independent loss; other draws of the
// run as without it.
TEST(SimulatedLink, BurstLossMatchesTheGilbertElliottChain) {
  LinkConfig c;
  c.downlink.latency_s = 0.002;
  c.downlink.jitter = LinkDirection::Jitter::kUniform;
  c.downlink.jitter_s = 0.001;
  c.downlink.burst = {true, 0.0625, 0.25, 1.0};
  const int n = 400000;
  auto measure = [&](const LinkConfig& config, double* mean_run) {
    SimulatedLink link(config, 7);
    long lost = 0, runs = 0, run = 0;
    for (int i = 0; i < n; ++i) {
      if (link.Downlink() < 0.0) {
        ++lost;
        ++run;
      } else if (run > 0) {
        ++runs;
        run = 0;
      }
    }
    *mean_run = static_cast<double>(lost) / static_cast<double>(runs);
    return static_cast<double>(lost) / n;
  };
  // Everything lost in the bad state, nothing in the good one: the losses
  // are the bad state's 20 %, in geometric runs of mean 4 (standard error
  // of the mean about 0.025).
  double mean_run = 0.0;
  EXPECT_NEAR(measure(c, &mean_run), 0.0625 / (0.0625 + 0.25), 0.01);
  EXPECT_NEAR(mean_run, 4.0, 0.15);
  // The good state loses with loss_probability: 2 % of its 80 % more.
  LinkConfig good_loss = c;
  good_loss.downlink.loss_probability = 0.02;
  EXPECT_NEAR(measure(good_loss, &mean_run), 0.2 + 0.8 * 0.02, 0.01);
  // loss_in_bad = 0: nothing lost in the bad state, and every delay as
  // without the chain (its draws are a stream of their own).
  LinkConfig quiet = c, none = c;
  quiet.downlink.loss_probability = 0.0;
  quiet.downlink.burst.loss_in_bad = 0.0;
  none.downlink.loss_probability = 0.0;
  none.downlink.burst = BurstLoss{};
  SimulatedLink a(quiet, 9), b(none, 9);
  for (int i = 0; i < 1000; ++i) {
    ASSERT_EQ(a.Uplink(), b.Uplink());
    ASSERT_EQ(a.Downlink(), b.Downlink());
  }
  LinkConfig never = c;
  never.downlink.burst.p_bad_good = 0.0;
  EXPECT_CONTRACT_VIOLATION(SimulatedLink(never, 1), "SimulatedLink: the downlink's burst probabilities");
}

TEST(SimulatedLink, SameSeedSameDraws) {
  LinkConfig c;
  c.uplink = {0.002, LinkDirection::Jitter::kUniform, 0.001, 0.2};
  SimulatedLink a(c, 5), b(c, 5), other(c, 6);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const double x = a.Uplink();
    EXPECT_EQ(x, b.Uplink());
    differs = differs || x != other.Uplink();
  }
  EXPECT_TRUE(differs);
}

// The controller on the reference plant from a tilted rest state, through `o`.
std::vector<LoopSample> RunTilted(double theta0, const LoopOptions& o, const NmpcConfig& config = NmpcConfig{}) {
  const LumpedConstants lc = DeriveLumpedConstants(PhysicalParameters{});
  NmpcController ctl(lc, config);
  ReferencePlant plant(lc);
  State x0;
  x0 << 0.0, theta0, 0.0, 0.0;
  plant.Reset(x0);
  EncoderPair enc{QuadratureEncoder(4096, 0.03), QuadratureEncoder(4096)};
  enc.cart.Reset(0.0);
  enc.pendulum.Reset(theta0);
  return RunClosedLoop(plant, enc, ctl, o);
}

TEST(ClosedLoopWatchdog, ZeroesThePwmWhenCommandsStopArriving) {
  LoopOptions o;
  o.duration_s = 1.0;
  o.link.downlink.loss_probability = 0.999999;  // (practically) every command is lost
  o.watchdog_timeout_s = 0.1;
  const std::vector<LoopSample> log = RunTilted(0.3, o);  // tilted: the controller commands a large u
  for (const LoopSample& s : log) {
    EXPECT_EQ(s.u_applied, 0.0);  // nothing ever arrived
    if (s.t >= 0.1) {
      EXPECT_TRUE(s.watchdog) << s.t;
    }
  }
}

// The plan buffer in the closed loop, from the link's own arrival times: at
// tick k the newest command to have arrived answers frame a; through tick
// a + 1 its first input is on the motor, and from tick a + K on (K >= 2) the
// plan has run out and the motor is at zero. With K = 1 that is every tick
// after a + 1 without a newer answer.
void ExpectThePlanBuffer(int k_sent, int* held, int* run_out) {
  LoopOptions o;
  o.duration_s = 0.5;
  o.watchdog_timeout_s = 0.3;  // longer than any plan: only the plan decides
  o.link.uplink.loss_probability = 0.5;  // many samples without a new command
  o.seed = 3;
  NmpcConfig config;
  config.plan_inputs_sent = k_sent;
  const std::vector<LoopSample> log = RunTilted(0.2, o, config);
  const double fs = o.pwm_full_scale;
  const auto run_out_at = static_cast<size_t>(std::max(k_sent, 2));
  for (size_t k = 1; k < log.size(); ++k) {
    // The newest answer to have arrived before t_k (the one at t_k itself
    // comes after the tick).
    long a = -1;
    for (size_t j = 0; j < k; ++j)
      if (log[j].command_arrived && log[j].t + log[j].loop_delay_s < log[k].t) a = static_cast<long>(j);
    if (a < 0 || log[k].watchdog) continue;
    const auto gap = k - static_cast<size_t>(a);
    if (gap == 1) {
      const double u = static_cast<double>(std::lround(log[static_cast<size_t>(a)].control.u * fs)) / fs;
      EXPECT_EQ(log[k].u_applied, u) << log[k].t;
    } else if (gap >= run_out_at) {
      EXPECT_EQ(log[k].u_applied, 0.0) << log[k].t;
      ++*run_out;
    } else {
      ++*held;
    }
  }
}

TEST(ClosedLoopPlanBuffer, APlanOfOneInputHoldsZeroAfterAMissingAnswer) {
  int held = 0, run_out = 0;
  ExpectThePlanBuffer(1, &held, &run_out);
  EXPECT_EQ(held, 0);
  EXPECT_GT(run_out, 5);
}

TEST(ClosedLoopPlanBuffer, APlanOfFourRunsOutAfterFourTicks) {
  int held = 0, run_out = 0;
  ExpectThePlanBuffer(4, &held, &run_out);
  EXPECT_GT(held, 5);  // ticks 2 and 3 after an answer: entries of the plan
}

// No automatic resume: once tripped, the board holds 0 to the end while the
// controller's policy is never to re-arm, though commands keep arriving; with
// rearm_after_frames = 1 it is armed again by the first frame that reports
// the trip, and applies the command that follows the ARM.
TEST(ClosedLoopWatchdog, StaysAtZeroUntilTheControllerReArms) {
  LoopOptions o;
  o.duration_s = 0.5;
  o.watchdog_timeout_s = 0.06;
  o.link.uplink.loss_probability = 0.5;
  o.seed = 3;
  const std::vector<LoopSample> never = RunTilted(0.2, o);
  size_t first_trip = never.size();
  for (size_t k = 0; k < never.size(); ++k) {
    if (never[k].watchdog && first_trip == never.size()) first_trip = k;
    if (k >= first_trip) {
      EXPECT_TRUE(never[k].watchdog) << never[k].t;
      EXPECT_EQ(never[k].u_applied, 0.0) << never[k].t;
    }
  }
  ASSERT_LT(first_trip + 4, never.size());
  o.rearm_after_frames = 1;
  const std::vector<LoopSample> rearmed = RunTilted(0.2, o);
  int resumed = 0;
  for (size_t k = 0; k + 1 < rearmed.size(); ++k) {
    // A frame that reports the trip gets an ARM and a command; when that
    // command arrives, the next sample has it on the motor.
    if (rearmed[k].watchdog && rearmed[k].controlled && !rearmed[k].command_lost) {
      const double fs = o.pwm_full_scale;
      EXPECT_FALSE(rearmed[k + 1].watchdog && rearmed[k + 1].controlled) << rearmed[k].t;
      EXPECT_EQ(rearmed[k + 1].u_applied, static_cast<double>(std::lround(rearmed[k].control.u * fs)) / fs)
          << rearmed[k].t;
      ++resumed;
    }
  }
  EXPECT_GT(resumed, 0);
}

TEST(SimulatedLink, ContractsAtConstruction) {
  LinkConfig c;
  c.uplink.loss_probability = 1.5;
  EXPECT_CONTRACT_VIOLATION(SimulatedLink(c, 1), "SimulatedLink: the uplink's loss 1.5, .* must be in \\[0, 1\\]");
  c = LinkConfig{};
  c.downlink.latency_s = -0.001;
  EXPECT_CONTRACT_VIOLATION(SimulatedLink(c, 1), "SimulatedLink: the downlink's latency -0.001 s");
  c = LinkConfig{};
  c.downlink.corrupt_probability = NAN;
  EXPECT_CONTRACT_VIOLATION(SimulatedLink(c, 1), "the downlink's loss 0, duplicate 0, reorder 0 and corrupt nan");
}

}  // namespace
}  // namespace nmpc
