#pragma once
// Runs a sweep's runs (or one shard's) in this process, on `jobs` threads,
// and writes the sweep folder (src/sweep_folder.hpp). Each run is
// RunScenarioLoop with a controller of its own: nothing is shared between
// runs but const tables, so the threads give the same rows as one thread.

#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "src/parallel_runs.hpp"
#include "src/sweep.hpp"
#include "src/sweep_folder.hpp"

namespace nmpc {

struct SweepOptions {
  int jobs = 0;  // 0: every core
  std::optional<ShardId> shard;
  bool figures = true;  // map.png (not for a shard: its merge draws it)
};

// Called from the main thread while the runs go (src/parallel_runs.hpp),
// counting the runs of this shard.
using SweepProgressFn = RunsProgressFn;

// The runs with index % n == k - 1: shard k of n.
std::vector<SweepRun> ShardRuns(const std::vector<SweepRun>& runs, const std::optional<ShardId>& shard);

// Every run's scenario is loaded before any runs, so that a bad value is
// an InputError (located at its axis) and no folder is made. Returns
// summary.json's document.
nlohmann::json RunSweep(const Sweep& sweep, const std::string& out_dir, const SweepOptions& options,
                        const SweepProgressFn& progress = {});

}  // namespace nmpc
