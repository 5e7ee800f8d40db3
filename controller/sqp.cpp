#include "controller/sqp.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "controller/all_finite.hpp"
#include "controller/tolerances.hpp"
#include "plant/contract.hpp"

namespace nmpc {

const char* ToString(SqpStatus s) {
  switch (s) {
    case SqpStatus::kConverged: return "converged";
    case SqpStatus::kIterationLimit: return "iteration_limit";
    case SqpStatus::kLineSearchStalled: return "line_search_stalled";
    case SqpStatus::kQpFailed: return "qp_failed";
    case SqpStatus::kNonFinite: return "non_finite";
    case SqpStatus::kInvalidInput: return "invalid_input";
    case SqpStatus::kDeadline: return "deadline";
  }
  return "unknown";
}

namespace {
const NmpcConfig& Validated(const EulerModel& model, const NmpcConfig& config) {
  const std::string why = ValidateNmpcConfig(config);
  NMPC_DEMAND(why.empty(), "Sqp: the configuration: {}", why);
  NMPC_DEMAND(model.sample_s() == config.sample_s && model.substeps() == config.euler_substeps,
              "Sqp: the model's sample time {} s and {} substeps differ from the configuration's {} s and {}",
              model.sample_s(), model.substeps(), config.sample_s, config.euler_substeps);
  return config;
}
}  // namespace

Sqp::Sqp(const EulerModel& model, const NmpcConfig& config)
    : model_(model),
      config_(Validated(model, config)),
      weights_(CostWeightsOf(config, model)),
      n_(config.horizon),
      shooting_(config.horizon, config.euler_substeps),
      qp_(config),
      qp_solution_(config.horizon + 1, 2 * config.horizon),
      qp_solver_(config.horizon + 1, 2 * config.horizon, GoldfarbIdnaniOptions{config.max_qp_iterations}),
      lq_step_(config.horizon),
      lq_dp_(config.horizon),
      start_(config.horizon + 1),
      rolled_u_(config.horizon),
      trial_(config.horizon + 1, config.horizon, config.euler_substeps),
      predicted_(4, config.horizon + 1),
      trace_(static_cast<size_t>(config.max_sqp_iterations)),
      soc_solution_(config.horizon + 1, 2 * config.horizon),
      soc_remainder_(config.horizon),
      warm_active_(static_cast<size_t>(config.horizon + 1)) {}

SqpResult Sqp::Solve(const State& x0, Eigen::VectorXd* zp, StepDeadline* deadline_or_null) {
  StepDeadline none;  // never reached: one code path with and without a deadline
  StepDeadline& deadline = deadline_or_null != nullptr ? *deadline_or_null : none;
  Eigen::VectorXd& z = *zp;
  SqpResult result;
  cost_eval_time_s_ = 0.0;
  cost_evals_ = 0;
  if (z.size() != num_variables() || !AllFinite(z) || !AllFinite(x0)) {
    result.status = SqpStatus::kInvalidInput;
    start_rolled_out_ = false;
    return result;
  }
  ClipToBounds(&z);
  start_ = z;
  // shooting_ holds z's rollout when FeedbackStart rolled out this start.
  bool rolled_out = start_rolled_out_ && x0 == rolled_x0_ && z.head(n_) == rolled_u_;
  start_rolled_out_ = false;
  double objective = 0.0;     // f at z, whose rollout is in shooting_ ...
  bool have_rollout = false;  // ... once this holds

  for (int it = 0; it < config_.max_sqp_iterations; ++it) {
    // Budget: no iteration that the longest one so far would carry past the deadline.
    if (!deadline.NextIterationFits()) {
      result.status = SqpStatus::kDeadline;
      break;
    }
    const double iteration_start = deadline.Now();
    SqpIterate& trace = trace_[static_cast<size_t>(it)];
    trace = SqpIterate{};
    // Linearise: the QP at z, with the Gauss-Newton Hessian (15) and the
    // sensitivities of the chain rule (14).
    qp_.Update(model_, weights_, x0, z, rolled_out, &shooting_);
    deadline.Charge(StepWork::kLinearisation);
    // Check: a non-finite cost ends the solve (the plan is restored); the
    // QP solver checks its data itself.
    if (!std::isfinite(shooting_.cost)) {
      result.status = SqpStatus::kNonFinite;
      break;
    }
    objective = shooting_.cost + SlackCost(z[n_]);
    have_rollout = true;
    // Solve the QP: the step dz and the multipliers.
    const QpStatus qs = SolveQp(z, &trace, &deadline);
    result.iterations = it + 1;
    result.qp_iterations += trace.qp_iterations;
    if (qs == QpStatus::kDeadline) {
      result.status = SqpStatus::kDeadline;
      break;
    }
    if (qs != QpStatus::kOptimal) {
      result.status = qs == QpStatus::kNonFinite ? SqpStatus::kNonFinite : SqpStatus::kQpFailed;
      break;
    }
    // Penalty and KKT: 1/mu from the multipliers, the merit, its slope along dz.
    const Merit merit = MeritAt(z, objective);
    trace.merit_before = merit.value;
    trace.merit_after = merit.value;
    trace.penalty = merit.penalty;
    trace.kkt_residual = merit.kkt;
    trace.directional_derivative = merit.slope;
    result.kkt_residual = merit.kkt;
    if (merit.kkt <= config_.kkt_tolerance) {
      result.status = SqpStatus::kConverged;
      break;
    }
    if (!(merit.slope < 0.0)) {
      result.status = SqpStatus::kLineSearchStalled;
      break;
    }
    // Line search: backtracking on the merit, the full step also corrected.
    const Step step = LineSearch(x0, z, merit, !trace.unconstrained_qp, &deadline);
    if (step.deadline) {
      result.status = SqpStatus::kDeadline;
      break;
    }
    if (!step.accepted) {
      result.status = SqpStatus::kLineSearchStalled;
      break;
    }
    trace.merit_after = step.merit;
    trace.step_length = step.length;
    trace.second_order_correction = step.second_order_correction;
    // Accept: the trial point becomes the plan, its rollout the next linearisation's.
    Accept(&z);
    objective = trial_.f;
    rolled_out = true;
    ++result.accepted_steps;
    result.status = SqpStatus::kIterationLimit;
    deadline.EndIteration(iteration_start);
  }
  return Finish(x0, &z, result, objective, have_rollout);
}

QpStatus Sqp::SolveQp(const Eigen::VectorXd& z, SqpIterate* trace, StepDeadline* deadline) {
  // By the Riccati recursion when the warm start predicts that nothing but
  // the slack's bound binds (and its answer confirms it), else by
  // Goldfarb-Idnani from the last QP's active set.
  const bool unconstrained = UnconstrainedQp(z, deadline);
  const QpStatus qs = unconstrained ? QpStatus::kOptimal
                                    : qp_solver_.Solve(qp_.problem(), &qp_solution_, warm_active_.data(),
                                                       warm_count_, deadline);
  // The answer's active set is the next QP's guess; an abandoned solve
  // leaves the guess it began from.
  if (qs == QpStatus::kOptimal) {
    warm_count_ = qp_solution_.active_count;
    std::copy_n(qp_solution_.active.begin(), warm_count_, warm_active_.begin());
  } else if (qs != QpStatus::kDeadline) {
    warm_count_ = 0;
  }
  trace->qp_status = qs;
  trace->qp_iterations = qp_solution_.iterations;
  trace->unconstrained_qp = unconstrained;
  return qs;
}

Sqp::Merit Sqp::MeritAt(const Eigen::VectorXd& z, double objective) const {
  // 1/mu = |lambda|_inf + 0.1 over the constraints that the merit's
  // |c(z)^+|_1 can see. Every iterate satisfies the bounds exactly (the QP
  // keeps them and a trial point is clipped), so their multipliers, the
  // slack bound's ~slack_l1 above all, would only inflate the penalty and
  // shorten the steps, not make the merit more exact.
  Merit merit;
  merit.penalty = qp_solution_.lambda_rows.lpNorm<Eigen::Infinity>() + tolerance::kPenaltyMargin;
  double max_violation = 0.0;
  const double violation = Violation(z, shooting_.x, &max_violation);
  merit.value = objective + merit.penalty * violation;
  merit.slope = qp_.problem().g.dot(qp_solution_.z) - merit.penalty * violation;
  merit.kkt = KktResidual(z, max_violation);
  return merit;
}

Sqp::Step Sqp::LineSearch(const State& x0, const Eigen::VectorXd& z, const Merit& merit, bool qp_by_solver,
                          StepDeadline* deadline) {
  // Backtracking with the Armijo condition. When the full step fails, it is
  // first tried with a second-order correction (Nocedal & Wright, Alg.
  // 18.3): the curvature of p(u) makes the full step violate the position
  // rows it was meant to satisfy (the Maratos effect), which the merit
  // punishes with 1/mu; re-solving the QP with the rows shifted by that
  // curvature restores full steps near a solution.
  const Eigen::VectorXd& dz = qp_solution_.z;
  double alpha = 1.0;
  Step abandoned;
  abandoned.deadline = true;
  for (int tried = 0; tried < config_.max_line_search_steps; ++tried, alpha *= 0.5) {
    if (deadline->Reached()) return abandoned;
    trial_.z = z + alpha * dz;
    ClipToBounds(&trial_.z);
    double violation = 0.0;
    const double phi = TrialMerit(x0, merit.penalty, &violation, deadline);
    if (std::isfinite(phi) && phi <= merit.value + config_.armijo_c1 * alpha * merit.slope)
      return Step{true, alpha, phi, false, false};
    // The correction only moves the rows: with none active in the QP and
    // none violated at the full step, dz itself solves the corrected QP.
    if (tried == 0 && (RowsActive() || violation > 0.0) &&
        SecondOrderCorrection(z, dz, trial_.x, qp_by_solver, deadline, &trial_.z)) {
      if (deadline->Reached()) return abandoned;
      const double corrected = TrialMerit(x0, merit.penalty, &violation, deadline);
      if (std::isfinite(corrected) && corrected <= merit.value + config_.armijo_c1 * merit.slope)
        return Step{true, 1.0, corrected, true, false};
    }
  }
  return Step{};
}

double Sqp::TrialMerit(const State& x0, double penalty, double* violation, StepDeadline* deadline) {
  const auto t0 = std::chrono::steady_clock::now();
  trial_.f = Rollout(model_, weights_, x0, trial_.z.head(n_), &trial_.x, &trial_.substeps) + SlackCost(trial_.z[n_]);
  cost_eval_time_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++cost_evals_;
  deadline->Charge(StepWork::kRollout);
  *violation = Violation(trial_.z, trial_.x, nullptr);
  return trial_.f + penalty * *violation;
}

void Sqp::Accept(Eigen::VectorXd* z) {
  // Swapped, not copied: the trial's rollout is what the next LinearizeAlong needs.
  *z = trial_.z;
  shooting_.x.swap(trial_.x);
  shooting_.substeps.swap(trial_.substeps);
}

SqpResult Sqp::Finish(const State& x0, Eigen::VectorXd* z, SqpResult result, double objective, bool have_rollout) {
  if (result.status == SqpStatus::kNonFinite || !z->allFinite()) {
    *z = start_;
    result.status = SqpStatus::kNonFinite;
    have_rollout = false;
  }
  if (have_rollout) {
    result.objective = objective;
    predicted_ = shooting_.x;
  } else {  // the restored plan, or no iteration at all: one fresh rollout
    result.objective = Rollout(model_, weights_, x0, z->head(n_), &predicted_) + SlackCost((*z)[n_]);
  }
  Violation(*z, predicted_, &result.max_violation);
  return result;
}

bool Sqp::SecondOrderCorrection(const Eigen::VectorXd& z, const Eigen::VectorXd& dz, const Trajectory& full,
                                bool qp_by_solver, StepDeadline* deadline, Eigen::VectorXd* corrected) {
  // The rows' second-order remainder along the full step:
  // e_k = y_k(u + du) - y_k(u) - S_k du (y the bounded position).
  qp_.PositionChange(dz.head(n_), &soc_remainder_);
  for (int k = 1; k <= n_; ++k) {
    soc_remainder_[k - 1] =
        BoundedPosition(weights_, full.col(k)) - BoundedPosition(weights_, shooting_.x.col(k)) - soc_remainder_[k - 1];
  }
  qp_.ShiftRows(soc_remainder_);
  // Only the rows moved: the solver goes on from the QP's answer when it
  // solved that QP (not the Riccati recursion).
  const QpStatus qs =
      qp_by_solver ? qp_solver_.Resolve(qp_.problem(), &soc_solution_, warm_active_.data(), warm_count_, deadline)
                   : qp_solver_.Solve(qp_.problem(), &soc_solution_, warm_active_.data(), warm_count_, deadline);
  qp_.RestoreRows();
  if (qs != QpStatus::kOptimal) return false;
  *corrected = z + soc_solution_.z;
  ClipToBounds(corrected);
  return true;
}

void Sqp::FeedbackGains(std::vector<Eigen::RowVector4d>* gains) const { LqrGains(shooting_, weights_, gains); }

void Sqp::FeedbackStart(const State& x0, const Eigen::VectorXd& plan, int shift,
                        const std::vector<Eigen::RowVector4d>& gains, const Trajectory& planned,
                        Eigen::VectorXd* start) {
  // The rollout goes straight into the workspace, substeps recorded, as
  // LinearizeAlong needs it.
  const int m = model_.substeps();
  shooting_.x.col(0) = x0;
  EulerModel::SinCos angle = EulerModel::SinCosOf(x0);  // carried, as Rollout carries it
  for (int k = 0; k < n_; ++k) {
    const int i = std::min(k + shift, n_ - 1);
    const double u = plan[i] + gains[static_cast<size_t>(i)].dot(shooting_.x.col(k) - planned.col(std::min(k + shift, n_)));
    (*start)[k] = std::clamp(u, -config_.u_max, config_.u_max);
    shooting_.x.col(k + 1) =
        model_.Step(shooting_.x.col(k), (*start)[k], shooting_.substeps.col(k * m).data(), &angle);
  }
  rolled_x0_ = x0;
  rolled_u_ = start->head(n_);
  start_rolled_out_ = true;
}

void Sqp::ShiftWarmStart(int samples) {
  // Numbering of the QP (n = N + 1 variables, 2N rows): lower bounds [0, n),
  // upper bounds [n, 2n), rows [2n, 2n + N) for +p and [2n + N, 2n + 2N) for -p.
  const int n = n_ + 1;
  int kept = 0;
  for (int i = 0; i < warm_count_; ++i) {
    int c = warm_active_[static_cast<size_t>(i)];
    if (c < 2 * n) {
      const int var = c % n, base = c - var;
      if (var == n_) {  // the slack's bound does not move
        warm_active_[static_cast<size_t>(kept++)] = c;
        continue;
      }
      if (var - samples < 0) continue;
      c = base + var - samples;
    } else {
      const int r = c - 2 * n, half = r / n_, k = r % n_;
      if (k - samples < 0) continue;
      c = 2 * n + half * n_ + k - samples;
    }
    warm_active_[static_cast<size_t>(kept++)] = c;
  }
  warm_count_ = kept;
}

void Sqp::ClipToBounds(Eigen::VectorXd* z) const {
  for (int k = 0; k < n_; ++k) (*z)[k] = std::clamp((*z)[k], -config_.u_max, config_.u_max);
  (*z)[n_] = std::max((*z)[n_], 0.0);
}

bool Sqp::UnconstrainedQp(const Eigen::VectorXd& z, StepDeadline* deadline) {
  // Only when the warm start predicts no active constraint but the slack's
  // lower bound (index n_ in the QP's numbering).
  for (int i = 0; i < warm_count_; ++i)
    if (warm_active_[static_cast<size_t>(i)] != n_) return false;
  const QpProblem& qp = qp_.problem();
  Eigen::VectorXd& dz = qp_solution_.z;
  const bool solved = lq_step_.Solve(shooting_, weights_, z.head(n_), &dz, &lq_dp_);
  deadline->Charge(StepWork::kRiccatiStep);
  if (!solved) return false;
  // The slack goes to zero (ds = -s: its bound holds it with multiplier
  // g_s + H_ss ds = slack_l1), and then every row reads |y_k + dy_k| <= p_max.
  for (int k = 0; k < n_; ++k) {
    if (!(std::abs(z[k] + dz[k]) <= config_.u_max)) return false;
    if (!(std::abs(BoundedPosition(weights_, shooting_.x.col(k + 1)) + lq_dp_[k]) <= config_.p_max)) return false;
  }
  const double ds = -z[n_];
  dz[n_] = ds;
  qp_solution_.lambda_lower.setZero();
  qp_solution_.lambda_upper.setZero();
  qp_solution_.lambda_rows.setZero();
  qp_solution_.lambda_lower[n_] = qp.g[n_] + qp.H(n_, n_) * ds;
  qp_solution_.active[0] = n_;
  qp_solution_.active_count = 1;
  qp_solution_.iterations = 1;  // the slack's bound, as the QP solver counts it
  qp_solution_.status = QpStatus::kOptimal;
  qp_solution_.hz.noalias() = qp.H * dz;  // as the QP solver leaves it
  qp_solution_.objective = 0.5 * dz.dot(qp_solution_.hz) + qp.g.dot(dz);
  return true;
}

bool Sqp::RowsActive() const {
  for (int j = 0; j < qp_solution_.active_count; ++j)
    if (qp_solution_.active[static_cast<size_t>(j)] >= 2 * (n_ + 1)) return true;
  return false;
}

double Sqp::Violation(const Eigen::VectorXd& z, const Trajectory& x, double* max_violation) const {
  const double s = z[n_];
  double sum = 0.0, worst = 0.0;
  auto add = [&](double v) {
    if (v > 0.0) {
      sum += v;
      worst = std::max(worst, v);
    }
  };
  for (int k = 0; k < n_; ++k) {
    add(std::abs(z[k]) - config_.u_max);
    const double p = BoundedPosition(weights_, x.col(k + 1));
    add(p - s - config_.p_max);
    add(-p - s - config_.p_max);
  }
  add(-s);
  if (max_violation) *max_violation = worst;
  return sum;
}

double Sqp::KktResidual(const Eigen::VectorXd& z, double max_violation) const {
  // The QP's stationarity H dz + g + A^T lambda = 0 makes -H dz the gradient
  // of the NLP's Lagrangian at z with the QP multipliers.
  double stationarity = qp_solution_.hz.lpNorm<Eigen::Infinity>();
  double complementarity = 0.0;
  const QpSolution& qs = qp_solution_;
  for (int k = 0; k < n_; ++k) {
    complementarity = std::max(complementarity, qs.lambda_lower[k] * std::abs(z[k] + config_.u_max));
    complementarity = std::max(complementarity, qs.lambda_upper[k] * std::abs(config_.u_max - z[k]));
    const double p = BoundedPosition(weights_, shooting_.x.col(k + 1));
    complementarity =
        std::max(complementarity, qs.lambda_rows[k] * std::abs(config_.p_max + z[n_] - p));
    complementarity =
        std::max(complementarity, qs.lambda_rows[n_ + k] * std::abs(config_.p_max + z[n_] + p));
  }
  complementarity = std::max(complementarity, qs.lambda_lower[n_] * std::abs(z[n_]));
  // Scaled as Ipopt scales its optimality error: the gradient by its own
  // size, complementarity by the multipliers' (they reach slack_l1 = 1e5,
  // so an absolute measure would ask for slacks below rounding).
  const double lambda_max = std::max({qs.lambda_lower.lpNorm<Eigen::Infinity>(),
                                      qs.lambda_upper.lpNorm<Eigen::Infinity>(),
                                      qs.lambda_rows.lpNorm<Eigen::Infinity>()});
  const double g_max = qp_.problem().g.lpNorm<Eigen::Infinity>();
  return std::max({stationarity / (1.0 + g_max), complementarity / (1.0 + lambda_max), max_violation});
}

}  // namespace nmpc
