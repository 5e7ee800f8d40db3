// Goldfarb-Idnani's steps as the paper numbers them: step 0 in Start (and
// the warm start), steps 1 and 2(a)-(c) in DualLoop. The factor updates
// are in goldfarb_idnani_factors.cpp.

#include "controller/goldfarb_idnani.hpp"

#include <algorithm>
#include <cmath>

#include "controller/all_finite.hpp"
#include "controller/tolerances.hpp"
#include "plant/contract.hpp"

namespace nmpc {

const char* ToString(QpStatus s) {
  switch (s) {
    case QpStatus::kOptimal: return "optimal";
    case QpStatus::kInfeasible: return "infeasible";
    case QpStatus::kIterationLimit: return "iteration_limit";
    case QpStatus::kNotConvex: return "not_convex";
    case QpStatus::kNonFinite: return "non_finite";
    case QpStatus::kInvalidInput: return "invalid_input";
    case QpStatus::kDeadline: return "deadline";
  }
  return "unknown";
}

namespace {
const GoldfarbIdnaniOptions& Checked(const GoldfarbIdnaniOptions& o) {
  NMPC_DEMAND(o.max_iterations >= 0 && std::isfinite(o.feasibility_tol) && o.feasibility_tol >= 0.0 &&
                  std::isfinite(o.kkt_tolerance) && o.kkt_tolerance > 0.0,
              "GoldfarbIdnani: max_iterations {} (>= 0), feasibility_tol {} (finite, >= 0), kkt_tolerance {} "
              "(finite, > 0)",
              o.max_iterations, o.feasibility_tol, o.kkt_tolerance);
  return o;
}
}  // namespace

GoldfarbIdnani::GoldfarbIdnani(int max_variables, int max_rows, GoldfarbIdnaniOptions options)
    : max_n_(NMPC_DEMAND_SIZE(max_variables, 1, "GoldfarbIdnani: max_variables")),
      max_m_(NMPC_DEMAND_SIZE(max_rows, 0, "GoldfarbIdnani: max_rows")),
      options_(Checked(options)),
      L_(max_variables, max_variables),
      L_inverse_(max_variables, max_variables),
      J_(max_variables, max_variables),
      R_(max_variables, max_variables),
      x_(max_variables),
      x_base_(max_variables),
      jt_n_(max_variables),
      z_(max_variables),
      r_(max_variables),
      u_(max_variables),
      r_fixed_(max_variables),
      u_fixed_(max_variables),
      row_scale_(max_rows),
      row_slack_(max_rows),
      threshold_(2 * max_variables + max_rows),
      g_times_z_(max_variables),
      gradient_(max_variables),
      x_previous_(max_variables),
      gradient_free_(max_variables),
      equality_rhs_(max_variables),
      reduced_gradient_(max_variables),
      projected_(max_variables),
      householder_(max_variables),
      j_times_v_(max_variables),
      normal_free_(max_variables),
      h_column_(max_variables),
      jt_h_(max_variables),
      new_row_(max_variables),
      free_solution_(max_variables),
      active_(static_cast<size_t>(max_variables)),
      is_active_(static_cast<size_t>(2 * max_variables + max_rows)),
      free_(static_cast<size_t>(max_variables)),
      position_(static_cast<size_t>(max_variables)),
      fixed_(static_cast<size_t>(max_variables)),
      side_(static_cast<size_t>(max_variables)),
      moved_before_(static_cast<size_t>(max_variables)),
      paired_rows_(max_rows, max_variables),
      refactor_guess_(static_cast<size_t>(max_variables)) {}

// ---------------------------------------------------------------------------
// Constraints

double GoldfarbIdnani::Slack(const QpView& qp, int c) const {
  if (c < n_) return x_[c] - qp.lb[c];
  if (c < 2 * n_) return qp.ub[c - n_] - x_[c - n_];
  return qp.d[Row(c)] - qp.C.row(Row(c)).dot(x_.head(n_));
}

double GoldfarbIdnani::NormalOn(const QpView& qp, int c, int v) const {
  if (c < n_) return c == v ? 1.0 : 0.0;
  if (c < 2 * n_) return c - n_ == v ? -1.0 : 0.0;
  return -qp.C(Row(c), v);
}

bool GoldfarbIdnani::Admissible(const QpView& qp, int c) const {
  if (c < 0 || c >= 2 * n_ + m_ || is_active_[static_cast<size_t>(c)]) return false;
  if (c < n_) return std::isfinite(qp.lb[c]);
  if (c < 2 * n_) return std::isfinite(qp.ub[c - n_]);
  return std::isfinite(qp.d[Row(c)]);
}

int GoldfarbIdnani::FixedBound(int b) const {
  const int v = fixed_[static_cast<size_t>(b)];
  return side_[static_cast<size_t>(v)] < 0 ? v : n_ + v;
}

// ---------------------------------------------------------------------------
// Entry points

QpStatus GoldfarbIdnani::Solve(const QpView& qp, QpSolution* out, const int* guess, int guess_count,
                               StepDeadline* deadline) {
  deadline_ = deadline;
  refactored_ = false;
  restarted_cold_ = false;
  QpStatus status = Start(qp, out, guess, guess_count);
  if (status == QpStatus::kIterationLimit && guess != nullptr && guess_count > 0) status = RestartCold(qp, out);
  if (status == QpStatus::kOptimal) status = Verified(qp, out);
  deadline_ = nullptr;
  return status;
}

QpStatus GoldfarbIdnani::RestartCold(const QpView& qp, QpSolution* out) {
  // A guess far from the answer can cost more active-set changes than the
  // cold start (each wrong fixing is undone one partial step at a time):
  // the cold start, with a budget of its own, is the fallback.
  const int iterations = out->iterations;
  const int fixed_by_guess = fixed_by_guess_, freed = freed_, moved = moved_;
  const QpStatus status = Start(qp, out, nullptr, 0);
  out->iterations += iterations;
  fixed_by_guess_ = fixed_by_guess;
  freed_ += freed;
  moved_ += moved;
  restarted_cold_ = true;
  return status;
}

QpStatus GoldfarbIdnani::Resolve(const QpView& qp, QpSolution* out, const int* guess, int guess_count,
                                 StepDeadline* deadline) {
  // The last solve's end is a dual-feasible start for the new right-hand
  // sides once its active rows are re-solved as equalities: G, a, C and the
  // bounds are the same, so its fixed variables, factors and row scales stay
  // valid.
  if (!resolvable_ || qp.num_variables() != n_ || qp.num_rows() != m_)
    return Solve(qp, out, guess, guess_count, deadline);
  deadline_ = deadline;
  const QpStatus status = ResolveFromLast(qp, out);
  deadline_ = nullptr;
  return status;
}

QpStatus GoldfarbIdnani::ResolveFromLast(const QpView& qp, QpSolution* out) {
  resolvable_ = false;
  refactored_ = false;
  restarted_cold_ = false;
  out->iterations = 0;
  fixed_by_guess_ = nb_;
  freed_ = 0;
  moved_ = 0;
  if (qp.d.hasNaN()) {
    q_ = 0;
    nb_ = 0;
    x_.head(n_).setZero();
    return Finish(qp, out, QpStatus::kNonFinite);
  }
  Thresholds(qp);  // the rows' bounds moved
  // The dual loop moved x, not x_base_: the fixed values anew, then the free
  // variables' minimum given them.
  for (int b = 0; b < nb_; ++b) {
    const int v = fixed_[static_cast<size_t>(b)];
    x_base_[v] = side_[static_cast<size_t>(v)] < 0 ? qp.lb[v] : qp.ub[v];
  }
  FreeMinimum(qp);
  std::fill(moved_before_.begin(), moved_before_.begin() + n_, 0);
  int changes = 0;
  if (!WarmStart(qp, nullptr, 0, &changes)) return Finish(qp, out, QpStatus::kNotConvex);
  ChargeChanges(changes);
  out->iterations += changes;
  QpStatus status = DualLoop(qp, out);
  if (status == QpStatus::kIterationLimit) status = RestartCold(qp, out);
  return status == QpStatus::kOptimal ? Verified(qp, out) : status;
}

QpStatus GoldfarbIdnani::Verified(const QpView& qp, QpSolution* out) {
  // The dual loop's x and u are sums of many steps, each rounded: refine
  // them on the final active set, and if that is not enough (factors that
  // drifted through many updates), factor that active set afresh, which is
  // a dual-feasible start the dual method confirms in no or few steps.
  if (Refined(qp, out)) return QpStatus::kOptimal;
  const int count = out->active_count;
  std::copy_n(out->active.begin(), count, refactor_guess_.begin());
  const int iterations = out->iterations;
  const int fixed_by_guess = fixed_by_guess_, freed = freed_, moved = moved_;
  const QpStatus status = Start(qp, out, refactor_guess_.data(), count);
  out->iterations += iterations;
  fixed_by_guess_ = fixed_by_guess;
  freed_ += freed;
  moved_ += moved;
  refactored_ = true;
  if (status == QpStatus::kOptimal) Refined(qp, out);
  return status;
}

bool GoldfarbIdnani::Refined(const QpView& qp, QpSolution* out) {
  for (int step = 0;; ++step) {
    if (KeepsPromise(qp, *out)) return true;
    if (step == tolerance::kRefinementSteps) return false;
    RefineOnActiveSet(qp);
    Finish(qp, out, QpStatus::kOptimal);
  }
}

void GoldfarbIdnani::RefineOnActiveSet(const QpView& qp) {
  // One step of iterative refinement of the active set's KKT system
  //   G_FF dx - N_F du = -r_d,  N_F^T dx = -s_A,
  // r_d = (G x + a - N u)_F and s_A the active rows' slacks: with dx = J y,
  // J^T G J = I and N_F^T J = [R^T 0] give R^T y_1 = -s_A,
  // y_2 = -J_2^T r_d and R du = y_1 + J_1^T r_d.
  auto gradient = gradient_.head(n_);
  gradient.noalias() = qp.H * x_.head(n_);
  gradient += qp.g;
  gradient_of_previous_ = false;  // x_previous_ is not this x
  auto r_d = gradient_free_.head(nf_);
  for (int i = 0; i < nf_; ++i) {
    const int v = free_[static_cast<size_t>(i)];
    double sum = gradient[v];
    for (int j = 0; j < q_; ++j) sum -= u_[j] * NormalOn(qp, active_[static_cast<size_t>(j)], v);
    r_d[i] = sum;
  }
  const auto J = J_.topLeftCorner(nf_, nf_);
  auto y = projected_.head(nf_);
  y.noalias() = -(J.transpose() * r_d);  // y_2, and -J_1^T r_d above it
  if (q_ > 0) {
    const auto R = R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>();
    auto y1 = equality_rhs_.head(q_);
    for (int j = 0; j < q_; ++j) y1[j] = -Slack(qp, active_[static_cast<size_t>(j)]);
    R.transpose().solveInPlace(y1);
    auto du = r_.head(q_);
    du = y1 - y.head(q_);  // y_1 + J_1^T r_d
    R.solveInPlace(du);
    u_.head(q_) += du;
    y.head(q_) = y1;
  }
  auto dx = free_solution_.head(nf_);
  dx.noalias() = J * y;
  for (int i = 0; i < nf_; ++i) x_[free_[static_cast<size_t>(i)]] += dx[i];
}

bool GoldfarbIdnani::KeepsPromise(const QpView& qp, const QpSolution& out) {
  // The stationarity residual G x + a - lambda_l + lambda_u + C^T lambda_r,
  // whose row part only the active rows carry; feasibility and the
  // multipliers' signs hold by construction.
  auto residual = gradient_.head(n_);
  gradient_of_previous_ = false;  // it holds the residual now
  residual = out.hz.head(n_) + qp.g - out.lambda_lower.head(n_) + out.lambda_upper.head(n_);
  for (int j = 0; j < q_; ++j) {
    const int r = Row(active_[static_cast<size_t>(j)]);
    residual += out.lambda_rows[r] * qp.C.row(r).transpose();
  }
  return residual.lpNorm<Eigen::Infinity>() <= options_.kkt_tolerance * (1.0 + qp.g.lpNorm<Eigen::Infinity>());
}

// ---------------------------------------------------------------------------
// Step 0: the minimum with the guessed bounds fixed, and the warm start

QpStatus GoldfarbIdnani::Start(const QpView& qp, QpSolution* out, const int* guess, int guess_count) {
  resolvable_ = false;
  n_ = qp.num_variables();
  m_ = qp.num_rows();
  q_ = 0;
  nb_ = 0;
  nf_ = 0;
  fixed_by_guess_ = 0;
  freed_ = 0;
  moved_ = 0;
  j_formed_ = false;
  gradient_of_previous_ = false;
  out->iterations = 0;
  out->active_count = 0;
  const bool sizes_fit = n_ >= 1 && n_ <= max_n_ && m_ <= max_m_ && qp.H.rows() == n_ && qp.H.cols() == n_ &&
                         qp.lb.size() == n_ && qp.ub.size() == n_ && qp.C.rows() == m_ &&
                         (m_ == 0 || qp.C.cols() == n_) && out->z.size() >= n_ && out->lambda_rows.size() >= m_ &&
                         static_cast<int>(out->active.size()) >= n_ && guess_count >= 0;
  if (!sizes_fit) {  // a caller's sizing error: report it, never write out of range
    out->status = QpStatus::kInvalidInput;
    return out->status;
  }
  std::fill(is_active_.begin(), is_active_.begin() + 2 * n_ + m_, 0);
  // One pass over C gives its rows' squared norms and pairing (PairedRows).
  // A row with a finite norm is finite, so only a norm that is not (an
  // infinity or a NaN, or an overflow) needs the exact check of C.
  auto squared_norm = row_scale_.head(m_);
  paired_rows_.Detect(qp.C, squared_norm);
  const bool rows_finite = AllFinite(squared_norm) || AllFinite(qp.C);
  if (!rows_finite || !AllFinite(qp.H) || !AllFinite(qp.g) || qp.d.hasNaN() || qp.lb.hasNaN() ||
      qp.ub.hasNaN()) {
    x_.head(n_).setZero();
    return Finish(qp, out, QpStatus::kNonFinite);
  }
  // Crossed bounds admit no point. (With lb <= ub, a fixed variable, on one
  // of its bounds, satisfies the other: step 1 looks at the free ones only.)
  if ((qp.lb.array() > qp.ub.array()).any()) {
    x_.head(n_).setZero();
    return Finish(qp, out, QpStatus::kInfeasible);
  }

  // The guess's finite bounds fix their variables.
  std::fill(side_.begin(), side_.begin() + n_, 0);
  for (int i = 0; guess != nullptr && i < guess_count; ++i) {
    const int c = guess[i];
    if (c < 0 || !IsBound(c)) continue;
    const int v = BoundVariable(c);
    const bool upper = c >= n_;
    const double bound = upper ? qp.ub[v] : qp.lb[v];
    if (!std::isfinite(bound) || side_[static_cast<size_t>(v)] != 0) continue;
    side_[static_cast<size_t>(v)] = upper ? 1 : -1;
    is_active_[static_cast<size_t>(c)] = 1;
    fixed_[static_cast<size_t>(nb_++)] = v;
    x_base_[v] = bound;
  }
  fixed_by_guess_ = nb_;
  out->iterations = nb_;
  for (int v = 0; v < n_; ++v) {
    if (side_[static_cast<size_t>(v)] != 0) {
      position_[static_cast<size_t>(v)] = -1;
    } else {
      position_[static_cast<size_t>(v)] = nf_;
      free_[static_cast<size_t>(nf_++)] = v;
    }
  }

  // x = -G_FF^{-1} (a_F + G_FB x_B): the unconstrained minimum of step 0,
  // given the fixed variables.
  if (!FactorFreeHessian(qp)) {
    x_.head(n_).setZero();
    return Finish(qp, out, QpStatus::kNotConvex);
  }
  FreeMinimum(qp);
  x_.head(n_) = x_base_.head(n_);
  if (deadline_ != nullptr) deadline_->Charge(StepWork::kQpStart);

  // Rows are compared by their slack per unit normal.
  for (int r = 0; r < m_; ++r) row_scale_[r] = squared_norm[r] > 0.0 ? 1.0 / std::sqrt(squared_norm[r]) : 1.0;
  Thresholds(qp);

  if (nb_ > 0 || guess_count > 0) {
    std::fill(moved_before_.begin(), moved_before_.begin() + n_, 0);
    int changes = 0;
    if (!WarmStart(qp, guess, guess == nullptr ? 0 : guess_count, &changes))
      return Finish(qp, out, QpStatus::kNotConvex);
    ChargeChanges(changes);
    out->iterations += changes;
  }
  return DualLoop(qp, out);
}

bool GoldfarbIdnani::WarmStart(const QpView& qp, const int* guess, int count, int* changes) {
  // The guessed rows enter the factors, unless dependent on those before.
  for (int i = 0; i < count && q_ < nf_; ++i) {
    const int c = guess[i];
    if (!Admissible(qp, c) || IsBound(c)) continue;  // bounds were fixed, not added
    FormJ();
    MultiplyNormalByJ(qp, c);
    const int free = nf_ - q_;
    if (jt_n_.segment(q_, free).squaredNorm() <= tolerance::kLinearDependence * jt_n_.head(nf_).squaredNorm()) continue;
    AddRow(c, 0.0);
    ++*changes;
  }
  // The minimum with the active set as equalities and its multipliers; act
  // on the clearly negative ones and repeat until none is. Each round
  // drops, frees or moves at least one constraint, and each variable moves
  // once at most: a bounded loop.
  for (;;) {
    MinimumOnActiveSet(qp);
    double largest = 0.0;
    for (int j = 0; j < q_; ++j) largest = std::max(largest, std::abs(u_[j]));
    for (int b = 0; b < nb_; ++b) largest = std::max(largest, std::abs(u_fixed_[b]));
    const double threshold = -tolerance::kNegativeMultiplier * (1.0 + largest);
    double worst = threshold;
    for (int j = 0; j < q_; ++j) worst = std::min(worst, u_[j]);
    for (int b = 0; b < nb_; ++b) worst = std::min(worst, u_fixed_[b]);
    if (worst >= threshold) return true;

    // Only those below half the most negative: dropping every negative one
    // at once also drops constraints that only looked wrong because of the
    // others (a bang-bang plan whose switch moved by a sample makes its
    // neighbours' multipliers negative too), which the dual method would
    // then add back one by one. A wrongly fixed variable is first moved to
    // its other bound (a moved switch puts it there, and the factors do not
    // change), and freed only if that is wrong too.
    const double cut = 0.5 * worst;
    for (int j = q_ - 1; j >= 0; --j) {
      if (u_[j] > cut) continue;
      DropRow(j);
      ++*changes;
    }
    bool bounds_changed = false;
    for (int b = nb_ - 1; b >= 0; --b) {
      if (u_fixed_[b] > cut) continue;
      FormJ();
      bounds_changed = true;
      ++*changes;
      const int v = fixed_[static_cast<size_t>(b)];
      if (!moved_before_[static_cast<size_t>(v)] && std::isfinite(qp.lb[v]) && std::isfinite(qp.ub[v])) {
        moved_before_[static_cast<size_t>(v)] = 1;
        is_active_[static_cast<size_t>(FixedBound(b))] = 0;
        side_[static_cast<size_t>(v)] = static_cast<signed char>(-side_[static_cast<size_t>(v)]);
        is_active_[static_cast<size_t>(FixedBound(b))] = 1;
        x_base_[v] = side_[static_cast<size_t>(v)] < 0 ? qp.lb[v] : qp.ub[v];
        ++moved_;
      } else if (!FreeVariable(qp, b)) {
        return false;
      }
    }
    if (bounds_changed) FreeMinimum(qp);
  }
}

void GoldfarbIdnani::FreeMinimum(const QpView& qp) {
  // x_F = -G_FF^{-1} (a_F + G_FB x_B), with G_FF^{-1} = L^{-T} L^{-1} = J J^T.
  auto rhs = reduced_gradient_.head(nf_);
  for (int i = 0; i < nf_; ++i) {
    const int v = free_[static_cast<size_t>(i)];
    double sum = qp.g[v];
    for (int b = 0; b < nb_; ++b) {
      const int f = fixed_[static_cast<size_t>(b)];
      sum += qp.H(v, f) * x_base_[f];
    }
    rhs[i] = sum;
  }
  auto x_free = free_solution_.head(nf_);
  if (j_formed_) {
    auto projected = projected_.head(nf_);
    projected.noalias() = J_.topLeftCorner(nf_, nf_).transpose() * rhs;
    x_free.noalias() = -(J_.topLeftCorner(nf_, nf_) * projected);
  } else {
    const auto L = L_.topLeftCorner(nf_, nf_).triangularView<Eigen::Lower>();
    x_free = -rhs;
    L.solveInPlace(x_free);
    L.transpose().solveInPlace(x_free);
  }
  for (int i = 0; i < nf_; ++i) x_base_[free_[static_cast<size_t>(i)]] = x_free[i];
}

void GoldfarbIdnani::MinimumOnActiveSet(const QpView& qp) {
  // x = x_base + J_1 w with N_F^T J_1 = R^T, so that R^T w = -s_A(x_base)
  // makes every active row hold with equality; then the rows' multipliers
  // u = R^{-1} J_1^T (G x + a)_F, and the fixed bounds' from stationarity.
  x_.head(n_) = x_base_.head(n_);
  auto gradient = gradient_.head(n_);
  if (q_ > 0) {
    const auto J1 = J_.topLeftCorner(nf_, q_);
    const auto R = R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>();
    auto w = equality_rhs_.head(q_);
    for (int j = 0; j < q_; ++j) w[j] = -Slack(qp, active_[static_cast<size_t>(j)]);
    R.transpose().solveInPlace(w);
    auto dx = free_solution_.head(nf_);
    dx.noalias() = J1 * w;
    for (int i = 0; i < nf_; ++i) x_[free_[static_cast<size_t>(i)]] += dx[i];
    UpdateGradient(qp);
    auto gradient_free = gradient_free_.head(nf_);
    for (int i = 0; i < nf_; ++i) gradient_free[i] = gradient[free_[static_cast<size_t>(i)]];
    auto u = u_.head(q_);
    u.noalias() = J1.transpose() * gradient_free;
    R.solveInPlace(u);
  } else {
    UpdateGradient(qp);
  }
  FixedMultipliers(qp);
}

void GoldfarbIdnani::UpdateGradient(const QpView& qp) {
  // G x + a in full on the warm start's first round; then updated by the
  // columns of the variables that moved since the last (the free ones, and
  // any moved to its other bound), most of the work saved when most
  // variables stay fixed.
  auto gradient = gradient_.head(n_);
  const auto x = x_.head(n_);
  auto previous = x_previous_.head(n_);
  int moved = 0;
  if (gradient_of_previous_)
    for (int v = 0; v < n_; ++v) moved += x[v] != previous[v];
  if (!gradient_of_previous_ || 2 * moved > n_) {
    gradient.noalias() = qp.H * x;
    gradient += qp.g;
  } else {
    for (int v = 0; v < n_; ++v)
      if (x[v] != previous[v]) gradient += (x[v] - previous[v]) * qp.H.col(v);
  }
  previous = x;
  gradient_of_previous_ = true;
}

void GoldfarbIdnani::FixedMultipliers(const QpView& qp) {
  // Stationarity G x + a = N u, read at a fixed variable v with normal
  // s_v e_v: u_v = s_v ((G x + a)_v - sum over active rows u_c (n_c)_v),
  // with G x + a in gradient_.
  auto sum = u_fixed_.head(nb_);
  for (int b = 0; b < nb_; ++b) sum[b] = gradient_[fixed_[static_cast<size_t>(b)]];
  AddActiveRowsAtFixed(qp, u_, sum);
  SignByBoundSide(sum);
}

void GoldfarbIdnani::AddActiveRowsAtFixed(const QpView& qp, const Eigen::VectorXd& weights,
                                          Eigen::Ref<Eigen::VectorXd> sum) const {
  // sum_b += sum over active positions j of w_j C_{r_j, v_b} (minus w_j
  // (n_c)_v, as n_c = -C_r), j in order. Row by row, so that the fixed
  // variables' sums are independent chains, each added up in j's order.
  for (int j = 0; j < q_; ++j) {
    const double w = weights[j];
    const int r = Row(active_[static_cast<size_t>(j)]);
    for (int b = 0; b < nb_; ++b) sum[b] += w * qp.C(r, fixed_[static_cast<size_t>(b)]);
  }
}

void GoldfarbIdnani::SignByBoundSide(Eigen::Ref<Eigen::VectorXd> values) const {
  for (int b = 0; b < nb_; ++b)
    if (side_[static_cast<size_t>(fixed_[static_cast<size_t>(b)])] > 0) values[b] = -values[b];
}

// ---------------------------------------------------------------------------
// Steps 1 and 2

QpStatus GoldfarbIdnani::DualLoop(const QpView& qp, QpSolution* out) {
  // The row slacks are carried along the primal steps, and computed afresh
  // to confirm an apparent optimum, so that rounding in the carried ones
  // cannot end the solve early.
  ExactRowSlacks(qp);
  bool slacks_exact = true;
  for (;;) {
    // Step 1: the most violated constraint p; none violated: x is optimal.
    int p = MostViolated(qp);
    if (p < 0 && !slacks_exact) {
      ExactRowSlacks(qp);
      slacks_exact = true;
      p = MostViolated(qp);
    }
    if (p < 0) return Finish(qp, out, QpStatus::kOptimal);

    // Step 2: with u+ = (u, 0), move until p is active.
    FormJ();
    double u_p = 0.0;
    for (;;) {
      if (out->iterations >= options_.max_iterations) return Finish(qp, out, QpStatus::kIterationLimit);
      // The step's deadline: abandoned before a change that would begin after it.
      if (deadline_ != nullptr && deadline_->Reached()) return Finish(qp, out, QpStatus::kDeadline);
      // Step 2(a): the step directions, z in the primal and r in the dual space.
      StepDirections(qp, p);
      // Step 2(b): the partial step t_1, to the first multiplier reaching
      // zero, and the full step t_2, to p's slack reaching zero.
      const Blocking partial = PartialStep();
      const double t2 = FullStep(qp, p);
      const double t = std::min(partial.t1, t2);
      // Step 2(c)(i): no step in either space: the constraints are infeasible.
      if (t == kInf) return Finish(qp, out, QpStatus::kInfeasible);
      ++out->iterations;
      if (deadline_ != nullptr) deadline_->Charge(StepWork::kActiveSetChange);
      // Step 2(c)(ii) and (iii): the step in the dual space, u+ += t (-r, 1),
      // and in the primal one, x += t z, when t_2 is finite (else n+
      // depends on the active normals).
      if (t2 < kInf) {
        for (int i = 0; i < nf_; ++i) {
          double& x = x_[free_[static_cast<size_t>(i)]];
          x += t * z_[i];
          if (!std::isfinite(x)) return Finish(qp, out, QpStatus::kNonFinite);
        }
        StepRowSlacks(qp, t);
        slacks_exact = false;
      }
      u_.head(q_) -= t * r_.head(q_);
      u_fixed_.head(nb_) -= t * r_fixed_.head(nb_);
      u_p += t;
      // A full step: p joins the active set; back to step 1.
      if (t2 <= partial.t1) {
        if (IsBound(p)) {
          FixVariable(qp, p, u_p);
        } else {
          AddRow(p, u_p);
        }
        break;
      }
      // A partial step: the blocking constraint leaves; back to step 2(a).
      if (partial.bound >= 0) {
        if (!FreeVariable(qp, partial.bound)) return Finish(qp, out, QpStatus::kNotConvex);
      } else {
        DropRow(partial.row);
      }
    }
  }
}

int GoldfarbIdnani::MostViolated(const QpView& qp) const {
  // The least slack per unit normal among the violated constraints; the
  // first of them (bounds before rows, in the factors' order) on a tie.
  int p = -1;
  double worst = 0.0;
  auto consider = [&](int c, double s) {  // most constraints fail the first test
    if (s < threshold_[c] && s < worst && !is_active_[static_cast<size_t>(c)]) {
      worst = s;
      p = c;
    }
  };
  for (int i = 0; i < nf_; ++i) {  // a fixed variable is within both its bounds
    const int v = free_[static_cast<size_t>(i)];
    consider(v, x_[v] - qp.lb[v]);
    consider(n_ + v, qp.ub[v] - x_[v]);
  }
  for (int r = 0; r < m_; ++r) consider(2 * n_ + r, row_slack_[r] * row_scale_[r]);
  return p;
}

void GoldfarbIdnani::ExactRowSlacks(const QpView& qp) {
  auto slack = row_slack_.head(m_);
  if (paired_rows_.paired()) {
    paired_rows_.Product(qp.C, x_.head(n_), slack);
    slack = qp.d - slack;
    return;
  }
  slack = qp.d;
  if (m_ > 0) slack.noalias() -= qp.C * x_.head(n_);
}

void GoldfarbIdnani::StepRowSlacks(const QpView& qp, double t) {
  // s(x + t z) = s(x) - t C_F z: only the free variables moved. With most
  // variables free, the whole product d - C x costs less (one pass over C
  // instead of one over s per column) and is exact; rows in opposite pairs
  // halve the products (PairedRows).
  if (paired_rows_.paired()) {
    paired_rows_.SubtractColumns(qp.C, free_.data(), z_.data(), t, nf_, row_slack_.head(m_));
    return;
  }
  if (2 * nf_ > n_) {
    ExactRowSlacks(qp);
    return;
  }
  auto slack = row_slack_.head(m_);
  for (int i = 0; i < nf_; ++i) slack -= (t * z_[i]) * qp.C.col(free_[static_cast<size_t>(i)]);
}

void GoldfarbIdnani::Thresholds(const QpView& qp) {
  // The normalised slack below which a constraint counts as violated:
  // -feasibility_tol (1 + |b| / |n|), or -inf for an absent one.
  const double tol = options_.feasibility_tol;
  auto threshold = [tol](double b, double scale) {
    return std::isfinite(b) ? -tol * (1.0 + std::abs(b) * scale) : -kInf;
  };
  for (int v = 0; v < n_; ++v) {
    threshold_[v] = threshold(qp.lb[v], 1.0);
    threshold_[n_ + v] = threshold(qp.ub[v], 1.0);
  }
  for (int r = 0; r < m_; ++r) threshold_[2 * n_ + r] = threshold(qp.d[r], row_scale_[r]);
}

void GoldfarbIdnani::StepDirections(const QpView& qp, int p) {
  // d = J^T n+, z = J_2 d_2, r = R^{-1} d_1.
  MultiplyNormalByJ(qp, p);
  const int free = nf_ - q_;
  z_.head(nf_).noalias() = J_.topLeftCorner(nf_, nf_).rightCols(free) * jt_n_.segment(q_, free);
  if (q_ > 0) {
    auto r = r_.head(q_);
    r = jt_n_.head(q_);
    R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(r);
  }
  if (nb_ > 0) FixedDualDirection(qp, p);
}

void GoldfarbIdnani::FixedDualDirection(const QpView& qp, int p) {
  // A fixed bound's dual direction, from N r = n+ - G z read at its
  // variable v: r_v = s_v ((n+)_v - (G z)_v - sum over active rows r_c (n_c)_v),
  // with the rows' normals n_c = -C_r. (G z)_v = G_vF z_F costs n_B n_F
  // products for the fixed variables alone, or n n_F as a pass of G's free
  // columns over every variable, which vectorises: the cheaper of the two.
  auto gz = g_times_z_.head(n_);
  if (2 * nb_ < n_) {
    // Each fixed v's sum over i in order; free variable by free variable,
    // so that the sums are independent chains.
    for (int b = 0; b < nb_; ++b) gz[fixed_[static_cast<size_t>(b)]] = 0.0;
    for (int i = 0; i < nf_; ++i) {
      const auto g_f = qp.H.row(free_[static_cast<size_t>(i)]);  // G's column f, read across
      const double z = z_[i];
      for (int b = 0; b < nb_; ++b) {
        const int v = fixed_[static_cast<size_t>(b)];
        gz[v] += g_f[v] * z;
      }
    }
  } else {
    // Four columns a pass (gz loaded and stored once for four), each entry
    // still summed in the column order of one axpy after another.
    gz.setZero();
    const auto column = [&](int i) { return qp.H.col(free_[static_cast<size_t>(i)]); };
    int i = 0;
    for (; i + 4 <= nf_; i += 4)
      gz = (((gz + z_[i] * column(i)) + z_[i + 1] * column(i + 1)) + z_[i + 2] * column(i + 2)) +
           z_[i + 3] * column(i + 3);
    for (; i < nf_; ++i) gz += z_[i] * column(i);
  }
  auto sum = r_fixed_.head(nb_);
  for (int b = 0; b < nb_; ++b) {
    const int v = fixed_[static_cast<size_t>(b)];
    sum[b] = NormalOn(qp, p, v) - gz[v];
  }
  AddActiveRowsAtFixed(qp, r_, sum);
  SignByBoundSide(sum);
}

GoldfarbIdnani::Blocking GoldfarbIdnani::PartialStep() const {
  // t_1 = min over r_j > 0 of u_j / r_j; a row wins a tie with a bound.
  Blocking blocking;
  for (int j = 0; j < q_; ++j) {
    if (r_[j] > tolerance::kLinearDependence) {
      const double ratio = u_[j] / r_[j];
      if (ratio < blocking.t1) {
        blocking.t1 = ratio;
        blocking.row = j;
      }
    }
  }
  double t1_fixed = kInf;
  int bound = -1;
  for (int b = 0; b < nb_; ++b) {
    if (r_fixed_[b] > tolerance::kLinearDependence) {
      const double ratio = std::max(u_fixed_[b], 0.0) / r_fixed_[b];
      if (ratio < t1_fixed) {
        t1_fixed = ratio;
        bound = b;
      }
    }
  }
  if (t1_fixed < blocking.t1) {
    blocking.t1 = t1_fixed;
    blocking.row = -1;
    blocking.bound = bound;
  }
  return blocking;
}

double GoldfarbIdnani::FullStep(const QpView& qp, int p) const {
  // t_2 = -s_p(x) / z^T n+, with z^T n+ = |d_2|^2 exactly (computed so to
  // avoid a cancellation); infinite when n+ depends on the active normals.
  const int free = nf_ - q_;
  const double zn = jt_n_.segment(q_, free).squaredNorm();
  if (free == 0 || !(zn > tolerance::kLinearDependence * jt_n_.head(nf_).squaredNorm())) return kInf;
  return -Slack(qp, p) / zn;
}

void GoldfarbIdnani::ChargeChanges(int changes) {
  if (deadline_ == nullptr) return;
  for (int i = 0; i < changes; ++i) deadline_->Charge(StepWork::kActiveSetChange);
}

// ---------------------------------------------------------------------------
// The answer

QpStatus GoldfarbIdnani::Finish(const QpView& qp, QpSolution* out, QpStatus status) {
  const int n = n_, m = m_;
  const auto x = x_.head(n);
  out->z.head(n) = x;
  out->lambda_lower.head(n).setZero();
  out->lambda_upper.head(n).setZero();
  out->lambda_rows.head(m).setZero();
  int count = 0;
  for (int j = 0; j < q_; ++j) {
    const int c = active_[static_cast<size_t>(j)];
    out->lambda_rows[Row(c)] = std::max(u_[j], 0.0);  // rounding can leave a hair below zero
    out->active[static_cast<size_t>(count++)] = c;
  }
  auto hx = out->hz.head(n);
  hx.noalias() = qp.H * x;
  if (status != QpStatus::kNonFinite && status != QpStatus::kNotConvex) {
    // The fixed bounds' multipliers, fresh from stationarity at the answer.
    gradient_.head(n) = hx + qp.g;
    FixedMultipliers(qp);
    for (int b = 0; b < nb_; ++b) {
      const int c = FixedBound(b);
      const double u = std::max(u_fixed_[b], 0.0);
      if (c < n) {
        out->lambda_lower[c] = u;
      } else {
        out->lambda_upper[c - n] = u;
      }
      out->active[static_cast<size_t>(count++)] = c;
    }
  }
  out->objective = 0.5 * x.dot(hx) + qp.g.dot(x);
  out->active_count = count;
  out->status = status;
  resolvable_ = status == QpStatus::kOptimal;
  return status;
}

}  // namespace nmpc
