#include "src/rig_records.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>

#include <fmt/format.h>

#include "plant/input_error.hpp"
#include "src/output_file.hpp"
#include "src/run_report.hpp"  // IntervalInputsField
#include "src/wire_protocol.hpp"

namespace nmpc {
namespace {

// The comma-separated fields of each data line, with the header checked:
// `header`, or one of `older` (formats before columns were appended).
std::vector<std::vector<std::string>> ReadCsv(const std::string& path, const std::string& header,
                                              const std::vector<std::string>& older = {}) {
  std::ifstream in(path);
  if (!in) throw InputError({path, 0, 0}, "cannot read");
  std::string line;
  if (!std::getline(in, line) ||
      (line != header && std::find(older.begin(), older.end(), line) == older.end()))
    throw InputError({path, 1, 1}, "not the expected header");
  const std::string& found = line;
  std::vector<std::vector<std::string>> rows;
  const size_t columns = static_cast<size_t>(std::count(found.begin(), found.end(), ',')) + 1;
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    // Every field, an empty last one too (a row with no u_intervals).
    std::vector<std::string> fields;
    for (size_t start = 0;;) {
      const size_t comma = line.find(',', start);
      fields.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (fields.size() != columns) {
      throw InputError({path, n, 1}, fmt::format("{} fields, expected {}", fields.size(), columns));
    }
    rows.push_back(std::move(fields));
  }
  return rows;
}

double Number(const std::string& s) { return std::strtod(s.c_str(), nullptr); }
long long Integer(const std::string& s) { return std::strtoll(s.c_str(), nullptr, 10); }

SqpStatus StatusNamed(const std::string& s) {
  for (SqpStatus v : {SqpStatus::kConverged, SqpStatus::kIterationLimit, SqpStatus::kLineSearchStalled,
                      SqpStatus::kQpFailed, SqpStatus::kNonFinite, SqpStatus::kInvalidInput,
                      SqpStatus::kDeadline}) {
    if (s == ToString(v)) return v;
  }
  return SqpStatus::kIterationLimit;
}
DeadlineOutcome DeadlineNamed(const std::string& s) {
  for (DeadlineOutcome v : {DeadlineOutcome::kNone, DeadlineOutcome::kStopped, DeadlineOutcome::kHit}) {
    if (s == ToString(v)) return v;
  }
  return DeadlineOutcome::kNone;
}
Fallback FallbackNamed(const std::string& s) {
  for (Fallback v : {Fallback::kNone, Fallback::kShiftedPlan, Fallback::kZero}) {
    if (s == ToString(v)) return v;
  }
  return Fallback::kNone;
}
StopReason StopReasonNamed(const std::string& s) {
  for (StopReason v : {StopReason::kNone, StopReason::kCartPosition, StopReason::kCartSpeed,
                       StopReason::kPendulumSpeed, StopReason::kNonFinite}) {
    if (s == ToString(v)) return v;
  }
  return StopReason::kNone;
}

// Its last columns were appended: step_deadline, then u_in_force and
// u_intervals. A file without step_deadline reads as steps the deadline
// never touched; one without the last two as steps given no inputs (0,
// none), as log.csv's columns then show.
const char* kFramesHeader =
    "seq,board_time_us,cart_count,pendulum_count,board_status,pwm_reported,applied_sensor_seq,plan_index,frames_missed,"
    "dt_s,"
    "p_meas,theta_meas,set_point,p_est,theta_est,v_est,omega_est,u,solve_time_s,sqp_iterations,qp_iterations,"
    "status,fallback,cost,max_violation,kkt_residual,cost_eval_time_s,command_sent,rearmed,pwm,command_seq,"
    "received_s,latency_s,stop_reason,stop_value,stop_bound,stopped,step_deadline,u_in_force,u_intervals";

// Header without its last `n` columns.
std::string WithoutLastColumns(std::string header, int n) {
  for (int i = 0; i < n; ++i) header.erase(header.rfind(','));
  return header;
}

// frames.csv's u_intervals field (IntervalInputsField) into c; `column` is
// the field's 1-based character column on line `line`.
void ReadIntervalInputs(const std::string& field, const std::string& path, int line, int column, ControlRecord& c) {
  c.intervals = 0;
  if (field.empty()) return;
  size_t start = 0;
  for (;;) {
    const size_t end = std::min(field.find(';', start), field.size());
    const std::string entry = field.substr(start, end - start);
    const int at = column + static_cast<int>(start);
    if (c.intervals == kEkfMaxSamplesPredicted) {
      throw InputError({path, line, at}, fmt::format("u_intervals: more than {} inputs", kEkfMaxSamplesPredicted));
    }
    char* stop = nullptr;
    const double v = std::strtod(entry.c_str(), &stop);
    if (entry.empty() || stop != entry.c_str() + entry.size()) {
      throw InputError({path, line, at}, fmt::format("u_intervals: '{}' is not a number", entry));
    }
    c.u_intervals[static_cast<size_t>(c.intervals++)] = v;
    if (end == field.size()) return;
    start = end + 1;
  }
}

const char* kTruthHeader =
    "seq,t,p,theta,v,omega,cart_count,pendulum_count,p_meas,theta_meas,u_applied,tripped,frame_lost,"
    "command_lost,compute_delay_s,loop_delay_s,deadline_miss,tick_late_s";

}  // namespace

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  const size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (pos - static_cast<double>(i)) * (v[j] - v[i]);
}

void WriteFramesCsvHeader(OutputFile& f) { f.Print("{}\n", kFramesHeader); }

void WriteFramesCsvRow(OutputFile& f, const FrameRecord& r) {
  const ControlRecord& c = r.control;
  f.Print("{},{},{},{},{},{},{},{},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},"
          "{:.9g},{},{},{},{},{:.17g},{:.17g},{:.17g},{:.9g},{},{},{},{},{:.17g},{:.9g},{},{:.17g},{:.17g},{},{},{:.17g},"
          "{}\n",
          r.seq, r.board_time_us, r.cart_count, r.pendulum_count, r.status, r.pwm_reported, r.applied_sensor_seq,
          r.plan_index, r.frames_missed, r.dt_s, r.p_measured, r.theta_measured, r.set_point_m, c.estimate[0], c.estimate[1],
          c.estimate[2], c.estimate[3], c.u, c.solve_time_s, c.sqp_iterations, c.qp_iterations, ToString(c.status),
          ToString(c.fallback), c.cost, c.max_violation, c.kkt_residual, r.cost_eval_time_s, r.command_sent ? 1 : 0,
          r.rearmed ? 1 : 0, r.pwm, r.command_seq, r.received_s, r.latency_s, ToString(r.stop.reason),
          r.stop.value, r.stop.bound, r.stopped ? 1 : 0, ToString(c.deadline), c.u_in_force, IntervalInputsField(c));
}

std::vector<FrameRecord> ReadFramesCsv(const std::string& path) {
  std::vector<FrameRecord> out;
  const std::string header = kFramesHeader;
  int line = 1;
  for (const auto& v : ReadCsv(path, header, {WithoutLastColumns(header, 2), WithoutLastColumns(header, 3)})) {
    ++line;
    FrameRecord r;
    size_t i = 0;
    r.seq = static_cast<std::uint32_t>(Integer(v[i++]));
    r.board_time_us = static_cast<std::uint64_t>(Integer(v[i++]));
    r.cart_count = static_cast<std::int32_t>(Integer(v[i++]));
    r.pendulum_count = static_cast<std::int32_t>(Integer(v[i++]));
    r.status = static_cast<std::uint32_t>(Integer(v[i++]));
    r.pwm_reported = static_cast<std::int32_t>(Integer(v[i++]));
    r.applied_sensor_seq = static_cast<std::uint32_t>(Integer(v[i++]));
    r.plan_index = static_cast<std::uint32_t>(Integer(v[i++]));
    r.frames_missed = static_cast<std::uint32_t>(Integer(v[i++]));
    r.dt_s = Number(v[i++]);
    r.p_measured = Number(v[i++]);
    r.theta_measured = Number(v[i++]);
    r.set_point_m = Number(v[i++]);
    for (int k = 0; k < 4; ++k) r.control.estimate[k] = Number(v[i++]);
    r.control.u = Number(v[i++]);
    r.control.solve_time_s = Number(v[i++]);
    r.control.sqp_iterations = static_cast<int>(Integer(v[i++]));
    r.control.qp_iterations = static_cast<int>(Integer(v[i++]));
    r.control.status = StatusNamed(v[i++]);
    r.control.fallback = FallbackNamed(v[i++]);
    r.control.cost = Number(v[i++]);
    r.control.max_violation = Number(v[i++]);
    r.control.kkt_residual = Number(v[i++]);
    r.cost_eval_time_s = Number(v[i++]);
    r.command_sent = Integer(v[i++]) != 0;
    r.rearmed = Integer(v[i++]) != 0;
    r.pwm = static_cast<std::int32_t>(Integer(v[i++]));
    r.command_seq = static_cast<std::uint32_t>(Integer(v[i++]));
    r.received_s = Number(v[i++]);
    r.latency_s = Number(v[i++]);
    r.stop.reason = StopReasonNamed(v[i++]);
    r.stop.value = Number(v[i++]);
    r.stop.bound = Number(v[i++]);
    r.stopped = Integer(v[i++]) != 0;
    if (i < v.size()) r.control.deadline = DeadlineNamed(v[i++]);
    if (i < v.size()) r.control.u_in_force = Number(v[i++]);
    if (i < v.size()) {
      int column = 1;
      for (size_t k = 0; k < i; ++k) column += static_cast<int>(v[k].size()) + 1;
      ReadIntervalInputs(v[i++], path, line, column, r.control);
    }
    out.push_back(std::move(r));
  }
  return out;
}

void WriteTruthCsv(OutputFile& f, const std::vector<TruthRecord>& truth, const std::vector<double>& tick_late_s) {
  f.Print("{}\n", kTruthHeader);
  for (size_t i = 0; i < truth.size(); ++i) {
    const TruthRecord& r = truth[i];
    f.Print("{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{},{},{:.17g},{:.17g},{:.17g},{},{},{},{:.17g},{:.17g},{},"
            "{:.9g}\n",
            r.seq, r.t, r.x[0], r.x[1], r.x[2], r.x[3], r.cart_count, r.pendulum_count, r.p_measured,
            r.theta_measured, r.u_applied, r.tripped ? 1 : 0, r.frame_lost ? 1 : 0, r.command_lost ? 1 : 0,
            r.compute_delay_s, r.loop_delay_s, r.deadline_miss ? 1 : 0, i < tick_late_s.size() ? tick_late_s[i] : 0.0);
  }
}

std::vector<TruthRecord> ReadTruthCsv(const std::string& path) {
  std::vector<TruthRecord> out;
  for (const auto& v : ReadCsv(path, kTruthHeader)) {
    TruthRecord r;
    size_t i = 0;
    r.seq = static_cast<std::uint32_t>(Integer(v[i++]));
    r.t = Number(v[i++]);
    for (int k = 0; k < 4; ++k) r.x[k] = Number(v[i++]);
    r.cart_count = static_cast<std::int32_t>(Integer(v[i++]));
    r.pendulum_count = static_cast<std::int32_t>(Integer(v[i++]));
    r.p_measured = Number(v[i++]);
    r.theta_measured = Number(v[i++]);
    r.u_applied = Number(v[i++]);
    r.tripped = Integer(v[i++]) != 0;
    r.frame_lost = Integer(v[i++]) != 0;
    r.command_lost = Integer(v[i++]) != 0;
    r.compute_delay_s = Number(v[i++]);
    r.loop_delay_s = Number(v[i++]);
    r.deadline_miss = Integer(v[i++]) != 0;
    out.push_back(r);
  }
  return out;
}

std::vector<TruthRecord> TruthFromFrames(const std::vector<FrameRecord>& frames, double sample_s,
                                         std::uint32_t pwm_full_scale) {
  std::vector<TruthRecord> truth;
  if (frames.empty()) return truth;
  const std::uint32_t first = frames.front().seq;
  size_t next = 0;
  for (std::uint32_t seq = first; seq <= frames.back().seq; ++seq) {
    TruthRecord r;
    r.seq = seq;
    r.t = static_cast<double>(seq - first) * sample_s;
    if (next < frames.size() && frames[next].seq == seq) {
      const FrameRecord& f = frames[next++];
      r.x = f.control.estimate;
      r.x[kP] = f.p_measured;
      r.x[kTheta] = f.theta_measured;
      r.cart_count = f.cart_count;
      r.pendulum_count = f.pendulum_count;
      r.p_measured = f.p_measured;
      r.theta_measured = f.theta_measured;
      r.u_applied = static_cast<double>(f.pwm_reported) / static_cast<double>(pwm_full_scale);
      r.tripped = (f.status & wire::kStatusTripped) != 0;
      r.compute_delay_s = f.latency_s;
    } else {
      r.frame_lost = true;
    }
    truth.push_back(r);
  }
  return truth;
}

nlohmann::json DeadlineStats::ToJson(double sample_s) const {
  std::vector<double> jitter;
  for (double p : period_s) jitter.push_back(std::abs(p - sample_s) * 1e6);
  std::vector<double> lat_us;
  for (double l : latency_s) lat_us.push_back(l * 1e6);
  auto stats = [](const std::vector<double>& v) {
    return nlohmann::json{{"p50", Percentile(v, 0.5)},
                          {"p99", Percentile(v, 0.99)},
                          {"max", v.empty() ? 0.0 : *std::max_element(v.begin(), v.end())},
                          {"count", v.size()}};
  };
  return {{"frame_to_command_us", stats(lat_us)},
          {"frame_period_jitter_us", stats(jitter)},
          {"late_commands", late_commands},
          {"slow_commands", slow_commands},
          {"misses", late_commands + slow_commands}};
}

DeadlineStats ComputeDeadlineStats(const std::vector<FrameRecord>& frames, double sample_s) {
  DeadlineStats d;
  for (size_t i = 0; i < frames.size(); ++i) {
    const FrameRecord& f = frames[i];
    if (f.command_sent) {
      d.latency_s.push_back(f.latency_s);
      if (f.latency_s > sample_s) ++d.slow_commands;
    }
    if (i == 0) continue;
    const FrameRecord& prev = frames[i - 1];
    if (f.seq == prev.seq + 1) {
      d.period_s.push_back(f.received_s - prev.received_s);
      // Frame k+1 reports the answer in force: the command for frame k
      // should be it by then.
      if (prev.command_sent && f.applied_sensor_seq != prev.seq) ++d.late_commands;
    }
  }
  return d;
}

void WriteDeadlineCsv(const std::string& path, const std::vector<FrameRecord>& frames, double sample_s) {
  OutputFile f(path);
  f.Print("seq,received_s,period_s,latency_s,late\n");
  for (size_t i = 0; i < frames.size(); ++i) {
    const FrameRecord& r = frames[i];
    const bool next_in_sequence = i + 1 < frames.size() && frames[i + 1].seq == r.seq + 1;
    const bool late = r.command_sent && ((next_in_sequence && frames[i + 1].applied_sensor_seq != r.seq) ||
                                         r.latency_s > sample_s);
    const double period = i > 0 && frames[i - 1].seq + 1 == r.seq ? r.received_s - frames[i - 1].received_s : 0.0;
    f.Print("{},{:.9f},{:.9g},{:.9g},{}\n", r.seq, r.received_s, period, r.command_sent ? r.latency_s : 0.0,
            late ? 1 : 0);
  }
  f.Close();
}

}  // namespace nmpc
