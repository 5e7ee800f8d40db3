// Invariants over random faults (issue 18, section 5): many short runs of
// the closed loop in virtual time, each with faults of the table of
// scenarios/faults/ drawn at random times, every sample checked against
// what must hold whatever the faults do:
//   - the command, computed and applied, is finite and within u_max;
//   - the motor is at zero at every tick by which no command has reached the
//     board for the watchdog time (from the link's own arrival times, not
//     the board's bookkeeping), and whenever the board is TRIPPED;
//   - the motor is at zero at every tick k by which the newest command to
//     have arrived answers a frame a with k - a >= max(K, 2): its plan has
//     run out
//     (a quarter of the runs send K = 3, the others the default 8);
//   - the log has one row per sample, at t_k = k Delta;
//   - nothing is lost: every frame outside a blackout is handled, every
//     command answering one reaches the board with the modelled delay
//     (unless a blackout takes it), and a non-finite measurement is answered
//     by a fallback;
//   - a plausibility stop has a fault to explain it, a jump far beyond the
//     bounds always stops the motor at its sample, and after a stop the motor
//     stays at zero and no command arrives.
// Seeded: a failure names the run's seed. NMPC_FAULT_PROPERTY_RUNS sets the
// number of runs (1000 by default).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <random>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "plant/lumped_constants.hpp"
#include "src/run_report.hpp"
#include "src/run_scenario.hpp"

namespace nmpc {
namespace {

using Kind = ScenarioEvent::Kind;

constexpr std::uint64_t kMasterSeed = 18;
constexpr double kDuration = 1.5;  // 60 samples
constexpr double kFixedDelay = 0.0005;

int Runs() {
  const char* s = std::getenv("NMPC_FAULT_PROPERTY_RUNS");
  return s != nullptr ? std::max(1, std::atoi(s)) : 1000;
}

Scenario BaseScenario() {
  Scenario sc = ParseScenario(
      "plant: {model: bullet, parameters: scenarios/params/rig.yaml}\n"
      "duration_s: 1.5\n"
      "timing: {compute_delay: fixed, compute_delay_s: 0.0005}\n",
      "fault_property.yaml");
  return sc;
}

// One fault of the table, drawn.
ScenarioEvent DrawFault(std::mt19937_64& rng, double sample_s, bool* jump_big) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto between = [&](double lo, double hi) { return lo + (hi - lo) * unit(rng); };
  ScenarioEvent e;
  e.t_s = between(0.0, kDuration - 0.1);
  *jump_big = false;
  switch (std::uniform_int_distribution<int>(0, 5)(rng)) {
    case 0:
      e.kind = Kind::kBlackout;
      e.duration_s = between(0.05, 0.6);
      break;
    case 1:
      e.kind = Kind::kEncoderStuck;
      e.axis_cart = unit(rng) < 0.5;
      e.duration_s = between(0.05, 0.5);
      break;
    case 2: {
      e.kind = Kind::kEncoderGlitch;  // an encoder jump
      e.axis_cart = unit(rng) < 0.5;
      const int magnitude = std::uniform_int_distribution<int>(1000, 20000)(rng);
      e.counts = unit(rng) < 0.5 ? magnitude : -magnitude;
      // Far beyond the bound whatever the plant does in a sample: a cart
      // jump of 0.46 m or more (18 m/s against 11.25), a pendulum jump of
      // 3 rad or more (123 rad/s against 65.7).
      *jump_big = magnitude >= (e.axis_cart ? 10000 : 2000);
      break;
    }
    case 3: {
      e.kind = Kind::kMeasurementNan;
      const int v = std::uniform_int_distribution<int>(0, 2)(rng);
      e.value = v == 0 ? ScenarioEvent::BadValue::kNan
                       : v == 1 ? ScenarioEvent::BadValue::kPlusInf : ScenarioEvent::BadValue::kMinusInf;
      const int m = std::uniform_int_distribution<int>(0, 2)(rng);
      e.measurement = m == 0 ? ScenarioEvent::Measurement::kBoth
                             : m == 1 ? ScenarioEvent::Measurement::kCart : ScenarioEvent::Measurement::kPendulum;
      e.duration_s = between(0.02, 0.3);
      break;
    }
    case 4:  // into an end stop at speed
      e.kind = Kind::kCartPush;
      e.force_N = between(30.0, 80.0);
      e.duration_s = 0.1;
      e.sign = unit(rng) < 0.5 ? 1 : -1;
      break;
    default:
      e.kind = Kind::kComputeOverrun;
      e.compute_delay_s = between(sample_s * 1.01, 0.2);
      e.duration_s = between(0.05, 0.5);
      break;
  }
  return e;
}

struct Tally {
  long runs = 0, samples = 0, violations = 0, starved_runs = 0;
  std::map<std::string, long> faults, stops;
  long fallbacks = 0, trips = 0, deadline_misses = 0, end_stop_hits = 0, plan_run_out = 0;
};

class RunChecker {
 public:
  RunChecker(const Scenario& sc, const std::vector<LoopSample>& log, std::uint64_t seed,
             const std::vector<bool>& big_jumps, Tally& tally)
      : sc_(sc), log_(log), seed_(seed), big_jumps_(big_jumps), tally_(tally) {}

  void Check() {
    const double dt = sc_.controller.sample_s;
    const double u_max = sc_.controller.u_max;
    const auto steps = static_cast<size_t>(std::lround(std::floor(sc_.duration_s / dt + 1e-9)));
    Expect(log_.size() == steps, fmt::format("{} rows for {} samples", log_.size(), steps));
    std::vector<double> arrivals;
    std::vector<std::pair<double, size_t>> answers;  // (arrival, the frame answered)
    for (size_t a = 0; a < log_.size(); ++a) {
      const LoopSample& s = log_[a];
      if (!s.command_arrived) continue;
      arrivals.push_back(s.t + s.loop_delay_s);
      answers.emplace_back(s.t + s.loop_delay_s, a);
    }
    std::sort(arrivals.begin(), arrivals.end());
    std::sort(answers.begin(), answers.end());
    // Entry 0 stays in force through tick a + 1 whatever K is.
    const size_t run_out = std::max<size_t>(static_cast<size_t>(sc_.controller.plan_inputs_sent), 2);
    size_t next_answer = 0;
    long newest_answer = -1;
    size_t next = 0;
    double newest = -std::numeric_limits<double>::infinity();
    long stop_row = -1;
    for (size_t k = 0; k < log_.size(); ++k) {
      const LoopSample& s = log_[k];
      ++tally_.samples;
      const std::string at = fmt::format("t = {}", s.t);
      Expect(s.t == static_cast<double>(k) * dt, at + ": not the sample time of row " + std::to_string(k));
      // The command, applied and computed.
      Expect(std::isfinite(s.u_applied) && std::abs(s.u_applied) <= u_max,
             fmt::format("{}: applied u = {}", at, s.u_applied));
      if (s.controlled) {
        Expect(std::isfinite(s.control.u) && std::abs(s.control.u) <= u_max,
               fmt::format("{}: computed u = {}", at, s.control.u));
      }
      // The watchdog, from the link's arrivals (one at t_k itself comes after tick k).
      while (next < arrivals.size() && arrivals[next] < s.t) newest = arrivals[next++];
      if (s.t - newest >= sc_.watchdog_timeout_s) {
        Expect(s.u_applied == 0.0, fmt::format("{}: u = {} with no command for {} s", at, s.u_applied, s.t - newest));
      }
      if (s.watchdog) Expect(s.u_applied == 0.0, at + ": TRIPPED with the motor driven");
      // The plan buffer: the newest plan to have arrived (a larger frame
      // answered is a larger seq) has run out by k = a + K.
      while (next_answer < answers.size() && answers[next_answer].first < s.t) {
        newest_answer = std::max(newest_answer, static_cast<long>(answers[next_answer++].second));
      }
      if (newest_answer >= 0 && k - static_cast<size_t>(newest_answer) >= run_out) {
        ++tally_.plan_run_out;
        Expect(s.u_applied == 0.0, fmt::format("{}: u = {} after the plan answering t = {} ran out", at, s.u_applied,
                                               log_[static_cast<size_t>(newest_answer)].t));
      }
      // Nothing lost.
      const bool dark = Covered(Kind::kBlackout, s.t);
      Expect(s.frame_lost == dark, fmt::format("{}: frame_lost {} in blackout {}", at, s.frame_lost, dark));
      Expect(s.controlled == !s.frame_lost, fmt::format("{}: frame delivered but not handled", at));
      const double compute = Overrun(s.t);
      const bool sent = s.controlled && (!s.stopped || s.stop.reason != StopReason::kNone) && !s.watchdog;
      if (sent) {
        Expect(s.command_arrived || (s.command_lost && Covered(Kind::kBlackout, s.t + compute)),
               fmt::format("{}: the command neither arrived nor went into a blackout", at));
      }
      if (s.command_arrived) {
        Expect(s.loop_delay_s == compute, fmt::format("{}: loop delay {} for compute {}", at, s.loop_delay_s, compute));
        Expect(s.deadline_miss == (compute > dt), fmt::format("{}: deadline_miss {}", at, s.deadline_miss));
      }
      if (s.controlled && !s.measurement_finite && !s.stopped) {
        // The finite differences fall back; the EKF may instead plan from
        // its prediction over the missing measurement, which is finite.
        const bool predicted = sc_.controller.estimator == Estimator::kEkf && s.control.estimate.allFinite();
        Expect(s.control.fallback != Fallback::kNone || predicted,
               at + ": a non-finite measurement neither fell back nor was predicted over");
      }
      // The plausibility stop.
      if (s.stop.reason != StopReason::kNone) {
        Expect(stop_row < 0, at + ": a second stop");
        if (stop_row < 0) stop_row = static_cast<long>(k);
        Expect(Explains(s.stop.reason, s.t), fmt::format("{}: a stop ({}, {} beyond {}) no fault explains", at,
                                                         ToString(s.stop.reason), s.stop.value, s.stop.bound));
        ++tally_.stops[ToString(s.stop.reason)];
      }
      if (stop_row >= 0) {
        if (s.controlled) Expect(s.stopped, at + ": not stopped after the stop");
        const LoopSample& first = log_[static_cast<size_t>(stop_row)];
        if (static_cast<long>(k) > stop_row) Expect(!s.command_arrived, at + ": a command after the stop");
        if (first.command_arrived && s.t > first.t + first.loop_delay_s) {
          Expect(s.u_applied == 0.0, fmt::format("{}: u = {} after the stop's zero command", at, s.u_applied));
        }
      }
      if (s.control.fallback != Fallback::kNone) ++tally_.fallbacks;
      tally_.trips += s.watchdog;
      tally_.deadline_misses += s.deadline_miss;
    }
    // A jump far beyond the bounds stops the motor at its sample when the
    // controller saw finite measurements at that sample and the one before
    // (a jump behind a blackout or a non-finite stretch spreads over the
    // longer span), the loop had not stopped before, and the axis was not
    // stuck.
    for (size_t i = 0; i < sc_.events.size(); ++i) {
      if (!big_jumps_[i]) continue;
      const ScenarioEvent& e = sc_.events[i];
      const auto k = static_cast<size_t>(std::ceil(e.t_s / dt - 1e-9));
      if (k == 0 || k >= log_.size() || StuckNear(e.axis_cart, log_[k].t)) continue;
      const auto seen = [](const LoopSample& s) { return s.controlled && s.measurement_finite; };
      if (!seen(log_[k]) || !seen(log_[k - 1])) continue;
      if (stop_row >= 0 && static_cast<size_t>(stop_row) < k) continue;
      Expect(stop_row == static_cast<long>(k),
             fmt::format("a jump of {} counts ({}) at t = {} did not stop the motor at its sample", e.counts,
                         e.axis_cart ? "cart" : "pendulum", log_[k].t));
    }
    tally_.end_stop_hits += log_.empty() ? 0 : log_.back().end_stop_hits;
  }

 private:
  void Expect(bool ok, const std::string& what) {
    if (ok) return;
    ++tally_.violations;
    if (tally_.violations <= 20) ADD_FAILURE() << "run seed " << seed_ << ": " << what;
  }
  bool Covered(Kind kind, double t) const {
    for (const ScenarioEvent& e : sc_.events)
      if (e.kind == kind && e.Covers(t)) return true;
    return false;
  }
  double Overrun(double t) const {
    for (const ScenarioEvent& e : sc_.events)
      if (e.kind == Kind::kComputeOverrun && e.Covers(t)) return e.compute_delay_s;
    return kFixedDelay;
  }
  bool StuckNear(bool cart, double t) const {
    for (const ScenarioEvent& e : sc_.events)
      if (e.kind == Kind::kEncoderStuck && e.axis_cart == cart && t + 1e-12 >= e.t_s &&
          t < e.t_s + e.duration_s + 0.05)
        return true;
    return false;
  }
  // A stop needs a fault that makes the measurement wrong by then.
  bool Explains(StopReason reason, double t) const {
    for (const ScenarioEvent& e : sc_.events) {
      if (e.t_s > t + 1e-12) continue;
      if (reason == StopReason::kNonFinite && e.kind == Kind::kMeasurementNan) return true;
      if (reason != StopReason::kNonFinite && (e.kind == Kind::kEncoderGlitch || e.kind == Kind::kEncoderStuck))
        return true;
    }
    return false;
  }

  const Scenario& sc_;
  const std::vector<LoopSample>& log_;
  std::uint64_t seed_;
  const std::vector<bool>& big_jumps_;
  Tally& tally_;
};

TEST(FaultProperty, InvariantsHoldEverySampleOverRandomFaults) {
  const Scenario base = BaseScenario();
  Scenario starved_base = base;
  starved_base.controller.max_sqp_iterations = 1;
  starved_base.controller.max_qp_iterations = 1;
  // Odd runs with the finite differences, even ones with the default (the
  // EKF): both answers to a missing measurement are checked.
  Scenario fd_base = base, fd_starved_base = starved_base;
  fd_base.controller.estimator = Estimator::kFiniteDifference;
  fd_starved_base.controller.estimator = Estimator::kFiniteDifference;
  const LumpedConstants model = DeriveLumpedConstants(base.parameters);
  NmpcController nominal(model, base.controller);
  NmpcController starved(model, starved_base.controller);
  NmpcController nominal_fd(model, fd_base.controller);
  NmpcController starved_fd(model, fd_starved_base.controller);
  Scenario short_plan_base = base;
  short_plan_base.controller.plan_inputs_sent = 3;
  NmpcController short_plan(model, short_plan_base.controller);
  Tally tally;
  const int runs = Runs();
  for (int run = 0; run < runs; ++run) {
    const std::uint64_t seed = kMasterSeed * 1000003ULL + static_cast<std::uint64_t>(run);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const bool use_starved = unit(rng) < 0.25;
    const bool fd = run % 2 == 1;
    const bool short_k = !use_starved && run % 4 == 2;
    Scenario sc = use_starved ? (fd ? fd_starved_base : starved_base) : short_k ? short_plan_base : (fd ? fd_base : base);
    sc.seed = seed % 2147483647ULL;
    const int rearm[] = {0, 1, 2, 4};
    sc.rearm_after_frames = rearm[std::uniform_int_distribution<int>(0, 3)(rng)];
    sc.initial_state = State::Zero();
    sc.initial_state[kP] = -0.3 + 0.6 * unit(rng);
    // Mostly balancing; a quarter from hanging (a swing-up's speeds).
    sc.initial_state[kTheta] = unit(rng) < 0.25 ? 3.141592653589793 : -0.05 + 0.1 * unit(rng);
    std::vector<bool> big;
    const int faults = std::uniform_int_distribution<int>(1, 3)(rng);
    for (int i = 0; i < faults; ++i) {
      bool b = false;
      sc.events.push_back(DrawFault(rng, sc.controller.sample_s, &b));
      big.push_back(b);
      ++tally.faults[ToString(sc.events.back().kind)];
    }
    NmpcController& controller =
        use_starved ? (fd ? starved_fd : starved) : short_k ? short_plan : (fd ? nominal_fd : nominal);
    controller.Reset();
    const std::vector<LoopSample> log = RunScenarioLoop(sc, controller);
    const long before = tally.violations;
    RunChecker(sc, log, seed, big, tally).Check();
    if (tally.violations > before && tally.violations <= 20) {
      for (const ScenarioEvent& e : sc.events) {
        ADD_FAILURE() << "run seed " << seed << " had " << ToString(e.kind) << " at " << e.t_s << " for "
                      << e.duration_s << " s (counts " << e.counts << ", compute " << e.compute_delay_s << ")";
      }
    }
    ++tally.runs;
    tally.starved_runs += use_starved;
  }
  std::string faults, stops;
  long injected = 0;
  for (const auto& [k, n] : tally.faults) {
    faults += fmt::format(" {} {}", k, n);
    injected += n;
  }
  for (const auto& [k, n] : tally.stops) stops += fmt::format(" {} {}", k, n);
  fmt::print("fault property: {} runs ({} starved), {} faults injected:{}; {} samples checked; {} fallbacks, {} "
             "tripped samples, {} deadline misses, {} end-stop hits, {} samples after a plan ran out; stops:{}; {} "
             "violations\n",
             tally.runs, tally.starved_runs, injected, faults, tally.samples, tally.fallbacks, tally.trips,
             tally.deadline_misses, tally.end_stop_hits, tally.plan_run_out, stops.empty() ? " none" : stops, tally.violations);
  EXPECT_EQ(tally.violations, 0);
}

}  // namespace
}  // namespace nmpc
