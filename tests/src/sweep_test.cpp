// The sweep's designs against their definitions: a grid is every
// combination in row-major order, a Latin hypercube has exactly one point
// in each stratum of each axis, the quantiles are those of the named
// distributions; the Wilson interval against published values; a run's
// scenario is the base with --set applied.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "src/scenario.hpp"
#include "src/sweep.hpp"
#include "src/sweep_folder.hpp"

namespace nmpc {
namespace {

namespace fs = std::filesystem;

const std::string kDir = "tests/sweeps/";

Sweep FromText(const std::string& text) { return ParseSweep(text, kDir + "inline.yaml"); }

TEST(Sweep, GridIsEveryCombinationFirstAxisSlowest) {
  const Sweep sw = FromText(
      "base: balance.yaml\n"
      "vary:\n"
      "  - key: seed\n    values: [1, 2, 3]\n"
      "  - key: controller.r\n    range: {from: 0.1, to: 0.3, step: 0.1}\n");
  const std::vector<SweepRun> runs = DesignRuns(sw);
  ASSERT_EQ(runs.size(), 9u);
  const std::vector<std::string> r = {"0.1", "0.2", "0.3"};
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(runs[static_cast<size_t>(i)].index, i);
    EXPECT_EQ(runs[static_cast<size_t>(i)].values[0], std::to_string(1 + i / 3));
    EXPECT_EQ(runs[static_cast<size_t>(i)].values[1], r[static_cast<size_t>(i % 3)]);
  }
}

TEST(Sweep, RangeIncludesItsEndOnTheGrid) {
  const Sweep sw = FromText("base: balance.yaml\nvary:\n  - key: controller.r\n    range: {from: 0.7, to: 1.3, step: 0.1}\n");
  const std::vector<SweepRun> runs = DesignRuns(sw);
  ASSERT_EQ(runs.size(), 7u);
  for (size_t i = 0; i < runs.size(); ++i) EXPECT_DOUBLE_EQ(std::stod(runs[i].values[0]), 0.7 + 0.1 * static_cast<double>(i));
  EXPECT_EQ(runs.back().values[0], "1.3");
}

TEST(Sweep, LatinHypercubePutsOnePointInEachStratumOfEachAxis) {
  for (int n : {1, 7, 50, 200}) {
    const auto points = LatinHypercube(n, 3, 42);
    ASSERT_EQ(points.size(), static_cast<size_t>(n));
    for (size_t j = 0; j < 3; ++j) {
      std::vector<int> count(static_cast<size_t>(n), 0);
      for (const auto& p : points) {
        ASSERT_GT(p[j], 0.0);
        ASSERT_LT(p[j], 1.0);
        ++count[static_cast<size_t>(std::floor(p[j] * n))];
      }
      for (int c : count) EXPECT_EQ(c, 1) << "n " << n << " axis " << j;
    }
  }
}

TEST(Sweep, LatinHypercubeOfADistributionStratifiesItsQuantiles) {
  // log-uniform on [0.01, 1]: the logs' strata, one value each.
  const Sweep sw = FromText(
      "base: balance.yaml\ndesign: latin_hypercube\nsamples: 20\nseed: 5\n"
      "vary:\n  - key: controller.r\n    distribution: {type: log_uniform, low: 0.01, high: 1}\n");
  std::vector<int> count(20, 0);
  for (const SweepRun& r : DesignRuns(sw)) {
    const double u = (std::log(std::stod(r.values[0])) - std::log(0.01)) / (std::log(1.0) - std::log(0.01));
    ++count[static_cast<size_t>(std::floor(u * 20))];
  }
  for (int c : count) EXPECT_EQ(c, 1);
}

TEST(Sweep, DesignsAreDeterministicAndSeeded) {
  EXPECT_EQ(LatinHypercube(30, 2, 7), LatinHypercube(30, 2, 7));
  EXPECT_NE(LatinHypercube(30, 2, 7), LatinHypercube(30, 2, 8));
  EXPECT_EQ(RandomPoints(30, 2, 7), RandomPoints(30, 2, 7));
  EXPECT_NE(RandomPoints(30, 2, 7), RandomPoints(30, 2, 8));
  // The axes' streams differ.
  const auto p = RandomPoints(30, 2, 7);
  EXPECT_NE(p[0][0], p[0][1]);
}

TEST(Sweep, RandomUniformDrawsHaveTheUniformMeanAndVariance) {
  const auto p = RandomPoints(20000, 1, 3);
  double mean = 0.0, var = 0.0;
  for (const auto& x : p) mean += x[0];
  mean /= 20000.0;
  for (const auto& x : p) var += (x[0] - mean) * (x[0] - mean);
  var /= 19999.0;
  // Standard errors: sqrt(1/12/n) = 0.002 for the mean, about 0.0006 for the variance.
  EXPECT_NEAR(mean, 0.5, 0.008);
  EXPECT_NEAR(var, 1.0 / 12.0, 0.0025);
}

TEST(Sweep, NormalQuantileInvertsTheNormalCdf) {
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-14);
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(NormalQuantile(0.001), -3.090232306167813, 1e-13);
  for (double u : {1e-12, 1e-6, 0.01, 0.02425, 0.1, 0.3, 0.7, 0.9, 0.97575, 0.999, 1 - 1e-9}) {
    const double x = NormalQuantile(u);
    EXPECT_NEAR(0.5 * std::erfc(-x / std::sqrt(2.0)), u, 1e-15 + 1e-13 * std::min(u, 1 - u)) << u;
  }
}

TEST(Sweep, WilsonIntervalMatchesPublishedValues) {
  // Newcombe (1998), Table I: 81/263 -> 0.2553-0.3662; 15/148 -> 0.0624-0.1605;
  // 0/20 -> 0-0.1611; 1/29 -> 0.0061-0.1718.
  const struct {
    int k, n;
    double lo, hi;
  } cases[] = {{81, 263, 0.2553, 0.3662}, {15, 148, 0.0624, 0.1605}, {0, 20, 0.0, 0.1611}, {1, 29, 0.0061, 0.1718}};
  for (const auto& c : cases) {
    const Interval w = Wilson95(c.k, c.n);
    EXPECT_NEAR(w.lo, c.lo, 5e-5) << c.k << "/" << c.n;
    EXPECT_NEAR(w.hi, c.hi, 5e-5) << c.k << "/" << c.n;
  }
  const Interval all = Wilson95(10, 10);
  EXPECT_DOUBLE_EQ(all.hi, 1.0);
}

TEST(Sweep, RunScenarioIsTheBaseWithSetApplied) {
  const Sweep sw = LoadSweep(kDir + "tilt.yaml");
  const std::vector<SweepRun> runs = DesignRuns(sw);
  ASSERT_EQ(runs.size(), 12u);
  const SweepRun& run = runs[7];  // theta 0.5, r x1.0
  const Scenario sc = LoadSweepRun(sw, run);
  const Scenario by_set = LoadScenario(kDir + "balance.yaml", RunOverrides(sw, run));
  EXPECT_EQ(ResolvedScenarioYaml(sc), ResolvedScenarioYaml(by_set));
  EXPECT_EQ(sc.initial_state[1], 0.5);
  EXPECT_EQ(sc.controller.r, 0.1 * 1.0);  // the base's r (the default) times the factor
  EXPECT_EQ(LoadSweepRun(sw, runs[6]).controller.r, 0.1 * 0.5);
  EXPECT_EQ(sc.name, "tilt_00007");
}

TEST(Sweep, PlantOverrideKeysReachThePlantOnly) {
  const Sweep sw = LoadSweep("scenarios/sweeps/pendulum_mass.yaml");
  const std::vector<SweepRun> runs = DesignRuns(sw);
  ASSERT_EQ(runs.size(), 28u);
  const Scenario sc = LoadSweepRun(sw, runs[0]);  // mass x0.7, latency 0
  EXPECT_EQ(sc.plant_parameters.pendulum.rod_mass_kg, 0.7 * sc.parameters.pendulum.rod_mass_kg);
  EXPECT_EQ(sc.plant_parameters.pendulum.tip_mass_kg, 0.7 * sc.parameters.pendulum.tip_mass_kg);
  EXPECT_EQ(sc.parameters.pendulum.rod_mass_kg, 0.12);  // the controller keeps the file's value
}

TEST(Sweep, ResolvedSweepGivesTheSameRuns) {
  for (const std::string& f : {kDir + "tilt.yaml", std::string("scenarios/sweeps/pendulum_mass.yaml")}) {
    const Sweep sw = LoadSweep(f);
    const Sweep again = ParseSweep(ResolvedSweepYaml(sw), kDir + "resolved.yaml");
    ASSERT_EQ(DesignRuns(sw).size(), DesignRuns(again).size());
    for (size_t i = 0; i < DesignRuns(sw).size(); ++i) {
      EXPECT_EQ(RunOverrides(sw, DesignRuns(sw)[i])[0].value, RunOverrides(again, DesignRuns(again)[i])[0].value);
    }
    EXPECT_EQ(ResolvedSweepYaml(sw), ResolvedSweepYaml(again));
  }
}

TEST(Sweep, SummaryCountsAndRanksTheRows) {
  const Sweep sw = FromText("base: balance.yaml\nvary:\n  - key: seed\n    values: [1, 2, 3, 4]\nexpect:\n  min_pass_rate: 0.5\n");
  const std::string header = "index,seed,pass,margin,failed,expect_max_abs_u,max_abs_u";
  const std::vector<std::string> rows = {"0,1,1,0.5,,0.25,0.25", "1,2,0,-0.2,max_abs_u,0.6,0.6",
                                         "2,3,1,0.1,,0.45,0.45", "3,4,0,-0.2,max_abs_u hold_upright_s,0.6,0.6"};
  const nlohmann::json s = SweepSummary(sw, header, rows, "abc");
  EXPECT_EQ(s["runs"], 4);
  EXPECT_EQ(s["passed"], 2);
  EXPECT_EQ(s["pass_rate"], 0.5);
  EXPECT_EQ(s["pass"], true);
  EXPECT_EQ(s["worst_runs"][0]["index"], 1);  // ties by index
  EXPECT_EQ(s["worst_runs"][1]["index"], 3);
  EXPECT_EQ(s["worst_runs"][1]["failed"], nlohmann::json({"max_abs_u", "hold_upright_s"}));
  EXPECT_EQ(s["worst_runs"][2]["index"], 2);
  EXPECT_EQ(s["metrics"]["max_abs_u"]["min"], 0.25);
  EXPECT_DOUBLE_EQ(s["metrics"]["max_abs_u"]["median"].get<double>(), 0.525);
  EXPECT_EQ(s["metrics"]["max_abs_u"]["max"], 0.6);
}

TEST(Sweep, CsvFieldsRoundTrip) {
  EXPECT_EQ(SplitCsvLine("1,\"a,b\",\"say \"\"hi\"\"\",,x"),
            (std::vector<std::string>{"1", "a,b", "say \"hi\"", "", "x"}));
}

}  // namespace
}  // namespace nmpc
