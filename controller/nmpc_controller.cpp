#include "controller/nmpc_controller.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "plant/angle.hpp"

namespace nmpc {

const char* ToString(Fallback f) {
  switch (f) {
    case Fallback::kNone: return "none";
    case Fallback::kShiftedPlan: return "shifted_plan";
    case Fallback::kZero: return "zero";
  }
  return "unknown";
}

namespace {
const NmpcConfig& Validated(const NmpcConfig& c) {
  const std::string why = ValidateNmpcConfig(c);
  if (!why.empty()) throw std::invalid_argument("NMPC configuration: " + why);
  return c;
}
}  // namespace

NmpcController::NmpcController(const LumpedConstants& model_constants, const NmpcConfig& config)
    : config_(Validated(config)),
      model_(model_constants, config.sample_s, config.euler_substeps),
      sqp_(model_, config_),
      estimator_(config.sample_s),
      plan_(Eigen::VectorXd::Zero(config.horizon + 1)),
      shifted_(Eigen::VectorXd::Zero(config.horizon + 1)),
      gains_(static_cast<size_t>(config.horizon), Eigen::RowVector4d::Zero()),
      planned_(Trajectory::Zero(4, config.horizon + 1)) {
  // Warm-up: two control steps of a swing from hanging at rest, then Reset.
  // They touch every page of the workspace and bind every library call, so
  // that the first real step is not a cold one (1.9 ms instead of ~0.6 on
  // this machine); Reset leaves nothing of them behind.
  Step(0.0, std::numbers::pi);
  Step(0.005, std::numbers::pi - 0.02);
  Reset();
}

void NmpcController::Reset() {
  estimator_.Reset();
  plan_.setZero();
  shifted_.setZero();
  has_plan_ = false;
  has_gains_ = false;
  sqp_.ResetWarmStart();
  last_u_ = 0.0;
  record_ = ControlRecord{};
  counters_ = ControllerCounters{};
}

const ControlRecord& NmpcController::Step(double p_measured, double theta_measured,
                                          double dt) noexcept {
  const auto t_start = std::chrono::steady_clock::now();
  const int n = config_.horizon;
  ControlRecord& rec = record_;
  rec = ControlRecord{};
  ++counters_.steps;

  State x0 = estimator_.Update(p_measured, theta_measured, dt);
  if (config_.delay_compensation_s > 0.0 && x0.allFinite()) {
    // Predict over the loop delay with the command now on the motor.
    const double u_now = has_plan_ ? last_u_ : 0.0;
    x0 = model_.Advance(x0, u_now, config_.delay_compensation_s);
  }

  // Warm start: the previous plan shifted by the samples elapsed, its last
  // input repeated; with WarmStart::kFeedback rolled out from the new
  // estimate under the last plan's LQR gains, so that the predicted
  // trajectory follows the last one instead of diverging from it.
  if (has_plan_) {
    const double ratio = dt > 0.0 ? dt / config_.sample_s : 1.0;
    const int shift = std::clamp(static_cast<int>(std::lround(std::isfinite(ratio) ? ratio : 1.0)), 1, n);
    if (config_.warm_start == WarmStart::kFeedback && has_gains_ && x0.allFinite()) {
      sqp_.FeedbackStart(x0, plan_, shift, gains_, planned_, &shifted_);
    } else {
      for (int k = 0; k < n; ++k) shifted_[k] = plan_[std::min(k + shift, n - 1)];
    }
    shifted_[n] = plan_[n];
    sqp_.ShiftWarmStart(shift);
  } else {
    shifted_.setZero();
    sqp_.ResetWarmStart();
  }
  if (!shifted_.allFinite()) shifted_.setZero();

  rec.estimate = x0;
  bool usable = false;
  if (x0.allFinite()) {
    plan_ = shifted_;
    const SqpResult r = sqp_.Solve(x0, &plan_);
    rec.sqp_iterations = r.iterations;
    rec.qp_iterations = r.qp_iterations;
    rec.status = r.status;
    rec.cost = r.objective;
    rec.max_violation = r.max_violation;
    rec.kkt_residual = r.kkt_residual;
    if (r.status == SqpStatus::kQpFailed) ++counters_.qp_failures;
    if (r.status == SqpStatus::kNonFinite) ++counters_.non_finite;
    // A failed QP after accepted steps still leaves a plan better than the
    // warm start; only a plan the solver never improved counts as a fallback.
    const bool failed = r.status == SqpStatus::kNonFinite ||
                        (r.status == SqpStatus::kQpFailed && r.accepted_steps == 0);
    usable = !failed && plan_.allFinite() && std::isfinite(r.objective);
    // The gains and states the next warm start follows: only in the
    // balancing regime (the whole plan within feedback_angle_rad of
    // upright), where the linearisation along the plan describes its
    // neighbours; a swing-up's plan, clipped and far from converged, is not
    // worth tracking. None after a failure, whose fallback plan they would
    // not belong to.
    has_gains_ = usable && config_.warm_start == WarmStart::kFeedback;
    for (int k = 0; k <= n && has_gains_; ++k)
      has_gains_ = std::abs(WrapAngle(sqp_.predicted()(kTheta, k))) < config_.feedback_angle_rad;
    if (has_gains_) {
      sqp_.FeedbackGains(&gains_);
      planned_ = sqp_.predicted();
    }
  } else {
    rec.status = SqpStatus::kNonFinite;
    ++counters_.non_finite;
    has_gains_ = false;
  }

  if (!usable) {
    if (has_plan_ && shifted_.allFinite()) {
      plan_ = shifted_;
      rec.fallback = Fallback::kShiftedPlan;
      ++counters_.fallbacks_to_shifted_plan;
    } else {
      plan_.setZero();
      rec.fallback = Fallback::kZero;
      ++counters_.fallbacks_to_zero;
    }
  }
  has_plan_ = true;

  double u = plan_[0];
  if (!std::isfinite(u)) {
    u = 0.0;
    plan_.setZero();
    rec.fallback = Fallback::kZero;
    ++counters_.fallbacks_to_zero;
  }
  rec.u = std::clamp(u, -config_.u_max, config_.u_max);
  last_u_ = rec.u;
  rec.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return rec;
}

}  // namespace nmpc
