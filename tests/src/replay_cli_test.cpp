// `testbench replay` as a user meets it: a virtual-time run folder replays
// to the same commands (exit 0, replay.csv, replay.json, replay.png), a
// different horizon does not (exit 1, the first differing sample named),
// and a folder that is not a run folder is bad input (exit 2).

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/src/cli_support.hpp"

namespace {

namespace fs = std::filesystem;

using Result = nmpc::test::CommandResult;

Result RunTestbench(const std::string& args) { return nmpc::test::RunCommand(TESTBENCH_BINARY, args); }

fs::path Scratch(const std::string& name) {
  return nmpc::test::FreshFolder("replay_cli_test_" + std::to_string(::getpid()) + "/" + name);
}

nlohmann::json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

// One recorded run for the tests below (the figures too: replay.png needs
// the same interpreter).
const fs::path& RecordedRun() {
  static const fs::path run = [] {
    const fs::path dir = Scratch("recorded") / "run";
    const Result r = RunTestbench("run scenarios/tip_disturbance.yaml --set duration_s=3 --set expect.hold_upright_s=0.5 --out " +
                                    dir.string());
    EXPECT_EQ(r.code, 0) << r.output;
    return dir;
  }();
  return run;
}

TEST(ReplayCli, AVirtualTimeRunReplaysToTheSameCommands) {
  const fs::path out = Scratch("same") / "replay";
  const Result r = RunTestbench("replay " + RecordedRun().string() + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("PASS: replay of"), std::string::npos) << r.output;
  const nlohmann::json j = ReadJson(out / "replay.json");
  EXPECT_EQ(j["compared"].get<long>(), 120);
  EXPECT_EQ(j["max_abs_difference"].get<double>(), 0.0);
  EXPECT_TRUE(j["first_beyond_tolerance"].is_null());
  EXPECT_TRUE(j["pass"].get<bool>());
  EXPECT_TRUE(fs::exists(out / "replay.csv"));
  EXPECT_GT(fs::file_size(out / "replay.png"), 10000u);
}

TEST(ReplayCli, AnotherHorizonDiffersAndNamesTheFirstSample) {
  const fs::path out = Scratch("horizon") / "replay";
  const Result r = RunTestbench("replay " + RecordedRun().string() +
                                " --no-figures --set controller.horizon=40 --out " + out.string());
  ASSERT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("first beyond the tolerance: sample "), std::string::npos) << r.output;
  const nlohmann::json j = ReadJson(out / "replay.json");
  EXPECT_FALSE(j["pass"].get<bool>());
  EXPECT_GT(j["max_abs_difference"].get<double>(), 1e-3);
  EXPECT_GE(j["first_beyond_tolerance"]["sample"].get<long>(), 0);
}

TEST(ReplayCli, TheDefaultFolderIsInsideTheRun) {
  const fs::path run = Scratch("default") / "run";
  fs::copy(RecordedRun(), run);
  const Result r = RunTestbench("replay " + run.string() + " --no-figures");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(run / "replay" / "replay.json"));
}

TEST(ReplayCli, NotARunFolderIsBadInput) {
  const fs::path dir = Scratch("bad");
  Result r = RunTestbench("replay " + (dir / "none").string());
  EXPECT_EQ(r.code, 2) << r.output;
  // A run folder whose log.csv is cut short.
  const fs::path run = dir / "run";
  fs::copy(RecordedRun(), run);
  std::ofstream(run / "log.csv", std::ios::app) << "1.0,2.0\n";
  r = RunTestbench("replay " + run.string() + " --no-figures");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("log.csv:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("fields, the header has"), std::string::npos) << r.output;
  // One without its scenario.
  fs::remove(run / "scenario.yaml");
  r = RunTestbench("replay " + run.string() + " --no-figures");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("scenario.yaml"), std::string::npos) << r.output;
}

TEST(ReplayCli, AnExcitationRunIsRefused) {
  // Its rows are open_loop: the NMPC did not run, there is nothing to replay.
  const fs::path run = Scratch("excitation") / "run";
  Result r = RunTestbench("run scenarios/excitation.yaml --set duration_s=1 --no-figures --out " + run.string());
  ASSERT_EQ(r.code, 0) << r.output;
  r = RunTestbench("replay " + run.string() + " --no-figures");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("open-loop"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(run / "replay")) << r.output;
}

TEST(ReplayCli, HelpDescribesIt) {
  const Result r = RunTestbench("replay --help");
  EXPECT_EQ(r.code, 0) << r.output;
  for (const char* s : {"RUN_DIR", "--out", "--set", "--tolerance", "--no-figures"}) {
    EXPECT_NE(r.output.find(s), std::string::npos) << s;
  }
}

}  // namespace
