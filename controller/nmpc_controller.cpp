#include "controller/nmpc_controller.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include "controller/samples_elapsed.hpp"
#include "controller/terminal_cost.hpp"
#include "plant/angle.hpp"
#include "plant/contract.hpp"

namespace nmpc {

const char* ToString(Fallback f) {
  switch (f) {
    case Fallback::kNone: return "none";
    case Fallback::kShiftedPlan: return "shifted_plan";
    case Fallback::kZero: return "zero";
  }
  return "unknown";
}

const char* ToString(DeadlineOutcome d) {
  switch (d) {
    case DeadlineOutcome::kNone: return "none";
    case DeadlineOutcome::kStopped: return "stopped";
    case DeadlineOutcome::kHit: return "hit";
  }
  return "unknown";
}

namespace {
const NmpcConfig& Validated(const NmpcConfig& c) {
  const std::string why = ValidateNmpcConfig(c);
  NMPC_DEMAND(why.empty(), "NMPC configuration: {}", why);
  return c;
}
}  // namespace

NmpcController::NmpcController(const LumpedConstants& model_constants, const NmpcConfig& config)
    : config_(Validated(config)),
      model_(model_constants, config.sample_s, config.euler_substeps),
      sqp_(model_, config_),
      guess_plan_(Eigen::VectorXd::Zero(config.horizon + 1)),
      weights_(CostWeightsOf(config_, model_)),
      estimator_(config.sample_s),
      plan_(Eigen::VectorXd::Zero(config.horizon + 1)),
      shifted_(Eigen::VectorXd::Zero(config.horizon + 1)),
      gains_(static_cast<size_t>(config.horizon), Eigen::RowVector4d::Zero()),
      planned_(Trajectory::Zero(4, config.horizon + 1)) {
  if (config_.estimator == Estimator::kEkf)
    ekf_.emplace(model_constants, config_.sample_s, config_.euler_substeps, config_.ekf);
  if (config_.lqr_guess) {
    guess_sqp_.emplace(model_, config_);
    const StateMatrix p = weights_.has_terminal ? StateMatrix(weights_.terminal + StateMatrix(weights_.q.asDiagonal()))
                                                : UprightRiccatiMatrix(model_, weights_.q, weights_.r);
    lqr_gain_ = UprightLqrGain(model_, p, weights_.r);
  }
  // Warm-up: two control steps of a swing from hanging at rest, then Reset.
  // They touch every page of the workspace and bind every library call, so
  // that the first real step does not pay for first-touch page faults and
  // symbol binding (docs/controller.md); Reset leaves nothing of them behind.
  warming_up_ = true;
  Step(0.0, std::numbers::pi);
  Step(0.005, std::numbers::pi - 0.02);
  warming_up_ = false;
  Reset();
}

void NmpcController::Reset() {
  estimator_.Reset();
  if (ekf_) ekf_->Reset();
  SetInputOffset(0.0);
  plan_.setZero();
  shifted_.setZero();
  has_plan_ = false;
  has_gains_ = false;
  sqp_.ResetWarmStart();
  if (guess_sqp_) guess_sqp_->ResetWarmStart();
  kept_guess_ = false;
  last_u_ = 0.0;
  previous_u_ = 0.0;
  applied_ = AppliedInputs{};
  record_ = ControlRecord{};
  counters_ = ControllerCounters{};
}

const ControlRecord& NmpcController::Step(double p_measured, double theta_measured, double dt,
                                          const AppliedInputs& applied) noexcept {
  applied_ = applied;
  applied_.intervals = std::clamp(applied.intervals, 1, kEkfMaxSamplesPredicted);
  last_u_ = applied.now;
  return StepWithApplied(p_measured, theta_measured, dt);
}

const ControlRecord& NmpcController::Step(double p_measured, double theta_measured,
                                          double dt) noexcept {
  applied_.intervals = 1;
  applied_.interval[0] = MeanInputOverInterval(config_, previous_u_, last_u_);
  applied_.now = last_u_;
  return StepWithApplied(p_measured, theta_measured, dt);
}

const ControlRecord& NmpcController::StepWithApplied(double p_measured, double theta_measured,
                                                     double dt) noexcept {
  const auto t_start = std::chrono::steady_clock::now();
  // The deadline counts from here, on the injected clock.
  StepDeadline deadline = config_.step_deadline_s > 0.0 && !warming_up_
                              ? StepDeadline(clock_ != nullptr ? clock_ : &steady_clock_, config_.step_deadline_s)
                              : StepDeadline();
  record_ = ControlRecord{};
  record_.u_in_force = last_u_;
  record_.u_intervals = applied_.interval;
  record_.intervals = applied_.intervals;
  ++counters_.steps;

  // Estimate: x_0 by the finite differences (19) or the EKF, theta wrapped;
  // the EKF's input disturbance goes into the model the plan is made on.
  const State measured = Estimate(p_measured, theta_measured, dt);
  // Predict over the delay: x_0 as it will be when the command reaches the motor.
  const State x0 = PredictOverDelay(measured);
  record_.estimate = x0;
  // Warm start: the previous plan shifted by the samples elapsed.
  PrepareWarmStart(x0, dt);
  // Solve: the SQP from the warm start; whether its plan can be used.
  const bool usable = SolvePlan(x0, &deadline);
  RecordDeadline(deadline);
  // Track: the plan's LQR gains for the next warm start, while balancing.
  KeepFeedbackGains(usable);
  // Choose the command: the plan's first input, else the shifted plan's, else zero.
  const double u = ChooseCommand(usable);
  // Bound it: within [-u_max, u_max]; it stays on the motor until the next step.
  record_.u = std::clamp(u, -config_.u_max, config_.u_max);
  previous_u_ = last_u_;
  last_u_ = record_.u;

  record_.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return record_;
}

State NmpcController::Estimate(double p_measured, double theta_measured, double dt) noexcept {
  if (!ekf_) return estimator_.Update(p_measured, theta_measured, dt);
  // The input on the motor over each sample since the last measurement,
  // as the board applied it (0 before the first plan).
  const int samples = ekf_->workspace().started ? ekf_->SamplesOver(dt) : 0;
  std::array<double, kEkfMaxSamplesPredicted>& u = record_.u_predicted;
  for (int i = 0; i < samples; ++i) {
    u[static_cast<size_t>(i)] = has_plan_ ? applied_.interval[static_cast<size_t>(std::min(i, applied_.intervals - 1))] : 0.0;
  }
  record_.samples_predicted = samples;
  const State x = ekf_->Update(p_measured, theta_measured, dt,
                               std::span<const double>(u.data(), static_cast<size_t>(std::max(samples, 1))));
  SetInputOffset(ekf_->bias());
  record_.input_bias = ekf_->bias();
  return x;
}

void NmpcController::SetInputOffset(double offset) noexcept {
  model_.set_input_offset(offset);
  sqp_.set_input_offset(offset);
  if (guess_sqp_) guess_sqp_->set_input_offset(offset);
}

State NmpcController::PredictOverDelay(const State& x0) const noexcept {
  if (!(config_.delay_compensation_s > 0.0) || !x0.allFinite()) return x0;
  const double u_now = has_plan_ ? last_u_ : 0.0;  // the command on the motor now
  return model_.Advance(x0, u_now, config_.delay_compensation_s);
}

int NmpcController::SamplesElapsed(double dt) const noexcept {
  return nmpc::SamplesElapsed(dt, config_.sample_s, config_.horizon);
}

void NmpcController::PrepareWarmStart(const State& x0, double dt) noexcept {
  if (!has_plan_) {
    shifted_.setZero();
    sqp_.ResetWarmStart();
    return;
  }
  // The inputs shifted, the last one repeated; with WarmStart::kFeedback
  // rolled out from the new estimate under the last plan's LQR gains, so
  // that the predicted trajectory follows the last one instead of
  // diverging from it.
  const int n = config_.horizon;
  const int shift = SamplesElapsed(dt);
  if (config_.warm_start == WarmStart::kFeedback && has_gains_ && x0.allFinite()) {
    sqp_.FeedbackStart(x0, plan_, shift, gains_, planned_, &shifted_);
  } else {
    for (int k = 0; k < n; ++k) shifted_[k] = plan_[std::min(k + shift, n - 1)];
  }
  shifted_[n] = plan_[n];
  sqp_.ShiftWarmStart(shift);
  if (guess_sqp_) guess_sqp_->ShiftWarmStart(shift);
  if (!shifted_.allFinite()) shifted_.setZero();
}

void NmpcController::RecordDeadline(const StepDeadline& deadline) noexcept {
  record_.deadline = deadline.hit()       ? DeadlineOutcome::kHit
                     : deadline.stopped() ? DeadlineOutcome::kStopped
                                          : DeadlineOutcome::kNone;
  if (record_.deadline == DeadlineOutcome::kHit) ++counters_.deadline_hits;
  if (record_.deadline == DeadlineOutcome::kStopped) ++counters_.deadline_stops;
}

bool NmpcController::SolvePlan(const State& x0, StepDeadline* deadline) noexcept {
  if (!x0.allFinite()) {
    record_.status = SqpStatus::kNonFinite;
    ++counters_.non_finite;
    return false;
  }
  plan_ = shifted_;
  kept_guess_ = false;
  const SqpResult r = sqp_.Solve(x0, &plan_, deadline);
  if (r.status == SqpStatus::kQpFailed) ++counters_.qp_failures;
  if (r.status == SqpStatus::kNonFinite) ++counters_.non_finite;
  // A failed QP or a deadline after accepted steps still leaves a plan
  // better than the warm start; only a plan the solver never improved
  // counts as a fallback.
  auto usable = [](const SqpResult& res, const Eigen::VectorXd& plan) {
    const bool failed = res.status == SqpStatus::kNonFinite || res.status == SqpStatus::kInvalidInput ||
                        ((res.status == SqpStatus::kQpFailed || res.status == SqpStatus::kDeadline) &&
                         res.accepted_steps == 0);
    return !failed && plan.allFinite() && std::isfinite(res.objective);
  };
  bool ok = usable(r, plan_);
  Record(r);
  // The LQR guess's SQP, when its first iteration fits in what is left of
  // the deadline: its plan is kept when it is usable and its merit is
  // lower (or the warm-started plan is not usable).
  if (!guess_sqp_ || !deadline->NextIterationFits()) return ok;
  LqrGuess(x0);
  const SqpResult g = guess_sqp_->Solve(x0, &guess_plan_, deadline);
  if (usable(g, guess_plan_) && (!ok || PlanMerit(g) < PlanMerit(r))) {
    plan_ = guess_plan_;
    kept_guess_ = true;
    ok = true;
    Record(g);
  }
  return ok;
}

void NmpcController::Record(const SqpResult& r) noexcept {
  record_.sqp_iterations = r.iterations;
  record_.qp_iterations = r.qp_iterations;
  record_.status = r.status;
  record_.cost = r.objective;
  record_.max_violation = r.max_violation;
  record_.kkt_residual = r.kkt_residual;
}

double NmpcController::PlanMerit(const SqpResult& r) const noexcept {
  return r.objective + config_.slack_l1 * r.max_violation;
}

void NmpcController::LqrGuess(const State& x0) noexcept {
  State x = x0;
  for (int k = 0; k < config_.horizon; ++k) {
    State e = x - weights_.reference;
    e[kTheta] = WrapAngle(e[kTheta]);
    const double u = std::clamp(lqr_gain_.dot(e), -config_.u_max, config_.u_max);
    guess_plan_[k] = std::isfinite(u) ? u : 0.0;
    x = model_.Step(x, guess_plan_[k]);
  }
  guess_plan_[config_.horizon] = 0.0;
}

void NmpcController::KeepFeedbackGains(bool usable) noexcept {
  // Only in the balancing regime (the whole plan within feedback_angle_rad
  // of upright), where the linearisation along the plan describes its
  // neighbours; a swing-up's plan, clipped and far from converged, is not
  // worth tracking. None after a failure, whose fallback plan they would
  // not belong to.
  has_gains_ = usable && config_.warm_start == WarmStart::kFeedback;
  for (int k = 0; k <= config_.horizon && has_gains_; ++k)
    has_gains_ = std::abs(WrapAngle(kept().predicted()(kTheta, k))) < config_.feedback_angle_rad;
  if (!has_gains_) return;
  kept().FeedbackGains(&gains_);
  planned_ = kept().predicted();
}

double NmpcController::ChooseCommand(bool usable) noexcept {
  if (!usable) FallBack(has_plan_ && shifted_.allFinite() ? Fallback::kShiftedPlan : Fallback::kZero);
  has_plan_ = true;
  // Finite by the checks above; zero if it were not, so that the command
  // is finite whatever happened.
  if (!std::isfinite(plan_[0])) FallBack(Fallback::kZero);
  return plan_[0];
}

void NmpcController::FallBack(Fallback to) noexcept {
  record_.fallback = to;
  if (to == Fallback::kShiftedPlan) {
    plan_ = shifted_;
    ++counters_.fallbacks_to_shifted_plan;
  } else {
    plan_.setZero();
    ++counters_.fallbacks_to_zero;
  }
}

}  // namespace nmpc
