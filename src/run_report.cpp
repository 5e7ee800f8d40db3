#include "src/run_report.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "controller/state_estimator.hpp"
#include "plant/lumped_constants.hpp"
#include "src/build_commit.hpp"
#include "src/output_file.hpp"
#include "src/rig_records.hpp"  // Percentile

namespace nmpc {

std::vector<int> PredictionHorizons(const Expectations& e, bool standard) {
  std::vector<int> h = standard ? StandardPredictionHorizons() : std::vector<int>{};
  for (const auto* limit : {&e.max_prediction_error_p_m, &e.max_prediction_error_theta_rad,
                            &e.rms_prediction_error_p_m, &e.rms_prediction_error_theta_rad}) {
    if (*limit) h.push_back((*limit)->horizon);
  }
  std::sort(h.begin(), h.end());
  h.erase(std::unique(h.begin(), h.end()), h.end());
  return h;
}

RunMetrics ComputeMetrics(const std::vector<LoopSample>& log, const Scenario& sc, const MetricsOptions& options) {
  RunMetrics m;
  const double dt = sc.controller.sample_s;
  m.duration_s = static_cast<double>(log.size()) * dt;
  std::vector<double> times, evals;
  double last_bad_end = 0.0;  // end of the last sample with |theta| >= tol
  bool ever_bad = false;
  // When commands reached the board, in order (a held-back one may arrive
  // after a later one).
  std::vector<double> arrivals;
  for (const LoopSample& s : log)
    if (s.command_arrived) arrivals.push_back(s.t + s.loop_delay_s);
  std::sort(arrivals.begin(), arrivals.end());
  size_t next_arrival = 0;
  double newest_arrival = -std::numeric_limits<double>::infinity();
  for (const LoopSample& s : log) {
    // An arrival at t_k itself comes after tick k (docs/protocol.md).
    while (next_arrival < arrivals.size() && arrivals[next_arrival] < s.t) newest_arrival = arrivals[next_arrival++];
    if (s.u_applied != 0.0) m.max_driven_command_age_s = std::max(m.max_driven_command_age_s, s.t - newest_arrival);
    m.end_stop_hits = std::max(m.end_stop_hits, s.end_stop_hits);
    if (s.controlled && !s.measurement_finite) ++m.non_finite_measurements;
    if (s.stopped) ++m.stopped_samples;
    if (s.stop.reason != StopReason::kNone && m.stop.reason == StopReason::kNone) {
      m.stop = s.stop;
      m.stop_t_s = s.t;
    }
    m.max_abs_u = std::isfinite(s.u_applied) ? std::max(m.max_abs_u, std::abs(s.u_applied))
                                             : std::numeric_limits<double>::infinity();
    const double p = std::abs(s.x_true[kP]);
    m.max_abs_p = std::max(m.max_abs_p, p);
    m.max_position_violation = std::max(m.max_position_violation, p - sc.controller.p_max);
    m.deadline_misses += s.deadline_miss;
    m.frames_lost += s.frame_lost;
    m.commands_lost += s.command_lost;
    m.watchdog_samples += s.watchdog;
    if (s.controlled) {
      // A non-finite command makes the largest |u| infinite: no bound holds.
      m.max_abs_u = std::isfinite(s.control.u) ? std::max(m.max_abs_u, std::abs(s.control.u))
                                               : std::numeric_limits<double>::infinity();
      if (s.control.fallback != Fallback::kNone) ++m.fallbacks;
      if (s.control.deadline == DeadlineOutcome::kStopped) ++m.step_deadline_stops;
      if (s.control.deadline == DeadlineOutcome::kHit) ++m.step_deadline_hits;
      times.push_back(s.control.solve_time_s * 1e3);
      evals.push_back(s.cost_eval_time_s * 1e6);
      const int it = s.control.sqp_iterations;
      if (it >= static_cast<int>(m.sqp_iteration_counts.size())) m.sqp_iteration_counts.resize(it + 1, 0);
      ++m.sqp_iteration_counts[it];
    }
    if (std::abs(WrapAngle(s.x_true[kTheta])) >= sc.expect.upright_tolerance_rad) {
      last_bad_end = s.t + dt;
      ever_bad = true;
    }
  }
  m.max_position_violation = std::max(m.max_position_violation, 0.0);
  if (m.stop.reason != StopReason::kNone) {
    // The first sample of the final stretch at zero, at or after the stop,
    // counted in samples (so that the figure is a whole number of them).
    long stop_row = -1, zero_row = -1;
    for (size_t i = 0; i < log.size(); ++i) {
      const LoopSample& s = log[i];
      if (stop_row < 0 && s.stop.reason != StopReason::kNone) stop_row = static_cast<long>(i);
      if (stop_row < 0) continue;
      if (s.u_applied != 0.0) {
        zero_row = -1;
      } else if (zero_row < 0) {
        zero_row = static_cast<long>(i);
      }
    }
    m.stop_zero_after_s = zero_row < 0 ? -1.0 : static_cast<double>(zero_row - stop_row) * dt;
  }
  if (!log.empty()) {
    const double first = log.front().t;
    const double start = ever_bad ? last_bad_end : first;
    m.upright_hold_s = std::max(0.0, m.duration_s + first - start);
    m.upright_since_s = m.upright_hold_s > 0.0 ? start : -1.0;
  }
  m.solve_p50_ms = Percentile(times, 0.50);
  m.solve_p90_ms = Percentile(times, 0.90);
  m.solve_p99_ms = Percentile(times, 0.99);
  m.solve_max_ms = times.empty() ? 0.0 : *std::max_element(times.begin(), times.end());
  m.cost_eval_p50_us = Percentile(evals, 0.5);
  m.cost_eval_max_us = evals.empty() ? 0.0 : *std::max_element(evals.begin(), evals.end());
  // The controller's own model: its parameter file, Delta and substeps.
  const EulerModel model(DeriveLumpedConstants(sc.parameters), dt, sc.controller.euler_substeps);
  m.prediction = ComputePredictionError(PredictionSamplesOf(log, dt, options.rig_log), model,
                                        sc.controller.delay_compensation_s,
                                        PredictionHorizons(sc.expect, options.standard_prediction_horizons));
  m.prediction_truth = !options.rig_log;
  return m;
}

nlohmann::json MakeSummary(const Scenario& sc, const RunMetrics& m, bool* pass) {
  using nlohmann::json;
  json expectations = json::array();
  bool all = true;
  auto check = [&](const char* name, double value, double limit, bool at_least) {
    const bool ok = at_least ? value >= limit : value <= limit;
    all = all && ok;
    expectations.push_back({{"name", name}, {"value", value}, {"limit", limit},
                            {"kind", at_least ? "at_least" : "at_most"}, {"pass", ok}});
  };
  const Expectations& e = sc.expect;
  if (e.upright_within_s) {
    // Never upright at the end counts as "later than any limit".
    const double since = m.upright_since_s < 0.0 ? m.duration_s : m.upright_since_s;
    check("upright_within_s", since, *e.upright_within_s, false);
  }
  if (e.hold_upright_s) check("hold_upright_s", m.upright_hold_s, *e.hold_upright_s, true);
  if (e.max_abs_u) check("max_abs_u", m.max_abs_u, *e.max_abs_u, false);
  if (e.max_abs_p) check("max_abs_p", m.max_abs_p, *e.max_abs_p, false);
  if (e.max_position_violation) check("max_position_violation", m.max_position_violation, *e.max_position_violation, false);
  if (e.max_deadline_misses) check("max_deadline_misses", m.deadline_misses, *e.max_deadline_misses, false);
  if (e.max_solve_time_ms) check("max_solve_time_ms", m.solve_max_ms, *e.max_solve_time_ms, false);
  if (e.min_deadline_misses) check("min_deadline_misses", m.deadline_misses, *e.min_deadline_misses, true);
  if (e.min_fallbacks) check("min_fallbacks", static_cast<double>(m.fallbacks), *e.min_fallbacks, true);
  if (e.max_fallbacks) check("max_fallbacks", static_cast<double>(m.fallbacks), *e.max_fallbacks, false);
  if (e.min_watchdog_samples) check("min_watchdog_samples", m.watchdog_samples, *e.min_watchdog_samples, true);
  if (e.max_watchdog_samples) check("max_watchdog_samples", m.watchdog_samples, *e.max_watchdog_samples, false);
  if (e.watchdog_zero_within_s) {
    check("watchdog_zero_within_s", m.max_driven_command_age_s, *e.watchdog_zero_within_s, false);
  }
  if (e.min_end_stop_hits) check("min_end_stop_hits", static_cast<double>(m.end_stop_hits), *e.min_end_stop_hits, true);
  if (e.stop_reason) {
    const bool ok = m.stop.reason == *e.stop_reason;
    all = all && ok;
    expectations.push_back({{"name", "stop_reason"}, {"value", ToString(m.stop.reason)},
                            {"limit", ToString(*e.stop_reason)}, {"kind", "equal"}, {"pass", ok}});
  }
  if (e.stop_zero_within_s) {
    // No stop, or a motor that never stays at zero, counts as later than any limit.
    const bool ok = m.stop_zero_after_s >= 0.0 && m.stop_zero_after_s <= *e.stop_zero_within_s;
    all = all && ok;
    expectations.push_back({{"name", "stop_zero_within_s"}, {"value", m.stop_zero_after_s},
                            {"limit", *e.stop_zero_within_s}, {"kind", "at_most"}, {"pass", ok}});
  }
  // A horizon with no sample to judge (a run too short) fails, value -1.
  const auto prediction = [&](const char* name, const std::optional<PredictionLimit>& limit, bool rms, bool theta) {
    if (!limit) return;
    const HorizonError* h = m.prediction.At(limit->horizon);
    const ErrorStats* s = h && h->measured.samples > 0 ? &h->measured : nullptr;
    const double value = !s ? -1.0
                         : theta ? (rms ? s->rms_theta : s->max_theta)
                                 : (rms ? s->rms_p : s->max_p);
    const bool ok = s && value <= limit->limit;
    all = all && ok;
    expectations.push_back({{"name", name}, {"horizon", limit->horizon}, {"value", value},
                            {"limit", limit->limit}, {"kind", "at_most"}, {"pass", ok}});
  };
  prediction("max_prediction_error_p_m", e.max_prediction_error_p_m, false, false);
  prediction("max_prediction_error_theta_rad", e.max_prediction_error_theta_rad, false, true);
  prediction("rms_prediction_error_p_m", e.rms_prediction_error_p_m, true, false);
  prediction("rms_prediction_error_theta_rad", e.rms_prediction_error_theta_rad, true, true);
  if (e.stop_within_s) {
    // No stop counts as later than any limit.
    const bool stopped = m.stop.reason != StopReason::kNone;
    const bool ok = stopped && m.stop_t_s <= *e.stop_within_s;
    all = all && ok;
    expectations.push_back({{"name", "stop_within_s"}, {"value", stopped ? m.stop_t_s : m.duration_s},
                            {"limit", *e.stop_within_s}, {"kind", "at_most"}, {"pass", ok}});
  }

  json summary;
  summary["pass"] = all;
#if defined(NMPC_VERSION)
  summary["version"] = NMPC_VERSION;
#endif
  summary["commit"] = BuildCommit();
  summary["scenario"] = sc.name;
  summary["scenario_file"] = sc.source_file;
  summary["plant"] = sc.plant_model;
  summary["parameters_file"] = sc.parameters_file;
  summary["seed"] = sc.seed;
  summary["duration_s"] = m.duration_s;
  summary["compute_delay"] = ToString(sc.delay_mode);
  summary["expectations"] = expectations;
  summary["metrics"] = {
      {"upright_hold_s", m.upright_hold_s},
      {"upright_since_s", m.upright_since_s},
      {"upright_tolerance_rad", e.upright_tolerance_rad},
      {"max_abs_u", m.max_abs_u},
      {"max_abs_p", m.max_abs_p},
      {"max_position_violation", m.max_position_violation},
      {"deadline_misses", m.deadline_misses},
      {"frames_lost", m.frames_lost},
      {"commands_lost", m.commands_lost},
      {"watchdog_samples", m.watchdog_samples},
      {"fallbacks", m.fallbacks},
      {"step_deadline", {{"stopped", m.step_deadline_stops}, {"hit", m.step_deadline_hits}}},
      {"solve_time_ms", {{"p50", m.solve_p50_ms}, {"p90", m.solve_p90_ms}, {"p99", m.solve_p99_ms}, {"max", m.solve_max_ms}}},
      {"cost_eval_time_us", {{"p50", m.cost_eval_p50_us}, {"max", m.cost_eval_max_us}}},
      {"sqp_iteration_counts", m.sqp_iteration_counts},
      {"end_stop_hits", m.end_stop_hits},
      {"max_driven_command_age_s", m.max_driven_command_age_s},
      {"non_finite_measurements", m.non_finite_measurements},
      {"prediction_error", PredictionJson(m.prediction, m.prediction_truth)},
  };
  summary["plausibility"] = {
      {"enabled", sc.plausibility.enabled},
      {"limits",
       {{"max_abs_p_m", sc.plausibility.max_abs_p_m},
        {"max_speed_m_per_s", sc.plausibility.max_speed_m_per_s},
        {"max_angular_speed_rad_per_s", sc.plausibility.max_angular_speed_rad_per_s},
        {"max_non_finite_s", sc.plausibility.max_non_finite_s}}},
      {"stopped", m.stop.reason != StopReason::kNone},
      {"reason", ToString(m.stop.reason)},
      {"t_s", m.stop_t_s},
      {"value", m.stop.value},
      {"bound", m.stop.bound},
      {"stopped_samples", m.stopped_samples},
      {"zero_after_s", m.stop_zero_after_s},
  };
  if (pass) *pass = all;
  return summary;
}

std::string IntervalInputsField(const ControlRecord& c) {
  const auto n = static_cast<std::ptrdiff_t>(std::clamp<int>(c.intervals, 0, kEkfMaxSamplesPredicted));
  return fmt::format("{:.17g}", fmt::join(c.u_intervals.begin(), c.u_intervals.begin() + n, ";"));
}

void WriteLogCsv(const std::string& path, const std::vector<LoopSample>& log) {
  OutputFile f(path);
  f.Print("t,p,theta,v,omega,p_meas,theta_meas,p_est,theta_est,v_est,omega_est,u,u_applied,"
          "set_point,compute_delay_s,loop_delay_s,frame_lost,command_lost,watchdog,"
          "sqp_iterations,qp_iterations,status,fallback,cost,max_violation,u_in_force,step_deadline,u_intervals\n");
  for (const LoopSample& s : log) {
    const ControlRecord& c = s.control;
    // 17 significant digits: the text round-trips to the same doubles.
    f.Print("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},"
            "{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{},{},{},{},{},{},{},{:.17g},{:.17g},{:.17g},{},{}\n",
            s.t, s.x_true[0], s.x_true[1], s.x_true[2], s.x_true[3], s.p_measured,
            s.theta_measured, c.estimate[0], c.estimate[1], c.estimate[2], c.estimate[3],
            c.u, s.u_applied, s.set_point_m, s.compute_delay_s, s.loop_delay_s,
            s.frame_lost ? 1 : 0, s.command_lost ? 1 : 0, s.watchdog ? 1 : 0,
            c.sqp_iterations, c.qp_iterations,
            s.stopped ? "stopped" : !s.controlled ? "no_frame" : s.open_loop ? "open_loop" : ToString(c.status),
            ToString(c.fallback), c.cost, c.max_violation, c.u_in_force,
            s.controlled ? ToString(c.deadline) : ToString(DeadlineOutcome::kNone), IntervalInputsField(c));
  }
  f.Close();
}

void WriteTimingCsv(const std::string& path, const std::vector<LoopSample>& log) {
  OutputFile f(path);
  f.Print("t,solve_time_s,cost_eval_time_s,sqp_iterations,deadline_miss\n");
  for (const LoopSample& s : log) {
    if (!s.controlled) continue;
    f.Print("{:.17g},{:.9g},{:.9g},{},{}\n", s.t, s.control.solve_time_s, s.cost_eval_time_s,
               s.control.sqp_iterations, s.deadline_miss ? 1 : 0);
  }
  f.Close();
}

void WriteHorizonCsv(const std::string& path, const std::vector<LoopSample>& log) {
  OutputFile f(path);
  size_t n = 0;
  for (const LoopSample& s : log) n = std::max(n, s.predicted_p.size());
  f.Print("t");
  for (size_t i = 0; i < n; ++i) f.Print(",p{}", i);
  for (size_t i = 0; i < n; ++i) f.Print(",theta{}", i);
  f.Print("\n");
  for (const LoopSample& s : log) {
    if (s.predicted_p.size() != n) continue;
    f.Print("{:.17g}", s.t);
    for (double v : s.predicted_p) f.Print(",{:.9g}", v);
    for (double v : s.predicted_theta) f.Print(",{:.9g}", v);
    f.Print("\n");
  }
  f.Close();
}

}  // namespace nmpc
