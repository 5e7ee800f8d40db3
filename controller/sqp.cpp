#include "controller/sqp.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "controller/all_finite.hpp"

namespace nmpc {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

void BuildNmpcQp(const ShootingWorkspace& ws, const NmpcConfig& config, const Eigen::VectorXd& z, QpProblem* qp) {
  const int n = ws.horizon;
  InitNmpcQp(config, qp);
  qp->H.topLeftCorner(n, n) = ws.hessian;
  qp->C.topLeftCorner(n, n).triangularView<Eigen::Lower>() = ws.position_sensitivity;
  CompleteNmpcQp(ws, config, z, qp);
}

void InitNmpcQp(const NmpcConfig& config, QpProblem* qp) {
  const int n = qp->num_variables() - 1;
  qp->H.col(n).head(n).setZero();
  qp->H.row(n).head(n).setZero();
  qp->H(n, n) = 2.0 * config.slack_l2;
  // Rows k-1 and N + k-1 (+-p_k) do not depend on u_j, j >= k.
  qp->C.topLeftCorner(n, n).triangularView<Eigen::StrictlyUpper>().setZero();
  qp->C.bottomLeftCorner(n, n).triangularView<Eigen::StrictlyUpper>().setZero();
  qp->C.col(n).setConstant(-1.0);
  qp->ub[n] = kInf;
}

void CompleteNmpcQp(const ShootingWorkspace& ws, const NmpcConfig& config, const Eigen::VectorXd& z, QpProblem* qp) {
  const int n = ws.horizon;
  const double s = z[n];
  qp->g.head(n) = ws.gradient;
  qp->g[n] = config.slack_l1 + 2.0 * config.slack_l2 * s;
  for (int k = 0; k < n; ++k) {
    qp->lb[k] = -config.u_max - z[k];
    qp->ub[k] = config.u_max - z[k];
  }
  qp->lb[n] = -s;
  // Rows k-1: p_k + S_k du - (s + ds) <= p_max, and N + k-1: -p_k - S_k du - (s + ds) <= p_max.
  // S is lower triangular: its negation by columns, from the diagonal down
  // (the zeros above are InitNmpcQp's).
  for (int j = 0; j < n; ++j) qp->C.col(j).segment(n + j, n - j) = -qp->C.col(j).segment(j, n - j);
  for (int k = 1; k <= n; ++k) {
    const double p = ws.x(kP, k);
    qp->d[k - 1] = config.p_max - p + s;
    qp->d[n + k - 1] = config.p_max + p + s;
  }
}

const char* ToString(SqpStatus s) {
  switch (s) {
    case SqpStatus::kConverged: return "converged";
    case SqpStatus::kIterationLimit: return "iteration_limit";
    case SqpStatus::kLineSearchStalled: return "line_search_stalled";
    case SqpStatus::kQpFailed: return "qp_failed";
    case SqpStatus::kNonFinite: return "non_finite";
  }
  return "unknown";
}

Sqp::Sqp(const EulerModel& model, const NmpcConfig& config)
    : model_(model),
      config_(config),
      weights_(CostWeightsOf(config)),
      n_(config.horizon),
      shooting_(config.horizon, config.euler_substeps),
      qp_(config.horizon + 1, 2 * config.horizon),
      qp_solution_(config.horizon + 1, 2 * config.horizon),
      qp_solver_(config.horizon + 1, 2 * config.horizon, GoldfarbIdnaniOptions{config.max_qp_iterations}),
      start_(config.horizon + 1),
      rolled_u_(config.horizon),
      trials_(kTrials, Trial(config.horizon + 1, config.horizon, config.euler_substeps)),
      predicted_(4, config.horizon + 1),
      trace_(static_cast<size_t>(config.max_sqp_iterations)),
      soc_solution_(config.horizon + 1, 2 * config.horizon),
      soc_remainder_(config.horizon),
      d_saved_(2 * config.horizon),
      warm_active_(static_cast<size_t>(config.horizon + 1)),
      lq_step_(config.horizon),
      lq_dp_(config.horizon) {
  InitNmpcQp(config_, &qp_);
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

bool Sqp::SecondOrderCorrection(const Eigen::VectorXd& z, const Eigen::VectorXd& dz, const Trajectory& full,
                                bool qp_by_solver, Eigen::VectorXd* corrected) {
  // The rows' second-order remainder along the full step:
  // e_k = p_k(u + du) - p_k(u) - S_k du.
  soc_remainder_.noalias() = qp_.C.topLeftCorner(n_, n_) * dz.head(n_);
  for (int k = 1; k <= n_; ++k) {
    soc_remainder_[k - 1] = full(kP, k) - shooting_.x(kP, k) - soc_remainder_[k - 1];
  }
  d_saved_ = qp_.d;
  qp_.d.head(n_) -= soc_remainder_;
  qp_.d.tail(n_) += soc_remainder_;
  // Only the rows moved: the solver goes on from the QP's answer when it
  // solved that QP (not the Riccati recursion).
  const QpStatus qs = qp_by_solver
                          ? qp_solver_.Resolve(qp_, &soc_solution_, warm_active_.data(), warm_count_)
                          : qp_solver_.Solve(qp_, &soc_solution_, warm_active_.data(), warm_count_);
  qp_.d = d_saved_;
  if (qs != QpStatus::kOptimal) return false;
  *corrected = z + soc_solution_.z;
  ClipToBounds(corrected);
  return true;
}

bool Sqp::UnconstrainedQp(const Eigen::VectorXd& z) {
  // Only when the warm start predicts no active constraint but the slack's
  // lower bound (index n_ in the QP's numbering).
  for (int i = 0; i < warm_count_; ++i)
    if (warm_active_[static_cast<size_t>(i)] != n_) return false;
  Eigen::VectorXd& dz = qp_solution_.z;
  if (!lq_step_.Solve(shooting_, weights_, z.head(n_), &dz, &lq_dp_)) return false;
  // The slack goes to zero (ds = -s: its bound holds it with multiplier
  // g_s + H_ss ds = slack_l1), and then every row reads |p_k + dp_k| <= p_max.
  for (int k = 0; k < n_; ++k) {
    if (!(std::abs(z[k] + dz[k]) <= config_.u_max)) return false;
    if (!(std::abs(shooting_.x(kP, k + 1) + lq_dp_[k]) <= config_.p_max)) return false;
  }
  const double ds = -z[n_];
  dz[n_] = ds;
  qp_solution_.lambda_lower.setZero();
  qp_solution_.lambda_upper.setZero();
  qp_solution_.lambda_rows.setZero();
  qp_solution_.lambda_lower[n_] = qp_.g[n_] + qp_.H(n_, n_) * ds;
  qp_solution_.active[0] = n_;
  qp_solution_.active_count = 1;
  qp_solution_.iterations = 1;  // the slack's bound, as the QP solver counts it
  qp_solution_.status = QpStatus::kOptimal;
  qp_solution_.hz.noalias() = qp_.H * dz;  // as the QP solver leaves it
  qp_solution_.objective = 0.5 * dz.dot(qp_solution_.hz) + qp_.g.dot(dz);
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
    const double p = x(kP, k + 1);
    add(p - s - config_.p_max);
    add(-p - s - config_.p_max);
  }
  add(-s);
  if (max_violation) *max_violation = worst;
  return sum;
}

double Sqp::Objective(const State& x0, const Eigen::VectorXd& z) {
  const auto t0 = std::chrono::steady_clock::now();
  Trial& t = trials_[0];
  const double f = Rollout(model_, weights_, x0, z.head(n_), &t.x, &t.substeps) + SlackCost(z[n_]);
  cost_eval_time_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++cost_evals_;
  return f;
}

void Sqp::Objectives(const State& x0, int count) {
  const auto t0 = std::chrono::steady_clock::now();
  const double* u[kTrials];
  Trajectory* x[kTrials];
  SubstepStates* substeps[kTrials];
  double f[kTrials];
  for (int b = 0; b < count; ++b) {
    Trial& t = trials_[static_cast<size_t>(b)];
    u[b] = t.z.data();
    x[b] = &t.x;
    substeps[b] = &t.substeps;
  }
  RolloutTogether(model_, weights_, x0, count, u, x, substeps, f);
  for (int b = 0; b < count; ++b) {
    Trial& t = trials_[static_cast<size_t>(b)];
    t.f = f[b] + SlackCost(t.z[n_]);
  }
  cost_eval_time_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  cost_evals_ += count;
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
    const double p = shooting_.x(kP, k + 1);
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
  const double g_max = qp_.g.lpNorm<Eigen::Infinity>();
  return std::max({stationarity / (1.0 + g_max), complementarity / (1.0 + lambda_max), max_violation});
}

SqpResult Sqp::Solve(const State& x0, Eigen::VectorXd* zp) {
  Eigen::VectorXd& z = *zp;
  SqpResult result;
  cost_eval_time_s_ = 0.0;
  cost_evals_ = 0;
  ClipToBounds(&z);
  start_ = z;
  // The rollout and objective of the current z, kept so that the result
  // needs no extra rollout: the linearisation's, then each accepted trial's.
  const Trajectory* z_rollout = nullptr;
  double z_objective = 0.0;
  // shooting_ holds z's rollout: FeedbackStart's for this start, or later an
  // accepted trial's.
  bool rollout_in_workspace = start_rolled_out_ && x0 == rolled_x0_ && z.head(n_) == rolled_u_;
  start_rolled_out_ = false;

  for (int it = 0; it < config_.max_sqp_iterations; ++it) {
    // The Hessian and the sensitivities go straight into the QP.
    auto hessian = qp_.H.topLeftCorner(n_, n_);
    auto sensitivity = qp_.C.topLeftCorner(n_, n_);
    if (rollout_in_workspace) {
      LinearizeAlong(model_, weights_, z.head(n_), &shooting_, hessian, sensitivity);
    } else {
      Linearize(model_, weights_, x0, z.head(n_), &shooting_, hessian, sensitivity);
    }
    // Checked here, once for the QP and its second-order correction, rather
    // than by the solver on each: Condense writes the Hessian's two
    // triangles with the same numbers and zeros above S's diagonal, so the
    // lower triangles decide.
    if (!std::isfinite(shooting_.cost) || !AllFinite(shooting_.gradient) || !LowerTriangleFinite(hessian) ||
        !LowerTriangleFinite(sensitivity)) {
      result.status = SqpStatus::kNonFinite;
      break;
    }
    const double f0 = shooting_.cost + SlackCost(z[n_]);
    z_rollout = &shooting_.x;
    z_objective = f0;
    CompleteNmpcQp(shooting_, config_, z, &qp_);
    const bool unconstrained = UnconstrainedQp(z);
    const QpStatus qs =
        unconstrained ? QpStatus::kOptimal : qp_solver_.Solve(qp_, &qp_solution_, warm_active_.data(), warm_count_);
    if (qs == QpStatus::kOptimal) {
      warm_count_ = qp_solution_.active_count;
      std::copy_n(qp_solution_.active.begin(), warm_count_, warm_active_.begin());
    } else {
      warm_count_ = 0;
    }
    SqpIterate& tr = trace_[static_cast<size_t>(it)];
    tr = SqpIterate{};
    tr.qp_status = qs;
    tr.qp_iterations = qp_solution_.iterations;
    tr.unconstrained_qp = unconstrained;
    result.iterations = it + 1;
    result.qp_iterations += qp_solution_.iterations;
    if (qs == QpStatus::kNonFinite) {
      result.status = SqpStatus::kNonFinite;
      break;
    }
    if (qs != QpStatus::kOptimal) {
      result.status = SqpStatus::kQpFailed;
      break;
    }
    const Eigen::VectorXd& dz = qp_solution_.z;

    // 1/mu = |lambda|_inf + 0.1 over the constraints that the merit's
    // |c(z)^+|_1 can see. Every iterate satisfies the bounds exactly (the QP
    // keeps them and the trial point is clipped), so their multipliers, the
    // slack bound's ~slack_l1 above all, would only inflate the penalty and
    // shorten the steps, not make the merit more exact.
    const double penalty = qp_solution_.lambda_rows.lpNorm<Eigen::Infinity>() + 0.1;
    double max_violation = 0.0;
    const double violation = Violation(z, shooting_.x, &max_violation);
    const double kkt = KktResidual(z, max_violation);
    const double merit0 = f0 + penalty * violation;
    const double slope = qp_.g.dot(dz) - penalty * violation;
    tr.merit_before = merit0;
    tr.merit_after = merit0;
    tr.penalty = penalty;
    tr.kkt_residual = kkt;
    tr.directional_derivative = slope;
    result.kkt_residual = kkt;
    if (kkt <= config_.kkt_tolerance) {
      result.status = SqpStatus::kConverged;
      break;
    }
    if (!(slope < 0.0)) {
      result.status = SqpStatus::kLineSearchStalled;
      break;
    }

    // Backtracking on the l1 merit function with the Armijo condition. When
    // the full step fails, first try it with a second-order correction
    // (Nocedal & Wright, Alg. 18.3): the curvature of p(u) makes the full
    // step violate the position rows it was meant to satisfy (the Maratos
    // effect), which the merit punishes with 1/mu; re-solving the QP with
    // the rows shifted by that curvature restores full steps near a solution.
    //
    // The full step is tried alone (it is the one usually taken); after it,
    // the points go in pairs whose rollouts run side by side (~1.3 times
    // one rollout's time): the corrected full step, if tried, with the next
    // step length (alpha), or two step lengths (alpha, alpha / 2). (Of the
    // corrections tried in swing-ups, ~6 % are taken and ~70 % of the rest
    // take alpha = 1/2: a third point in the batch, at ~0.6 of a rollout
    // more, pays off less often than it is wasted.) The decisions are those
    // of trying one point after another.
    double alpha = 1.0;
    int ls = 0;  // step lengths tried
    int accepted = -1;  // the accepted point's place in trials_
    bool corrected = false;  // trials_[0] holds the corrected full step, not yet tried
    while (accepted < 0 && (corrected || ls < config_.max_line_search_steps)) {
      int count = corrected ? 1 : 0;
      const int remaining = config_.max_line_search_steps - ls;
      const int lengths = remaining <= 0 ? 0 : (ls == 0 || remaining == 1 || corrected ? 1 : 2);
      for (int b = 0; b < lengths; ++b) {
        Eigen::VectorXd& t = trials_[static_cast<size_t>(count++)].z;
        t = z + (b == 0 ? alpha : 0.5 * alpha) * dz;
        ClipToBounds(&t);
      }
      Objectives(x0, count);
      for (int b = 0; b < count && accepted < 0; ++b) {
        const Trial& t = trials_[static_cast<size_t>(b)];
        const double violation_trial = Violation(t.z, t.x, nullptr);
        const double merit = t.f + penalty * violation_trial;
        if (corrected) {  // the corrected full step, held to the full step's test
          corrected = false;
          if (std::isfinite(merit) && merit <= merit0 + config_.armijo_c1 * slope) {
            accepted = b;
            tr.merit_after = merit;
            tr.step_length = 1.0;
            tr.second_order_correction = true;
          }
          continue;
        }
        if (std::isfinite(merit) && merit <= merit0 + config_.armijo_c1 * alpha * slope) {
          accepted = b;
          tr.merit_after = merit;
          tr.step_length = alpha;
          break;
        }
        // The correction only moves the rows: with none active in the QP and
        // none violated at the trial point, dz itself solves the corrected QP,
        // and the corrected step would be this one again. (Only the full
        // step is ever corrected: it is alone in trials_[0].)
        if (ls == 0 && (RowsActive() || violation_trial > 0.0))
          corrected = SecondOrderCorrection(z, dz, t.x, !unconstrained, &trials_[0].z);
        ++ls;
        alpha *= 0.5;
      }
    }
    if (accepted < 0) {
      result.status = SqpStatus::kLineSearchStalled;
      break;
    }
    // The accepted point's rollout becomes the next linearisation's
    // trajectory (swapped, not copied).
    Trial& t = trials_[static_cast<size_t>(accepted)];
    z = t.z;
    shooting_.x.swap(t.x);
    shooting_.substeps.swap(t.substeps);
    rollout_in_workspace = true;
    z_rollout = &shooting_.x;
    z_objective = t.f;
    ++result.accepted_steps;
    result.status = SqpStatus::kIterationLimit;
  }

  if (result.status == SqpStatus::kNonFinite || !z.allFinite()) {
    z = start_;
    result.status = SqpStatus::kNonFinite;
    z_rollout = nullptr;
  }
  if (z_rollout) {
    result.objective = z_objective;
    predicted_ = *z_rollout;
  } else {
    result.objective = Objective(x0, z);  // the restored plan: one fresh rollout
    predicted_ = trials_[0].x;
  }
  Violation(z, predicted_, &result.max_violation);
  return result;
}

}  // namespace nmpc
