#include "src/replay.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "controller/nmpc_controller.hpp"
#include "plant/lumped_constants.hpp"

namespace nmpc {
namespace {

// The board's timestamp of run time t: whole microseconds, as the
// simulated board stamps its frames (src/simulated_board.cpp).
long long Microseconds(double t) { return std::llround(t * 1e6); }

}  // namespace

std::vector<ReplayFrame> ReplayFramesOf(const std::vector<LoggedSample>& log, const Scenario& sc) {
  using M = ScenarioEvent::Measurement;
  using V = ScenarioEvent::BadValue;
  std::vector<ReplayFrame> out(log.size());
  bool have_frame = false;
  double t_first = 0.0, t_last = 0.0;
  for (size_t i = 0; i < log.size(); ++i) {
    const LoggedSample& s = log[i];
    ReplayFrame& f = out[i];
    f.t = s.t;
    f.set_point_m = s.set_point_m;
    f.u_recorded = s.u;
    f.u_in_force = s.u_in_force;
    f.u_intervals = s.u_intervals;
    f.step_deadline = s.step_deadline;
    if (s.status == "no_frame") continue;  // the loop never had this frame
    if (!have_frame) t_first = s.t;
    f.dt_s = have_frame ? static_cast<double>(Microseconds(s.t) - Microseconds(t_last)) / 1e6 : 0.0;
    have_frame = true;
    f.handled = true;
    t_last = s.t;
    f.stepped = s.status != "stopped";
    f.p = s.p_meas;
    f.theta = s.theta_meas;
    // measurement_nan, on board time from the first frame.
    const double t_run = static_cast<double>(Microseconds(s.t) - Microseconds(t_first)) / 1e6;
    for (const ScenarioEvent& e : sc.events) {
      if (e.kind != ScenarioEvent::Kind::kMeasurementNan || !e.Covers(t_run)) continue;
      const double bad = e.value == V::kNan        ? std::numeric_limits<double>::quiet_NaN()
                         : e.value == V::kPlusInf ? std::numeric_limits<double>::infinity()
                                                  : -std::numeric_limits<double>::infinity();
      if (e.measurement != M::kPendulum) f.p = bad;
      if (e.measurement != M::kCart) f.theta = bad;
    }
  }
  return out;
}

bool DeadlineOnModelledClock(const Scenario& sc, bool rig_folder) {
  return !rig_folder && sc.transport == Transport::kVirtual && sc.delay_mode == DelayMode::kFixed;
}

ReplayResult Replay(const Scenario& sc, const std::vector<ReplayFrame>& frames, double tolerance,
                    bool modelled_deadline) {
  NmpcConfig config = sc.controller;
  if (!modelled_deadline) config.step_deadline_s = 0.0;
  NmpcController controller(DeriveLumpedConstants(sc.parameters), config);
  ModelledStepClock modelled;
  if (modelled_deadline) controller.set_step_clock(&modelled);
  ReplayResult r;
  r.tolerance = tolerance;
  r.deadline_modelled = modelled_deadline;
  r.u_replayed.assign(frames.size(), std::numeric_limits<double>::quiet_NaN());
  double set_point = 0.0, sum2 = 0.0, in_force_before = 0.0;
  for (size_t i = 0; i < frames.size(); ++i) {
    const ReplayFrame& f = frames[i];
    if (!f.stepped) continue;
    if (f.step_deadline != "none") {
      r.deadline_stopped += f.step_deadline == "stopped";
      r.deadline_hit += f.step_deadline == "hit";
      if (r.first_deadline < 0) r.first_deadline = static_cast<long>(i);
    }
    if (f.set_point_m != set_point) {
      set_point = f.set_point_m;
      controller.set_set_point(set_point);
    }
    // The loop's AppliedInputs: the recorded ones, else rebuilt from the
    // input in force at the previous stepped frame and at this one.
    double u;
    if (f.u_in_force) {
      AppliedInputs applied;
      applied.now = *f.u_in_force;
      if (f.u_intervals && !f.u_intervals->empty()) {
        applied.intervals = static_cast<int>(std::min<size_t>(f.u_intervals->size(), applied.interval.size()));
        std::copy_n(f.u_intervals->begin(), applied.intervals, applied.interval.begin());
      } else {
        applied.interval[0] = MeanInputOverInterval(sc.controller, in_force_before, *f.u_in_force);
      }
      u = controller.Step(f.p, f.theta, f.dt_s, applied).u;
      in_force_before = *f.u_in_force;
    } else {
      u = controller.Step(f.p, f.theta, f.dt_s).u;
    }
    r.u_replayed[i] = u;
    const double d = std::abs(u - f.u_recorded);
    ++r.compared;
    const bool beyond = !(d <= tolerance);  // NaN too
    if (beyond && r.first_beyond < 0) r.first_beyond = static_cast<long>(i);
    r.max_abs_diff = std::isnan(d) ? d : std::max(r.max_abs_diff, d);
    sum2 += d * d;
  }
  r.rms_diff = r.compared > 0 ? std::sqrt(sum2 / static_cast<double>(r.compared)) : 0.0;
  return r;
}

}  // namespace nmpc
