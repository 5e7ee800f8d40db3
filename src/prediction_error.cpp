#include "src/prediction_error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "plant/angle.hpp"
#include "src/output_file.hpp"

namespace nmpc {
namespace {

// Advances x over sample interval i after sample k, [t_k + i Delta,
// t_k + (i+1) Delta), from run time t_k + *tau on (*tau the offset reached
// so far), under the input the motor had there: u_applied of sample k+i up
// to its switch, then that of sample k+i+1.
void AdvanceInterval(const EulerModel& model, const std::vector<PredictionSample>& samples, size_t k, int i,
                     State* x, double* tau) {
  const double dt = model.sample_s();
  const PredictionSample& here = samples[k + static_cast<size_t>(i)];
  const PredictionSample& next = samples[k + static_cast<size_t>(i) + 1];
  const double a = static_cast<double>(i) * dt, b = static_cast<double>(i + 1) * dt;
  // No switch within the sample when the command came at its end or later
  // (compared as an offset: a + dt need not round to b).
  const bool at_end = !(here.switch_s < dt), at_start = !(here.switch_s > 0.0);
  const double sw = at_end ? b : at_start ? a : a + here.switch_s;
  if (*tau <= a) {
    // A whole sample under one input: the step the SQP's model takes.
    if (at_end || here.u_applied == next.u_applied) {
      *x = model.Step(*x, here.u_applied);
      *tau = b;
      return;
    }
    if (at_start) {
      *x = model.Step(*x, next.u_applied);
      *tau = b;
      return;
    }
  }
  const auto piece = [&](double to, double u) {
    if (to <= *tau) return;
    *x = model.Advance(*x, u, to - *tau);
    *tau = to;
  };
  piece(sw, here.u_applied);
  piece(b, next.u_applied);
}

}  // namespace

std::vector<int> StandardPredictionHorizons() { return {1, 10, 30, 60}; }

std::vector<PredictionSample> PredictionSamplesOf(const std::vector<LoopSample>& log, double sample_s,
                                                  bool rig_log) {
  std::vector<PredictionSample> out(log.size());
  for (size_t i = 0; i < log.size(); ++i) {
    const LoopSample& s = log[i];
    PredictionSample& p = out[i];
    p.t = s.t;
    // An experiment's sample (open_loop) has no estimate the NMPC planned from.
    p.start = s.controlled && !s.stopped && !s.open_loop && s.control.estimate.allFinite();
    p.estimate = s.control.estimate;
    p.input_offset = s.control.input_bias;
    p.u_applied = s.u_applied;
    if (rig_log) {
      p.switch_s = std::clamp(s.compute_delay_s, 0.0, sample_s);
      p.measured = !s.frame_lost;
    } else {
      // rig-emulator's truth.csv (a testbench run over UDP) has the loop
      // delay of the commands that came, not the flag.
      const bool arrived = s.command_arrived || (!s.frame_lost && !s.command_lost && s.loop_delay_s > 0.0);
      p.switch_s = arrived && s.loop_delay_s >= 0.0 && s.loop_delay_s < sample_s ? s.loop_delay_s : sample_s;
      p.measured = true;
      p.has_truth = true;
      p.truth = s.x_true;
    }
    p.measured = p.measured && std::isfinite(s.p_measured) && std::isfinite(s.theta_measured);
    p.p_meas = s.p_measured;
    p.theta_meas = s.theta_measured;
  }
  return out;
}

const HorizonError* PredictionReport::At(int horizon) const {
  for (const HorizonError& h : horizons)
    if (h.horizon == horizon) return &h;
  return nullptr;
}

State PredictFrom(const EulerModel& model, const std::vector<PredictionSample>& samples, size_t k, int h,
                  double delay_compensation_s) {
  EulerModel m = model;
  m.set_input_offset(samples[k].input_offset);
  State x = samples[k].estimate;
  double tau = delay_compensation_s;
  for (int i = 0; i < h; ++i) AdvanceInterval(m, samples, k, i, &x, &tau);
  return x;
}

PredictionReport ComputePredictionError(const std::vector<PredictionSample>& samples, const EulerModel& model,
                                        double delay_compensation_s, std::vector<int> horizons) {
  std::sort(horizons.begin(), horizons.end());
  horizons.erase(std::unique(horizons.begin(), horizons.end()), horizons.end());
  PredictionReport r;
  const size_t n = samples.size(), nh = horizons.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.t.resize(n);
  for (size_t k = 0; k < n; ++k) r.t[k] = samples[k].t;
  r.p_error.assign(nh, std::vector<double>(n, nan));
  r.theta_error.assign(nh, std::vector<double>(n, nan));
  struct Sums {
    double p2 = 0.0, theta2 = 0.0;
  };
  std::vector<Sums> measured(nh), truth(nh), alone(nh);
  r.horizons.resize(nh);
  for (size_t j = 0; j < nh; ++j) r.horizons[j].horizon = horizons[j];
  const int longest = nh == 0 ? 0 : horizons.back();
  const auto add = [](ErrorStats* e, Sums* sums, double dp, double dth) {
    ++e->samples;
    sums->p2 += dp * dp;
    sums->theta2 += dth * dth;
    e->max_p = std::max(e->max_p, std::abs(dp));
    e->max_theta = std::max(e->max_theta, std::abs(dth));
  };
  EulerModel m = model;
  for (size_t k = 0; k < n; ++k) {
    if (!samples[k].start) continue;
    // From the estimate, with the step's input offset.
    m.set_input_offset(samples[k].input_offset);
    State x = samples[k].estimate;
    double tau = delay_compensation_s;
    size_t next = 0;  // the next horizon to record
    for (int i = 0; i < longest && k + static_cast<size_t>(i) + 1 < n; ++i) {
      AdvanceInterval(m, samples, k, i, &x, &tau);
      if (i + 1 != horizons[next]) continue;
      const PredictionSample& target = samples[k + static_cast<size_t>(i) + 1];
      HorizonError& e = r.horizons[next];
      if (target.measured) {
        const double dp = x[kP] - target.p_meas, dth = WrapAngle(x[kTheta] - target.theta_meas);
        r.p_error[next][k] = dp;
        r.theta_error[next][k] = dth;
        add(&e.measured, &measured[next], dp, dth);
      }
      if (target.has_truth) {
        add(&e.truth, &truth[next], x[kP] - target.truth[kP], WrapAngle(x[kTheta] - target.truth[kTheta]));
      }
      ++next;
    }
    // From the plant's true state at t_k, the model alone.
    if (!samples[k].has_truth) continue;
    m.set_input_offset(0.0);
    x = samples[k].truth;
    tau = 0.0;
    next = 0;
    for (int i = 0; i < longest && k + static_cast<size_t>(i) + 1 < n; ++i) {
      AdvanceInterval(m, samples, k, i, &x, &tau);
      if (i + 1 != horizons[next]) continue;
      const PredictionSample& target = samples[k + static_cast<size_t>(i) + 1];
      add(&r.horizons[next].model, &alone[next], x[kP] - target.truth[kP],
          WrapAngle(x[kTheta] - target.truth[kTheta]));
      ++next;
    }
  }
  const auto rms = [](double sum, long count) { return count > 0 ? std::sqrt(sum / static_cast<double>(count)) : 0.0; };
  for (size_t j = 0; j < nh; ++j) {
    HorizonError& e = r.horizons[j];
    e.measured.rms_p = rms(measured[j].p2, e.measured.samples);
    e.measured.rms_theta = rms(measured[j].theta2, e.measured.samples);
    e.truth.rms_p = rms(truth[j].p2, e.truth.samples);
    e.truth.rms_theta = rms(truth[j].theta2, e.truth.samples);
    e.model.rms_p = rms(alone[j].p2, e.model.samples);
    e.model.rms_theta = rms(alone[j].theta2, e.model.samples);
  }
  return r;
}

nlohmann::json PredictionJson(const PredictionReport& r, bool truth) {
  const auto stats = [](const ErrorStats& s) {
    return nlohmann::json{{"samples", s.samples}, {"rms_p_m", s.rms_p},       {"max_p_m", s.max_p},
                          {"rms_theta_rad", s.rms_theta}, {"max_theta_rad", s.max_theta}};
  };
  nlohmann::json list = nlohmann::json::array();
  for (const HorizonError& h : r.horizons) {
    nlohmann::json e = stats(h.measured);
    e["horizon"] = h.horizon;
    if (truth) {
      e["truth"] = stats(h.truth);
      e["model"] = stats(h.model);
    }
    list.push_back(e);
  }
  return list;
}

void WritePredictionCsv(const std::string& path, const PredictionReport& r) {
  OutputFile f(path);
  f.Print("t");
  for (const HorizonError& h : r.horizons) f.Print(",p_err_h{},theta_err_h{}", h.horizon, h.horizon);
  f.Print("\n");
  for (size_t k = 0; k < r.t.size(); ++k) {
    f.Print("{:.17g}", r.t[k]);
    for (size_t j = 0; j < r.horizons.size(); ++j) {
      if (std::isnan(r.p_error[j][k])) {
        f.Print(",,");
      } else {
        f.Print(",{:.9g},{:.9g}", r.p_error[j][k], r.theta_error[j][k]);
      }
    }
    f.Print("\n");
  }
  f.Close();
}

}  // namespace nmpc
