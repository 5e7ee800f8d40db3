#pragma once
// One control step of the NMPC, as the loop calls it every Delta: measured p
// and theta in, a bounded PWM command and a record out.
//
// Lifecycle: construct (sizes everything for the configured horizon) ->
// Reset -> Step, Step, ... Step allocates nothing, throws nothing, does no
// I/O and ends within the SQP and QP iteration caps, and with
// NmpcConfig::step_deadline_s at the deadline on the injected clock
// (set_step_clock; the steady clock by default). Its command is always
// finite and within [-u_max, u_max]: when the solve fails or produces a
// non-finite plan, or the deadline comes before any step was accepted, it
// falls back to the shifted previous plan, then to zero, and counts it.

#include <array>
#include <chrono>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "controller/ekf_estimator.hpp"
#include "controller/nmpc_config.hpp"
#include "controller/sqp.hpp"
#include "controller/state_estimator.hpp"
#include "controller/step_clock.hpp"

namespace nmpc {

enum class Fallback { kNone, kShiftedPlan, kZero };
const char* ToString(Fallback f);

// What the step's deadline did: nothing; kept an SQP iteration (or the
// LQR guess's SQP) from beginning, for want of time; or came while the
// step was working, which abandoned that work.
enum class DeadlineOutcome { kNone, kStopped, kHit };
const char* ToString(DeadlineOutcome d);

struct ControlRecord {
  double u = 0.0;                 // the command to apply
  State estimate = State::Zero();  // x_0 the NMPC planned from
  double solve_time_s = 0.0;      // wall time of the whole step
  int sqp_iterations = 0;
  int qp_iterations = 0;          // active-set changes, all QPs of the step
  SqpStatus status = SqpStatus::kIterationLimit;
  Fallback fallback = Fallback::kNone;
  double cost = 0.0;              // objective of the returned plan
  double max_violation = 0.0;     // largest constraint violation of the plan
  double kkt_residual = 0.0;
  double input_bias = 0.0;        // the estimated input disturbance the plan compensates (EKF; else 0)
  double u_in_force = 0.0;        // the input on the motor as the step took it (AppliedInputs::now, or its last command)
  // The input the EKF predicted with over each sample since its last
  // measurement, oldest first (0 samples: no prediction, or no EKF).
  std::array<double, kEkfMaxSamplesPredicted> u_predicted{};
  int samples_predicted = 0;
  // The step's AppliedInputs::interval as it took them (its first
  // `intervals`, oldest first; 0: no step): the loop's reconstruction, or
  // without one the step's own last two commands. Fed back to a step with
  // the same measurements and u_in_force, they give it the same estimate.
  std::array<double, kEkfMaxSamplesPredicted> u_intervals{};
  int intervals = 0;
  DeadlineOutcome deadline = DeadlineOutcome::kNone;
};

struct ControllerCounters {
  long steps = 0;
  long fallbacks_to_shifted_plan = 0;
  long fallbacks_to_zero = 0;
  long qp_failures = 0;
  long non_finite = 0;
  long deadline_stops = 0;  // steps whose deadline was DeadlineOutcome::kStopped
  long deadline_hits = 0;   // ... kHit
};

// The inputs the board applied, as the loop reconstructs them from the
// frames' reports (SENSOR_FRAME: the command and the entry of its plan in
// force), the plans it sent and the board's rules (docs/protocol.md, "The
// plan buffer"): the mean input on the motor over each sample interval
// since the previous handled frame, oldest first, for the estimator; and
// the input in force at this frame's tick, on the motor until this step's
// command arrives, for the delay compensation. A gap longer than
// kEkfMaxSamplesPredicted samples gives its first ones.
struct AppliedInputs {
  std::array<double, kEkfMaxSamplesPredicted> interval{};
  int intervals = 1;  // 1 .. kEkfMaxSamplesPredicted
  double now = 0.0;
};

// The mean input over a sample interval in which a command arrived
// delay_compensation_s after the interval's opening tick: `held` before the
// arrival, `arrived` after it.
inline double MeanInputOverInterval(const NmpcConfig& config, double held, double arrived) {
  const double lag = config.delay_compensation_s / config.sample_s;
  return lag * held + (1.0 - lag) * arrived;
}

class NmpcController {
 public:
  // Throws std::invalid_argument if the configuration is unusable. Runs two
  // warm-up steps (a few ms) and resets, so that the first real step finds
  // its memory paged in.
  NmpcController(const LumpedConstants& model_constants, const NmpcConfig& config);

  void Reset();
  // dt: time since the previous frame; 0 means the nominal Delta. A frame
  // lost on the way makes it 2 Delta: the estimate differences over it and
  // the warm start shifts by as many samples.
  const ControlRecord& Step(double p_measured, double theta_measured, double dt = 0.0) noexcept;
  // The same with the inputs the board applied, which the estimator and the
  // delay compensation take instead of the step's own last two commands
  // (which they equal while every command arrives in time). Without them
  // the motor is taken to have had the command before last for the first
  // delay_compensation_s of the last interval, then the last command.
  const ControlRecord& Step(double p_measured, double theta_measured, double dt,
                            const AppliedInputs& applied) noexcept;
  // The clock the step's deadline is read on, not owned (it must outlive
  // the steps); nullptr: the steady clock.
  void set_step_clock(StepClock* clock) { clock_ = clock; }
  StepClock* step_clock() const { return clock_; }
  // Cart set-point: the cost penalises p - set_point instead of p.
  void set_set_point(double p_ref) {
    sqp_.set_set_point(p_ref);
    if (guess_sqp_) guess_sqp_->set_set_point(p_ref);
    weights_.reference[kP] = p_ref;
  }

  // The plan behind the last command: u_0..u_{N-1} and the slack.
  const Eigen::VectorXd& plan() const { return plan_; }
  // Predicted states x_0..x_N of that plan.
  const Trajectory& predicted() const { return kept().predicted(); }
  // The warm start the last step's SQP began from (NmpcConfig::warm_start).
  const Eigen::VectorXd& warm_start() const { return shifted_; }
  const ControllerCounters& counters() const { return counters_; }
  const NmpcConfig& config() const { return config_; }
  // The SQP whose plan was kept (the warm-started one, or the LQR guess's).
  const Sqp& sqp() const { return kept(); }
  // Whether the last step kept the plan of the LQR guess's SQP.
  bool kept_lqr_guess() const { return kept_guess_; }

 private:
  // The step itself, on the inputs in applied_.
  const ControlRecord& StepWithApplied(double p_measured, double theta_measured, double dt) noexcept;
  // Step's phases, in the order it calls them.
  State Estimate(double p_measured, double theta_measured, double dt) noexcept;
  State PredictOverDelay(const State& x0) const noexcept;
  void SetInputOffset(double offset) noexcept;  // the models' (EulerModel::set_input_offset)
  int SamplesElapsed(double dt) const noexcept;  // the warm start's shift, in [1, N]
  void PrepareWarmStart(const State& x0, double dt) noexcept;
  bool SolvePlan(const State& x0, StepDeadline* deadline) noexcept;
  void RecordDeadline(const StepDeadline& deadline) noexcept;  // record_.deadline, counted
  void KeepFeedbackGains(bool usable) noexcept;
  double ChooseCommand(bool usable) noexcept;
  void FallBack(Fallback to) noexcept;  // the plan and record of a fallback, counted
  // The upright LQR's clipped closed-loop rollout from x0 into guess_plan_.
  void LqrGuess(const State& x0) noexcept;
  // A solve's merit for choosing between plans: its objective plus the
  // exact penalty on its largest violation.
  double PlanMerit(const SqpResult& r) const noexcept;
  void Record(const SqpResult& r) noexcept;
  const Sqp& kept() const { return kept_guess_ ? *guess_sqp_ : sqp_; }

  NmpcConfig config_;
  StepClock* clock_ = nullptr;  // injected; nullptr: steady_clock_
  SteadyStepClock steady_clock_;
  bool warming_up_ = false;  // the constructor's warm-up steps run without a deadline
  EulerModel model_;
  Sqp sqp_;
  // With NmpcConfig::lqr_guess: the second SQP, its start and the gain.
  std::optional<Sqp> guess_sqp_;
  Eigen::VectorXd guess_plan_;
  Eigen::RowVector4d lqr_gain_ = Eigen::RowVector4d::Zero();
  CostWeights weights_;
  bool kept_guess_ = false;
  StateEstimator estimator_;
  std::optional<EkfEstimator> ekf_;  // with Estimator::kEkf
  Eigen::VectorXd plan_;
  Eigen::VectorXd shifted_;
  std::vector<Eigen::RowVector4d> gains_;  // along the last plan
  Trajectory planned_;                     // the last plan's predicted states
  bool has_plan_ = false;
  bool has_gains_ = false;
  // The input on the motor at this sample and at the one before: the last
  // two commands, or what the board reported (Step with AppliedInputs).
  double last_u_ = 0.0;
  double previous_u_ = 0.0;
  // What this step's estimate and delay compensation take (see AppliedInputs).
  AppliedInputs applied_;
  ControlRecord record_;
  ControllerCounters counters_;
};

}  // namespace nmpc
