#pragma once
// What a sweep leaves behind (docs/sweep.md): sweep.yaml (the resolved
// sweep), results.csv (one row a run), summary.json (the pass rate with its
// Wilson interval, the worst runs, each column's min/median/max), map.png,
// failing/run_NNNNN/ (scenario.yaml and log.csv of every failing run), and
// for a shard shard.json. The folder is built under a temporary name beside
// its target and renamed when complete, as a run folder is.

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "src/scenario.hpp"
#include "src/sweep.hpp"

namespace nmpc {

// The columns of results.csv after index, the axes, pass, margin and
// failed: each expectation's value (expect_NAME) the runs have, then the
// metrics (all deterministic: no wall-clock times).
std::vector<std::string> ExpectationColumns(const std::vector<Scenario>& runs);
const std::vector<std::string>& MetricColumns();
std::string ResultsHeader(const Sweep& sweep, const std::vector<std::string>& expectation_columns);

// One run's row of results.csv (without its newline) from its scenario's
// summary (MakeSummary); `pass` is the run's verdict.
std::string ResultsRow(const SweepRun& run, const nlohmann::json& summary, double sqp_iterations_mean,
                       const std::vector<std::string>& expectation_columns, bool* pass);

struct ShardId {
  int k = 1, n = 1;  // shard k of n, 1 <= k <= n
};

// The rest of the sweep folder in `tmp` (where failing/ already is): the
// files from the rows (in index order), then the rename to `out_dir`.
// Returns summary.json's document.
nlohmann::json FinishSweepFolder(const Sweep& sweep, const std::string& sweep_yaml, const std::string& header,
                                 const std::vector<std::string>& rows, const std::string& commit,
                                 const std::optional<ShardId>& shard, int total_runs, bool figures,
                                 const std::string& tmp, const std::string& out_dir);

// summary.json's document from results.csv's text (exposed for the tests).
nlohmann::json SweepSummary(const Sweep& sweep, const std::string& header, const std::vector<std::string>& rows,
                            const std::string& commit);

// RFC 4180 fields of one line.
std::vector<std::string> SplitCsvLine(const std::string& line);

// The merged sweep folder of shard folders `dirs` at `out_dir`: the same
// bytes as the unsharded sweep's. Throws InputError for folders that are
// not the shards 1..N of one sweep, each once.
nlohmann::json MergeSweepShards(const std::vector<std::string>& dirs, const std::string& out_dir, bool figures);

// Where the map script lives (the source tree).
std::string MapScript();

}  // namespace nmpc
