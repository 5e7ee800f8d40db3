#include "controller/goldfarb_idnani.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>  // the row scan's two-lane pass (x86-64 has SSE2 always)
#endif

#include "controller/all_finite.hpp"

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
      active_rows_(max_variables, max_variables),
      x_(max_variables),
      x_unconstrained_(max_variables),
      d_(max_variables),
      step_(max_variables),
      r_(max_variables),
      u_(max_variables),
      row_norm_(max_rows),
      row_threshold_(max_rows),
      row_limit_(max_rows),
      bound_threshold_(2 * max_variables),
      row_slack_(max_rows),
      pair_opposite_(max_rows),
      pair_equal_(max_rows),
      householder_(max_variables),
      jv_(max_variables),
      tmp_(max_variables),
      u_fixed_(max_variables),
      r_fixed_(max_variables),
      hz_(max_variables),
      x_previous_(max_variables),
      row_copy_(max_variables),
      fixed_rhs_(max_variables),
      cz_opposite_(max_rows),
      cz_equal_(max_rows),
      active_(static_cast<size_t>(max_variables)),
      is_active_(static_cast<size_t>(2 * max_variables + max_rows)),
      free_(static_cast<size_t>(max_variables)),
      position_(static_cast<size_t>(max_variables)),
      fixed_list_(static_cast<size_t>(max_variables)),
      side_(static_cast<size_t>(max_variables)),
      moved_before_(static_cast<size_t>(max_variables)) {
  fixed_rhs_.setZero();  // FixedDualDirection writes all of it only with many fixed
}

double GoldfarbIdnani::Slack(const QpView& qp, int c) const {
  if (c < n_) return x_[c] - qp.lb[c];
  if (c < 2 * n_) return qp.ub[c - n_] - x_[c - n_];
  const int r = c - 2 * n_;
  return qp.d[r] - qp.C.row(r).dot(x_.head(n_));
}

double GoldfarbIdnani::NormalOn(const QpView& qp, int c, int v) const {
  if (c < n_) return c == v ? 1.0 : 0.0;
  if (c < 2 * n_) return c - n_ == v ? -1.0 : 0.0;
  return -qp.C(c - 2 * n_, v);
}

int GoldfarbIdnani::FixedBound(int b) const {
  const int v = fixed_list_[static_cast<size_t>(b)];
  return side_[static_cast<size_t>(v)] < 0 ? v : n_ + v;
}

void GoldfarbIdnani::NormalTimesJ(const QpView& qp, int c) {
  auto d = d_.head(nf_);
  if (c < 2 * n_) {
    const int v = c < n_ ? c : c - n_;
    const int pos = position_[static_cast<size_t>(v)];
    if (pos < 0) {
      d.setZero();  // a bound of a fixed variable: no component on the free ones
    } else if (c < n_) {
      d = J().row(pos).transpose();
    } else {
      d = -J().row(pos).transpose();
    }
  } else {
    const double* coefficients = CopiedRow(qp, c - 2 * n_);
    auto row = tmp_.head(nf_);
    for (int j = 0; j < nf_; ++j) row[j] = coefficients[free_[static_cast<size_t>(j)]];
    d.noalias() = -(J().transpose() * row);
  }
}

void GoldfarbIdnani::AddToFactors() {
  // Map d_2 = (J^T n)[q:] onto beta e_1 by one Householder reflection applied
  // to the columns of J_2, so that d = J^T n keeps holding: an orthogonal
  // update like Powell's rotations, in two vectorised passes over J_2
  // (a product and a rank-one update) instead of n - q rotations.
  const int free = nf_ - q_;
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
      auto jv = jv_.head(nf_);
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
  row_limit_[active_[k] - 2 * n_] = row_threshold_[active_[k] - 2 * n_];
  for (int j = k; j < q_ - 1; ++j) {
    active_[j] = active_[j + 1];
    u_[j] = u_[j + 1];
    active_rows_.col(j).head(n_) = active_rows_.col(j + 1).head(n_);
  }
  --q_;
}

bool GoldfarbIdnani::FreeVariable(const QpView& qp, int b) {
  // Appending variable v to H_FF = L L^T: L' = [L 0; l^T lambda] with
  // l = L^{-1} h, lambda^2 = eta - l^T l. With J = L^{-T} Q, Q^T l = J^T h =: y,
  // so J' = [J, -J y / lambda; 0, 1/lambda] keeps J'^T H' J' = I without L,
  // and the active normals gain the row w^T = (n_v^T - y_1^T R) / lambda
  // below [R; 0]. Rotating that row into rows 0..q-1 (applied to the columns
  // of J' as well) restores the triangle.
  const int v = fixed_list_[static_cast<size_t>(b)];
  const int k = nf_;
  auto h = tmp_.head(k);
  for (int j = 0; j < k; ++j) h[j] = qp.H(free_[static_cast<size_t>(j)], v);
  auto y = jv_.head(k);
  y.noalias() = J().transpose() * h;
  const double eta = qp.H(v, v);
  const double lambda2 = eta - y.squaredNorm();
  if (!(lambda2 > 1e-24 * std::abs(eta)) || !std::isfinite(lambda2)) return false;
  const double lambda = std::sqrt(lambda2);
  auto column = householder_.head(k);
  column.noalias() = J() * y;
  J_.col(k).head(k) = -column / lambda;
  J_.row(k).head(k).setZero();
  J_(k, k) = 1.0 / lambda;
  auto w = r_fixed_.head(q_);  // scratch: the fixed directions are recomputed before use
  for (int j = 0; j < q_; ++j) {
    w[j] = (NormalOn(qp, active_[static_cast<size_t>(j)], v) - y.head(j + 1).dot(R_.col(j).head(j + 1))) / lambda;
  }
  nf_ = k + 1;
  for (int j = 0; j < q_; ++j) {
    const Givens g(R_(j, j), w[j]);
    R_(j, j) = g.h;
    w[j] = 0.0;
    for (int col = j + 1; col < q_; ++col) g.Apply(&R_(j, col), &w[col]);
    RotateColumns(J(), j, k, g);
  }
  free_[static_cast<size_t>(k)] = v;
  position_[static_cast<size_t>(v)] = k;
  is_active_[static_cast<size_t>(FixedBound(b))] = 0;
  side_[static_cast<size_t>(v)] = 0;
  --nb_;
  fixed_list_[static_cast<size_t>(b)] = fixed_list_[static_cast<size_t>(nb_)];
  u_fixed_[b] = u_fixed_[nb_];
  r_fixed_[b] = r_fixed_[nb_];
  ++freed_;
  return true;
}

void GoldfarbIdnani::FixVariable(const QpView& qp, int p, double u_p) {
  // Added the usual way, n_p = +-e_v would be the q-th active normal. Made
  // the first instead (R's new column moved to the front and the triangle
  // restored by rotations of rows (i-1, i), i = q..1), J^T n_p = R e_1 says
  // that row v of J vanishes beyond column 0: deleting that row, column 0 of
  // J and row and column 0 of R leaves the factors of the problem without v.
  const int v = p < n_ ? p : p - n_;
  const int pos = position_[static_cast<size_t>(v)];
  const int q = q_;
  AddToFactors();  // R_.col(q) = d_(0..q)
  for (int col = q; col >= 1; --col) R_.col(col).head(col) = R_.col(col - 1).head(col);
  for (int col = 1; col <= q; ++col) R_(col, col) = 0.0;
  R_.col(0).head(q + 1) = d_.head(q + 1);
  for (int i = q; i >= 1; --i) {
    const Givens g(R_(i - 1, 0), R_(i, 0));
    R_(i - 1, 0) = g.h;
    R_(i, 0) = 0.0;
    // Columns before i are zero in rows i-1 and i (and not stored below
    // their diagonal).
    for (int col = i; col <= q; ++col) g.Apply(&R_(i - 1, col), &R_(i, col));
    RotateColumns(J(), i - 1, i, g);
  }
  // Drop row and column 0 of R (q+1 square, upper triangular).
  for (int col = 0; col < q; ++col) R_.col(col).head(col + 1) = R_.col(col + 1).segment(1, col + 1);
  // Drop column 0 of J: the active columns move down one; the last null
  // column (their order is free) fills the gap.
  const int k = nf_;
  for (int col = 0; col < q; ++col) J_.col(col).head(k) = J_.col(col + 1).head(k);
  if (k - 1 > q) J_.col(q).head(k) = J_.col(k - 1).head(k);
  // Drop row pos: the last row takes its place.
  const int last = k - 1;
  if (pos != last) {
    J_.row(pos).head(last) = J_.row(last).head(last);
    const int moved = free_[static_cast<size_t>(last)];
    free_[static_cast<size_t>(pos)] = moved;
    position_[static_cast<size_t>(moved)] = pos;
  }
  nf_ = last;
  x_[v] = p < n_ ? qp.lb[v] : qp.ub[v];
  position_[static_cast<size_t>(v)] = -1;
  side_[static_cast<size_t>(v)] = p < n_ ? -1 : 1;
  fixed_list_[static_cast<size_t>(nb_)] = v;
  u_fixed_[nb_] = u_p;
  ++nb_;
  is_active_[static_cast<size_t>(p)] = 1;
}

GoldfarbIdnani::Blocking GoldfarbIdnani::FixedDualDirection(const QpView& qp, int p) {
  // From n_p - H z = N r, the row of a fixed bound v (normal s e_v, s = +-1):
  // r_v = s ((n_p)_v - (H z)_v - sum over active rows of r_c (n_c)_v).
  // (H z)_B = H_BF z_F by axpys of H's (contiguous) free columns.
  // With few fixed, gathered dot products (nb n_F) instead.
  auto hz = hz_.head(n_);
  if (2 * nb_ >= n_) {
    // Four columns a pass (hz loaded and stored once for four), each entry
    // summed in the column order of one axpy after another.
    hz.setZero();
    double* h = hz.data();
    const int n = n_;
    int j = 0;
    for (; j + 4 <= nf_; j += 4) {
      const int* f = free_.data() + j;
      const double *c0 = qp.H.col(f[0]).data(), *c1 = qp.H.col(f[1]).data(), *c2 = qp.H.col(f[2]).data(),
                   *c3 = qp.H.col(f[3]).data();
      const double s0 = step_[j], s1 = step_[j + 1], s2 = step_[j + 2], s3 = step_[j + 3];
      for (int i = 0; i < n; ++i) h[i] = (((h[i] + s0 * c0[i]) + s1 * c1[i]) + s2 * c2[i]) + s3 * c3[i];
    }
    for (; j < nf_; ++j) hz += step_[j] * qp.H.col(free_[static_cast<size_t>(j)]);
  } else {
    // Four fixed variables at a time: four independent chains of adds, each
    // summed in the order of one alone (a single chain waits on the adder).
    const int* free = free_.data();
    const double* step = step_.data();
    int b = 0;
    for (; b + 4 <= nb_; b += 4) {
      const int* v = fixed_list_.data() + b;
      const double *h0 = qp.H.col(v[0]).data(), *h1 = qp.H.col(v[1]).data(), *h2 = qp.H.col(v[2]).data(),
                   *h3 = qp.H.col(v[3]).data();
      double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0;
      for (int j = 0; j < nf_; ++j) {
        const int f = free[j];
        const double z = step[j];
        a0 += h0[f] * z;
        a1 += h1[f] * z;
        a2 += h2[f] * z;
        a3 += h3[f] * z;
      }
      hz[v[0]] = a0;
      hz[v[1]] = a1;
      hz[v[2]] = a2;
      hz[v[3]] = a3;
    }
    for (; b < nb_; ++b) {
      const int v = fixed_list_[static_cast<size_t>(b)];
      const double* hv = qp.H.col(v).data();
      double acc = 0.0;
      for (int j = 0; j < nf_; ++j) acc += hv[free[j]] * step[j];
      hz[v] = acc;
    }
  }
  // Every variable's (n_p)_v - (H z)_v - sum r_c (n_c)_v at once, in vector
  // passes over contiguous rows (C's are strided: its copies of the active
  // rows and of p's), each entry summed in the order of the scalar formula;
  // then the fixed ones' entries, signed.
  // (With few fixed, hz holds only their entries: y's others are left
  // stale, never read.)
  auto y = fixed_rhs_.head(n_);
  if (2 * nb_ >= n_) {
    y = -hz;
  } else {
    for (int b = 0; b < nb_; ++b) {
      const int v = fixed_list_[static_cast<size_t>(b)];
      y[v] = -hz[v];
    }
  }
  if (p >= 2 * n_) {
    y -= Eigen::Map<const Eigen::VectorXd>(CopiedRow(qp, p - 2 * n_), n_);
  } else if (p < n_) {
    y[p] += 1.0;
  } else {
    y[p - n_] -= 1.0;
  }
  for (int j = 0; j < q_; ++j) y += r_[j] * active_rows_.col(j).head(n_);
  // The ratio test over the fixed bounds in the same pass.
  const double dep_tol = 1e3 * std::numeric_limits<double>::epsilon();
  double t1 = kInf;
  int kb = -1;
  for (int b = 0; b < nb_; ++b) {
    const int v = fixed_list_[static_cast<size_t>(b)];
    const double r = side_[static_cast<size_t>(v)] < 0 ? y[v] : -y[v];
    r_fixed_[b] = r;
    if (r > dep_tol) {
      const double ratio = std::max(u_fixed_[b], 0.0) / r;
      if (ratio < t1) { t1 = ratio; kb = b; }
    }
  }
  return {t1, kb};
}

const double* GoldfarbIdnani::CopiedRow(const QpView& qp, int r) {
  if (copied_row_ != r) {
    row_copy_.head(n_) = qp.C.row(r).transpose();
    copied_row_ = r;
  }
  return row_copy_.data();
}

void GoldfarbIdnani::AppendActiveRow(const QpView& qp, int c) {
  active_[static_cast<size_t>(q_)] = c;
  is_active_[static_cast<size_t>(c)] = 1;
  row_limit_[c - 2 * n_] = -kInf;
  active_rows_.col(q_).head(n_) = Eigen::Map<const Eigen::VectorXd>(CopiedRow(qp, c - 2 * n_), n_);
  ++q_;
}

void GoldfarbIdnani::FixedMultipliers(const QpView& qp) {
  // Stationarity H x + g = sum u_c n_c, read at a fixed variable; H x is in hz_.
  const double* rows = active_rows_.data();
  const Eigen::Index ld = active_rows_.outerStride();
  for (int b = 0; b < nb_; ++b) {
    const int v = fixed_list_[static_cast<size_t>(b)];
    double acc = hz_[v] + qp.g[v];
    for (int j = 0; j < q_; ++j) acc += u_[j] * rows[j * ld + v];
    u_fixed_[b] = side_[static_cast<size_t>(v)] < 0 ? acc : -acc;
  }
}

void GoldfarbIdnani::ReducedGradient(const QpView& qp, Eigen::Ref<Eigen::VectorXd> out) const {
  // Four free variables at a time (four independent chains of adds, each
  // in the order of one alone), then the rest one by one.
  const int* fixed = fixed_list_.data();
  const double* xu = x_unconstrained_.data();
  int j = 0;
  for (; j + 4 <= nf_; j += 4) {
    const int* v = free_.data() + j;
    double a0 = qp.g[v[0]], a1 = qp.g[v[1]], a2 = qp.g[v[2]], a3 = qp.g[v[3]];
    for (int b = 0; b < nb_; ++b) {
      const int f = fixed[b];
      const double* h = qp.H.col(f).data();
      const double x = xu[f];
      a0 += h[v[0]] * x;
      a1 += h[v[1]] * x;
      a2 += h[v[2]] * x;
      a3 += h[v[3]] * x;
    }
    out[j] = a0;
    out[j + 1] = a1;
    out[j + 2] = a2;
    out[j + 3] = a3;
  }
  for (; j < nf_; ++j) {
    const int v = free_[static_cast<size_t>(j)];
    double acc = qp.g[v];
    for (int b = 0; b < nb_; ++b) {
      const int f = fixed[b];
      acc += qp.H(v, f) * xu[f];
    }
    out[j] = acc;
  }
}

void GoldfarbIdnani::UnconstrainedMinimum(const QpView& qp) {
  // x_F = -H_FF^{-1} (g_F + H_FB x_B), with H_FF^{-1} = J J^T.
  auto rhs = tmp_.head(nf_);
  ReducedGradient(qp, rhs);
  auto y = jv_.head(nf_);
  y.noalias() = J().transpose() * rhs;
  auto xf = householder_.head(nf_);
  xf.noalias() = -(J() * y);
  for (int j = 0; j < nf_; ++j) x_unconstrained_[free_[static_cast<size_t>(j)]] = xf[j];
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
  const int n = nf_;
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

int GoldfarbIdnani::WarmStart(const QpView& qp, const int* guess, int count, bool* not_convex) {
  // J is formed only when a guessed row enters or a variable must be freed:
  // a guess of bounds alone that is right costs one Cholesky factorisation.
  const double dep_tol = 1e3 * std::numeric_limits<double>::epsilon();
  int changes = 0;
  for (int i = 0; i < count && q_ < nf_; ++i) {
    const int c = guess[i];
    if (!Admissible(qp, c) || c < 2 * n_) continue;  // bounds were fixed, not added
    FormJ();
    NormalTimesJ(qp, c);
    const int free = nf_ - q_;
    if (d_.segment(q_, free).squaredNorm() <= dep_tol * d_.head(nf_).squaredNorm()) continue;  // dependent: skip
    AddToFactors();
    AppendActiveRow(qp, c);
    ++changes;
  }
  // The minimum with the fixed variables at their bounds and the guessed rows
  // as equalities, x = x_u + J_1 w with R^T w = b - N^T x_u, its multipliers
  // u = R^{-1} J_1^T (H x + g) and the fixed bounds' from stationarity; act
  // on the negative ones and repeat until none is (a round drops, frees or
  // moves at least one, and each input moves once at most: a bounded loop).
  int round = 0;
  for (;;) {
    x_.head(n_) = x_unconstrained_.head(n_);
    if (q_ > 0) {
      for (int j = 0; j < q_; ++j) r_[j] = -Slack(qp, active_[j]);
      auto w = r_.head(q_);
      R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().transpose().solveInPlace(w);
      auto dx = d_.head(nf_);
      dx.noalias() = J().leftCols(q_) * w;
      for (int j = 0; j < nf_; ++j) x_[free_[static_cast<size_t>(j)]] += dx[j];
      auto gradient = step_.head(nf_);
      for (int j = 0; j < nf_; ++j) {
        const int v = free_[static_cast<size_t>(j)];
        gradient[j] = qp.H.col(v).dot(x_.head(n_)) + qp.g[v];
      }
      auto u = u_.head(q_);
      u.noalias() = J().leftCols(q_).transpose() * gradient;
      R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(u);
    }
    // H x for the fixed multipliers: in full on the first round, then
    // updated by the columns of the variables that moved (the free ones and
    // any input moved to its other bound), which is most of the work saved
    // when most variables stay fixed.
    {
      auto hx = hz_.head(n_);
      int changed = 0;
      if (round > 0)
        for (int v = 0; v < n_; ++v) changed += x_[v] != x_previous_[v];
      if (round == 0 || 2 * changed > n_) {
        hx.noalias() = qp.H * x_.head(n_);
      } else {
        for (int v = 0; v < n_; ++v) {
          const double dv = x_[v] - x_previous_[v];
          if (dv != 0.0) hx += dv * qp.H.col(v);
        }
      }
      x_previous_.head(n_) = x_.head(n_);
      ++round;
    }
    FixedMultipliers(qp);
    double largest = 0.0;
    for (int j = 0; j < q_; ++j) largest = std::max(largest, std::abs(u_[j]));
    for (int b = 0; b < nb_; ++b) largest = std::max(largest, std::abs(u_fixed_[b]));
    const double threshold = -1e-12 * (1.0 + largest);

    // Each round acts on the clearly negative multipliers only, those below
    // half the most negative, and re-solves: dropping every negative one at
    // once also drops constraints that only looked wrong because of the
    // others (a bang-bang plan whose switch moved by a sample makes its
    // neighbours' multipliers negative too), which the dual method then has
    // to add back one by one. A wrongly fixed input is first moved to its
    // other bound (a moved switch puts it there; the factors do not change),
    // and freed only if that is wrong too.
    double worst = threshold;
    for (int j = 0; j < q_; ++j) worst = std::min(worst, u_[j]);
    for (int b = 0; b < nb_; ++b) worst = std::min(worst, u_fixed_[b]);
    if (worst >= threshold) break;
    const double cut = 0.5 * worst;
    int dropped = 0;
    for (int j = q_ - 1; j >= 0; --j) {
      if (u_[j] <= cut) {
        DropFromFactors(j);
        ++dropped;
      }
    }
    bool bounds_changed = false;
    for (int b = nb_ - 1; b >= 0; --b) {
      if (u_fixed_[b] > cut) continue;
      FormJ();
      bounds_changed = true;
      const int v = fixed_list_[static_cast<size_t>(b)];
      if (!moved_before_[static_cast<size_t>(v)] && std::isfinite(qp.lb[v]) && std::isfinite(qp.ub[v])) {
        moved_before_[static_cast<size_t>(v)] = 1;
        is_active_[static_cast<size_t>(FixedBound(b))] = 0;
        side_[static_cast<size_t>(v)] = static_cast<signed char>(-side_[static_cast<size_t>(v)]);
        is_active_[static_cast<size_t>(FixedBound(b))] = 1;
        x_unconstrained_[v] = side_[static_cast<size_t>(v)] < 0 ? qp.lb[v] : qp.ub[v];
        ++moved_;
      } else if (!FreeVariable(qp, b)) {
        *not_convex = true;
        return changes;
      }
      ++dropped;
    }
    if (bounds_changed) UnconstrainedMinimum(qp);
    changes += dropped;
  }
  return changes;
}

void GoldfarbIdnani::ExactRowSlacks(const QpView& qp) {
  // All row slacks in one column-major product: C is stored by columns,
  // so row-by-row dot products would walk it with a stride of m.
  // With mirrored pairs, half the product: the pair's shared parts once.
  const int n = n_, m = m_;
  auto x = x_.head(n);
  auto row_slack = row_slack_.head(m);
  const int pairs = qp.mirrored_pairs;
  if (Mirrored(qp)) {
    const int mc = qp.mirrored_columns;
    auto opposite = pair_opposite_.head(pairs);
    auto equal = pair_equal_.head(pairs);
    if (qp.mirrored_lower_triangular && mc <= pairs) {
      opposite.head(mc).noalias() = qp.C.topLeftCorner(mc, mc).triangularView<Eigen::Lower>() * x.head(mc);
      opposite.tail(pairs - mc).noalias() = qp.C.block(mc, 0, pairs - mc, mc) * x.head(mc);
    } else {
      opposite.noalias() = qp.C.topLeftCorner(pairs, mc) * x.head(mc);
    }
    equal.noalias() = qp.C.topRightCorner(pairs, n - mc) * x.tail(n - mc);
    row_slack.head(pairs) = qp.d.head(pairs) - opposite - equal;
    row_slack.tail(pairs) = qp.d.tail(pairs) + opposite - equal;
  } else if (m > 0) {
    row_slack = qp.d;
    row_slack.noalias() -= qp.C * x;
  }
}

void GoldfarbIdnani::CarryRowSlacks(const QpView& qp, double t) {
  // slack -= t C_F z, by axpys of C's free columns (m n_F, or half that with
  // mirrored pairs) instead of the m n product.
  const int m = m_;
  if (Mirrored(qp)) {
    const int pairs = qp.mirrored_pairs, mc = qp.mirrored_columns;
    // A lower-triangular mirrored block has column v zero above row v.
    const bool lower = qp.mirrored_lower_triangular && mc <= pairs;
    // With no free "equal" column (the NMPC's slack sits on its bound),
    // only the opposite parts move the slacks, and only from the first
    // free column's row on.
    int first = pairs;
    bool equal_free = false;
    for (int j = 0; j < nf_; ++j) {
      const int v = free_[static_cast<size_t>(j)];
      if (v >= mc) equal_free = true;
      else first = std::min(first, lower ? v : 0);
    }
    if (equal_free) {
      first = 0;
      cz_equal_.head(pairs).setZero();
    }
    auto opposite = cz_opposite_.segment(first, pairs - first);
    opposite.setZero();
    for (int j = 0; j < nf_; ++j) {
      const int v = free_[static_cast<size_t>(j)];
      const double a = t * step_[j];
      if (v >= mc) {
        cz_equal_.head(pairs) += a * qp.C.col(v).head(pairs);
      } else {
        const int from = lower ? v : 0;
        cz_opposite_.segment(from, pairs - from) += a * qp.C.col(v).segment(from, pairs - from);
      }
    }
    if (equal_free) {
      const auto equal = cz_equal_.head(pairs);
      row_slack_.head(pairs) -= opposite + equal;
      row_slack_.segment(pairs, pairs) -= equal - opposite;
    } else {
      row_slack_.segment(first, pairs - first) -= opposite;
      row_slack_.segment(pairs + first, pairs - first) += opposite;
    }
  } else {
    auto cz = cz_opposite_.head(m);
    cz.setZero();
    for (int j = 0; j < nf_; ++j) cz += (t * step_[j]) * qp.C.col(free_[static_cast<size_t>(j)]);
    row_slack_.head(m) -= cz;
  }
}

void GoldfarbIdnani::RowThresholds(const QpView& qp) {
  const double tol = options_.feasibility_tol;
  for (int r = 0; r < m_; ++r) {
    row_threshold_[r] = std::isfinite(qp.d[r]) ? -tol * (1.0 + std::abs(qp.d[r]) * row_norm_[r]) : -kInf;
    row_limit_[r] = is_active_[static_cast<size_t>(2 * n_ + r)] ? -kInf : row_threshold_[r];
  }
}

int GoldfarbIdnani::MostViolatedRow(double worst) const {
  // The first row of least normalised slack s_r among those below their
  // limit, if that least is below `worst`: what a scan keeping the first
  // strict improvement picks. First the least, in a branch-free pass (two
  // rows a vector; a row that is no candidate counts as `worst`), then the
  // first row that attains it; s_r is the same product in both passes.
  const int m = m_;
  const double* slack = row_slack_.data();
  const double* norm = row_norm_.data();
  const double* limit = row_limit_.data();
  double least = worst;
  int r = 0;
#if defined(__SSE2__)
  const __m128d fallback = _mm_set1_pd(worst);
  __m128d best = fallback;
  for (; r + 2 <= m; r += 2) {
    const __m128d s = _mm_mul_pd(_mm_loadu_pd(slack + r), _mm_loadu_pd(norm + r));
    const __m128d candidate = _mm_cmplt_pd(s, _mm_loadu_pd(limit + r));
    best = _mm_min_pd(best, _mm_or_pd(_mm_and_pd(candidate, s), _mm_andnot_pd(candidate, fallback)));
  }
  least = std::min(_mm_cvtsd_f64(best), _mm_cvtsd_f64(_mm_unpackhi_pd(best, best)));
#endif
  for (; r < m; ++r) {
    const double s = slack[r] * norm[r];
    if (s < limit[r] && s < least) least = s;
  }
  if (!(least < worst)) return -1;
  r = 0;
#if defined(__SSE2__)
  const __m128d target = _mm_set1_pd(least);
  for (; r + 2 <= m; r += 2) {
    const __m128d s = _mm_mul_pd(_mm_loadu_pd(slack + r), _mm_loadu_pd(norm + r));
    const int hit = _mm_movemask_pd(_mm_and_pd(_mm_cmplt_pd(s, _mm_loadu_pd(limit + r)), _mm_cmpeq_pd(s, target)));
    if (hit) return r + ((hit & 1) ? 0 : 1);
  }
#endif
  for (; r < m; ++r) {
    const double s = slack[r] * norm[r];
    if (s < limit[r] && s == least) return r;
  }
  return -1;  // not reached: the least was attained
}

bool GoldfarbIdnani::Mirrored(const QpView& qp) const {
  const int pairs = qp.mirrored_pairs;
  return pairs > 0 && 2 * pairs == m_ && qp.mirrored_columns >= 0 && qp.mirrored_columns <= n_;
}

QpStatus GoldfarbIdnani::Finish(const QpView& qp, QpSolution* out, QpStatus status) {
  const int n = n_, m = m_;
  auto x = x_.head(n);
  out->z.head(n) = x;
  out->lambda_lower.head(n).setZero();
  out->lambda_upper.head(n).setZero();
  out->lambda_rows.head(m).setZero();
  int count = 0;
  for (int j = 0; j < q_; ++j) {  // rows only: bounds are fixed, not factored
    const int c = active_[j];
    out->lambda_rows[c - 2 * n] = u_[j];
    out->active[static_cast<size_t>(count++)] = c;
  }
  auto hx = out->hz.head(n);
  hx.noalias() = qp.H * x;
  hz_.head(n) = hx;
  if (status != QpStatus::kNonFinite && status != QpStatus::kNotConvex) {
    // The fixed bounds' multipliers, fresh from stationarity at the answer
    // (rounding can leave them a hair below zero).
    FixedMultipliers(qp);
    for (int b = 0; b < nb_; ++b) {
      const int c = FixedBound(b);
      const double u = std::max(u_fixed_[b], 0.0);
      if (c < n) out->lambda_lower[c] = u;
      else out->lambda_upper[c - n] = u;
      out->active[static_cast<size_t>(count++)] = c;
    }
  }
  out->objective = 0.5 * x.dot(hx) + qp.g.dot(x);
  out->active_count = count;
  out->status = status;
  resolvable_ = status == QpStatus::kOptimal;
  return status;
}

QpStatus GoldfarbIdnani::Solve(const QpView& qp, QpSolution* out, const int* guess, int guess_count) {
  resolvable_ = false;
  n_ = qp.num_variables();
  m_ = qp.num_rows();
  const int n = n_, m = m_;
  q_ = 0;
  nb_ = 0;
  nf_ = 0;
  fixed_by_guess_ = 0;
  freed_ = 0;
  moved_ = 0;
  copied_row_ = -1;
  out->iterations = 0;
  out->active_count = 0;
  if (n < 1 || n > max_n_ || m > max_m_) {  // a caller's sizing error: report, never write out of range
    out->status = QpStatus::kNonFinite;
    return out->status;
  }
  auto x = x_.head(n);
  auto finish = [&](QpStatus status) { return Finish(qp, out, status); };
  std::fill(is_active_.begin(), is_active_.begin() + 2 * n + m, 0);
  const bool matrices_finite = qp.finite_matrices || (AllFinite(qp.H) && AllFinite(qp.g) && AllFinite(qp.C));
  if (!matrices_finite || qp.d.hasNaN() || qp.lb.hasNaN() || qp.ub.hasNaN()) {
    x.setZero();
    return finish(QpStatus::kNonFinite);
  }

  // The guess's finite bounds fix their variables.
  std::fill(side_.begin(), side_.begin() + n, 0);
  for (int i = 0; i < guess_count && guess; ++i) {
    const int c = guess[i];
    if (c < 0 || c >= 2 * n) continue;
    const bool upper = c >= n;
    const int v = upper ? c - n : c;
    const double bound = upper ? qp.ub[v] : qp.lb[v];
    if (!std::isfinite(bound) || side_[static_cast<size_t>(v)] != 0) continue;
    side_[static_cast<size_t>(v)] = upper ? 1 : -1;
    is_active_[static_cast<size_t>(c)] = 1;
    fixed_list_[static_cast<size_t>(nb_++)] = v;
    x_unconstrained_[v] = bound;
  }
  fixed_by_guess_ = nb_;
  out->iterations = nb_;
  for (int v = 0; v < n; ++v) {
    if (side_[static_cast<size_t>(v)] != 0) {
      position_[static_cast<size_t>(v)] = -1;
    } else {
      position_[static_cast<size_t>(v)] = nf_;
      free_[static_cast<size_t>(nf_++)] = v;
    }
  }

  // H_FF = L L^T, in place (no allocation).
  const double diag_max = qp.H.diagonal().cwiseAbs().maxCoeff();
  auto L = L_.topLeftCorner(nf_, nf_);
  if (nf_ > 0) {
    if (nf_ == n) {
      L = qp.H;
    } else {
      for (int j = 0; j < nf_; ++j)
        for (int i = 0; i < nf_; ++i) L(i, j) = qp.H(free_[static_cast<size_t>(i)], free_[static_cast<size_t>(j)]);
    }
    const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(L);
    if (llt.info() != Eigen::Success ||
        L.diagonal().minCoeff() <= 1e-12 * std::sqrt(std::max(diag_max, 1e-300))) {
      x.setZero();
      return finish(QpStatus::kNotConvex);
    }
  }
  // x_u = -H_FF^{-1} (g_F + H_FB x_B) by two triangular solves; J = L^{-T} is
  // formed only when a constraint first enters (an unconstrained answer
  // never needs it).
  {
    auto xf = householder_.head(nf_);
    ReducedGradient(qp, xf);
    xf = -xf;
    L.triangularView<Eigen::Lower>().solveInPlace(xf);
    L.triangularView<Eigen::Lower>().transpose().solveInPlace(xf);
    for (int j = 0; j < nf_; ++j) x_unconstrained_[free_[static_cast<size_t>(j)]] = xf[j];
  }
  j_formed_ = false;
  x = x_unconstrained_.head(n);

  // Row norms by columns: C is stored by columns.
  // Mirrored pairs have equal norms: half the rows, and of a lower-
  // triangular block only the lower part.
  auto row_norm = row_norm_.head(m);
  row_norm.setZero();
  if (Mirrored(qp)) {
    const int pairs = qp.mirrored_pairs, mc = qp.mirrored_columns;
    const bool lower = qp.mirrored_lower_triangular && mc <= pairs;
    for (int j = 0; j < n; ++j) {
      const int first = lower && j < mc ? j : 0;
      row_norm.segment(first, pairs - first) += qp.C.col(j).segment(first, pairs - first).cwiseAbs2();
    }
    row_norm.segment(pairs, pairs) = row_norm.head(pairs);
  } else {
    for (int j = 0; j < n; ++j) row_norm += qp.C.col(j).cwiseAbs2();
  }
  // Per bound and row, once: the (normalised) violation that counts,
  // -tol (1 + |b|) or -inf when absent, and the rows' 1 / norm, so that the
  // scan of every iteration multiplies and compares only.
  const double tol = options_.feasibility_tol;
  for (int c = 0; c < n; ++c) {
    bound_threshold_[c] = std::isfinite(qp.lb[c]) ? -tol * (1.0 + std::abs(qp.lb[c])) : -kInf;
    bound_threshold_[n + c] = std::isfinite(qp.ub[c]) ? -tol * (1.0 + std::abs(qp.ub[c])) : -kInf;
  }
  // (A mirrored pair shares its norm: one square root and division for both.)
  const int distinct_norms = Mirrored(qp) ? qp.mirrored_pairs : m;
  for (int r = 0; r < distinct_norms; ++r) {
    const double norm = row_norm_[r] > 0.0 ? std::sqrt(row_norm_[r]) : 1.0;
    row_norm_[r] = 1.0 / norm;
  }
  if (distinct_norms < m) row_norm.tail(m - distinct_norms) = row_norm.head(distinct_norms);
  RowThresholds(qp);
  if (nb_ > 0 || (guess && guess_count > 0)) {
    std::fill(moved_before_.begin(), moved_before_.begin() + n, 0);
    bool not_convex = false;
    out->iterations += WarmStart(qp, guess, guess && guess_count > 0 ? guess_count : 0, &not_convex);
    if (not_convex) return finish(QpStatus::kNotConvex);
  }
  return DualLoop(qp, out);
}

QpStatus GoldfarbIdnani::Resolve(const QpView& qp, QpSolution* out, const int* guess, int guess_count) {
  // The last solve's end is a dual-feasible start for the new right-hand
  // sides once its active rows are re-solved as equalities: H, g, C and the
  // bounds are the same, so its fixed variables, factors and row norms stay
  // valid; the unconstrained minimum is formed again for the free set the
  // dual loop left.
  if (!resolvable_ || qp.num_variables() != n_ || qp.num_rows() != m_) return Solve(qp, out, guess, guess_count);
  resolvable_ = false;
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
  RowThresholds(qp);
  // The dual loop moved x, not x_unconstrained_: the fixed values anew, then
  // the free variables' minimum given them.
  for (int b = 0; b < nb_; ++b) {
    const int v = fixed_list_[static_cast<size_t>(b)];
    x_unconstrained_[v] = side_[static_cast<size_t>(v)] < 0 ? qp.lb[v] : qp.ub[v];
  }
  FormJ();
  UnconstrainedMinimum(qp);
  std::fill(moved_before_.begin(), moved_before_.begin() + n_, 0);
  bool not_convex = false;
  out->iterations += WarmStart(qp, nullptr, 0, &not_convex);
  if (not_convex) return Finish(qp, out, QpStatus::kNotConvex);
  return DualLoop(qp, out);
}

QpStatus GoldfarbIdnani::DualLoop(const QpView& qp, QpSolution* out) {
  const int n = n_;
  auto x = x_.head(n);
  auto finish = [&](QpStatus status) { return Finish(qp, out, status); };
  const double dep_tol = 1e3 * std::numeric_limits<double>::epsilon();
  bool ordered_bounds = true;  // lb <= ub everywhere (NaN was excluded above)
  for (int v = 0; v < n; ++v) ordered_bounds = ordered_bounds && qp.lb[v] <= qp.ub[v];
  bool slack_fresh = false;  // row_slack_ valid for the current x
  bool slack_exact = false;  // ... and computed, not carried

  for (;;) {
    // Step 1: the most violated constraint, by normalised violation.
    int p = -1;
    double worst = 0.0;
    if (ordered_bounds) {
      // A fixed variable sits exactly on one bound and, with lb <= ub, within
      // the other: only the free variables' bounds can be violated. Ties go
      // to the lower index, as in the scan of all bounds below.
      auto consider = [&](double s, int c) {
        if (s < bound_threshold_[c] && (s < worst || (s == worst && p >= 0 && c < p))) {
          worst = s;
          p = c;
        }
      };
      for (int j = 0; j < nf_; ++j) {
        const int v = free_[static_cast<size_t>(j)];
        consider(x[v] - qp.lb[v], v);  // +inf for an absent bound
        consider(qp.ub[v] - x[v], n + v);
      }
    } else {
      for (int c = 0; c < n; ++c) {
        const double s = x[c] - qp.lb[c];
        if (s < bound_threshold_[c] && s < worst && !is_active_[c]) { worst = s; p = c; }
      }
      for (int c = 0; c < n; ++c) {
        const double s = qp.ub[c] - x[c];
        if (s < bound_threshold_[n + c] && s < worst && !is_active_[n + c]) { worst = s; p = n + c; }
      }
    }
    // The row slacks are carried along the steps (below) and recomputed in
    // full only to confirm an apparent optimum, so rounding cannot end the
    // solve early.
    if (!slack_fresh) {
      ExactRowSlacks(qp);
      slack_fresh = slack_exact = true;
    }
    if (const int r = MostViolatedRow(worst); r >= 0) p = 2 * n + r;
    if (p < 0 && !slack_exact) {
      slack_fresh = false;
      continue;
    }
    if (p < 0) return finish(QpStatus::kOptimal);

    // Step 2: move towards satisfying constraint p, dropping (or freeing) blockers.
    FormJ();
    double u_p = 0.0;
    for (;;) {
      if (out->iterations >= options_.max_iterations) return finish(QpStatus::kIterationLimit);
      NormalTimesJ(qp, p);
      const int free = nf_ - q_;
      auto step = step_.head(nf_);
      step.noalias() = J().rightCols(free) * d_.segment(q_, free);  // primal direction z on the free variables
      if (q_ > 0) {
        auto r = r_.head(q_);
        r = d_.head(q_);
        R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(r);
      }
      const Blocking fixed = nb_ > 0 ? FixedDualDirection(qp, p) : Blocking{};
      double t1 = kInf;
      int k = -1;     // blocking active position, or
      int kb = -1;    // blocking fixed bound
      for (int j = 0; j < q_; ++j) {
        if (r_[j] > dep_tol) {
          const double ratio = u_[j] / r_[j];
          if (ratio < t1) { t1 = ratio; k = j; }
        }
      }
      if (fixed.ratio < t1) {  // a row's ratio wins ties, as when the rows are scanned first
        t1 = fixed.ratio;
        k = -1;
        kb = fixed.bound;
      }
      // z^T n_p = |d_2|^2 exactly; computing it so avoids a cancellation.
      const double zn = d_.segment(q_, free).squaredNorm();
      double t2 = kInf;
      if (free > 0 && zn > dep_tol * d_.head(nf_).squaredNorm()) t2 = -Slack(qp, p) / zn;

      if (t1 == kInf && t2 == kInf) return finish(QpStatus::kInfeasible);
      ++out->iterations;
      const double t = std::min(t1, t2);
      if (t2 != kInf) {
        // Only the free variables move: their sum of x * 0 is NaN exactly
        // when one of them is not finite.
        double moved_zero = 0.0;
        for (int j = 0; j < nf_; ++j) {
          double& xv = x_[free_[static_cast<size_t>(j)]];
          xv += t * step[j];
          moved_zero += xv * 0.0;
        }
        if (moved_zero != 0.0) return finish(QpStatus::kNonFinite);
        CarryRowSlacks(qp, t);
        slack_exact = false;
      }
      // (t2 == inf: n_p depends on the active normals, a pure dual step.)
      u_.head(q_) -= t * r_.head(q_);
      u_fixed_.head(nb_) -= t * r_fixed_.head(nb_);
      u_p += t;
      if (t2 != kInf && t2 <= t1) {
        if (p < 2 * n) {
          FixVariable(qp, p, u_p);
          break;
        }
        AddToFactors();
        u_[q_] = u_p;
        AppendActiveRow(qp, p);
        break;
      }
      if (kb >= 0) {
        if (!FreeVariable(qp, kb)) return finish(QpStatus::kNotConvex);
      } else {
        DropFromFactors(k);
      }
    }
  }
}

}  // namespace nmpc
