#pragma once
// The paper's SQP (Section III) for the NMPC problem over z = [u_0..u_{N-1}, s]:
//   minimise  V(u) + l1 s + l2 s^2
//   s.t.      |u_k| <= u_max,  |y_k(u)| <= p_max + s  (k = 1..N),  s >= 0,
// y_k the bounded position of x_k (p_k, or its stopping point: shooting.hpp),
// with the Gauss-Newton Hessian (15), QP subproblems by Goldfarb-Idnani
// (warm-started, the guessed bounds' inputs eliminated), and a
// backtracking (Armijo) line search on the l1 merit function (8),
//   phi(z) = f(z) + (1/mu) |c(z)^+|_1,  1/mu = |lambda|_inf + 0.1,
// with a second-order correction of the full step.
//
// Each iteration: linearise, check, solve the QP (the Riccati recursion
// when nothing binds, else Goldfarb-Idnani), penalty and KKT residual, line
// search, accept.
//
// Model (EulerModel, NmpcConfig) and workspace (everything below) are apart;
// Solve allocates nothing and ends within max_sqp_iterations iterations,
// or earlier at a deadline (StepDeadline): no iteration is begun that the
// longest one so far would carry past it, and at the deadline itself the
// running QP or line search is abandoned and z is the last accepted
// iterate (the start when none was).

#include <vector>

#include <Eigen/Core>

#include "controller/goldfarb_idnani.hpp"
#include "controller/lq_step.hpp"
#include "controller/nmpc_config.hpp"
#include "controller/nmpc_qp.hpp"
#include "controller/shooting.hpp"

namespace nmpc {

enum class SqpStatus {
  kConverged,          // KKT residual below the tolerance
  kIterationLimit,     // the iteration cap ended it (the normal real-time case)
  kLineSearchStalled,  // no step decreased the merit function
  kQpFailed,           // a QP subproblem did not return a solution
  kNonFinite,          // a non-finite value appeared; the plan was restored
  kInvalidInput,       // z's size or a non-finite x0 or guess: nothing solved, z untouched
  kDeadline,           // the step's deadline ended it: z is the last accepted iterate, or the start
};

const char* ToString(SqpStatus s);

struct SqpIterate {
  double merit_before = 0.0;  // phi at the start of the iteration
  double merit_after = 0.0;   // phi at the accepted point (same penalty)
  double directional_derivative = 0.0;
  double penalty = 0.0;       // 1/mu
  double step_length = 0.0;   // alpha, 0 when rejected
  bool second_order_correction = false;  // the accepted step was the corrected full step
  double kkt_residual = 0.0;
  int qp_iterations = 0;
  QpStatus qp_status = QpStatus::kOptimal;
  bool unconstrained_qp = false;  // solved by the Riccati recursion (nothing binding)
};

struct SqpResult {
  SqpStatus status = SqpStatus::kIterationLimit;
  int iterations = 0;          // QP subproblems solved
  int qp_iterations = 0;       // active-set changes, all QPs
  int accepted_steps = 0;
  double objective = 0.0;      // f at the returned point
  double max_violation = 0.0;  // largest constraint violation at the returned point
  double kkt_residual = 0.0;   // of the last linearisation
};

class Sqp {
 public:
  // A valid config (ValidateNmpcConfig) whose sample time and substeps are
  // the model's.
  Sqp(const EulerModel& model, const NmpcConfig& config);

  // z holds the initial guess on entry (clipped to the bounds) and the result
  // on return. x0 is the state at the start of the horizon. z must have
  // num_variables() entries, and z and x0 must be finite, or the result is
  // kInvalidInput with z untouched. `deadline` (optional): the step's, with
  // its clock charged for the work done (see above).
  SqpResult Solve(const State& x0, Eigen::VectorXd* z, StepDeadline* deadline = nullptr);

  // Rollout of the returned plan: column k is the predicted x_k, k = 0..N.
  const Trajectory& predicted() const { return predicted_; }
  // Per-iteration record of the last Solve (first result.iterations entries).
  const std::vector<SqpIterate>& trace() const { return trace_; }
  const NmpcConfig& config() const { return config_; }
  // The NLP's size as the solver holds it: the QP's variables, and its
  // constraints (two bounds on each input, the slack's lower bound, the rows).
  int num_variables() const { return n_ + 1; }
  int num_constraints() const { return 2 * n_ + 1 + 2 * n_; }
  void set_set_point(double p_ref) { weights_.reference[kP] = p_ref; }
  // The model's input offset (EulerModel::set_input_offset): the plan's
  // inputs are commands, the model is driven by command + offset.
  void set_input_offset(double offset) { model_.set_input_offset(offset); }
  // The QP warm start: the last QP's active set, shifted by `samples` when
  // the plan is (constraints on u_k and p_k move to k - samples), or forgotten.
  void ShiftWarmStart(int samples);
  void ResetWarmStart() {
    warm_count_ = 0;
    start_rolled_out_ = false;
  }
  // Time-varying LQR gains along the last linearisation (u_k = u_k* + K_k
  // (x_k - x_k*) keeps a rollout near the planned one); O(N) 4x4 products.
  void FeedbackGains(std::vector<Eigen::RowVector4d>* gains) const;
  // The feedback warm start: from x0, u_k = clip(plan_{k+s} + K_{k+s} (x_k -
  // planned_{k+s})) (the last index repeated past the horizon), into
  // start[0..N-1]. Its rollout is kept, so that the next Solve from x0 and
  // this start linearises along it instead of rolling out again.
  void FeedbackStart(const State& x0, const Eigen::VectorXd& plan, int shift,
                     const std::vector<Eigen::RowVector4d>& gains, const Trajectory& planned,
                     Eigen::VectorXd* start);
  // Wall time spent in cost-function evaluations (rollouts) by the last
  // Solve, and their number: the paper's Fig. 7 (bottom).
  double cost_eval_time_s() const { return cost_eval_time_s_; }
  int cost_evals() const { return cost_evals_; }

 private:
  // The l1 merit function's parts at the current plan, for one iteration.
  struct Merit {
    double penalty = 0.0;  // 1/mu
    double value = 0.0;    // phi(z)
    double slope = 0.0;    // phi's directional derivative along the QP step
    double kkt = 0.0;      // the scaled KKT residual
  };
  // The line search's outcome: the accepted point is in trial_.
  struct Step {
    bool accepted = false;
    double length = 0.0;  // alpha
    double merit = 0.0;   // phi at the accepted point
    bool second_order_correction = false;
    bool deadline = false;  // abandoned at the step's deadline
  };

  // The phases of an iteration.
  QpStatus SolveQp(const Eigen::VectorXd& z, SqpIterate* trace, StepDeadline* deadline);
  Merit MeritAt(const Eigen::VectorXd& z, double objective) const;
  Step LineSearch(const State& x0, const Eigen::VectorXd& z, const Merit& merit, bool qp_by_solver,
                  StepDeadline* deadline);
  void Accept(Eigen::VectorXd* z);
  SqpResult Finish(const State& x0, Eigen::VectorXd* z, SqpResult result, double objective, bool have_rollout);

  // The QP at z by the Riccati recursion (LqStep) when the warm start
  // predicts nothing active but the slack's bound and the unconstrained
  // minimiser satisfies every bound and row: qp_solution_ is then the QP's
  // exact solution, as Goldfarb-Idnani would return it. False: solve it.
  bool UnconstrainedQp(const Eigen::VectorXd& z, StepDeadline* deadline);
  // The full step corrected for the position rows' curvature, given the
  // full step's rollout in `full`: into *corrected (clipped); false when its
  // QP has no answer. `qp_by_solver`: qp_solver_ solved this iteration's QP
  // (not the Riccati recursion), so that it can go on from that answer.
  bool SecondOrderCorrection(const Eigen::VectorXd& z, const Eigen::VectorXd& dz, const Trajectory& full,
                             bool qp_by_solver, StepDeadline* deadline, Eigen::VectorXd* corrected);
  // phi's parts at a trial point: f from its rollout (into trial_), then
  // the l1 violation.
  double TrialMerit(const State& x0, double penalty, double* violation, StepDeadline* deadline);
  double KktResidual(const Eigen::VectorXd& z, double max_violation) const;
  bool RowsActive() const;  // a position row is in the last QP's active set
  void ClipToBounds(Eigen::VectorXd* z) const;
  double SlackCost(double s) const { return config_.slack_l1 * s + config_.slack_l2 * s * s; }
  // l1 constraint violation of a plan and its rollout, and the largest one.
  double Violation(const Eigen::VectorXd& z, const Trajectory& x, double* max_violation) const;

  EulerModel model_;
  NmpcConfig config_;
  CostWeights weights_;
  int n_;  // horizon

  ShootingWorkspace shooting_;  // the linearisation; its hessian and position_sensitivity go unused (NmpcQp holds them)
  NmpcQp qp_;
  QpSolution qp_solution_;
  GoldfarbIdnani qp_solver_;
  LqStep lq_step_;
  Eigen::VectorXd lq_dp_;  // the Riccati step's predicted position changes
  Eigen::VectorXd start_;  // the plan Solve began from, restored on a non-finite end
  // FeedbackStart's rollout in shooting_ is of these, until the next Solve.
  bool start_rolled_out_ = false;
  State rolled_x0_ = State::Zero();
  Eigen::VectorXd rolled_u_;
  // A line search's trial point with its rollout and substep records (what
  // the next linearisation needs when the point is accepted).
  struct Trial {
    Trial(int variables, int horizon, int substeps_per_sample)
        : z(variables), x(4, horizon + 1), substeps(EulerModel::kRecord, horizon * substeps_per_sample) {}
    Eigen::VectorXd z;
    Trajectory x;
    SubstepStates substeps;
    double f = 0.0;  // the objective at z
  };
  Trial trial_;
  Trajectory predicted_;
  std::vector<SqpIterate> trace_;
  QpSolution soc_solution_;
  Eigen::VectorXd soc_remainder_;  // e_k = y_k(u + du) - y_k(u) - S_k du
  std::vector<int> warm_active_;   // constraint indices of the last QP's active set
  int warm_count_ = 0;
  double cost_eval_time_s_ = 0.0;
  int cost_evals_ = 0;
};

}  // namespace nmpc
