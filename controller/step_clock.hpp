#pragma once
// The clock a control step reads its deadline on (NmpcConfig::step_deadline_s),
// injected into the step so that the caller decides what time is: the
// steady clock on the rig, work done at modelled costs in the simulated
// loop with a fixed compute delay (deterministic), a fake one in tests.
//
// StepDeadline is one step's deadline on such a clock. The solver asks it
// at fixed points: before each SQP iteration whether the longest iteration
// of the step so far still fits in what is left (Fits), and before each QP
// active-set change and each line-search rollout whether the deadline has
// come (Reached). No call does I/O, allocates or throws.

namespace nmpc {

// The units of the solver's work between two of the deadline's checks.
enum class StepWork {
  kLinearisation,    // NmpcQp::Update: rollout, sensitivities, condensing
  kRiccatiStep,      // the unconstrained QP by the Riccati recursion
  kQpStart,          // a Goldfarb-Idnani solve's step 0 (factorisation, warm start's first round)
  kActiveSetChange,  // one of its active-set changes
  kRollout,          // one rollout of a trial point (line search)
};

class StepClock {
 public:
  virtual ~StepClock() = default;
  // Seconds on a monotonic clock of any origin.
  virtual double Now() noexcept = 0;
  // The solver has done one unit of `work`; a clock of real time ignores it.
  virtual void Charge(StepWork /*work*/) noexcept {}
};

// std::chrono::steady_clock.
class SteadyStepClock final : public StepClock {
 public:
  double Now() noexcept override;
};

// What each unit of work costs on the modelled machine, in seconds: the
// medians measured by bench/nmpc_bench on the development machine
// (docs/controller.md, "The step's deadline").
struct StepWorkCosts {
  double linearisation_s = 20.4e-6;
  double riccati_step_s = 4.9e-6;
  double qp_start_s = 51.5e-6;
  double active_set_change_s = 2.2e-6;
  double rollout_s = 6.8e-6;
};

// Time as the work charged to it, each unit at its cost: the same steps
// reach the deadline at the same point on every machine and every run.
class ModelledStepClock final : public StepClock {
 public:
  explicit ModelledStepClock(const StepWorkCosts& costs = {}) : costs_(costs) {}
  double Now() noexcept override { return now_; }
  void Charge(StepWork work) noexcept override;

 private:
  StepWorkCosts costs_;
  double now_ = 0.0;
};

// One step's deadline, from the moment of construction; the default one
// has no clock and is never reached.
class StepDeadline {
 public:
  StepDeadline() = default;
  // clock != nullptr, budget_s > 0.
  StepDeadline(StepClock* clock, double budget_s) noexcept;

  bool active() const { return clock_ != nullptr; }
  double Now() noexcept { return clock_ ? clock_->Now() : 0.0; }
  void Charge(StepWork work) noexcept {
    if (clock_) clock_->Charge(work);
  }
  // Whether the deadline has come; once it has, the step is marked hit.
  bool Reached() noexcept;
  // Whether work as long as the longest SQP iteration so far would end
  // before the deadline; when not, the step is marked stopped.
  bool NextIterationFits() noexcept;
  // An SQP iteration that began at `start_s` (Now()) has ended.
  void EndIteration(double start_s) noexcept;

  double longest_iteration_s() const { return longest_iteration_s_; }
  bool hit() const { return hit_; }          // work was abandoned at the deadline
  bool stopped() const { return stopped_; }  // an iteration was not begun for want of time

 private:
  StepClock* clock_ = nullptr;
  double end_s_ = 0.0;
  double longest_iteration_s_ = 0.0;
  bool hit_ = false;
  bool stopped_ = false;
};

}  // namespace nmpc
