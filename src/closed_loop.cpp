#include "src/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "src/scenario_events.hpp"

namespace nmpc {
namespace {

struct Command {
  double arrival = 0.0;
  long seq = 0;
  double u = 0.0;
};

// The device's side: encoder reading with optional noise and glitches,
// command hold and watchdog.
class Device {
 public:
  Device(EncoderPair& enc, const LoopOptions& o)
      : enc_(enc), noise_rng_(o.seed ^ 0x9e3779b97f4a7c15ULL), noise_p_(o.sensor_noise_p_counts),
        noise_theta_(o.sensor_noise_theta_counts), timeout_(o.watchdog_timeout_s) {}

  void Sample(const Plant& plant, double* p, double* theta) {
    std::normal_distribution<double> n01(0.0, 1.0);
    // Draw both always: switching noise on and off keeps the stream aligned.
    const double np = n01(noise_rng_), nt = n01(noise_rng_);
    const std::int64_t cp = enc_.cart.Count(plant.cart_encoder_position()) + glitch_p_ +
                            std::llround(noise_p_ * np);
    const std::int64_t ct = enc_.pendulum.Count(plant.state()[kTheta]) + glitch_theta_ +
                            std::llround(noise_theta_ * nt);
    *p = enc_.cart.Decode(cp);
    *theta = enc_.pendulum.Decode(ct);
  }
  void Apply(const Command& c) {
    if (c.seq <= last_seq_) return;  // an older command overtaken by a newer one
    last_seq_ = c.seq;
    u_ = c.u;
    last_valid_ = c.arrival;
    tripped_ = false;
  }
  double watchdog_deadline() const { return tripped_ ? std::numeric_limits<double>::infinity() : last_valid_ + timeout_; }
  void Trip() {
    tripped_ = true;
    u_ = 0.0;
  }
  double u() const { return u_; }
  bool tripped() const { return tripped_; }

  void SetNoise(bool on, double p_counts, double theta_counts) {
    noise_p_ = on ? p_counts : 0.0;
    noise_theta_ = on ? theta_counts : 0.0;
  }
  void Glitch(bool cart_axis, int counts) { (cart_axis ? glitch_p_ : glitch_theta_) += counts; }

 private:
  EncoderPair& enc_;
  std::mt19937_64 noise_rng_;
  double noise_p_, noise_theta_;
  std::int64_t glitch_p_ = 0, glitch_theta_ = 0;
  double timeout_;
  double u_ = 0.0;
  long last_seq_ = -1;
  double last_valid_ = 0.0;
  bool tripped_ = false;
};

}  // namespace

std::vector<LoopSample> RunClosedLoop(Plant& plant, EncoderPair& encoders,
                                      NmpcController& controller, const LoopOptions& options,
                                      const ProgressFn& progress) {
  const double dt = controller.config().sample_s;
  const long steps = std::lround(std::floor(options.duration_s / dt + 1e-9));
  std::vector<LoopSample> log;
  log.reserve(static_cast<size_t>(steps));
  Device device(encoders, options);
  SimulatedLink link(options.link, options.seed);
  std::vector<Command> in_flight;  // commands on the downlink
  std::vector<ScenarioEvent> events = options.events;
  std::stable_sort(events.begin(), events.end(),
                   [](const ScenarioEvent& a, const ScenarioEvent& b) { return a.t_s < b.t_s; });
  size_t next_event = 0;
  double set_point = 0.0;
  // The device's and the controller's events; disturbances are the plant's,
  // handed to it before the run.
  struct LoopEffects final : EventEffects {
    Device& device;
    NmpcController& controller;
    double& set_point;
    LoopEffects(Device& d, NmpcController& c, double& s) : device(d), controller(c), set_point(s) {}
    void SetSensorNoise(bool on, double p_counts, double theta_counts) override {
      device.SetNoise(on, p_counts, theta_counts);
    }
    void GlitchEncoder(bool cart_axis, int counts) override { device.Glitch(cart_axis, counts); }
    void MoveSetPoint(double p_m) override {
      set_point = p_m;
      controller.set_set_point(p_m);
    }
  } effects(device, controller, set_point);
  double last_frame_t = -1.0;

  for (long k = 0; k < steps; ++k) {
    const double t_k = static_cast<double>(k) * dt;
    // Events due at this sample act before the device samples.
    while (next_event < events.size() && events[next_event].t_s <= t_k + 1e-12) {
      Dispatch(events[next_event++], effects);
    }

    LoopSample s;
    s.t = t_k;
    s.x_true = plant.state();
    s.u_applied = device.u();
    s.watchdog = device.tripped();
    s.set_point_m = set_point;
    device.Sample(plant, &s.p_measured, &s.theta_measured);

    const double up = link.Uplink();
    const double down = link.Downlink();
    s.frame_lost = up < 0.0;
    if (!s.frame_lost) {
      const double since =
          last_frame_t < 0.0 ? 0.0 : static_cast<double>(std::llround(t_k * 1e6) - std::llround(last_frame_t * 1e6)) / 1e6;
      last_frame_t = t_k;
      s.control = controller.Step(s.p_measured, s.theta_measured, since);
      s.controlled = true;
      const Trajectory& pred = controller.predicted();
      s.predicted_p.resize(static_cast<size_t>(pred.cols()));
      s.predicted_theta.resize(static_cast<size_t>(pred.cols()));
      for (Eigen::Index i = 0; i < pred.cols(); ++i) {
        s.predicted_p[static_cast<size_t>(i)] = pred(kP, i);
        s.predicted_theta[static_cast<size_t>(i)] = pred(kTheta, i);
      }
      const int evals = controller.sqp().cost_evals();
      s.cost_eval_time_s = evals > 0 ? controller.sqp().cost_eval_time_s() / evals : 0.0;
      s.compute_delay_s = options.delay_mode == DelayMode::kFixed ? options.fixed_delay_s
                                                                  : s.control.solve_time_s;
      s.command_lost = down < 0.0;
      if (!s.command_lost) {
        s.loop_delay_s = up + s.compute_delay_s + down;
        s.deadline_miss = s.loop_delay_s > dt;
        const double fs = options.pwm_full_scale;
        in_flight.push_back({t_k + s.loop_delay_s, k, static_cast<double>(std::lround(s.control.u * fs)) / fs});
      }
    }

    // Advance to t_{k+1}, applying arrivals and the watchdog in time order.
    const double t_next = t_k + dt;
    double t = t_k;
    for (;;) {
      double t_event = t_next;
      auto first = std::min_element(in_flight.begin(), in_flight.end(),
                                    [](const Command& a, const Command& b) { return a.arrival < b.arrival; });
      const bool have_cmd = first != in_flight.end() && first->arrival < t_next;
      if (have_cmd) t_event = std::max(first->arrival, t);
      const double wd = device.watchdog_deadline();
      const bool watchdog_first = wd <= t_event && wd <= t_next;
      if (watchdog_first) t_event = std::max(wd, t);
      if (t_event > t) plant.Advance(t_event - t, device.u());
      t = t_event;
      if (watchdog_first) {
        device.Trip();
        continue;
      }
      if (!have_cmd) break;
      device.Apply(*first);
      in_flight.erase(first);
    }
    if (t_next > t) plant.Advance(t_next - t, device.u());
    log.push_back(s);
    if (progress && (k % 20 == 0 || k + 1 == steps)) {
      progress(static_cast<double>(k + 1) / static_cast<double>(steps));
    }
  }
  return log;
}

}  // namespace nmpc
