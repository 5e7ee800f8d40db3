#include "src/sweep_run.hpp"

#include <algorithm>
#include <filesystem>

#include <fmt/format.h>

#include "plant/lumped_constants.hpp"
#include "src/build_commit.hpp"
#include "src/output_file.hpp"
#include "src/parallel_runs.hpp"
#include "src/run_report.hpp"
#include "src/run_scenario.hpp"

namespace nmpc {
namespace fs = std::filesystem;
using nlohmann::json;

std::vector<SweepRun> ShardRuns(const std::vector<SweepRun>& runs, const std::optional<ShardId>& shard) {
  if (!shard) return runs;
  std::vector<SweepRun> mine;
  for (const SweepRun& r : runs) {
    if (r.index % shard->n == shard->k - 1) mine.push_back(r);
  }
  return mine;
}

namespace {

struct RunResult {
  std::string row;
  bool pass = false;
};

// One run in virtual time; a failing run's scenario.yaml and log.csv go to
// failing/run_NNNNN/ in `tmp`.
RunResult RunOne(const SweepRun& run, const Scenario& sc,
                 const std::vector<std::string>& expectation_columns, const fs::path& tmp) {
  NmpcController controller(DeriveLumpedConstants(sc.parameters), sc.controller);
  const std::vector<LoopSample> log = RunScenarioLoop(sc, controller);
  // results.csv has no prediction error but the expectations': the
  // standard horizons would be work for nothing.
  const RunMetrics metrics = ComputeMetrics(log, sc, {.standard_prediction_horizons = false});
  bool pass = false;
  const json summary = MakeSummary(sc, metrics, &pass);
  long iterations = 0, steps = 0;
  for (size_t i = 0; i < metrics.sqp_iteration_counts.size(); ++i) {
    iterations += static_cast<long>(i) * metrics.sqp_iteration_counts[i];
    steps += metrics.sqp_iteration_counts[i];
  }
  RunResult r;
  r.row = ResultsRow(run, summary, steps > 0 ? static_cast<double>(iterations) / static_cast<double>(steps) : 0.0,
                     expectation_columns, &r.pass);
  if (!r.pass) {
    const fs::path dir = tmp / "failing" / fmt::format("run_{:05d}", run.index);
    fs::create_directories(dir);
    WriteTextFile((dir / "scenario.yaml").string(), ResolvedScenarioYaml(sc));
    WriteLogCsv((dir / "log.csv").string(), log);
  }
  return r;
}

}  // namespace

json RunSweep(const Sweep& sweep, const std::string& out_dir, const SweepOptions& options,
              const SweepProgressFn& progress) {
  const std::vector<SweepRun> all = DesignRuns(sweep);
  // Every run's scenario, before anything runs: a value the scenario
  // refuses is bad input, whichever shard would have run it.
  std::vector<Scenario> scenarios;
  scenarios.reserve(all.size());
  for (const SweepRun& r : all) scenarios.push_back(LoadSweepRun(sweep, r));
  const std::vector<std::string> expectation_columns = ExpectationColumns(scenarios);
  const std::vector<SweepRun> mine = ShardRuns(all, options.shard);

  const fs::path target(out_dir);
  const fs::path tmp = TemporaryBeside(target, "tmp");
  try {
    if (target.has_parent_path()) fs::create_directories(target.parent_path());
    fs::create_directories(tmp / "failing");
  } catch (const fs::filesystem_error& e) {
    throw InputError({out_dir, 0, 0}, "cannot create the sweep folder: " + e.code().message());
  }

  std::vector<RunResult> results(mine.size());
  try {
    RunInParallel(
        mine.size(), options.jobs,
        [&](size_t i) {
          results[i] = RunOne(mine[i], scenarios[static_cast<size_t>(mine[i].index)], expectation_columns, tmp);
          return results[i].pass;
        },
        progress);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    try {
      throw;
    } catch (const WriteError& e) {
      throw InputError({out_dir, 0, 0}, fmt::format("cannot write the sweep folder: {}: {}", e.path(), e.reason()));
    } catch (const fs::filesystem_error& e) {
      throw InputError({out_dir, 0, 0}, fmt::format("cannot write the sweep folder: {}", e.code().message()));
    }
  }
  std::vector<std::string> rows;
  for (const RunResult& r : results) rows.push_back(r.row);
  return FinishSweepFolder(sweep, ResolvedSweepYaml(sweep), ResultsHeader(sweep, expectation_columns), rows,
                           BuildCommit(), options.shard, static_cast<int>(all.size()), options.figures, tmp.string(),
                           out_dir);
}

}  // namespace nmpc
