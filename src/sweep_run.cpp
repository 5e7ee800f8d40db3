#include "src/sweep_run.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "plant/lumped_constants.hpp"
#include "src/build_commit.hpp"
#include "src/output_file.hpp"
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

  const int total = static_cast<int>(mine.size());
  int jobs = options.jobs > 0 ? options.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  jobs = std::max(1, std::min(jobs, total));
  std::vector<RunResult> results(mine.size());
  std::atomic<size_t> next{0};
  std::mutex mutex;
  std::condition_variable changed;
  int done = 0, failed = 0;
  std::exception_ptr error;
  const auto worker = [&] {
    for (;;) {
      const size_t i = next.fetch_add(1);
      if (i >= mine.size()) return;
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (error) return;
      }
      try {
        results[i] = RunOne(mine[i], scenarios[static_cast<size_t>(mine[i].index)], expectation_columns, tmp);
        std::lock_guard<std::mutex> lock(mutex);
        ++done;
        failed += results[i].pass ? 0 : 1;
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
      }
      changed.notify_one();
    }
  };
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  std::vector<std::thread> threads;
  for (int t = 0; t < jobs; ++t) threads.emplace_back(worker);
  {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      const bool finished = done == total || error;
      if (progress) {
        const int d = done, f = failed;
        lock.unlock();
        progress(d, f, total, elapsed());
        lock.lock();
      }
      if (finished) break;
      changed.wait_for(lock, std::chrono::milliseconds(500));
    }
  }
  for (std::thread& t : threads) t.join();
  if (error) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    try {
      std::rethrow_exception(error);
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
