#include "controller/nmpc_config.hpp"

#include <cmath>
#include <numbers>

#include <fmt/format.h>

namespace nmpc {
namespace {
// Sanity bounds on the sizes, each far beyond any real-time use.
constexpr int kMaxHorizon = 1000;        // the dense QP: 8 MB for its N x N Hessian alone
constexpr int kMaxSubsteps = 10000;      // a rollout's N M substeps would take milliseconds alone
constexpr int kMaxSqpIterations = 1000;  // "until converged": the KKT test stops it long before
constexpr int kMaxLineSearchSteps = 60;  // each halves the step: 2^-60 is below a double's resolution
// Armijo's constant must stay below 1/2 for a full Newton step to pass the
// sufficient-decrease test near the solution.
constexpr double kMaxArmijoC1 = 0.5;
}  // namespace

void ApplyProfile(NmpcConfig* c) {
  if (c->profile != Profile::kPaper) return;
  c->theta_cost = ThetaCost::kQuadratic;
  c->q_energy = 0.0;
  c->lqr_guess = false;
  c->terminal_cost = TerminalCost::kNone;
  c->position_bound = PositionBound::kPosition;
  c->estimator = Estimator::kFiniteDifference;
}

std::string ValidateNmpcConfig(const NmpcConfig& c) {
  auto finite_pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (c.horizon < 1 || c.horizon > kMaxHorizon)
    return fmt::format("horizon {} outside [1, {}]", c.horizon, kMaxHorizon);
  if (!finite_pos(c.sample_s)) return "sample_s must be positive";
  if (c.euler_substeps < 1 || c.euler_substeps > kMaxSubsteps)
    return fmt::format("euler_substeps outside [1, {}]", kMaxSubsteps);
  for (double qi : c.q)
    if (!std::isfinite(qi) || qi < 0.0) return "Q weights must be finite and >= 0";
  if (!finite_pos(c.r)) return "R must be positive (it makes the Gauss-Newton Hessian definite)";
  if (!(std::isfinite(c.q_energy) && c.q_energy >= 0.0)) return "q_energy must be finite and >= 0";
  if (!finite_pos(c.u_max)) return "u_max must be positive";
  if (!finite_pos(c.p_max)) return "p_max must be positive";
  if (!finite_pos(c.braking_fraction)) return "braking_fraction must be positive";
  if (!finite_pos(c.slack_l1)) return "slack_l1 must be positive";
  if (!finite_pos(c.slack_l2)) return "slack_l2 must be positive";
  if (c.plan_inputs_sent < 1 || c.plan_inputs_sent > kMaxPlanInputsSent)
    return fmt::format("plan_inputs_sent {} outside [1, {}]", c.plan_inputs_sent, kMaxPlanInputsSent);
  if (c.command_copies < 1 || c.command_copies > kMaxCommandCopies)
    return fmt::format("command_copies {} outside [1, {}]", c.command_copies, kMaxCommandCopies);
  if (!finite_pos(c.command_copy_spacing_s)) return "command_copy_spacing_s must be positive";
  if (!(c.delay_compensation_s >= 0.0 && c.delay_compensation_s < c.sample_s)) return "delay_compensation_s outside [0, sample_s)";
  if (!(c.feedback_angle_rad > 0.0 && c.feedback_angle_rad <= std::numbers::pi)) return "feedback_angle_rad outside (0, pi]";
  if (c.max_sqp_iterations < 1 || c.max_sqp_iterations > kMaxSqpIterations)
    return fmt::format("max_sqp_iterations outside [1, {}]", kMaxSqpIterations);
  if (!(c.kkt_tolerance >= 0.0) || !std::isfinite(c.kkt_tolerance)) return "kkt_tolerance must be >= 0";
  if (c.max_qp_iterations < 1) return "max_qp_iterations must be >= 1";
  if (c.max_line_search_steps < 1 || c.max_line_search_steps > kMaxLineSearchSteps)
    return fmt::format("max_line_search_steps outside [1, {}]", kMaxLineSearchSteps);
  if (!(std::isfinite(c.step_deadline_s) && c.step_deadline_s >= 0.0)) return "step_deadline_s must be finite and >= 0";
  if (!(c.armijo_c1 > 0.0 && c.armijo_c1 < kMaxArmijoC1))
    return fmt::format("armijo_c1 must lie in (0, {})", kMaxArmijoC1);
  if (c.estimator == Estimator::kEkf) {
    const EkfSettings& e = c.ekf;
    if (!finite_pos(e.position_std_m) || !finite_pos(e.angle_std_rad))
      return "the EKF's measurement standard deviations must be positive";
    if (!finite_pos(e.velocity_noise) || !finite_pos(e.angular_velocity_noise))
      return "the EKF's velocity process noises must be positive";
    if (!(std::isfinite(e.bias_noise) && e.bias_noise >= 0.0)) return "the EKF's bias_noise must be finite and >= 0";
    if (!(std::isfinite(e.bias_max) && e.bias_max >= 0.0 && e.bias_max < c.u_max))
      return "the EKF's bias_max outside [0, u_max)";
  }
  return {};
}

}  // namespace nmpc
