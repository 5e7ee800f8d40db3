// The identification experiment's input (src/excitation.cpp) against what
// it must be: the chirp's zero crossings count the integral of its
// frequency; the PRBS is a maximum-length sequence (balanced, and its
// circular autocorrelation is -1 at every shift but 0); the pull on the
// cart subtracts gain x p; and a scenario's loop sends exactly that, with
// no controller step (scenarios/excitation.yaml on the CVODE plant).

#include <gtest/gtest.h>

#include <cmath>

#include "plant/lumped_constants.hpp"
#include "src/excitation.hpp"
#include "src/run_scenario.hpp"
#include "src/scenario.hpp"

namespace nmpc {
namespace {

TEST(Excitation, ChirpSweepsItsBandAndStopsAfterIt) {
  ExcitationConfig c;
  c.signal = ExcitationSignal::kChirp;
  c.amplitude = 0.2;
  c.start_s = 1.0;
  c.f_start_hz = 0.5;
  c.f_end_hz = 2.5;
  c.sweep_s = 10.0;
  EXPECT_EQ(ExcitationSignalValue(c, 0.99), 0.0);
  EXPECT_EQ(ExcitationSignalValue(c, 11.0), 0.0);
  EXPECT_EQ(ExcitationSignalValue(c, 30.0), 0.0);
  // Zero crossings: twice the cycles, the integral of f over the sweep
  // (0.5 + 2.5) / 2 * 10 = 15 cycles.
  int crossings = 0;
  double peak = 0.0, last = ExcitationSignalValue(c, 1.0 + 1e-4);
  for (double t = 1.0 + 2e-4; t < 11.0; t += 1e-4) {
    const double v = ExcitationSignalValue(c, t);
    if ((v > 0.0) != (last > 0.0)) ++crossings;
    peak = std::max(peak, std::abs(v));
    last = v;
  }
  EXPECT_NEAR(crossings, 30, 1);
  EXPECT_LE(peak, 0.2);
  EXPECT_GT(peak, 0.1999);
}

TEST(Excitation, PrbsIsAMaximumLengthSequence) {
  ExcitationConfig c;
  c.signal = ExcitationSignal::kPrbs;
  c.amplitude = 0.1;
  c.start_s = 0.0;
  c.bit_s = 0.1;
  std::vector<int> bits;
  for (int i = 0; i < 511; ++i) {
    const double v = ExcitationSignalValue(c, (i + 0.5) * c.bit_s);
    ASSERT_EQ(std::abs(v), 0.1) << i;
    // Held over the bit.
    ASSERT_EQ(ExcitationSignalValue(c, (i + 0.01) * c.bit_s), v) << i;
    ASSERT_EQ(ExcitationSignalValue(c, (i + 0.99) * c.bit_s), v) << i;
    bits.push_back(v > 0.0 ? 1 : -1);
  }
  EXPECT_EQ(ExcitationSignalValue(c, 511.5 * c.bit_s), 0.0);
  int sum = 0;
  for (int b : bits) sum += b;
  EXPECT_EQ(std::abs(sum), 1);  // 256 of one sign, 255 of the other
  for (int shift = 1; shift < 511; ++shift) {
    int r = 0;
    for (int i = 0; i < 511; ++i) r += bits[i] * bits[(i + shift) % 511];
    ASSERT_EQ(r, -1) << shift;
  }
}

TEST(Excitation, PullsTheCartTowardsTheCentre) {
  ExcitationConfig c;
  c.signal = ExcitationSignal::kChirp;
  c.position_gain_per_m = 0.3;
  const double t = 3.3;
  EXPECT_DOUBLE_EQ(ExcitationCommand(c, t, 0.5), ExcitationSignalValue(c, t) - 0.15);
  EXPECT_DOUBLE_EQ(ExcitationCommand(c, t, -0.2), ExcitationSignalValue(c, t) + 0.06);
  EXPECT_FALSE(IsOpenLoop(ExcitationConfig{}));
  EXPECT_TRUE(IsOpenLoop(c));
}

TEST(Excitation, TheLoopSendsItInPlaceOfTheNmpc) {
  const Scenario sc = LoadScenario("scenarios/excitation.yaml", {{"plant.model", "reference"}, {"duration_s", "4"}});
  ASSERT_TRUE(IsOpenLoop(sc.excitation));
  NmpcController controller(DeriveLumpedConstants(sc.parameters), sc.controller);
  const std::vector<LoopSample> log = RunScenarioLoop(sc, controller);
  ASSERT_EQ(log.size(), 160u);
  double largest = 0.0;
  for (size_t k = 0; k + 1 < log.size(); ++k) {
    const LoopSample& s = log[k];
    ASSERT_TRUE(s.controlled && s.open_loop) << k;
    // The loop's time is the board's microseconds, t_k to rounding.
    EXPECT_NEAR(s.control.u, ExcitationCommand(sc.excitation, s.t, s.p_measured), 1e-12) << k;
    EXPECT_EQ(s.control.sqp_iterations, 0) << k;
    EXPECT_TRUE(s.predicted_p.empty()) << k;
    // The board applies it from the next tick's report on, to the PWM's resolution.
    EXPECT_NEAR(log[k + 1].u_applied, s.control.u, 0.5 / sc.pwm_full_scale) << k;
    largest = std::max(largest, std::abs(s.control.u));
  }
  EXPECT_GT(largest, 0.1);
  EXPECT_EQ(controller.counters().steps, 0);
}

}  // namespace
}  // namespace nmpc
