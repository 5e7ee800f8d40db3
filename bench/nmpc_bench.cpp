// Timing of the control path. Each repetition times exactly one call (by the
// steady clock around it alone, per_call.hpp), so the reported median and
// max are those of single calls:
//   ./build/bench/nmpc_bench
// (Release build; pin to one core with `taskset -c 1` for steadier figures.)

#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

#include "bench/per_call.hpp"
#include "controller/lq_step.hpp"
#include "controller/nmpc_controller.hpp"
#include "controller/nmpc_qp.hpp"
#include "controller/shooting.hpp"
#include "controller/sqp.hpp"
#include "plant/angle.hpp"
#include "plant/physical_parameters.hpp"
#include "plant/reference_plant.hpp"

namespace nmpc {
namespace {

using bench::TimeOneCall;

struct Situation {
  double p_prev, theta_prev, p, theta;
};

// Two consecutive measurements (the estimator differentiates them).
Situation Hanging() { return {0.0, std::numbers::pi, 0.0, std::numbers::pi - 0.001}; }
Situation Swing() { return {0.30, 2.20, 0.36, 2.05}; }       // mid-swing, input saturated
Situation Upright() { return {0.10, 0.10, 0.13, 0.14}; }     // upright after a push

// The controller's configuration of a formulation: the default, or the
// paper's (controller.profile: paper). The step benchmarks run both, so
// that each figure of the default has the paper's beside it in one run.
NmpcConfig ConfigOf(Profile profile) {
  NmpcConfig c;
  c.profile = profile;
  ApplyProfile(&c);
  return c;
}

// One object per formulation, made by make() (a std::unique_ptr<T>) on
// first use: the harness calls a benchmark function once per repetition,
// and a control loop's state must outlive the repetitions.
template <class T, class Make>
T& PerProfile(Profile profile, Make make) {
  static std::unique_ptr<T> slots[2];
  auto& slot = slots[profile == Profile::kPaper ? 1 : 0];
  if (!slot) slot = make();
  return *slot;
}

void BM_ControlStep(benchmark::State& state, Situation s, Profile profile) {
  // One controller for all repetitions, as a control loop has one: a
  // repetition is then the step alone, not the step of a controller whose
  // storage was just allocated.
  NmpcController& ctl = PerProfile<NmpcController>(
      profile, [&] { return std::make_unique<NmpcController>(DeriveLumpedConstants(PhysicalParameters{}), ConfigOf(profile)); });
  int iters = 0;
  for (auto _ : state) {
    ctl.Reset();
    ctl.Step(s.p_prev, s.theta_prev);  // warm plan and estimator history
    const ControlRecord* r = nullptr;
    TimeOneCall(state, [&] { r = &ctl.Step(s.p, s.theta); });
    benchmark::DoNotOptimize(r->u);
    iters = r->sqp_iterations;
  }
  state.counters["sqp_iterations"] = iters;
}

// The default rig's model and the paper's weights with a workspace for
// them: the QP benchmarks time the solver on the paper's QP.
struct Shooting {
  NmpcConfig cfg = ConfigOf(Profile::kPaper);
  EulerModel model{DeriveLumpedConstants(PhysicalParameters{}), cfg.sample_s, cfg.euler_substeps};
  ShootingWorkspace ws{cfg.horizon, cfg.euler_substeps};
  CostWeights w = CostWeightsOf(cfg, model);
};

void BM_Linearize(benchmark::State& state) {
  Shooting s;
  State x0;
  x0 << 0.3, 2.2, 1.0, -3.0;
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(s.cfg.horizon, 0.3);
  for (auto _ : state) {
    TimeOneCall(state, [&] { Linearize(s.model, s.w, x0, u, &s.ws); });
    benchmark::DoNotOptimize(s.ws.hessian.data());
  }
}

// The first QP of the mid-swing step (the inputs start at zero).
QpProblem MidSwingQp() {
  Shooting s;
  State x0;
  x0 << 0.36, 2.05, 2.4, -6.0;
  NmpcQp qp(s.cfg);
  qp.Update(s.model, s.w, x0, Eigen::VectorXd::Zero(s.cfg.horizon + 1), false, &s.ws);
  return qp.problem();
}

// Goldfarb-Idnani on all 61 variables from a cold start.
void BM_QpSolve(benchmark::State& state) {
  const QpProblem qp = MidSwingQp();
  const int n = qp.num_variables(), m = qp.num_rows();
  GoldfarbIdnani solver(n, m, {2000, 1e-9});
  QpSolution sol(n, m);
  int it = 0;
  for (auto _ : state) {
    TimeOneCall(state, [&] { solver.Solve(qp, &sol); });
    it = sol.iterations;
  }
  state.counters["active_set_changes"] = it;
}

// The same QP warm-started with its own optimal active set (a warm start's
// best case: the guessed bounds' inputs eliminated, no change needed).
void BM_QpSolveWarm(benchmark::State& state) {
  const QpProblem qp = MidSwingQp();
  const int n = qp.num_variables(), m = qp.num_rows();
  GoldfarbIdnani solver(n, m, {2000, 1e-9});
  QpSolution cold(n, m), sol(n, m);
  solver.Solve(qp, &cold);
  int freed = 0;
  for (auto _ : state) {
    TimeOneCall(state, [&] { solver.Solve(qp, &sol, cold.active.data(), cold.active_count); });
    freed = solver.freed();
  }
  state.counters["fixed"] = solver.fixed_by_guess();
  state.counters["freed"] = freed;
  state.counters["active"] = cold.active_count;
}

// Step 0 of the same cold solve alone (a solver allowed no active-set
// change): the pair detection, the Cholesky factorisation, J = L^-T and
// the first search for a violated constraint. With BM_QpSolve it gives
// the cost of one active-set change: (solve - start) / changes.
void BM_QpStart(benchmark::State& state) {
  const QpProblem qp = MidSwingQp();
  const int n = qp.num_variables(), m = qp.num_rows();
  GoldfarbIdnani solver(n, m, {0, 1e-9});
  QpSolution sol(n, m);
  for (auto _ : state) {
    TimeOneCall(state, [&] { solver.Solve(qp, &sol); });
    benchmark::DoNotOptimize(sol.z.data());
  }
}

// One rollout of a mid-swing plan with its cost: the line search's unit.
void BM_Rollout(benchmark::State& state) {
  Shooting s;
  State x0;
  x0 << 0.36, 2.05, 2.4, -6.0;
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(s.cfg.horizon, 0.3);
  Trajectory x(4, s.cfg.horizon + 1);
  SubstepStates substeps(EulerModel::kRecord, s.cfg.horizon * s.cfg.euler_substeps);
  for (auto _ : state) {
    double f = 0.0;
    TimeOneCall(state, [&] { f = Rollout(s.model, s.w, x0, u, &x, &substeps); });
    benchmark::DoNotOptimize(f);
  }
}

// A step whose caps never end it (1000 SQP iterations, no KKT exit), ended
// by a 1 ms deadline on the steady clock: its time is the deadline plus
// what the step does after the check that stopped it.
void BM_ControlStepAtDeadline(benchmark::State& state) {
  static NmpcController& ctl = *[] {
    NmpcConfig c = ConfigOf(Profile::kDefault);
    c.max_sqp_iterations = 1000;
    c.kkt_tolerance = 0.0;
    c.step_deadline_s = 1e-3;
    return new NmpcController(DeriveLumpedConstants(PhysicalParameters{}), c);
  }();
  const Situation s = Swing();
  int hits = 0, iterations = 0;
  for (auto _ : state) {
    ctl.Reset();
    ctl.Step(s.p_prev, s.theta_prev);
    const ControlRecord* r = nullptr;
    TimeOneCall(state, [&] { r = &ctl.Step(s.p, s.theta); });
    hits += r->deadline == DeadlineOutcome::kHit;
    iterations = r->sqp_iterations;
  }
  state.counters["hit"] = hits;
  state.counters["sqp_iterations"] = iterations;
}

// The Gauss-Newton step of an upright state with nothing binding, by the
// Riccati recursion (what the SQP uses for such QPs instead of the solver).
void BM_LqStep(benchmark::State& state) {
  Shooting s;
  State x0;
  x0 << 0.05, 0.02, 0.0, 0.1;
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(s.cfg.horizon);
  Linearize(s.model, s.w, x0, u, &s.ws);
  LqStep lq(s.cfg.horizon);
  Eigen::VectorXd du(s.cfg.horizon), dp(s.cfg.horizon);
  for (auto _ : state) {
    TimeOneCall(state, [&] { lq.Solve(s.ws, s.w, u, &du, &dp); });
    benchmark::DoNotOptimize(du.data());
  }
}

// One control step of a running closed loop: the swing-up from hanging at
// rest on the CVODE plant, ideal measurements, the command applied at once.
// Each repetition is the next sample of the same run (400 repetitions =
// 10 s), so the median and max are over the steps of a real swing-up and
// balance, warm starts and all.
void BM_ClosedLoopStep(benchmark::State& state, Profile profile) {
  struct Loop {
    explicit Loop(Profile p)
        : plant(DeriveLumpedConstants(PhysicalParameters{})),
          ctl(DeriveLumpedConstants(PhysicalParameters{}), ConfigOf(p)) {
      State x0;
      x0 << 0.0, std::numbers::pi, 0.0, 0.0;
      plant.Reset(x0);
    }
    ReferencePlant plant;
    NmpcController ctl;
    double u = 0.0;
  };
  Loop& loop = PerProfile<Loop>(profile, [&] { return std::make_unique<Loop>(profile); });
  for (auto _ : state) {
    const State x = loop.plant.state();
    const ControlRecord* r = nullptr;
    TimeOneCall(state, [&] { r = &loop.ctl.Step(x[kP], x[kTheta]); });
    loop.u = r->u;
    loop.plant.Advance(NmpcConfig{}.sample_s, loop.u);
    state.counters["sqp_iterations"] = r->sqp_iterations;
  }
}

// The mid-swing steps of a running loop: the run of BM_ClosedLoopStep (the
// swing-up on the CVODE plant) is played once, and the controller is kept
// as the loop left it before each sample whose command came out saturated
// with the pendulum between 0.8 and 2.6 rad from upright. Repetition i times
// the step of snapshot i mod their number from that controller (its warm
// start and estimator history), so the median and max are over the real
// saturated mid-swing steps. BM_ControlStep/swing is the same regime
// entered from a reset (a warm start computed with no velocity yet), which
// is harder.
void BM_ControlStepMidSwing(benchmark::State& state, Profile profile) {
  struct Snapshot {
    NmpcController ctl;
    double p, theta;
  };
  using Snapshots = std::vector<Snapshot>;
  const Snapshots& snapshots = PerProfile<Snapshots>(profile, [&] {
    const LumpedConstants constants = DeriveLumpedConstants(PhysicalParameters{});
    ReferencePlant plant(constants);
    State x0;
    x0 << 0.0, std::numbers::pi, 0.0, 0.0;
    plant.Reset(x0);
    NmpcController ctl(constants, ConfigOf(profile));
    auto kept = std::make_unique<Snapshots>();
    for (int k = 0; k < 400; ++k) {
      const State x = plant.state();
      const NmpcController before = ctl;
      const double u = ctl.Step(x[kP], x[kTheta]).u;
      const double from_upright = std::abs(WrapAngle(x[kTheta]));
      if (std::abs(u) >= NmpcConfig{}.u_max && from_upright > 0.8 && from_upright < 2.6)
        kept->push_back({before, x[kP], x[kTheta]});
      plant.Advance(NmpcConfig{}.sample_s, u);
    }
    return kept;
  });
  if (snapshots.empty()) {
    state.SkipWithError("the swing-up had no saturated mid-swing sample");
    return;
  }
  NmpcController& ctl = PerProfile<NmpcController>(profile, [&] { return std::make_unique<NmpcController>(snapshots.front().ctl); });
  static size_t next[2] = {0, 0};
  for (auto _ : state) {
    const Snapshot& s = snapshots[next[profile == Profile::kPaper ? 1 : 0]++ % snapshots.size()];
    ctl = s.ctl;
    const ControlRecord* r = nullptr;
    TimeOneCall(state, [&] { r = &ctl.Step(s.p, s.theta); });
    benchmark::DoNotOptimize(r->u);
  }
  state.counters["samples"] = static_cast<double>(snapshots.size());
}

#define NMPC_PER_CALL(fn) BENCHMARK(fn)->NMPC_PER_CALL_OPTIONS(benchmark::kMicrosecond, 300)
#define NMPC_PER_CALL_CAPTURE(fn, name, ...) \
  BENCHMARK_CAPTURE(fn, name, __VA_ARGS__)->NMPC_PER_CALL_OPTIONS(benchmark::kMicrosecond, 300)

// BM_ControlStep/hanging, /swing, /upright, each of the default and of the
// paper's formulation (/paper), interleaved so that a noisy stretch of the
// machine hits both alike.
NMPC_PER_CALL_CAPTURE(BM_ControlStep, hanging, Hanging(), Profile::kDefault);
NMPC_PER_CALL_CAPTURE(BM_ControlStep, hanging/paper, Hanging(), Profile::kPaper);
NMPC_PER_CALL_CAPTURE(BM_ControlStep, swing, Swing(), Profile::kDefault);
NMPC_PER_CALL_CAPTURE(BM_ControlStep, swing/paper, Swing(), Profile::kPaper);
NMPC_PER_CALL_CAPTURE(BM_ControlStep, upright, Upright(), Profile::kDefault);
NMPC_PER_CALL_CAPTURE(BM_ControlStep, upright/paper, Upright(), Profile::kPaper);
NMPC_PER_CALL_CAPTURE(BM_ControlStepMidSwing, default, Profile::kDefault);
NMPC_PER_CALL_CAPTURE(BM_ControlStepMidSwing, paper, Profile::kPaper);
NMPC_PER_CALL(BM_Linearize);
NMPC_PER_CALL(BM_QpSolve);
NMPC_PER_CALL(BM_QpSolveWarm);
NMPC_PER_CALL(BM_LqStep);
NMPC_PER_CALL(BM_QpStart);
NMPC_PER_CALL(BM_Rollout);
NMPC_PER_CALL(BM_ControlStepAtDeadline);
BENCHMARK_CAPTURE(BM_ClosedLoopStep, default, Profile::kDefault)
    ->NMPC_PER_CALL_OPTIONS(benchmark::kMicrosecond, 400);
BENCHMARK_CAPTURE(BM_ClosedLoopStep, paper, Profile::kPaper)->NMPC_PER_CALL_OPTIONS(benchmark::kMicrosecond, 400);

}  // namespace
}  // namespace nmpc

BENCHMARK_MAIN();
