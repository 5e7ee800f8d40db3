#include "src/loop_records.hpp"

#include <algorithm>
#include <cmath>

namespace nmpc {

std::vector<LoopSample> MergeRecords(const std::vector<TruthRecord>& truth,
                                     const std::vector<FrameRecord>& frames,
                                     const std::vector<ScenarioEvent>& events) {
  // Truth counts from its first tick's seq (0 in virtual time; the tick of
  // the ARM on rig-emulator).
  const std::uint32_t base = truth.empty() ? 0 : truth.front().seq;
  std::vector<const FrameRecord*> by_seq(truth.size(), nullptr);
  for (const FrameRecord& f : frames) {
    const std::uint32_t i = f.seq - base;  // a frame before the base wraps past the end
    if (i < by_seq.size()) by_seq[i] = &f;
  }
  std::vector<ScenarioEvent> set_points;
  for (const ScenarioEvent& e : events) {
    if (e.kind == ScenarioEvent::Kind::kSetPoint) set_points.push_back(e);
  }
  std::stable_sort(set_points.begin(), set_points.end(),
                   [](const ScenarioEvent& a, const ScenarioEvent& b) { return a.t_s < b.t_s; });
  std::vector<LoopSample> rows;
  rows.reserve(truth.size());
  size_t next_set_point = 0;
  double set_point = 0.0;
  for (const TruthRecord& r : truth) {
    while (next_set_point < set_points.size() && set_points[next_set_point].t_s <= r.t + 1e-12) {
      set_point = set_points[next_set_point++].p_m;
    }
    LoopSample s;
    s.t = r.t;
    s.x_true = r.x;
    s.p_measured = r.p_measured;
    s.theta_measured = r.theta_measured;
    s.u_applied = r.u_applied;
    s.u_mean_before = r.u_mean_before;
    s.watchdog = r.tripped;
    s.frame_lost = r.frame_lost;
    s.command_lost = r.command_lost;
    s.compute_delay_s = r.compute_delay_s;
    s.loop_delay_s = r.loop_delay_s;
    s.deadline_miss = r.deadline_miss;
    s.command_arrived = r.command_arrived;
    s.end_stop_hits = r.end_stop_hits;
    s.set_point_m = set_point;
    const std::uint32_t i = r.seq - base;
    if (const FrameRecord* f = i < by_seq.size() ? by_seq[i] : nullptr) {
      s.controlled = true;
      s.control = f->control;
      s.set_point_m = f->set_point_m;
      s.cost_eval_time_s = f->cost_eval_time_s;
      s.predicted_p = f->predicted_p;
      s.predicted_theta = f->predicted_theta;
      s.measurement_finite = std::isfinite(f->p_measured) && std::isfinite(f->theta_measured);
      s.stop = f->stop;
      s.stopped = f->stopped;
      s.open_loop = f->open_loop;
    }
    rows.push_back(std::move(s));
  }
  return rows;
}

}  // namespace nmpc
