// iterations_study: why do 4 SQP iterations suffice? (issue 16; docs/iterations.md)
//
// Runs each scenario file of a grid (scripts/swing_grid.py --write-only DIR)
// for every profile and SQP iteration cap, in virtual time exactly as
// `testbench run FILE --set controller.profile=P --set
// controller.max_sqp_iterations=C` does, and records per run: the
// expectations' verdict, the closed-loop cost, the step's solve times. At
// every K-th sample of the first runs it also measures the optimality gap of
// the returned plan: the plan's merit (objective + rho1 * largest violation,
// both evaluated by one function) against the best local optimum Ipopt finds for the same NLP from the same
// estimate, started from the plan itself, from zero and from the upright
// LQR's clipped rollout. The plans are recovered by replaying the logged
// measurements through a second controller of the same configuration (the
// controller is deterministic; the replay's commands are checked against
// the log's, bit for bit).
//
//   iterations_study --grid DIR --out DIR [--runs N] [--caps 1,2,3,4,8,50]
//                    [--profiles default,paper] [--gap-every K] [--gap-runs M]
//                    [--shard I/N]
//
// Writes runs-I.csv, gaps-I.csv and traces-I.csv into --out
// (scripts/plot_iterations.py draws the figures). Exit status: 0 done,
// 2 bad input, 3 a replay that does not reproduce its run.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "controller/nmpc_controller.hpp"
#include "controller/shooting.hpp"
#include "controller/terminal_cost.hpp"
#include "plant/angle.hpp"
#include "plant/input_error.hpp"
#include "reference/ipopt_reference.hpp"
#include "src/run_report.hpp"
#include "src/run_scenario.hpp"
#include "src/scenario.hpp"

namespace fs = std::filesystem;

namespace {

struct Args {
  std::string grid;
  std::string out;
  int runs = 40;
  std::vector<int> caps = {1, 2, 3, 4, 8, 50};
  std::vector<std::string> profiles = {"default", "paper"};
  int gap_every = 10;
  int gap_runs = 10;
  std::vector<int> trace_runs = {0};
  std::string shard = "0/1";
};

void DrawProgress(double fraction, const std::string& what) {
  constexpr int kWidth = 40;
  const int filled = std::clamp(static_cast<int>(fraction * kWidth + 0.5), 0, kWidth);
  std::fprintf(stderr, "\r  [%s%s] %3d%% %-40s", std::string(static_cast<size_t>(filled), '#').c_str(),
               std::string(static_cast<size_t>(kWidth - filled), '.').c_str(),
               static_cast<int>(fraction * 100.0 + 0.5), what.c_str());
  std::fflush(stderr);
}

// The paper's stage cost on the true state (theta wrapped), the same
// yardstick for every profile: sum over the samples of x^T Q x + R u^2.
double ClosedLoopCost(const std::vector<nmpc::LoopSample>& log) {
  const nmpc::NmpcConfig paper;
  double j = 0.0;
  for (const nmpc::LoopSample& s : log) {
    nmpc::State x = s.x_true;
    x[nmpc::kTheta] = nmpc::WrapAngle(x[nmpc::kTheta]);
    for (int i = 0; i < 4; ++i) j += paper.q[static_cast<size_t>(i)] * x[i] * x[i];
    j += paper.r * s.u_applied * s.u_applied;
  }
  return j;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t i = static_cast<size_t>(std::min<double>(static_cast<double>(v.size() - 1),
                                                        std::floor(q * static_cast<double>(v.size() - 1) + 0.5)));
  return v[i];
}

// The upright LQR's clipped rollout from x0, as the default controller's
// second SQP starts (NmpcController::LqrGuess).
Eigen::VectorXd LqrStart(const nmpc::EulerModel& model, const nmpc::NmpcConfig& c, const nmpc::State& x0) {
  const nmpc::CostWeights w = nmpc::CostWeightsOf(c, model);
  const nmpc::StateMatrix p = nmpc::UprightRiccatiMatrix(model, w.q, w.r);
  const Eigen::RowVector4d k = nmpc::UprightLqrGain(model, p, w.r);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(c.num_variables());
  nmpc::State x = x0;
  for (int i = 0; i < c.horizon; ++i) {
    nmpc::State e = x;
    e[nmpc::kTheta] = nmpc::WrapAngle(e[nmpc::kTheta]);
    z[i] = std::clamp(k.dot(e), -c.u_max, c.u_max);
    x = model.Step(x, z[i]);
  }
  return z;
}

// The plan's merit as the controller chooses by it (objective + rho1 *
// largest violation), for any z: the inputs clipped to their bounds and the
// slack to s >= 0 first. Ipopt's answers sit within its bound relaxation
// (1e-8) outside the bounds, which rho1 = 1e5 would turn into -1e-3 of
// objective.
double MeritOf(const nmpc::EulerModel& model, const nmpc::NmpcConfig& c, const nmpc::State& x0,
               const Eigen::VectorXd& z) {
  const int n = c.horizon;
  const Eigen::VectorXd u = z.head(n).cwiseMax(-c.u_max).cwiseMin(c.u_max);
  const double s = std::max(0.0, z[n]);
  nmpc::Trajectory x(4, n + 1);
  const double f = nmpc::Rollout(model, nmpc::CostWeightsOf(c, model), x0, u, &x) + c.slack_l1 * s +
                   c.slack_l2 * s * s;
  const double violation = std::max(0.0, x.row(nmpc::kP).cwiseAbs().maxCoeff() - c.p_max - s);
  return f + c.slack_l1 * violation;
}

struct Gap {
  double t = 0.0;
  nmpc::State x0;
  double plan_merit = 0.0;
  double best = 0.0;       // the best Ipopt objective over the starts
  int best_start = -1;     // 0 the plan, 1 zero, 2 the LQR rollout
  double from_plan = 0.0;  // Ipopt's objective from the plan (NaN: not solved)
  double u0_plan = 0.0, u0_best = 0.0;
  double ipopt_s = 0.0;
};

// The plans behind the logged commands, by replaying the measurements; the
// gap at every `every`-th controlled sample. Returns false when the replay
// does not reproduce the log.
bool MeasureGaps(const nmpc::Scenario& sc, const std::vector<nmpc::LoopSample>& log, int every,
                 std::vector<Gap>* gaps) {
  const nmpc::NmpcConfig& c = sc.controller;
  const nmpc::LumpedConstants lc = nmpc::DeriveLumpedConstants(sc.parameters);
  nmpc::NmpcController replay(lc, c);
  // The NLP the controller solved: with the EKF it carries the estimated
  // input bias as the model's input offset, so the reference does too.
  nmpc::EulerModel model(lc, c.sample_s, c.euler_substeps);
  bool first = true;
  int controlled = 0;
  for (const nmpc::LoopSample& s : log) {
    if (!s.controlled) continue;
    // The loop's dt: board time since the previous frame, in whole microseconds.
    const double dt = first ? 0.0 : static_cast<double>(std::lround(c.sample_s * 1e6)) / 1e6;
    first = false;
    const nmpc::ControlRecord& r = replay.Step(s.p_measured, s.theta_measured, dt);
    if (r.u != s.control.u) return false;
    if (controlled++ % every != 0) continue;
    model.set_input_offset(r.input_bias);
    Gap g;
    g.t = s.t;
    g.x0 = r.estimate;
    g.plan_merit = MeritOf(model, c, r.estimate, replay.plan());
    g.u0_plan = replay.plan()[0];
    const auto t0 = std::chrono::steady_clock::now();
    const Eigen::VectorXd starts[3] = {replay.plan(), Eigen::VectorXd::Zero(c.num_variables()),
                                       LqrStart(model, c, r.estimate)};
    g.best = std::numeric_limits<double>::infinity();
    g.from_plan = std::numeric_limits<double>::quiet_NaN();
    for (int i = 0; i < 3; ++i) {
      const nmpc::IpoptReferenceResult ref = nmpc::SolveWithIpopt(model, c, r.estimate, starts[i]);
      if (!ref.solved) continue;
      const double merit = MeritOf(model, c, r.estimate, ref.z);
      if (i == 0) g.from_plan = merit;
      if (merit < g.best) {
        g.best = merit;
        g.best_start = i;
        g.u0_best = ref.z[0];
      }
    }
    g.ipopt_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    gaps->push_back(g);
  }
  return true;
}

std::vector<std::string> GridFiles(const std::string& dir, int runs) {
  std::vector<std::string> files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".yaml" && e.path().filename().string().rfind("grid_", 0) == 0)
      files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  if (static_cast<int>(files.size()) > runs) files.resize(static_cast<size_t>(runs));
  return files;
}

int Main(const Args& a) {
  int shard = 0, shards = 1;
  if (std::sscanf(a.shard.c_str(), "%d/%d", &shard, &shards) != 2 || shards < 1 || shard < 0 || shard >= shards) {
    fmt::print(stderr, "--shard {}: expected I/N with 0 <= I < N\n", a.shard);
    return 2;
  }
  if (!fs::is_directory(a.grid)) {
    fmt::print(stderr, "--grid {}: not a folder (make it with scripts/swing_grid.py --write-only DIR)\n", a.grid);
    return 2;
  }
  const std::vector<std::string> files = GridFiles(a.grid, a.runs);
  if (files.empty()) {
    fmt::print(stderr, "--grid {}: no grid_*.yaml files\n", a.grid);
    return 2;
  }
  fs::create_directories(a.out);
  std::ofstream runs_csv(fs::path(a.out) / fmt::format("runs-{}.csv", shard));
  std::ofstream gaps_csv(fs::path(a.out) / fmt::format("gaps-{}.csv", shard));
  std::ofstream traces_csv(fs::path(a.out) / fmt::format("traces-{}.csv", shard));
  if (!runs_csv || !gaps_csv || !traces_csv) {
    fmt::print(stderr, "--out {}: cannot write there\n", a.out);
    return 2;
  }
  runs_csv << "run,plant,profile,cap,pass,upright_s,closed_loop_cost,mean_sqp_iterations,step_p50_ms,step_p99_ms,"
              "step_max_ms,fallbacks\n";
  gaps_csv << "run,plant,profile,cap,t,p,theta,v,omega,plan_merit,best,best_start,from_plan,u0_plan,u0_best,ipopt_s\n";
  traces_csv << "run,profile,cap,t,p,theta,u\n";

  struct Job {
    size_t file;
    std::string profile;
    int cap;
  };
  // The shard takes every N-th job of the whole list.
  std::vector<Job> jobs;
  size_t index = 0;
  for (size_t f = 0; f < files.size(); ++f)
    for (const std::string& p : a.profiles)
      for (int cap : a.caps)
        if (index++ % static_cast<size_t>(shards) == static_cast<size_t>(shard)) jobs.push_back({f, p, cap});

  const bool tty = isatty(STDERR_FILENO) != 0;
  for (size_t j = 0; j < jobs.size(); ++j) {
    const Job& job = jobs[j];
    const std::string& file = files[job.file];
    const std::string label = fmt::format("{} {} cap {}", fs::path(file).stem().string(), job.profile, job.cap);
    if (tty) DrawProgress(static_cast<double>(j) / static_cast<double>(jobs.size()), label);
    const nmpc::Scenario sc = nmpc::LoadScenario(
        file, {{"controller.profile", job.profile}, {"controller.max_sqp_iterations", std::to_string(job.cap)}});
    nmpc::NmpcController controller(nmpc::DeriveLumpedConstants(sc.parameters), sc.controller);
    const std::vector<nmpc::LoopSample> log = nmpc::RunScenarioLoop(sc, controller);
    const nmpc::RunMetrics m = nmpc::ComputeMetrics(log, sc);
    bool pass = false;
    (void)nmpc::MakeSummary(sc, m, &pass);
    std::vector<double> step_ms;
    double iterations = 0.0;
    for (const nmpc::LoopSample& s : log) {
      if (!s.controlled) continue;
      step_ms.push_back(1e3 * s.control.solve_time_s);
      iterations += s.control.sqp_iterations;
    }
    const int run = static_cast<int>(job.file);
    runs_csv << fmt::format("{},{},{},{},{},{:.3f},{:.6g},{:.3f},{:.4f},{:.4f},{:.4f},{}\n", run, sc.plant_model,
                            job.profile, job.cap, pass ? 1 : 0, m.upright_since_s, ClosedLoopCost(log),
                            iterations / static_cast<double>(std::max<size_t>(1, step_ms.size())),
                            Percentile(step_ms, 0.5), Percentile(step_ms, 0.99),
                            step_ms.empty() ? 0.0 : *std::max_element(step_ms.begin(), step_ms.end()),
                            controller.counters().fallbacks_to_shifted_plan + controller.counters().fallbacks_to_zero);
    runs_csv.flush();
    if (std::find(a.trace_runs.begin(), a.trace_runs.end(), run) != a.trace_runs.end()) {
      for (const nmpc::LoopSample& s : log)
        traces_csv << fmt::format("{},{},{},{:.4f},{:.6f},{:.6f},{:.6f}\n", run, job.profile, job.cap, s.t,
                                  s.x_true[nmpc::kP], s.x_true[nmpc::kTheta], s.u_applied);
      traces_csv.flush();
    }
    if (run < a.gap_runs && a.gap_every > 0) {
      std::vector<Gap> gaps;
      if (!MeasureGaps(sc, log, a.gap_every, &gaps)) {
        fmt::print(stderr, "\n{}: the replay of {} does not reproduce its commands\n", label, file);
        return 3;
      }
      for (const Gap& g : gaps)
        gaps_csv << fmt::format("{},{},{},{},{:.4f},{:.6f},{:.6f},{:.6f},{:.6f},{:.9g},{:.9g},{},{:.9g},{:.6f},{:.6f},"
                                "{:.3f}\n",
                                run, sc.plant_model, job.profile, job.cap, g.t, g.x0[0], g.x0[1], g.x0[2], g.x0[3],
                                g.plan_merit, g.best, g.best_start, g.from_plan, g.u0_plan, g.u0_best, g.ipopt_s);
      gaps_csv.flush();
    }
  }
  if (tty) {
    DrawProgress(1.0, "done");
    std::fputc('\n', stderr);
  }
  return 0;
}

std::vector<int> ParseInts(const std::string& s) {
  std::vector<int> v;
  size_t pos = 0;
  while (pos <= s.size()) {
    const size_t comma = s.find(',', pos);
    v.push_back(std::stoi(s.substr(pos, comma - pos)));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The iterations study: success, closed-loop cost, optimality gap against Ipopt and solve "
               "times over a swing-up grid for each profile and SQP iteration cap (docs/iterations.md)"};
  Args a;
  std::string caps = "1,2,3,4,8,50", profiles = "default,paper", trace_runs = "0";
  app.add_option("--grid", a.grid, "Folder of grid_*.yaml scenario files (scripts/swing_grid.py --write-only)")
      ->required();
  app.add_option("--out", a.out, "Folder for runs-I.csv, gaps-I.csv, traces-I.csv")->required();
  app.add_option("--runs", a.runs, "The first N grid files")->check(CLI::Range(1, 100000));
  app.add_option("--caps", caps, "SQP iteration caps, comma-separated");
  app.add_option("--profiles", profiles, "controller.profile values, comma-separated");
  app.add_option("--gap-every", a.gap_every, "Optimality gap at every K-th sample (0: none)")
      ->check(CLI::Range(0, 100000));
  app.add_option("--gap-runs", a.gap_runs, "... of the first M runs")->check(CLI::Range(0, 100000));
  app.add_option("--trace-runs", trace_runs, "Runs whose trajectories go to traces-I.csv, comma-separated");
  app.add_option("--shard", a.shard, "Run the I-th of N shares of the jobs (I/N)");
  try {
    app.parse(argc, argv);
    a.caps = ParseInts(caps);
    a.trace_runs = ParseInts(trace_runs);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const std::exception&) {
    fmt::print(stderr, "--caps {} / --trace-runs {}: expected comma-separated integers\n", caps, trace_runs);
    return 2;
  }
  for (int c : a.caps)
    if (c < 1) {
      fmt::print(stderr, "--caps: {} is not a cap (>= 1)\n", c);
      return 2;
    }
  a.profiles.clear();
  for (size_t pos = 0; pos <= profiles.size();) {
    const size_t comma = profiles.find(',', pos);
    a.profiles.push_back(profiles.substr(pos, comma - pos));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  try {
    return Main(a);
  } catch (const nmpc::InputError& e) {
    fmt::print(stderr, "\n{}\n", e.what());
    return 2;
  }
}
