// `testbench suite` as a user's CI meets it: one line a scenario and a
// total, exit 0/1 by the verdicts; the JUnit XML valid against
// tests/junit/junit.xsd (xmllint, libxml2's schema validator) and holding
// what CI servers show (a testcase a scenario with its time, a failure
// naming each failed expectation with value and limit, the run folder in
// system-out); report.html's tables; every bad file reported with every
// error at once (FILE:LINE:COL, file order), exit 2 and nothing run.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "tests/src/cli_support.hpp"

namespace {

namespace fs = std::filesystem;

using Result = nmpc::test::CommandResult;
using nmpc::test::Slurp;

Result Shell(const std::string& cmd) { return nmpc::test::RunCommand(cmd, ""); }

Result RunTestbench(const std::string& args) { return nmpc::test::RunCommand(TESTBENCH_BINARY, args); }

fs::path Scratch(const std::string& name) { return nmpc::test::FreshFolder("suite_cli_" + name); }

// xmllint's answer to an XPath expression over `file` (a number or a string).
std::string XPath(const fs::path& file, const std::string& expr) {
  const Result r = Shell("xmllint --xpath \"" + expr + "\" " + file.string());
  EXPECT_EQ(r.code, 0) << expr << "\n" << r.output;
  // xmllint ends its answer with a newline of its own.
  EXPECT_EQ(r.output.back(), '\n') << r.output;
  return r.output.substr(0, r.output.size() - 1);
}

TEST(SuiteCli, RunsEveryScenarioWritesJunitAndReportAndExitsOneOnAFailure) {
  const fs::path dir = Scratch("two");
  const fs::path junit = dir / "out" / "junit.xml";
  const Result r = RunTestbench("suite tests/suite/scenarios --no-figures --jobs 2 --out " + (dir / "out").string() +
                                " --junit " + junit.string());
  ASSERT_EQ(r.code, 1) << r.output;
  // A line a scenario, in file order, then the total.
  const size_t balance = r.output.find("  PASS  balance");
  const size_t strict = r.output.find("  FAIL  too_strict");
  ASSERT_NE(balance, std::string::npos) << r.output;
  ASSERT_NE(strict, std::string::npos) << r.output;
  EXPECT_LT(balance, strict);
  // The failed expectation with the value and limit of the run's summary.json.
  const nlohmann::json summary = nlohmann::json::parse(Slurp(dir / "out" / "too_strict" / "summary.json"));
  std::string failed_line;
  for (const nlohmann::json& e : summary["expectations"]) {
    if (e["name"] == "max_abs_p") {
      EXPECT_FALSE(e["pass"].get<bool>());
      EXPECT_GT(e["value"].get<double>(), 0.1);  // it starts 0.1 m off the centre
      failed_line = fmt::format("max_abs_p {:.6g} (limit <= {:.6g})", e["value"].get<double>(), e["limit"].get<double>());
    } else {
      EXPECT_TRUE(e["pass"].get<bool>()) << e.dump();
    }
  }
  ASSERT_EQ(failed_line.rfind("max_abs_p 0.1", 0), 0u) << failed_line;
  EXPECT_NE(r.output.find(failed_line), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("max_abs_u", strict), std::string::npos) << "a passed expectation listed\n" << r.output;
  EXPECT_NE(r.output.find("FAIL: 1 of 2 scenarios passed, 1 failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("2/2 scenarios, 1 failed"), std::string::npos) << r.output;  // the progress line
  // Each run folder, as `testbench run` writes it.
  for (const char* name : {"balance", "too_strict"}) {
    EXPECT_TRUE(fs::is_regular_file(dir / "out" / name / "log.csv")) << name;
    EXPECT_TRUE(fs::is_regular_file(dir / "out" / name / "summary.json")) << name;
  }

  // The schema first, then the content.
  const Result valid = Shell("xmllint --noout --schema tests/junit/junit.xsd " + junit.string());
  EXPECT_EQ(valid.code, 0) << valid.output;
  EXPECT_EQ(XPath(junit, "count(/testsuites/testsuite)"), "1");
  EXPECT_EQ(XPath(junit, "string(/testsuites/testsuite/@tests)"), "2");
  EXPECT_EQ(XPath(junit, "string(/testsuites/testsuite/@failures)"), "1");
  EXPECT_EQ(XPath(junit, "count(//testcase)"), "2");
  EXPECT_EQ(XPath(junit, "count(//testcase[@name='balance']/failure)"), "0");
  EXPECT_EQ(XPath(junit, "count(//testcase[@name='too_strict']/failure)"), "1");
  EXPECT_EQ(XPath(junit, "string(//testcase[@name='too_strict']/failure)"), failed_line + "\n");
  EXPECT_EQ(XPath(junit, "string(//testcase[@name='too_strict']/failure/@message)"),
            "1 expectation failed: " + failed_line);
  const std::string time = XPath(junit, "string(//testcase[@name='balance']/@time)");
  EXPECT_GT(std::stod(time), 0.0) << time;
  EXPECT_NE(XPath(junit, "string(//testcase[@name='balance']/system-out)").find((dir / "out" / "balance").string()),
            std::string::npos);

  // The report: a row a scenario, the expectations of each, no figures
  // (--no-figures), no video.
  const std::string html = Slurp(dir / "out" / "report.html");
  EXPECT_NE(html.find("<title>testbench suite: 1 of 2 passed</title>"), std::string::npos);
  EXPECT_NE(html.find("href=\"too_strict/log.csv\""), std::string::npos);
  EXPECT_NE(html.find("href=\"balance/summary.json\""), std::string::npos);
  EXPECT_EQ(html.find("<img"), std::string::npos);
  EXPECT_EQ(html.find("<video"), std::string::npos);
}

TEST(SuiteCli, TheSchemaRefusesJunitWithoutWhatCiShows) {
  // The schema is a check only if it can fail: a testcase without its time
  // and a failure without its message are refused.
  const fs::path dir = Scratch("schema");
  std::ofstream(dir / "bad.xml")
      << "<?xml version=\"1.0\"?>\n<testsuites name=\"s\" tests=\"1\" failures=\"1\" errors=\"0\" time=\"1\">"
         "<testsuite name=\"s\" tests=\"1\" failures=\"1\" errors=\"0\" skipped=\"0\" time=\"1\" "
         "timestamp=\"2026-12-17T18:00:00\" hostname=\"h\"><testcase name=\"a\" classname=\"c\">"
         "<failure type=\"expectation\">x</failure><system-out>y</system-out></testcase></testsuite></testsuites>\n";
  const Result r = Shell("xmllint --noout --schema tests/junit/junit.xsd " + (dir / "bad.xml").string());
  EXPECT_NE(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("'time' is required"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("'message' is required"), std::string::npos) << r.output;
}

TEST(SuiteCli, EveryBadFileWithEveryErrorAtOnceExitTwoAndNothingRun) {
  const fs::path dir = Scratch("bad");
  const Result r = RunTestbench("suite tests/suite/scenarios/balance.yaml tests/suite/bad --out " +
                                (dir / "out").string() + " --junit " + (dir / "junit.xml").string());
  EXPECT_EQ(r.code, 2) << r.output;
  // The folder's files in name order, each one's errors in file order.
  const std::string expected =
      "tests/suite/bad/misspelt_plant.yaml:1:1: unknown key 'duraton_s'; did you mean 'duration_s'?\n"
      "tests/suite/bad/misspelt_plant.yaml:2:1: unknown key 'plnt'; did you mean 'plant'?\n"
      "tests/suite/bad/several.yaml:3:1: unknown key 'controler'; did you mean 'controller'?\n"
      "tests/suite/bad/several.yaml:5:13: 'duration_s' = -1 is out of range (0, 3600]\n"
      "tests/suite/bad/several.yaml:7:18: 'timing.compute_delay' = 'fixd' is not one of: fixed, measured; "
      "did you mean 'fixed'?\n"
      "tests/suite/bad/several.yaml:8:20: 'timing.physics_rate_hz' must be a number, got 'ten'\n"
      "tests/suite/bad/several.yaml:11:14: 'expect.max_abs_p' = -2 is out of range [0, inf]\n";
  EXPECT_EQ(r.output, expected);
  EXPECT_FALSE(fs::exists(dir / "out"));
  EXPECT_FALSE(fs::exists(dir / "junit.xml"));
}

TEST(SuiteCli, APathThatIsNoScenarioIsBadInput) {
  const fs::path dir = Scratch("no_such");
  const Result r = RunTestbench("suite tests/suite/no_such.yaml tests/suite --out " + (dir / "out").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("tests/suite/no_such.yaml: no such scenario file or folder"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("tests/suite: no scenario files (*.yaml) in this folder"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

}  // namespace
