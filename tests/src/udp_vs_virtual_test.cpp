// The same scenario over UDP in real time (hil.NAME) and in virtual time
// (scenario.NAME): both pass their expectations, and the pendulum is
// upright for good at nearly the same time after the push; and a
// plausibility stop (faults.stuck_then_jump) is the same stop in both
// summaries. The run folders are the ones those tests wrote (ctest
// fixtures).

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace {

nlohmann::json Summary(const std::string& folder) {
  std::ifstream in(std::string(NMPC_BINARY_DIR) + "/" + folder + "/summary.json");
  EXPECT_TRUE(in) << folder;
  return in ? nlohmann::json::parse(in) : nlohmann::json{};
}

// Real time replaces the fixed 0.5 ms compute delay of virtual time by the
// measured loop delay, its jitter and the emulator's late ticks. The
// virtual run's own upright time moves over [1.95, 2.9] s when only the
// compute delay (0.3-0.8 ms) or a 0.1 ms uplink latency changes: a second
// is the width of that spread.
constexpr double kUprightCloseS = 1.0;

class UdpVsVirtual : public ::testing::TestWithParam<const char*> {};

TEST_P(UdpVsVirtual, BothPassAndTheUprightTimesAreClose) {
  const nlohmann::json udp = Summary(std::string("hil-runs/") + GetParam());
  const nlohmann::json virt = Summary(std::string("scenario-runs/") + GetParam());
  ASSERT_FALSE(udp.is_null());
  ASSERT_FALSE(virt.is_null());
  EXPECT_TRUE(udp["pass"].get<bool>());
  EXPECT_TRUE(virt["pass"].get<bool>());
  EXPECT_EQ(udp["transport"], "udp");
  const double a = udp["metrics"]["upright_since_s"].get<double>();
  const double b = virt["metrics"]["upright_since_s"].get<double>();
  EXPECT_GE(a, 0.0);
  EXPECT_NEAR(a, b, kUprightCloseS) << "udp " << a << " s, virtual " << b << " s";
}

// The swing-up is not compared: its upright time is not a smooth function of
// the loop delay (the virtual run fails its own expectations at a compute
// delay of 0.3 or 0.8 ms instead of 0.5 ms).
INSTANTIATE_TEST_SUITE_P(Hil, UdpVsVirtual, ::testing::Values("tip_disturbance"));

// The cart encoder's jump is 8000 counts in one sample (14.7 m/s); the
// cart's own motion in that sample, balancing, adds a few mm/s, which
// differs between the runs.
constexpr double kStopValueCloseMps = 0.1;

TEST(UdpVsVirtualStop, APlausibilityStopIsReportedAsInVirtualTime) {
  const nlohmann::json udp = Summary("hil-runs/stuck_then_jump");
  const nlohmann::json virt = Summary("fault-runs/stuck_then_jump");
  ASSERT_FALSE(udp.is_null());
  ASSERT_FALSE(virt.is_null());
  EXPECT_TRUE(udp["pass"].get<bool>());
  EXPECT_TRUE(virt["pass"].get<bool>());
  EXPECT_EQ(udp["transport"], "udp");
  EXPECT_EQ(udp["controller_end"], "motor_stopped");
  ASSERT_TRUE(udp.contains("plausibility"));
  const nlohmann::json& a = udp["plausibility"];
  const nlohmann::json& b = virt["plausibility"];
  EXPECT_EQ(a.size(), b.size());
  for (const auto& [key, value] : b.items()) EXPECT_TRUE(a.contains(key)) << key;
  EXPECT_EQ(a["enabled"], b["enabled"]);
  EXPECT_EQ(a["limits"], b["limits"]);
  EXPECT_TRUE(a["stopped"].get<bool>());
  EXPECT_EQ(a["reason"], "cart_speed");
  EXPECT_EQ(a["reason"], b["reason"]);
  EXPECT_EQ(a["bound"], b["bound"]);
  EXPECT_NEAR(a["t_s"].get<double>(), b["t_s"].get<double>(), 1e-9);
  EXPECT_NEAR(a["value"].get<double>(), b["value"].get<double>(), kStopValueCloseMps);
  EXPECT_NEAR(a["zero_after_s"].get<double>(), b["zero_after_s"].get<double>(), 1e-9);
  EXPECT_GE(a["stopped_samples"].get<int>(), 1);
}

}  // namespace
