// tip_push_bound: the largest tip push that any controller within |u| <=
// u_max and |p| <= p_max could recover (issue 16, goal 3; docs/controller.md,
// "Disturbance rejection").
//
// Balancing at the rail's centre, upright at rest, a horizontal push of F
// newtons at the tip for push_s. For each F, reference/push_recovery.hpp
// solves the long-horizon problem for s*(F), the smallest rail half-length
// on which the push is caught and the pendulum brought to rest upright; F
// is recoverable when s*(F) <= p_max. Bisection on F gives the bound, for
// the inputs free from the push's onset (any controller), and for u = 0
// over the first sample interval (a controller that sees the push at its
// next sample) and over the whole push.
//
//   tip_push_bound [--parameters FILE] [--horizon S] [--step S] [--scan]
//
// Exit status: 0 done, 2 bad input (a parameter file, an option).

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "plant/input_error.hpp"
#include "plant/lumped_constants.hpp"
#include "plant/physical_parameters.hpp"
#include "reference/push_recovery.hpp"

namespace {

struct Args {
  std::string parameters = "scenarios/params/rig.yaml";
  double horizon_s = 3.5;
  double step_s = 0.005;
  double push_s = 0.05;
  double sample_s = 0.025;  // the controller's, for the blind variant
  double u_max = 0.5;
  double p_max = 0.7;
  double f_max = 4.0;
  double resolution = 0.002;
  double theta_limit = 1.5707963267948966;
  bool scan = false;
};

struct Evaluation {
  bool recoverable = false;
  nmpc::PushRecoveryResult result;
};

// s*(F) from the nearest solved problem's solution, else from the LQR start.
Evaluation Evaluate(const nmpc::PushRecoveryProblem& base, double force, double p_max,
                    const nmpc::PushRecoveryResult* start) {
  nmpc::PushRecoveryProblem pr = base;
  pr.force_N = force;
  Evaluation e;
  e.result = nmpc::SolvePushRecovery(pr, start);
  if (!e.result.solved && start != nullptr) {
    nmpc::PushRecoveryResult cold = nmpc::SolvePushRecovery(pr, nullptr);
    if (cold.solved) e.result = cold;
  }
  e.recoverable = e.result.solved && e.result.peak_p <= p_max;
  return e;
}

void Bound(const nmpc::PushRecoveryProblem& base, const Args& a, const std::string& label) {
  double lo = 0.0, hi = a.f_max;
  Evaluation at_lo = Evaluate(base, lo, a.p_max, nullptr);
  if (!at_lo.recoverable) {
    fmt::print("{}: not even F = 0 is recoverable (status {})\n", label, at_lo.result.status);
    return;
  }
  const Evaluation at_hi = Evaluate(base, hi, a.p_max, &at_lo.result);
  if (at_hi.recoverable) {
    fmt::print("{}: F = {:.3f} N is still recoverable (s* = {:.4f} m); raise --f-max\n", label, hi,
               at_hi.result.peak_p);
    return;
  }
  while (hi - lo > a.resolution) {
    const double mid = 0.5 * (lo + hi);
    const Evaluation e = Evaluate(base, mid, a.p_max, &at_lo.result);
    fmt::print(stderr, "  {}: F = {:.4f} N: {} (s* = {:.4f} m, status {})\n", label, mid,
               e.recoverable ? "recoverable" : "not recoverable", e.result.peak_p, e.result.status);
    if (e.recoverable) {
      lo = mid;
      at_lo = e;
    } else {
      hi = mid;
    }
  }
  const nmpc::PushRecoveryResult& r = at_lo.result;
  double max_theta = 0.0;
  for (int k = 0; k < r.x.cols(); ++k) max_theta = std::max(max_theta, std::abs(r.x(nmpc::kTheta, k)));
  fmt::print("{}: largest recoverable push {:.3f} N (between {:.4f} and {:.4f}); at it s* = {:.4f} m, "
             "largest |theta| {:.3f} rad\n",
             label, lo, lo, hi, r.peak_p, max_theta);
}

int Main(const Args& a) {
  const nmpc::PhysicalParameters p = nmpc::LoadPhysicalParameters(a.parameters);
  const nmpc::RigidDriveModel rd = nmpc::DeriveRigidDriveModel(p);
  nmpc::PushRecoveryProblem base;
  base.constants = nmpc::DeriveLumpedConstants(p);
  base.pendulum_moment_kgm = rd.pendulum_mass_kg * rd.com_distance_m;
  base.tip_arm_m = p.pendulum.rod_length_m;
  base.u_max = a.u_max;
  base.horizon_s = a.horizon_s;
  base.step_s = a.step_s;
  base.push_s = a.push_s;
  base.theta_limit_rad = a.theta_limit;
  fmt::print("eq. (17) of {}, |u| <= {}, |p| <= {} m, |theta| <= {:.4f} rad, horizon {} s on a {} ms grid (RK4), "
             "push {} ms at the tip\n",
             a.parameters, a.u_max, a.p_max, a.theta_limit, a.horizon_s, 1000.0 * a.step_s, 1000.0 * a.push_s);
  // The bound for a controller blind to the push for 0, one sample
  // interval (25 ms) and the whole push.
  const std::vector<double> blinds = {0.0, a.sample_s, a.push_s};
  if (a.scan) {
    fmt::print("F [N]  s* [m] for u = 0 over the first {} ms\n",
               fmt::join(std::vector<double>{0.0, 1000.0 * a.sample_s, 1000.0 * a.push_s}, ", "));
    std::vector<nmpc::PushRecoveryResult> last(blinds.size());
    std::vector<bool> have(blinds.size(), false);
    for (double f = 0.0; f <= a.f_max + 1e-9; f += 0.25) {
      std::string line = fmt::format("{:5.2f}", f);
      for (size_t i = 0; i < blinds.size(); ++i) {
        nmpc::PushRecoveryProblem pr = base;
        pr.blind_s = blinds[i];
        const Evaluation e = Evaluate(pr, f, a.p_max, have[i] ? &last[i] : nullptr);
        line += e.result.solved ? fmt::format("  {:8.4f}", e.result.peak_p) : fmt::format("  none ({})", e.result.status);
        if (e.result.solved) {
          last[i] = e.result;
          have[i] = true;
        }
      }
      fmt::print("{}\n", line);
      std::fflush(stdout);
    }
  }
  for (double blind : blinds) {
    nmpc::PushRecoveryProblem pr = base;
    pr.blind_s = blind;
    Bound(pr, a, fmt::format("u = 0 over the first {:.0f} ms", 1000.0 * blind));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The largest tip push recoverable within the limits, by a long-horizon Ipopt solve "
               "(docs/controller.md, \"Disturbance rejection\")"};
  Args a;
  app.add_option("--parameters", a.parameters, "Parameter file (the model's constants)")->check(CLI::ExistingFile);
  app.add_option("--horizon", a.horizon_s, "Horizon in seconds")->check(CLI::Range(0.5, 20.0));
  app.add_option("--step", a.step_s, "Grid step in seconds (divides the push and the sample interval)")
      ->check(CLI::Range(0.001, 0.05));
  app.add_option("--push", a.push_s, "Push duration in seconds")->check(CLI::Range(0.001, 1.0));
  app.add_option("--sample", a.sample_s, "The controller's sample interval, for the blind variant (s)")
      ->check(CLI::Range(0.001, 1.0));
  app.add_option("--u-max", a.u_max, "Input bound |u| <= U")->check(CLI::Range(0.01, 1.0));
  app.add_option("--p-max", a.p_max, "Rail bound |p| <= P (m)")->check(CLI::Range(0.01, 5.0));
  app.add_option("--f-max", a.f_max, "Bisection's upper end (N)")->check(CLI::Range(0.1, 100.0));
  app.add_option("--resolution", a.resolution, "Bisection's resolution (N)")->check(CLI::Range(1e-5, 1.0));
  app.add_option("--theta-limit", a.theta_limit, "|theta| <= this along the way (rad; pi/2 by default: a catch)")
      ->check(CLI::Range(0.1, 100.0));
  app.add_flag("--scan", a.scan, "Also print s*(F) for F = 0, 0.25, ... f-max");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  for (double d : {a.push_s, a.sample_s}) {
    const double steps = d / a.step_s;
    if (std::abs(steps - std::round(steps)) > 1e-9) {
      fmt::print(stderr, "--step {} does not divide {} s (the push, the sample interval)\n", a.step_s, d);
      return 2;
    }
  }
  try {
    return Main(a);
  } catch (const nmpc::InputError& e) {
    fmt::print(stderr, "{}\n", e.what());
    return 2;
  }
}
