#include "src/sweep_folder.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>

#include <fmt/format.h>

#include "src/output_file.hpp"
#include "src/rig_records.hpp"  // Percentile
#include "src/run_scenario.hpp"

#ifndef NMPC_SOURCE_DIR
#define NMPC_SOURCE_DIR "."
#endif

namespace nmpc {
namespace fs = std::filesystem;
using nlohmann::json;

std::string MapScript() { return std::string(NMPC_SOURCE_DIR) + "/scripts/plot_sweep.py"; }

namespace {

std::string Exact(double v) { return fmt::format("{}", v); }

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q(1, '"');
  for (char c : s) {
    q += c;
    if (c == '"') q += c;
  }
  q += '"';
  return q;
}

// The expectations in the order the scenario format lists them.
const std::vector<std::pair<std::string, std::optional<double> Expectations::*>>& ExpectationKeys() {
  using X = Expectations;
  static const std::vector<std::pair<std::string, std::optional<double> X::*>> keys = {
      {"upright_within_s", &X::upright_within_s},   {"hold_upright_s", &X::hold_upright_s},
      {"max_abs_u", &X::max_abs_u},                 {"max_abs_p", &X::max_abs_p},
      {"max_position_violation", &X::max_position_violation},
      {"max_deadline_misses", &X::max_deadline_misses}, {"max_solve_time_ms", &X::max_solve_time_ms}};
  return keys;
}

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError({path.string(), 0, 0}, "cannot read the file");
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  size_t start = 0;
  while (start < text.size()) {
    const size_t nl = text.find('\n', start);
    lines.push_back(text.substr(start, nl - start));
    if (nl == std::string::npos) break;
    start = nl + 1;
  }
  return lines;
}

int RowIndex(const std::string& row) { return std::stoi(row.substr(0, row.find(','))); }

}  // namespace

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

std::vector<std::string> ExpectationColumns(const std::vector<Scenario>& runs) {
  std::vector<std::string> columns;
  for (const auto& [name, at] : ExpectationKeys()) {
    const bool any = std::any_of(runs.begin(), runs.end(), [&](const Scenario& sc) { return (sc.expect.*at).has_value(); });
    if (any) columns.push_back("expect_" + name);
  }
  return columns;
}

const std::vector<std::string>& MetricColumns() {
  static const std::vector<std::string> columns = {
      "upright_since_s", "upright_hold_s", "max_abs_u",        "max_abs_p", "max_position_violation",
      "deadline_misses", "frames_lost",    "commands_lost",    "watchdog_samples", "fallbacks",
      "sqp_iterations_mean"};
  return columns;
}

std::string ResultsHeader(const Sweep& sweep, const std::vector<std::string>& expectation_columns) {
  std::string h = "index";
  const auto add = [&h](const std::string& c) {
    h += ',';
    h += c;
  };
  for (const SweepAxis& a : sweep.axes) add(CsvField(a.name));
  for (const char* c : {"pass", "margin", "failed"}) add(c);
  for (const std::string& c : expectation_columns) add(c);
  for (const std::string& c : MetricColumns()) add(c);
  return h;
}

std::string ResultsRow(const SweepRun& run, const json& summary, double sqp_iterations_mean,
                       const std::vector<std::string>& expectation_columns, bool* pass) {
  std::string row = fmt::format("{}", run.index);
  const auto add = [&row](const std::string& c) {
    row += ',';
    row += c;
  };
  for (const std::string& v : run.values) add(CsvField(v));
  // The margin: the smallest of the expectations' signed distances from
  // their limits (positive: inside), each relative to its limit when the
  // limit is not 0.
  double margin = std::numeric_limits<double>::infinity();
  std::string failed;
  std::map<std::string, double> values;
  for (const json& e : summary["expectations"]) {
    const std::string name = e["name"].get<std::string>();
    const double value = e["value"].get<double>(), limit = e["limit"].get<double>();
    double m = e["kind"] == "at_least" ? value - limit : limit - value;
    if (limit != 0.0) m /= std::abs(limit);
    margin = std::min(margin, m);
    if (!e["pass"].get<bool>()) {
      if (!failed.empty()) failed += ' ';
      failed += name;
    }
    values["expect_" + name] = value;
  }
  const bool ok = summary["pass"].get<bool>();
  row += fmt::format(",{},{},{}", ok ? 1 : 0, std::isfinite(margin) ? Exact(margin) : std::string(), failed);
  for (const std::string& c : expectation_columns) {
    const auto it = values.find(c);
    add(it == values.end() ? std::string() : Exact(it->second));
  }
  const json& m = summary["metrics"];
  for (const std::string& c : MetricColumns()) {
    add(Exact(c == "sqp_iterations_mean" ? sqp_iterations_mean : m[c].get<double>()));
  }
  if (pass) *pass = ok;
  return row;
}

json SweepSummary(const Sweep& sweep, const std::string& header, const std::vector<std::string>& rows,
                  const std::string& commit) {
  const std::vector<std::string> columns = SplitCsvLine(header);
  const size_t axes = sweep.axes.size();
  const size_t pass_col = 1 + axes, margin_col = pass_col + 1, failed_col = pass_col + 2;
  int passed = 0;
  struct Worst {
    double margin;
    int index;
    json entry;
  };
  std::vector<Worst> worst;
  std::vector<std::vector<double>> numbers(columns.size());
  for (const std::string& row : rows) {
    const std::vector<std::string> f = SplitCsvLine(row);
    if (f.size() != columns.size()) throw std::logic_error("results.csv: a row with the wrong number of fields");
    const bool ok = f[pass_col] == "1";
    passed += ok ? 1 : 0;
    json values = json::object();
    for (size_t j = 0; j < axes; ++j) values[columns[1 + j]] = f[1 + j];
    json failed = json::array();
    for (const std::string& name : SplitCsvLine(f[failed_col])) {
      // The failed names are separated by spaces within their field.
      size_t start = 0;
      while (start < name.size()) {
        const size_t sp = name.find(' ', start);
        failed.push_back(name.substr(start, sp - start));
        if (sp == std::string::npos) break;
        start = sp + 1;
      }
    }
    const double margin = f[margin_col].empty() ? std::numeric_limits<double>::infinity() : std::stod(f[margin_col]);
    json entry = {{"index", std::stoi(f[0])}, {"values", values}, {"pass", ok}, {"failed", failed}};
    entry["margin"] = std::isfinite(margin) ? json(margin) : json(nullptr);
    worst.push_back({margin, std::stoi(f[0]), entry});
    for (size_t c = failed_col + 1; c < columns.size(); ++c) {
      if (!f[c].empty()) numbers[c].push_back(std::stod(f[c]));
    }
  }
  std::stable_sort(worst.begin(), worst.end(), [](const Worst& a, const Worst& b) {
    return a.margin != b.margin ? a.margin < b.margin : a.index < b.index;
  });
  constexpr size_t kWorst = 10;
  json worst_runs = json::array();
  for (size_t i = 0; i < std::min(kWorst, worst.size()); ++i) worst_runs.push_back(worst[i].entry);
  json metrics = json::object();
  for (size_t c = failed_col + 1; c < columns.size(); ++c) {
    const std::vector<double>& v = numbers[c];
    if (v.empty()) continue;
    metrics[columns[c]] = {{"min", *std::min_element(v.begin(), v.end())},
                           {"median", Percentile(v, 0.5)},
                           {"max", *std::max_element(v.begin(), v.end())}};
  }
  const int n = static_cast<int>(rows.size());
  const double rate = n > 0 ? static_cast<double>(passed) / n : 0.0;
  const Interval w = Wilson95(passed, n);
  json axes_names = json::array();
  for (const SweepAxis& a : sweep.axes) axes_names.push_back(a.name);
  json s;
  s["pass"] = n > 0 && rate >= sweep.min_pass_rate;
  s["sweep"] = sweep.name;
  s["base"] = sweep.base_file;
  s["commit"] = commit;
  s["design"] = ToString(sweep.design);
  s["axes"] = axes_names;
  s["runs"] = n;
  s["passed"] = passed;
  s["failed"] = n - passed;
  s["pass_rate"] = rate;
  s["pass_rate_wilson95"] = {{"lo", w.lo}, {"hi", w.hi}};
  s["min_pass_rate"] = sweep.min_pass_rate;
  s["worst_runs"] = worst_runs;
  s["metrics"] = metrics;
  // Axes drawn on a log scale: the log-uniform ones.
  json log_axes = json::array();
  for (const SweepAxis& a : sweep.axes) {
    if (a.kind == SweepAxis::Kind::kDistribution && a.distribution.kind == SweepDistribution::Kind::kLogUniform) {
      log_axes.push_back(a.name);
    }
  }
  s["map"] = {{"x", sweep.map_x}, {"y", sweep.map_y}, {"metric", sweep.map_metric}, {"log_axes", log_axes}};
  return s;
}

json FinishSweepFolder(const Sweep& sweep, const std::string& sweep_yaml, const std::string& header,
                       const std::vector<std::string>& rows, const std::string& commit,
                       const std::optional<ShardId>& shard, int total_runs, bool figures, const std::string& tmp_name,
                       const std::string& out_dir) {
  const fs::path tmp(tmp_name);
  json summary = SweepSummary(sweep, header, rows, commit);
  std::string csv = header + "\n";
  for (const std::string& r : rows) csv += r + "\n";
  try {
    WriteTextFile((tmp / "sweep.yaml").string(), sweep_yaml);
    WriteTextFile((tmp / "results.csv").string(), csv);
    WriteTextFile((tmp / "summary.json").string(), summary.dump(2) + "\n");
    if (shard) {
      const json s = {{"shard", shard->k}, {"shards", shard->n}, {"runs", total_runs}};
      WriteTextFile((tmp / "shard.json").string(), s.dump(2) + "\n");
    } else if (figures) {
      DrawFigures(tmp.string(), MapScript());
    }
    SyncFolder(tmp.string());
    ReplaceFolder(tmp, fs::path(out_dir));
  } catch (const WriteError& e) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw InputError({out_dir, 0, 0}, fmt::format("cannot write the sweep folder: {}: {}",
                                                  fs::path(e.path()).filename().string(), e.reason()));
  } catch (const fs::filesystem_error& e) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw InputError({out_dir, 0, 0}, fmt::format("cannot write the sweep folder: {}", e.code().message()));
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  return summary;
}

json MergeSweepShards(const std::vector<std::string>& dirs, const std::string& out_dir, bool figures) {
  if (dirs.empty()) throw InputError({"sweep-merge", 0, 0}, "no shard folders given");
  std::string sweep_yaml, header, commit;
  int n = 0, total = -1;
  std::set<int> ks;
  std::vector<std::string> rows;
  std::vector<fs::path> failing;
  for (const std::string& d : dirs) {
    const fs::path dir(d);
    const fs::path shard_file = dir / "shard.json";
    if (!fs::is_regular_file(shard_file)) throw InputError({d, 0, 0}, "not a shard folder (no shard.json)");
    json shard;
    try {
      shard = json::parse(Slurp(shard_file));
    } catch (const json::exception& e) {
      throw InputError({shard_file.string(), 0, 0}, fmt::format("not valid JSON: {}", e.what()));
    }
    if (!shard.contains("shard") || !shard.contains("shards") || !shard.contains("runs")) {
      throw InputError({shard_file.string(), 0, 0}, "expected shard, shards and runs");
    }
    const int k = shard["shard"].get<int>(), kn = shard["shards"].get<int>(), runs = shard["runs"].get<int>();
    const std::string yaml = Slurp(dir / "sweep.yaml");
    const std::vector<std::string> lines = Lines(Slurp(dir / "results.csv"));
    if (lines.empty()) throw InputError({(dir / "results.csv").string(), 0, 0}, "empty");
    const json summary = json::parse(Slurp(dir / "summary.json"));
    if (n == 0) {
      n = kn;
      total = runs;
      sweep_yaml = yaml;
      header = lines[0];
      commit = summary.value("commit", "");
    } else if (kn != n || runs != total || yaml != sweep_yaml || lines[0] != header ||
               summary.value("commit", "") != commit) {
      throw InputError({d, 0, 0}, fmt::format("not a shard of the same sweep as {} (sweep.yaml, results.csv's "
                                              "columns, the shard count or the program's commit differ)", dirs[0]));
    }
    if (!ks.insert(k).second) throw InputError({d, 0, 0}, fmt::format("shard {}/{} is given twice", k, n));
    rows.insert(rows.end(), lines.begin() + 1, lines.end());
    if (fs::is_directory(dir / "failing")) {
      for (const auto& entry : fs::directory_iterator(dir / "failing")) failing.push_back(entry.path());
    }
  }
  for (int k = 1; k <= n; ++k) {
    if (!ks.count(k)) throw InputError({dirs[0], 0, 0}, fmt::format("shard {}/{} is missing", k, n));
  }
  std::sort(rows.begin(), rows.end(), [](const std::string& a, const std::string& b) { return RowIndex(a) < RowIndex(b); });
  for (size_t i = 0; i < rows.size(); ++i) {
    if (RowIndex(rows[i]) != static_cast<int>(i)) {
      throw InputError({dirs[0], 0, 0}, fmt::format("the shards' runs are not the runs 0..{} each once", total - 1));
    }
  }
  if (static_cast<int>(rows.size()) != total) {
    throw InputError({dirs[0], 0, 0}, fmt::format("the shards hold {} runs of {}", rows.size(), total));
  }
  const Sweep sweep = ParseSweep(sweep_yaml, (fs::path(dirs[0]) / "sweep.yaml").string());
  const fs::path target(out_dir);
  const fs::path tmp = TemporaryBeside(target, "tmp");
  try {
    if (target.has_parent_path()) fs::create_directories(target.parent_path());
    fs::create_directories(tmp / "failing");
    // Each file rewritten (and synced) rather than copied.
    for (const fs::path& f : failing) {
      fs::create_directories(tmp / "failing" / f.filename());
      for (const auto& file : fs::directory_iterator(f)) {
        WriteTextFile((tmp / "failing" / f.filename() / file.path().filename()).string(), Slurp(file.path()));
      }
    }
  } catch (const fs::filesystem_error& e) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw InputError({out_dir, 0, 0}, "cannot create the sweep folder: " + e.code().message());
  } catch (const WriteError& e) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw InputError({out_dir, 0, 0}, fmt::format("cannot write the sweep folder: {}: {}", e.path(), e.reason()));
  }
  return FinishSweepFolder(sweep, sweep_yaml, header, rows, commit, std::nullopt, total, figures, tmp.string(), out_dir);
}

}  // namespace nmpc
