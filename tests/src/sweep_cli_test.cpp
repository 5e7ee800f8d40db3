// `testbench sweep` and `sweep-merge` as a user meets them: precise messages
// for bad sweep files (each file in tests/sweeps/bad/ states its message on
// its first line), exit 2 and no folder; exit 0/1 by the pass rate; shards
// merged to the same bytes as the unsharded sweep; and each failing run's
// scenario.yaml reproducing that run's log.csv under `testbench run`.

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "tests/src/cli_support.hpp"

namespace {

namespace fs = std::filesystem;

using Result = nmpc::test::CommandResult;
using nmpc::test::Slurp;

Result RunTestbench(const std::string& args) { return nmpc::test::RunCommand(TESTBENCH_BINARY, args); }

fs::path Scratch(const std::string& name) { return nmpc::test::FreshFolder("sweep_cli_" + name); }

// Every file under `dir` by its relative path, with its bytes.
std::map<std::string, std::string> Tree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = Slurp(e.path());
  }
  return files;
}

TEST(SweepCli, BadFilesGetTheirMessageExitTwoAndNoFolder) {
  const fs::path scratch = Scratch("bad");
  int checked = 0;
  for (const auto& e : fs::directory_iterator("tests/sweeps/bad")) {
    std::ifstream in(e.path());
    std::string first;
    std::getline(in, first);
    const std::string prefix = "# expect: ";
    ASSERT_EQ(first.rfind(prefix, 0), 0u) << e.path();
    const std::string want = first.substr(prefix.size());
    const fs::path out = scratch / e.path().stem();
    const Result r = RunTestbench("sweep " + e.path().string() + " --out " + out.string() + " --no-figures");
    EXPECT_EQ(r.code, 2) << e.path() << "\n" << r.output;
    EXPECT_NE(r.output.find(want), std::string::npos) << e.path() << "\nwant: " << want << "\ngot:  " << r.output;
    ++checked;
  }
  EXPECT_GE(checked, 15);
  EXPECT_TRUE(fs::is_empty(scratch)) << "a bad sweep left something in " << scratch;
}

TEST(SweepCli, BadShardOptionIsBadInput) {
  const fs::path scratch = Scratch("shard_option");
  for (const char* s : {"0/2", "3/2", "1", "a/b", "1/2/3"}) {
    const Result r = RunTestbench(std::string("sweep tests/sweeps/tilt.yaml --shard ") + s + " --out " +
                                  (scratch / "x").string());
    EXPECT_EQ(r.code, 2) << s << "\n" << r.output;
  }
  EXPECT_TRUE(fs::is_empty(scratch));
}

TEST(SweepCli, FolderThatCannotBeMadeIsBadInput) {
  const Result r = RunTestbench("sweep tests/sweeps/tilt.yaml --no-figures --out /proc/no_such_place/sweep");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("/proc/no_such_place/sweep: cannot create the sweep folder:"), std::string::npos) << r.output;
}

TEST(SweepCli, DryRunCountsTheRunsAndWritesNothing) {
  const fs::path scratch = Scratch("dry_run");
  const Result r = RunTestbench("sweep scenarios/sweeps/mismatch.yaml --dry-run --out " + (scratch / "x").string());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("mismatch: 1000 runs (latin_hypercube)"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::is_empty(scratch));
}

// The unsharded sweep (figures on, two threads) and its three shards (one
// thread each), merged: the same files, byte for byte; each failing run's
// scenario.yaml reruns to the same log.csv.
class SweepFolder : public ::testing::Test {
 protected:
  // ctest runs each test of the suite as a process of its own, side by
  // side: each makes its own folder.
  static void SetUpTestSuite() {
    scratch_ = new fs::path(Scratch("folder_" + std::to_string(getpid())));
    const Result r = RunTestbench("sweep tests/sweeps/tilt.yaml --jobs 2 --out " + (*scratch_ / "whole").string());
    code_ = r.code;
    output_ = new std::string(r.output);
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*scratch_, ec);
    delete scratch_;
    delete output_;
  }
  static fs::path* scratch_;
  static std::string* output_;
  static int code_;
};
fs::path* SweepFolder::scratch_ = nullptr;
std::string* SweepFolder::output_ = nullptr;
int SweepFolder::code_ = -1;

TEST_F(SweepFolder, PassRateDecidesTheExitStatus) {
  ASSERT_EQ(code_, 0) << *output_;  // min_pass_rate 0.5
  const std::string csv = Slurp(*scratch_ / "whole/results.csv");
  int rows = 0, passed = 0;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("index,initial_state.theta_rad,r,pass,margin,failed,expect_hold_upright_s,expect_max_abs_u,expect_max_abs_p,", 0), 0u) << line;
  while (std::getline(in, line)) {
    ++rows;
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    passed += f.at(3) == "1";
    // The verdict is the expectations' on the row's own values (hold_upright_s
    // >= 1, max_abs_u <= 0.5, max_abs_p <= 0.72), and a pendulum at rest
    // upright stays there.
    const bool holds = std::stod(f.at(6)) >= 1.0 && std::stod(f.at(7)) <= 0.5 && std::stod(f.at(8)) <= 0.72;
    EXPECT_EQ(f.at(3), holds ? "1" : "0") << line;
    EXPECT_EQ(f.at(5), holds ? "" : "hold_upright_s") << line;
    if (f.at(1) == "0.0") {
      EXPECT_EQ(f.at(3), "1") << line;
    }
  }
  EXPECT_EQ(rows, 12);
  EXPECT_GT(passed, 0);
  EXPECT_LT(passed, 12);
  EXPECT_TRUE(fs::is_regular_file(*scratch_ / "whole/map.png"));
  // The same sweep needing every run to pass fails: exit 1, folder written.
  const fs::path strict = *scratch_ / "strict.yaml";
  std::string text = Slurp("tests/sweeps/tilt.yaml");
  text.replace(text.find("min_pass_rate: 0.5"), 18, "min_pass_rate: 1.0");
  text.replace(text.find("base: balance.yaml"), 18, "base: " + fs::absolute("tests/sweeps/balance.yaml").string());
  std::ofstream(strict, std::ios::trunc) << text;
  const Result r = RunTestbench("sweep " + strict.string() + " --no-figures --out " + (*scratch_ / "strict").string());
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_EQ(Slurp(*scratch_ / "strict/results.csv"), Slurp(*scratch_ / "whole/results.csv"));
}

TEST_F(SweepFolder, ShardsMergeToTheSameBytes) {
  ASSERT_EQ(code_, 0) << *output_;
  std::string dirs;
  for (int k = 1; k <= 3; ++k) {
    const fs::path d = *scratch_ / ("shard" + std::to_string(k));
    const Result r = RunTestbench("sweep tests/sweeps/tilt.yaml --jobs 1 --shard " + std::to_string(k) + "/3 --out " +
                                  d.string());
    EXPECT_LE(r.code, 1) << r.output;
    EXPECT_TRUE(fs::is_regular_file(d / "shard.json"));
    dirs += " " + d.string();
  }
  const fs::path merged = *scratch_ / "merged";
  const Result r = RunTestbench("sweep-merge" + dirs + " --out " + merged.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto whole = Tree(*scratch_ / "whole"), parts = Tree(merged);
  ASSERT_EQ(whole.size(), parts.size());
  for (const auto& [name, bytes] : whole) {
    ASSERT_TRUE(parts.count(name)) << name;
    EXPECT_TRUE(parts.at(name) == bytes) << name << " differs";
  }
  // Shards missing or given twice are bad input.
  const fs::path bad = *scratch_ / "bad_merge";
  EXPECT_EQ(RunTestbench("sweep-merge " + (*scratch_ / "shard1").string() + " " + (*scratch_ / "shard2").string() +
                         " --out " + bad.string()).code, 2);
  EXPECT_EQ(RunTestbench("sweep-merge " + (*scratch_ / "shard1").string() + " " + (*scratch_ / "shard1").string() +
                         " " + (*scratch_ / "shard2").string() + " --out " + bad.string()).code, 2);
  EXPECT_EQ(RunTestbench("sweep-merge " + (*scratch_ / "whole").string() + " --out " + bad.string()).code, 2);
  EXPECT_FALSE(fs::exists(bad));
}

TEST_F(SweepFolder, FailingRunsReproduceUnderRun) {
  ASSERT_EQ(code_, 0) << *output_;
  int reproduced = 0;
  for (const auto& e : fs::directory_iterator(*scratch_ / "whole/failing")) {
    const fs::path again = *scratch_ / ("again_" + e.path().filename().string());
    const Result r = RunTestbench("run " + (e.path() / "scenario.yaml").string() + " --no-figures --out " + again.string());
    EXPECT_EQ(r.code, 1) << r.output;  // it fails again
    EXPECT_TRUE(Slurp(again / "log.csv") == Slurp(e.path() / "log.csv")) << e.path();
    ++reproduced;
  }
  EXPECT_GE(reproduced, 3);
}

}  // namespace
