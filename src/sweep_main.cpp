#include "src/sweep_main.hpp"

#include <cstdio>
#include <filesystem>

#include <fmt/format.h>

#include "plant/input_error.hpp"
#include "src/exit_status.hpp"
#include "src/progress_line.hpp"
#include "src/sweep.hpp"
#include "src/sweep_run.hpp"

namespace nmpc {
namespace {

int Report(const nlohmann::json& s, const std::string& out) {
  fmt::print("  runs {}, passed {}, failed {}: pass rate {:.4g} (Wilson 95 % [{:.4g}, {:.4g}]), needed {:.4g}\n",
             s["runs"].get<int>(), s["passed"].get<int>(), s["failed"].get<int>(), s["pass_rate"].get<double>(),
             s["pass_rate_wilson95"]["lo"].get<double>(), s["pass_rate_wilson95"]["hi"].get<double>(),
             s["min_pass_rate"].get<double>());
  const bool pass = s["pass"].get<bool>();
  fmt::print("{}: {} -> {}\n", pass ? "PASS" : "FAIL", s["sweep"].get<std::string>(), out);
  return pass ? kExitPass : kExitFail;
}

}  // namespace

SweepCommands::SweepCommands(CLI::App& app) {
  sweep_ = app.add_subcommand("sweep", "Run a sweep file: a base scenario over varied keys (docs/sweep.md)");
  sweep_->add_option("SWEEP", file_, "Sweep YAML file (format: docs/sweep.md)")->required();
  sweep_->add_option("--out", out_, "Sweep folder to write (default runs/<sweep name>)");
  sweep_->add_option("--jobs", jobs_, "Runs at once, each on a thread (default: every core)")->check(CLI::Range(1, 4096));
  sweep_->add_option("--shard", shard_, "Run only shard K of N (1 <= K <= N): the runs with index % N == K - 1")
      ->type_name("K/N");
  sweep_->add_flag("--no-figures", no_figures_, "Skip map.png");
  sweep_->add_flag("--dry-run", dry_run_, "Check the file and every run's scenario, print the number of runs, run none");
  merge_ = app.add_subcommand("sweep-merge", "Merge the shard folders of one sweep into its sweep folder");
  merge_->add_option("DIR", dirs_, "Shard folders (testbench sweep --shard K/N), every K once")->required();
  merge_->add_option("--out", out_, "Sweep folder to write")->required();
  merge_->add_flag("--no-figures", no_figures_, "Skip map.png");
}

bool SweepCommands::parsed() const { return sweep_->parsed() || merge_->parsed(); }

int SweepCommands::Run() const { return sweep_->parsed() ? Sweep() : Merge(); }

int SweepCommands::Sweep() const {
  SweepOptions options;
  options.jobs = jobs_;
  options.figures = !no_figures_;
  if (!shard_.empty()) {
    int k = 0, n = 0;
    char tail = 0;
    if (std::sscanf(shard_.c_str(), "%d/%d%c", &k, &n, &tail) != 2 || n < 1 || k < 1 || k > n) {
      fmt::print(stderr, "--shard {}: expected K/N with 1 <= K <= N\n", shard_);
      return kExitBadInput;
    }
    options.shard = ShardId{k, n};
  }
  const nmpc::Sweep sweep = LoadSweep(file_);
  if (dry_run_) {
    const std::vector<SweepRun> runs = DesignRuns(sweep);
    for (const SweepRun& r : runs) LoadSweepRun(sweep, r);
    fmt::print("{}: {} runs ({})\n", sweep.name, runs.size(), ToString(sweep.design));
    return kExitPass;
  }
  const std::string out = out_.empty() ? (std::filesystem::path("runs") / sweep.name).string() : out_;
  const size_t runs = DesignRuns(sweep).size();
  fmt::print(stderr, "testbench: sweep {}: {} runs ({}){}\n", sweep.name, runs, ToString(sweep.design),
             options.shard ? fmt::format(", shard {}/{}", options.shard->k, options.shard->n) : std::string());
  const nlohmann::json s = RunSweep(sweep, out, options, ProgressLine("runs"));
  return Report(s, out);
}

int SweepCommands::Merge() const {
  const nlohmann::json s = MergeSweepShards(dirs_, out_, !no_figures_);
  return Report(s, out_);
}

}  // namespace nmpc
