#include "controller/goldfarb_idnani.hpp"

#include <cmath>
#include <limits>

namespace nmpc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Givens rotation that maps (a, b) to (h, 0).
struct Givens {
  double c = 1.0, s = 0.0, h = 0.0;
  Givens(double a, double b) {
    // sqrt rather than hypot: the factors are O(1)-scaled, and hypot's
    // overflow guard costs more than the rest of the rotation.
    h = std::sqrt(a * a + b * b);
    if (h > 0.0) {
      c = a / h;
      s = b / h;
    }
  }
  void Apply(double* a, double* b) const {
    const double ta = *a, tb = *b;
    *a = c * ta + s * tb;
    *b = -s * ta + c * tb;
  }
};

// Columns are contiguous in Eigen's default storage: a vectorisable loop.
void RotateColumns(Eigen::Block<Eigen::MatrixXd> M, int i, int j, const Givens& g) {
  double* __restrict a = M.col(i).data();
  double* __restrict b = M.col(j).data();
  const double c = g.c, s = g.s;
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    const double ta = a[r], tb = b[r];
    a[r] = c * ta + s * tb;
    b[r] = -s * ta + c * tb;
  }
}

}  // namespace

const char* ToString(QpStatus s) {
  switch (s) {
    case QpStatus::kOptimal: return "optimal";
    case QpStatus::kInfeasible: return "infeasible";
    case QpStatus::kIterationLimit: return "iteration_limit";
    case QpStatus::kNotConvex: return "not_convex";
    case QpStatus::kNonFinite: return "non_finite";
  }
  return "unknown";
}

GoldfarbIdnani::GoldfarbIdnani(int max_variables, int max_rows, GoldfarbIdnaniOptions options)
    : max_n_(max_variables),
      max_m_(max_rows),
      options_(options),
      L_(max_variables, max_variables),
      M_(max_variables, max_variables),
      J_(max_variables, max_variables),
      R_(max_variables, max_variables),
      x_(max_variables),
      x_unconstrained_(max_variables),
      d_(max_variables),
      step_(max_variables),
      r_(max_variables),
      u_(max_variables),
      row_norm_(max_rows),
      row_slack_(max_rows),
      pair_opposite_(max_rows),
      pair_equal_(max_rows),
      householder_(max_variables),
      jv_(max_variables),
      tmp_(max_variables),
      active_(static_cast<size_t>(max_variables)),
      is_active_(static_cast<size_t>(2 * max_variables + max_rows)) {}

double GoldfarbIdnani::Slack(const QpView& qp, int c) const {
  if (c < n_) return x_[c] - qp.lb[c];
  if (c < 2 * n_) return qp.ub[c - n_] - x_[c - n_];
  const int r = c - 2 * n_;
  return qp.d[r] - qp.C.row(r).dot(x_.head(n_));
}

void GoldfarbIdnani::NormalTimesJ(const QpView& qp, int c) {
  auto d = d_.head(n_);
  if (c < n_) {
    d = J().row(c).transpose();
  } else if (c < 2 * n_) {
    d = -J().row(c - n_).transpose();
  } else {
    d.noalias() = -(J().transpose() * qp.C.row(c - 2 * n_).transpose());
  }
}

void GoldfarbIdnani::AddToFactors() {
  // Map d_2 = (J^T n)[q:] onto beta e_1 by one Householder reflection applied
  // to the columns of J_2, so that d = J^T n keeps holding: an orthogonal
  // update like Powell's rotations, in two vectorised passes over J_2
  // (a product and a rank-one update) instead of n - q rotations.
  const int free = n_ - q_;
  if (free > 1) {
    auto d2 = d_.segment(q_, free);
    const double norm = d2.norm();
    const double beta = d2[0] >= 0.0 ? -norm : norm;  // the sign that avoids cancellation in v
    auto v = householder_.head(free);
    v = d2;
    v[0] -= beta;
    const double vtv = v.squaredNorm();
    if (vtv > 0.0) {
      auto J2 = J().rightCols(free);
      auto jv = jv_.head(n_);
      jv.noalias() = J2 * v;
      J2.noalias() -= (2.0 / vtv) * jv * v.transpose();
    }
    d2.setZero();
    d2[0] = beta;
  }
  R_.col(q_).head(q_ + 1) = d_.head(q_ + 1);
}

void GoldfarbIdnani::DropFromFactors(int k) {
  // Delete column k of R, then restore triangularity with rotations of rows
  // (j, j+1), applied to columns (j, j+1) of J as well.
  for (int col = k; col < q_ - 1; ++col) R_.col(col).head(q_) = R_.col(col + 1).head(q_);
  for (int j = k; j < q_ - 1; ++j) {
    const Givens g(R_(j, j), R_(j + 1, j));
    R_(j, j) = g.h;
    R_(j + 1, j) = 0.0;
    for (int col = j + 1; col < q_ - 1; ++col) g.Apply(&R_(j, col), &R_(j + 1, col));
    RotateColumns(J(), j, j + 1, g);
  }
  is_active_[static_cast<size_t>(active_[k])] = 0;
  for (int j = k; j < q_ - 1; ++j) {
    active_[j] = active_[j + 1];
    u_[j] = u_[j + 1];
  }
  --q_;
}

bool GoldfarbIdnani::Admissible(const QpView& qp, int c) const {
  if (c < 0 || c >= 2 * n_ + m_ || is_active_[static_cast<size_t>(c)]) return false;
  if (c < n_) return std::isfinite(qp.lb[c]);
  if (c < 2 * n_) return std::isfinite(qp.ub[c - n_]);
  return std::isfinite(qp.d[c - 2 * n_]);
}

void GoldfarbIdnani::FormJ() {
  if (j_formed_) return;
  // M = L^{-1} column by column (forward substitution as column updates,
  // contiguous in column-major storage; n^3/6 multiply-adds), then J = M^T.
  const int n = n_;
  auto L = L_.topLeftCorner(n, n);
  auto M = M_.topLeftCorner(n, n);
  for (int j = 0; j < n; ++j) {
    auto y = M.col(j);
    y.head(j).setZero();
    y.tail(n - j).setZero();
    y[j] = 1.0;
    for (int k = j; k < n; ++k) {
      y[k] /= L(k, k);
      const int below = n - k - 1;
      if (below > 0) y.tail(below) -= y[k] * L.col(k).tail(below);
    }
  }
  J() = M.transpose();
  j_formed_ = true;
}

int GoldfarbIdnani::WarmStart(const QpView& qp, const int* guess, int count) {
  FormJ();
  const double dep_tol = 1e3 * std::numeric_limits<double>::epsilon();
  const int n = n_;
  int changes = 0;
  for (int i = 0; i < count && q_ < n; ++i) {
    const int c = guess[i];
    if (!Admissible(qp, c)) continue;
    NormalTimesJ(qp, c);
    const int free = n - q_;
    if (d_.segment(q_, free).squaredNorm() <= dep_tol * d_.head(n).squaredNorm()) continue;  // dependent: skip
    AddToFactors();
    active_[q_] = c;
    is_active_[static_cast<size_t>(c)] = 1;
    ++q_;
    ++changes;
  }
  // The minimum on the guessed set as equalities, x = x_u + J_1 w with
  // R^T w = b - N^T x_u, and its multipliers u = R^{-1} J_1^T (H x + g);
  // drop the most negative multiplier until none is.
  auto x = x_.head(n);
  while (q_ > 0) {
    x = x_unconstrained_.head(n);
    for (int j = 0; j < q_; ++j) r_[j] = -Slack(qp, active_[j]);
    auto w = r_.head(q_);
    R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().transpose().solveInPlace(w);
    x.noalias() += J().leftCols(q_) * w;
    auto gradient = step_.head(n);
    gradient = qp.g;
    gradient.noalias() += qp.H * x;
    auto u = u_.head(q_);
    u.noalias() = J().leftCols(q_).transpose() * gradient;
    R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(u);
    // Drop every negative multiplier of this round at once (from the back,
    // so that positions stay valid), then re-solve; usually one round.
    const double threshold = -1e-12 * (1.0 + u.cwiseAbs().maxCoeff());
    int dropped = 0;
    for (int j = q_ - 1; j >= 0; --j) {
      if (u_[j] < threshold) {
        DropFromFactors(j);
        ++dropped;
      }
    }
    if (dropped == 0) break;
    changes += dropped;
  }
  if (q_ == 0) x = x_unconstrained_.head(n);
  return changes;
}

QpStatus GoldfarbIdnani::Solve(const QpView& qp, QpSolution* out, const int* guess, int guess_count) {
  n_ = qp.num_variables();
  m_ = qp.num_rows();
  const int n = n_, m = m_;
  q_ = 0;
  out->iterations = 0;
  out->active_count = 0;
  auto x = x_.head(n);
  auto finish = [&](QpStatus status) {
    out->z.head(n) = x;
    out->lambda_lower.head(n).setZero();
    out->lambda_upper.head(n).setZero();
    out->lambda_rows.head(m).setZero();
    for (int j = 0; j < q_; ++j) {
      const int c = active_[j];
      if (c < n) out->lambda_lower[c] = u_[j];
      else if (c < 2 * n) out->lambda_upper[c - n] = u_[j];
      else out->lambda_rows[c - 2 * n] = u_[j];
    }
    auto hx = tmp_.head(n);
    hx.noalias() = qp.H * x;
    out->objective = 0.5 * x.dot(hx) + qp.g.dot(x);
    out->active_count = q_;
    for (int j = 0; j < q_; ++j) out->active[static_cast<size_t>(j)] = active_[j];
    out->status = status;
    return status;
  };
  if (n < 1 || n > max_n_ || m > max_m_) {  // a caller's sizing error: report, never write out of range
    out->status = QpStatus::kNonFinite;
    return out->status;
  }

  std::fill(is_active_.begin(), is_active_.begin() + 2 * n + m, 0);
  if (!qp.H.allFinite() || !qp.g.allFinite() || !qp.C.allFinite() || qp.d.hasNaN() ||
      qp.lb.hasNaN() || qp.ub.hasNaN()) {
    x.setZero();
    return finish(QpStatus::kNonFinite);
  }

  // H = L L^T, in place (no allocation).
  auto L = L_.topLeftCorner(n, n);
  L = qp.H;
  const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(L);
  const double diag_max = qp.H.diagonal().cwiseAbs().maxCoeff();
  if (llt.info() != Eigen::Success ||
      L.diagonal().minCoeff() <= 1e-12 * std::sqrt(std::max(diag_max, 1e-300))) {
    x.setZero();
    return finish(QpStatus::kNotConvex);
  }
  // x_u = -H^{-1} g by two triangular solves; J = L^{-T} is formed only when a
  // constraint first enters (an unconstrained answer never needs it).
  x = -qp.g;
  L.triangularView<Eigen::Lower>().solveInPlace(x);
  L.triangularView<Eigen::Lower>().transpose().solveInPlace(x);
  j_formed_ = false;

  // Row norms by columns: C is stored by columns.
  auto row_norm = row_norm_.head(m);
  row_norm.setZero();
  for (int j = 0; j < n; ++j) row_norm += qp.C.col(j).cwiseAbs2();
  for (int r = 0; r < m; ++r) row_norm_[r] = row_norm_[r] > 0.0 ? std::sqrt(row_norm_[r]) : 1.0;
  x_unconstrained_.head(n) = x;
  if (guess && guess_count > 0) out->iterations += WarmStart(qp, guess, guess_count);
  const double tol = options_.feasibility_tol;
  const double dep_tol = 1e3 * std::numeric_limits<double>::epsilon();
  auto row_slack = row_slack_.head(m);

  for (;;) {
    // Step 1: the most violated constraint, by normalised violation.
    int p = -1;
    double worst = 0.0;
    for (int c = 0; c < n; ++c) {
      if (is_active_[c]) continue;
      if (std::isfinite(qp.lb[c])) {
        const double s = x[c] - qp.lb[c];
        if (s < -tol * (1.0 + std::abs(qp.lb[c])) && s < worst) { worst = s; p = c; }
      }
    }
    for (int c = 0; c < n; ++c) {
      if (is_active_[n + c]) continue;
      if (std::isfinite(qp.ub[c])) {
        const double s = qp.ub[c] - x[c];
        if (s < -tol * (1.0 + std::abs(qp.ub[c])) && s < worst) { worst = s; p = n + c; }
      }
    }
    // All row slacks in one column-major product: C is stored by columns,
    // so row-by-row dot products would walk it with a stride of m.
    // With mirrored pairs, half the product: the pair's shared parts once.
    const int pairs = qp.mirrored_pairs;
    if (pairs > 0 && 2 * pairs == m && qp.mirrored_columns >= 0 && qp.mirrored_columns <= n) {
      const int mc = qp.mirrored_columns;
      auto opposite = pair_opposite_.head(pairs);
      auto equal = pair_equal_.head(pairs);
      opposite.noalias() = qp.C.topLeftCorner(pairs, mc) * x.head(mc);
      equal.noalias() = qp.C.topRightCorner(pairs, n - mc) * x.tail(n - mc);
      row_slack.head(pairs) = qp.d.head(pairs) - opposite - equal;
      row_slack.tail(pairs) = qp.d.tail(pairs) + opposite - equal;
    } else if (m > 0) {
      row_slack = qp.d;
      row_slack.noalias() -= qp.C * x;
    }
    for (int r = 0; r < m; ++r) {
      if (is_active_[2 * n + r] || !std::isfinite(qp.d[r])) continue;
      const double s = row_slack[r] / row_norm_[r];
      if (s < -tol * (1.0 + std::abs(qp.d[r]) / row_norm_[r]) && s < worst) { worst = s; p = 2 * n + r; }
    }
    if (p < 0) return finish(QpStatus::kOptimal);

    // Step 2: move towards satisfying constraint p, dropping blockers.
    FormJ();
    auto J = this->J();
    double u_p = 0.0;
    for (;;) {
      if (out->iterations >= options_.max_iterations) return finish(QpStatus::kIterationLimit);
      NormalTimesJ(qp, p);
      const int free = n - q_;
      auto step = step_.head(n);
      step.noalias() = J.rightCols(free) * d_.segment(q_, free);  // primal direction z
      if (q_ > 0) {
        auto r = r_.head(q_);
        r = d_.head(q_);
        R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(r);
      }
      double t1 = kInf;
      int k = -1;
      for (int j = 0; j < q_; ++j) {
        if (r_[j] > dep_tol) {
          const double ratio = u_[j] / r_[j];
          if (ratio < t1) { t1 = ratio; k = j; }
        }
      }
      // z^T n_p = |d_2|^2 exactly; computing it so avoids a cancellation.
      const double zn = d_.segment(q_, free).squaredNorm();
      double t2 = kInf;
      if (zn > dep_tol * d_.head(n).squaredNorm()) t2 = -Slack(qp, p) / zn;

      if (t1 == kInf && t2 == kInf) return finish(QpStatus::kInfeasible);
      ++out->iterations;
      if (t2 == kInf) {
        // n_p depends on the active normals: a pure dual step, then drop.
        u_.head(q_) -= t1 * r_.head(q_);
        u_p += t1;
        DropFromFactors(k);
        continue;
      }
      const double t = std::min(t1, t2);
      x.noalias() += t * step;
      u_.head(q_) -= t * r_.head(q_);
      u_p += t;
      if (!x.allFinite()) return finish(QpStatus::kNonFinite);
      if (t2 <= t1) {
        AddToFactors();
        active_[q_] = p;
        u_[q_] = u_p;
        is_active_[p] = 1;
        ++q_;
        break;
      }
      DropFromFactors(k);
    }
  }
}

}  // namespace nmpc
