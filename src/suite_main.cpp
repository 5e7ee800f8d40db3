#include "src/suite_main.hpp"

#include <unistd.h>

#include <ctime>
#include <filesystem>
#include <mutex>

#include <fmt/format.h>

#include "render/render_video.hpp"
#include "src/exit_status.hpp"
#include "src/output_file.hpp"
#include "src/progress_line.hpp"
#include "src/suite.hpp"
#include "src/suite_report.hpp"

namespace nmpc {
namespace fs = std::filesystem;

namespace {

std::string UtcTimestamp() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &utc);
  return text;
}

std::string HostName() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "localhost";
  return name;
}

// A file the user named (--junit, the report in --out) that cannot be
// written: bad input, as a run folder that cannot be.
void WriteOutput(const std::string& path, const std::string& text) {
  try {
    if (fs::path(path).has_parent_path()) fs::create_directories(fs::path(path).parent_path());
    WriteTextFile(path, text);
  } catch (const fs::filesystem_error& e) {
    throw InputError({path, 0, 0}, "cannot write: " + e.code().message());
  }
}

}  // namespace

SuiteCommand::SuiteCommand(CLI::App& app) {
  suite_ = app.add_subcommand("suite", "Run many scenario files at once, for CI: a run folder each, JUnit XML, "
                                       "report.html");
  suite_->add_option("PATH", paths_, "Scenario files, or folders whose *.yaml files (not subfolders') are scenarios")
      ->required();
  suite_->add_option("--out", out_, "Folder of the run folders (OUT/<scenario name>) and report.html")
      ->capture_default_str();
  suite_->add_option("--jobs", jobs_, "Scenarios at once, each on a thread (default: every core)")
      ->check(CLI::Range(1, 4096));
  suite_->add_option("--junit", junit_, "Also write the results as JUnit XML to this file");
  suite_->add_flag("--no-figures", no_figures_, "Skip response.png and timing.png");
  suite_->add_flag("--video", video_, "Also render each run's video.mp4 (shown in report.html)");
  suite_->add_option("--width", width_, "Video width in pixels (even)")->check(CLI::Range(64, 7680));
  suite_->add_option("--height", height_, "Video height in pixels (even)")->check(CLI::Range(64, 4320));
  suite_->add_option("--fps", fps_, "Video frames per second")->check(CLI::Range(1, 240));
}

bool SuiteCommand::parsed() const { return suite_->parsed(); }

int SuiteCommand::Run() const {
  // Every file first: a bad one is reported with every other, and none runs.
  const std::vector<Scenario> scenarios = LoadSuite(SuiteFiles(paths_));
  SuiteOptions options;
  options.out_dir = out_;
  options.jobs = jobs_;
  options.extras.figures = !no_figures_;
  options.video = video_;
  // One video at a time: the renderer is not known to be safe on several
  // threads at once.
  auto render_lock = std::make_shared<std::mutex>();
  if (video_) {
    RenderVideoOptions video;
    video.video.width = width_;
    video.video.height = height_;
    video.video.fps = fps_;
    options.extras.after_write = [video, render_lock](const std::string& dir, const RunOutcome&) {
      const RunRecording rec = LoadRunRecording(dir);
      std::lock_guard<std::mutex> lock(*render_lock);
      RenderVideo(rec, dir + "/video.mp4", video);
    };
  }
  const std::string timestamp = UtcTimestamp();
  fmt::print(stderr, "testbench: suite of {} scenario{} -> {}\n", scenarios.size(), scenarios.size() == 1 ? "" : "s",
             out_);
  const SuiteResult result = RunSuite(scenarios, options, ProgressLine("scenarios"));

  size_t width = 8;
  for (const SuiteCaseResult& c : result.cases) width = std::max(width, c.name.size());
  for (const SuiteCaseResult& c : result.cases) {
    std::string failures;
    for (const std::string& f : FailedExpectations(c.summary)) {
      if (!failures.empty()) failures += "; ";
      failures += f;
    }
    fmt::print("  {:<4}  {:<{}}  {:>7.2f} s{}\n", c.pass ? "PASS" : "FAIL", c.name, width, c.wall_s,
               failures.empty() ? std::string() : "  " + failures);
  }
  const std::string report = (fs::path(out_) / "report.html").string();
  WriteOutput(report, SuiteReportHtml(result, out_, timestamp));
  if (!junit_.empty()) WriteOutput(junit_, SuiteJunitXml(result, timestamp, HostName()));
  const int failed = result.failed();
  fmt::print("{}: {} of {} scenarios passed, {} failed, in {:.1f} s -> {}\n", failed == 0 ? "PASS" : "FAIL",
             result.cases.size() - static_cast<size_t>(failed), result.cases.size(), failed, result.wall_s, report);
  return failed == 0 ? kExitPass : kExitFail;
}

}  // namespace nmpc
