// `testbench replay` as a user meets it: a virtual-time run folder replays
// to the same commands (exit 0, replay.csv, replay.json, replay.png), with
// lost commands too; a folder without the interval inputs up to its first
// loss, with a warning; a different horizon does not (exit 1, the first
// differing sample named); and a folder that is not a run folder, or
// whose u_intervals is malformed, is bad input (exit 2).

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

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

// log.csv's lines, header first.
std::vector<std::string> Lines(const fs::path& p) {
  std::vector<std::string> out;
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// The fields of a CSV line.
std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> out;
  for (size_t start = 0;;) {
    const size_t comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

size_t ColumnOf(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  EXPECT_NE(it, header.end()) << name;
  return static_cast<size_t>(it - header.begin());
}

// A run folder of a scenario with losses (its own expectations may pass or fail).
fs::path LossRun(const std::string& name) {
  const fs::path dir = Scratch("loss_" + name) / "run";
  const Result r = RunTestbench("run scenarios/" + name + ".yaml --no-figures --out " + dir.string());
  EXPECT_TRUE(r.code == 0 || r.code == 1) << r.output;
  return dir;
}

// What log.csv says about the run: the rows whose controller stepped, and
// the first row whose frame or command the link lost (-1: none).
struct LogFacts {
  long stepped = 0, first_loss = -1, commands_lost = 0;
};
LogFacts FactsOf(const fs::path& log) {
  const std::vector<std::string> lines = Lines(log);
  const std::vector<std::string> header = Fields(lines.at(0));
  const size_t status = ColumnOf(header, "status"), frame = ColumnOf(header, "frame_lost"),
               command = ColumnOf(header, "command_lost");
  LogFacts f;
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> v = Fields(lines[i]);
    f.stepped += v[status] != "no_frame" && v[status] != "stopped";
    f.commands_lost += v[command] == "1";
    if (f.first_loss < 0 && (v[frame] == "1" || v[command] == "1")) f.first_loss = static_cast<long>(i - 1);
  }
  return f;
}

// log.csv without its u_intervals column (the last), as the format before it.
void CutIntervalColumn(const fs::path& log) {
  std::vector<std::string> lines = Lines(log);
  ASSERT_EQ(Fields(lines.at(0)).back(), "u_intervals");
  std::ofstream out(log, std::ios::trunc);
  for (const std::string& line : lines) out << line.substr(0, line.rfind(',')) << "\n";
}

TEST(ReplayCli, FoldersWithLostCommandsReplayEveryCommandToTheBit) {
  for (const char* name : {"independent_loss", "burst_loss"}) {
    SCOPED_TRACE(name);
    const fs::path run = LossRun(name);
    const LogFacts facts = FactsOf(run / "log.csv");
    ASSERT_GT(facts.commands_lost, 0);
    const fs::path out = run.parent_path() / "replay";
    const Result r = RunTestbench("replay " + run.string() + " --tolerance 0 --no-figures --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(r.output.find("no u_intervals column"), std::string::npos) << r.output;
    const nlohmann::json j = ReadJson(out / "replay.json");
    EXPECT_EQ(j["compared"].get<long>(), facts.stepped);
    EXPECT_EQ(j["max_abs_difference"].get<double>(), 0.0);
    EXPECT_TRUE(j["first_beyond_tolerance"].is_null());
  }
}

TEST(ReplayCli, AFolderWithoutTheIntervalInputsReplaysUpToItsFirstLossAndWarns) {
  // With losses: the same commands up to the first lost frame or command,
  // then a difference (exit 1).
  const fs::path run = Scratch("old_format") / "run";
  fs::copy(LossRun("independent_loss"), run);
  const LogFacts facts = FactsOf(run / "log.csv");
  ASSERT_GE(facts.first_loss, 0);
  CutIntervalColumn(run / "log.csv");
  Result r = RunTestbench("replay " + run.string() + " --tolerance 0 --no-figures");
  ASSERT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("warning: log.csv has no u_intervals column"), std::string::npos) << r.output;
  const nlohmann::json j = ReadJson(run / "replay" / "replay.json");
  EXPECT_GT(j["first_beyond_tolerance"]["sample"].get<long>(), facts.first_loss);
  // Without: every command, with the same warning.
  const fs::path calm = Scratch("old_format_calm") / "run";
  fs::copy(RecordedRun(), calm);
  ASSERT_LT(FactsOf(calm / "log.csv").first_loss, 0);
  CutIntervalColumn(calm / "log.csv");
  r = RunTestbench("replay " + calm.string() + " --tolerance 0 --no-figures");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: log.csv has no u_intervals column"), std::string::npos) << r.output;
}

TEST(ReplayCli, AMalformedIntervalFieldIsBadInputAtItsColumn) {
  // Row 11's field replaced; the error names the line and the character
  // column of the entry at fault.
  struct Case {
    std::string field;
    size_t offset;  // of the bad entry in the field
    std::string says;
  };
  const std::string nine = "0.1;0.1;0.1;0.1;0.1;0.1;0.1;0.1;0.1";
  for (const Case& c : {Case{"0.25;x", 5, "'x' is not a finite number"}, Case{"0.25;;0.1", 5, "'' is not"},
                        Case{"nan", 0, "'nan' is not a finite number"}, Case{nine, 32, "more than 8 inputs"},
                        Case{"", 0, "no input on a row with a step"}}) {
    SCOPED_TRACE(c.field);
    const fs::path run = Scratch("malformed") / "run";
    fs::copy(RecordedRun(), run);
    std::vector<std::string> lines = Lines(run / "log.csv");
    const size_t row = 11;
    ASSERT_NE(Fields(lines.at(row)).back(), "");
    const size_t column = lines[row].rfind(',') + 2;  // 1-based, of the field
    lines[row] = lines[row].substr(0, column - 1) + c.field;
    {
      std::ofstream out(run / "log.csv", std::ios::trunc);
      for (const std::string& line : lines) out << line << "\n";
    }
    const Result r = RunTestbench("replay " + run.string() + " --no-figures");
    EXPECT_EQ(r.code, 2) << r.output;
    const std::string where = "log.csv:" + std::to_string(row + 1) + ":" + std::to_string(column + c.offset) + ": ";
    EXPECT_NE(r.output.find(where), std::string::npos) << where << "\n" << r.output;
    EXPECT_NE(r.output.find(c.says), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(run / "replay")) << r.output;
  }
}

TEST(ReplayCli, HelpDescribesIt) {
  const Result r = RunTestbench("replay --help");
  EXPECT_EQ(r.code, 0) << r.output;
  for (const char* s : {"RUN_DIR", "--out", "--set", "--tolerance", "--no-figures"}) {
    EXPECT_NE(r.output.find(s), std::string::npos) << s;
  }
}

}  // namespace
