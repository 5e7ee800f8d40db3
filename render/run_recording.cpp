#include "render/run_recording.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include <fmt/format.h>

#include "render/gl_context.hpp"

namespace nmpc {
namespace {

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    const size_t c = line.find(',', start);
    out.push_back(line.substr(start, c == std::string::npos ? std::string::npos : c - start));
    if (c == std::string::npos) break;
    start = c + 1;
  }
  return out;
}

double ParseNumber(const std::string& s, const std::string& file, int line) {
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size()) {
    throw RenderError(fmt::format("{}:{}: '{}' is not a number", file, line, s));
  }
  return v;
}

// A number that must be finite: a time, a state, a PWM.
double ParseFinite(const std::string& s, const std::string& file, int line) {
  const double v = ParseNumber(s, file, line);
  if (!std::isfinite(v)) throw RenderError(fmt::format("{}:{}: '{}' is not a finite number", file, line, s));
  return v;
}

int ParseCount(const std::string& s, const std::string& file, int line) {
  int v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || v < 0) {
    throw RenderError(fmt::format("{}:{}: '{}' is not a count", file, line, s));
  }
  return v;
}

struct Csv {
  std::map<std::string, size_t> columns;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> lines;
};

Csv ReadCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw RenderError(path + ": cannot open");
  Csv csv;
  std::string line;
  if (!std::getline(in, line)) throw RenderError(path + ":1: empty file");
  const std::vector<std::string> head = SplitCsv(line);
  for (size_t i = 0; i < head.size(); ++i) csv.columns[head[i]] = i;
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    std::vector<std::string> cells = SplitCsv(line);
    if (cells.size() != head.size()) {
      throw RenderError(fmt::format("{}:{}: {} fields, the header has {}", path, n, cells.size(), head.size()));
    }
    csv.rows.push_back(std::move(cells));
    csv.lines.push_back(n);
  }
  return csv;
}

// log.csv's u_intervals field: empty, or 1 to kMaxRecordedIntervals finite
// numbers joined by ';'. `column` is the field's character column (from 1).
std::vector<double> ParseIntervals(const std::string& field, const std::string& file, int line, size_t column) {
  std::vector<double> out;
  if (field.empty()) return out;
  for (size_t start = 0;;) {
    const size_t end = std::min(field.find(';', start), field.size());
    const std::string entry = field.substr(start, end - start);
    if (out.size() == kMaxRecordedIntervals) {
      throw RenderError(fmt::format("{}:{}:{}: u_intervals: more than {} inputs", file, line, column + start,
                                    kMaxRecordedIntervals));
    }
    double v = 0.0;
    const auto r = std::from_chars(entry.data(), entry.data() + entry.size(), v);
    if (r.ec != std::errc() || r.ptr != entry.data() + entry.size() || !std::isfinite(v)) {
      throw RenderError(
          fmt::format("{}:{}:{}: u_intervals: '{}' is not a finite number", file, line, column + start, entry));
    }
    out.push_back(v);
    if (end == field.size()) return out;
    start = end + 1;
  }
}

// The character column (from 1) of field `index` of a row.
size_t FieldColumn(const std::vector<std::string>& row, size_t index) {
  size_t column = 1;
  for (size_t k = 0; k < index; ++k) column += row[k].size() + 1;
  return column;
}

size_t Column(const Csv& c, const std::string& name, const std::string& path) {
  const auto it = c.columns.find(name);
  if (it == c.columns.end()) throw RenderError(fmt::format("{}:1: no column '{}'", path, name));
  return it->second;
}

// An event's key, or `fallback` when it is absent; a value of the wrong type
// is a malformed run folder.
double Number(const YAML::Node& map, const char* key, double fallback, const std::string& file) {
  if (!map.IsMap() || !map[key]) return fallback;
  try {
    return map[key].as<double>();
  } catch (const YAML::Exception&) {
    throw RenderError(fmt::format("{}:{}: '{}' is not a number", file, map[key].Mark().line + 1, key));
  }
}
std::string Text(const YAML::Node& map, const char* key, const std::string& fallback, const std::string& file) {
  if (!map.IsMap() || !map[key]) return fallback;
  if (!map[key].IsScalar()) throw RenderError(fmt::format("{}:{}: '{}' is not a string", file, map[key].Mark().line + 1, key));
  return map[key].Scalar();
}

double Lookup(const YAML::Node& root, const char* section, const char* key, double fallback) {
  if (root && root.IsMap() && root[section] && root[section][key]) {
    try {
      return root[section][key].as<double>();
    } catch (const YAML::Exception&) {
    }
  }
  return fallback;
}

}  // namespace

double RunRecording::duration_s() const {
  return samples.empty() ? 0.0 : samples.back().t + sample_s;
}

RunRecording LoadRunRecording(const std::string& dir) {
  RunRecording r;
  const std::string log_path = dir + "/log.csv";
  const Csv log = ReadCsv(log_path);
  const size_t ct = Column(log, "t", log_path), cp = Column(log, "p", log_path),
               cth = Column(log, "theta", log_path), cu = Column(log, "u_applied", log_path),
               cit = Column(log, "sqp_iterations", log_path);
  const bool measured = log.columns.count("p_meas") != 0 && log.columns.count("theta_meas") != 0;
  const size_t cpm = measured ? Column(log, "p_meas", log_path) : cp;
  const size_t cthm = measured ? Column(log, "theta_meas", log_path) : cth;
  // The controller's view: all five columns or none.
  const char* view[] = {"p_meas", "theta_meas", "u", "set_point", "status"};
  r.has_controller_view = true;
  for (const char* c : view) r.has_controller_view = r.has_controller_view && log.columns.count(c) > 0;
  size_t cv[5] = {};
  if (r.has_controller_view) {
    for (size_t j = 0; j < 5; ++j) cv[j] = Column(log, view[j], log_path);
  }
  r.has_u_in_force = log.columns.count("u_in_force") > 0;
  const size_t cif = r.has_u_in_force ? Column(log, "u_in_force", log_path) : 0;
  r.has_u_intervals = log.columns.count("u_intervals") > 0;
  const size_t civ = r.has_u_intervals ? Column(log, "u_intervals", log_path) : 0;
  const bool has_deadline = log.columns.count("step_deadline") > 0;
  const size_t cdl = has_deadline ? Column(log, "step_deadline", log_path) : 0;
  for (size_t i = 0; i < log.rows.size(); ++i) {
    const auto& row = log.rows[i];
    RecordedSample s;
    if (r.has_u_in_force) s.u_in_force = ParseNumber(row[cif], log_path, log.lines[i]);
    if (has_deadline) s.step_deadline = row[cdl];
    if (r.has_controller_view) {
      s.u_command = ParseNumber(row[cv[2]], log_path, log.lines[i]);
      s.set_point_m = ParseNumber(row[cv[3]], log_path, log.lines[i]);
      s.status = row[cv[4]];
    }
    if (r.has_u_intervals) {
      const size_t column = FieldColumn(row, civ);
      s.u_intervals = ParseIntervals(row[civ], log_path, log.lines[i], column);
      // Every step was given at least one interval's input; a row without
      // a step none.
      const bool stepped = r.has_controller_view && s.status != "no_frame" && s.status != "stopped" &&
                           s.status != "open_loop";
      if (r.has_controller_view && stepped == s.u_intervals.empty()) {
        throw RenderError(fmt::format("{}:{}:{}: u_intervals: {} on a row {}", log_path, log.lines[i], column,
                                      stepped ? "no input" : "inputs", stepped ? "with a step" : "without a step"));
      }
    }
    s.t = ParseFinite(row[ct], log_path, log.lines[i]);
    s.p = ParseFinite(row[cp], log_path, log.lines[i]);
    s.theta = ParseFinite(row[cth], log_path, log.lines[i]);
    s.u = ParseFinite(row[cu], log_path, log.lines[i]);
    s.p_measured = ParseNumber(row[cpm], log_path, log.lines[i]);
    s.theta_measured = ParseNumber(row[cthm], log_path, log.lines[i]);
    s.sqp_iterations = ParseCount(row[cit], log_path, log.lines[i]);
    if (!r.samples.empty() && !(s.t > r.samples.back().t)) {
      throw RenderError(fmt::format("{}:{}: time does not increase", log_path, log.lines[i]));
    }
    r.samples.push_back(std::move(s));
  }
  if (r.samples.size() < 2) throw RenderError(log_path + ": fewer than two samples");
  r.sample_s = r.samples[1].t - r.samples[0].t;
  // Every difference of two times the renderer forms lies within this span.
  if (!std::isfinite(r.samples.back().t - r.samples.front().t + r.sample_s) || !std::isfinite(r.duration_s())) {
    throw RenderError(log_path + ": the times span more than a double can hold");
  }

  // Solve times (wall clock) and horizons are optional extras.
  std::map<double, size_t> index;
  for (size_t i = 0; i < r.samples.size(); ++i) index[r.samples[i].t] = i;
  const std::string timing_path = dir + "/timing.csv";
  if (std::ifstream(timing_path)) {
    const Csv tm = ReadCsv(timing_path);
    const size_t t0 = Column(tm, "t", timing_path), ts = Column(tm, "solve_time_s", timing_path);
    for (size_t i = 0; i < tm.rows.size(); ++i) {
      const auto it = index.find(ParseNumber(tm.rows[i][t0], timing_path, tm.lines[i]));
      if (it != index.end()) r.samples[it->second].solve_ms = 1e3 * ParseNumber(tm.rows[i][ts], timing_path, tm.lines[i]);
    }
  }
  const std::string horizon_path = dir + "/horizon.csv";
  if (std::ifstream(horizon_path)) {
    const Csv hz = ReadCsv(horizon_path);
    const size_t n = (hz.columns.size() - 1) / 2;
    for (size_t i = 0; i < hz.rows.size(); ++i) {
      const auto it = index.find(ParseNumber(hz.rows[i][0], horizon_path, hz.lines[i]));
      if (it == index.end()) continue;
      RecordedSample& s = r.samples[it->second];
      for (size_t k = 0; k < n; ++k) {
        s.horizon_p.push_back(ParseNumber(hz.rows[i][1 + k], horizon_path, hz.lines[i]));
        s.horizon_theta.push_back(ParseNumber(hz.rows[i][1 + n + k], horizon_path, hz.lines[i]));
      }
    }
  }

  YAML::Node scenario, params;
  try {
    scenario = YAML::LoadFile(dir + "/scenario.yaml");
  } catch (const YAML::Exception&) {
  }
  try {
    params = YAML::LoadFile(dir + "/parameters.yaml");
  } catch (const YAML::Exception&) {
  }
  r.name = scenario && scenario["name"] ? scenario["name"].as<std::string>() : std::string("run");
  r.p_max = Lookup(scenario, "controller", "p_max", r.p_max);
  r.u_max = Lookup(scenario, "controller", "u_max", r.u_max);
  r.rod_length_m = Lookup(params, "pendulum", "rod_length_m", r.rod_length_m);
  r.end_stop_m = Lookup(params, "rail", "end_stop_m", r.end_stop_m);
  r.pulley_radius_m = Lookup(params, "drive", "pulley_radius_m", r.pulley_radius_m);
  if (scenario && scenario["events"] && scenario["events"].IsSequence()) {
    const std::string where = dir + "/scenario.yaml";
    for (const YAML::Node& e : scenario["events"]) {
      const std::string type = Text(e, "type", "", where);
      if (type != "tip_impulse" && type != "cart_push") continue;
      DisturbanceWindow w;
      w.start_s = Number(e, "t_s", 0.0, where);
      w.end_s = w.start_s + Number(e, "duration_s", 0.0, where);
      w.at_tip = type == "tip_impulse";
      const double deg = Number(e, "direction_deg", 0.0, where);
      if (w.at_tip) {
        w.angle_rad = deg * std::numbers::pi / 180.0;
      } else if (e["towards"]) {
        w.sign = Text(e, "towards", "+x", where) == "-x" ? -1 : 1;
      } else {
        w.sign = std::cos(deg * std::numbers::pi / 180.0) >= 0.0 ? 1 : -1;  // direction_deg, as the scenario accepts
      }
      r.disturbances.push_back(w);
    }
  }
  return r;
}

RecordedState StateAt(const RunRecording& r, double t) {
  RecordedState s;
  const auto& v = r.samples;
  auto it = std::upper_bound(v.begin(), v.end(), t, [](double x, const RecordedSample& a) { return x < a.t; });
  if (it == v.begin()) {
    s.last = &v.front();
    s.p = v.front().p;
    s.theta = v.front().theta;
  } else {
    const RecordedSample& a = *(it - 1);
    s.last = &a;
    if (it == v.end()) {
      s.p = a.p;
      s.theta = a.theta;
    } else {
      const RecordedSample& b = *it;
      // std::lerp stays finite between finite ends: a + w (b - a) does not
      // when b - a overflows (p = 1e308 then -1e308).
      const double w = (t - a.t) / (b.t - a.t);
      s.p = std::lerp(a.p, b.p, w);
      s.theta = std::lerp(a.theta, b.theta, w);
    }
  }
  s.u = s.last->u;  // the PWM is held between samples
  s.solve_ms = s.last->solve_ms;
  s.sqp_iterations = s.last->sqp_iterations;
  return s;
}

}  // namespace nmpc
