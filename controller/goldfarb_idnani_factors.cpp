// The factors of Goldfarb-Idnani over the free variables, J = L^{-T} Q and
// R with L^{-1} N_F = Q [R; 0], and their updates when the active set
// changes: a row added (one Householder reflection) or dropped (Givens
// rotations), a bound added by fixing its variable, a fixed variable freed.
// Every update is orthogonal (Powell 1985), so J^T G_FF J = I holds to
// rounding however many updates pile up.

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "controller/goldfarb_idnani.hpp"
#include "controller/tolerances.hpp"

namespace nmpc {
namespace {

// The Givens rotation that maps (a, b) to (h, 0).
struct Givens {
  Givens(double a, double b) : h(std::hypot(a, b)) {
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
  double h;
  double c = 1.0;
  double s = 0.0;
};

// Columns i and j of M rotated by g.
void RotateColumns(Eigen::Block<Eigen::MatrixXd> M, int i, int j, const Givens& g) {
  for (Eigen::Index r = 0; r < M.rows(); ++r) g.Apply(&M(r, i), &M(r, j));
}

}  // namespace

bool GoldfarbIdnani::FactorFreeHessian(const QpView& qp) {
  if (nf_ == 0) return true;
  auto L = L_.topLeftCorner(nf_, nf_);
  for (int j = 0; j < nf_; ++j)
    for (int i = 0; i < nf_; ++i) L(i, j) = qp.H(free_[static_cast<size_t>(i)], free_[static_cast<size_t>(j)]);
  const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(L);  // in place
  const double diagonal_max = qp.H.diagonal().cwiseAbs().maxCoeff();
  return llt.info() == Eigen::Success &&
         L.diagonal().minCoeff() > tolerance::kCholeskyPivot * std::sqrt(diagonal_max);
}

void GoldfarbIdnani::FormJ() {
  // J = L^{-T}, with Q = I while no constraint is in the factors. L^{-1} is
  // lower triangular: its column j solves L y = e_j from row j down, a
  // triangle of n - j rows (n^3/6 multiply-adds in all, not the n^3/2 of a
  // solve against the identity's every column).
  if (j_formed_) return;
  const int n = nf_;
  auto L = L_.topLeftCorner(n, n);
  auto inverse = L_inverse_.topLeftCorner(n, n);
  for (int j = 0; j < n; ++j) {
    auto y = inverse.col(j);
    y.head(j).setZero();
    y.tail(n - j).setZero();
    y[j] = 1.0;
    L.bottomRightCorner(n - j, n - j).triangularView<Eigen::Lower>().solveInPlace(y.tail(n - j));
  }
  J_.topLeftCorner(n, n) = inverse.transpose();
  j_formed_ = true;
}

void GoldfarbIdnani::MultiplyNormalByJ(const QpView& qp, int c) {
  auto d = jt_n_.head(nf_);
  const auto J = J_.topLeftCorner(nf_, nf_);
  if (IsBound(c)) {
    const int pos = position_[static_cast<size_t>(BoundVariable(c))];
    if (pos < 0) {
      d.setZero();  // a bound of a fixed variable: no component on the free ones
    } else if (c < n_) {
      d = J.row(pos).transpose();
    } else {
      d = -J.row(pos).transpose();
    }
    return;
  }
  auto normal = normal_free_.head(nf_);
  for (int i = 0; i < nf_; ++i) normal[i] = NormalOn(qp, c, free_[static_cast<size_t>(i)]);
  d.noalias() = J.transpose() * normal;
}

void GoldfarbIdnani::AddNormal() {
  // A Householder reflection of J_2's columns maps d_2 onto beta e_1, so
  // that d = J^T n+ keeps holding and d becomes R's new column q.
  const int free = nf_ - q_;
  if (free > 1) {
    auto d2 = jt_n_.segment(q_, free);
    const double norm = d2.norm();
    const double beta = d2[0] >= 0.0 ? -norm : norm;  // the sign that avoids cancellation in v
    auto v = householder_.head(free);
    v = d2;
    v[0] -= beta;
    const double vtv = v.squaredNorm();
    if (vtv > 0.0) {
      auto J2 = J_.topLeftCorner(nf_, nf_).rightCols(free);
      auto jv = j_times_v_.head(nf_);
      jv.noalias() = J2 * v;
      J2.noalias() -= (2.0 / vtv) * jv * v.transpose();
    }
    d2.setZero();
    d2[0] = beta;
  }
  R_.col(q_).head(q_ + 1) = jt_n_.head(q_ + 1);
}

void GoldfarbIdnani::AddRow(int c, double u_c) {
  AddNormal();
  active_[static_cast<size_t>(q_)] = c;
  is_active_[static_cast<size_t>(c)] = 1;
  u_[q_] = u_c;
  ++q_;
}

void GoldfarbIdnani::DropRow(int k) {
  // Column k of R deleted, triangularity restored by rotations of rows
  // (j, j+1), applied to columns (j, j+1) of J as well.
  for (int col = k; col < q_ - 1; ++col) R_.col(col).head(q_) = R_.col(col + 1).head(q_);
  for (int j = k; j < q_ - 1; ++j) {
    const Givens g(R_(j, j), R_(j + 1, j));
    R_(j, j) = g.h;
    R_(j + 1, j) = 0.0;
    for (int col = j + 1; col < q_ - 1; ++col) g.Apply(&R_(j, col), &R_(j + 1, col));
    RotateColumns(J_.topLeftCorner(nf_, nf_), j, j + 1, g);
  }
  is_active_[static_cast<size_t>(active_[static_cast<size_t>(k)])] = 0;
  for (int j = k; j < q_ - 1; ++j) {
    active_[static_cast<size_t>(j)] = active_[static_cast<size_t>(j + 1)];
    u_[j] = u_[j + 1];
  }
  --q_;
}

void GoldfarbIdnani::FixVariable(const QpView& qp, int c, double u_c) {
  // Added the usual way, n_c = +-e_v would be active normal q. Made the
  // first instead (R's new column moved to the front, the triangle restored
  // by rotations of rows (i-1, i), i = q..1), J^T n_c = R e_1 says that row
  // v of J vanishes beyond column 0: deleting that row, column 0 of J and
  // row and column 0 of R leaves the factors of the problem without v.
  const int v = BoundVariable(c);
  const int pos = position_[static_cast<size_t>(v)];
  const int q = q_;
  auto J = J_.topLeftCorner(nf_, nf_);
  AddNormal();  // R's column q = d(0..q)
  for (int col = q; col >= 1; --col) R_.col(col).head(col) = R_.col(col - 1).head(col);
  for (int col = 1; col <= q; ++col) R_(col, col) = 0.0;
  R_.col(0).head(q + 1) = jt_n_.head(q + 1);
  for (int i = q; i >= 1; --i) {
    const Givens g(R_(i - 1, 0), R_(i, 0));
    R_(i - 1, 0) = g.h;
    R_(i, 0) = 0.0;
    // Columns before i are zero in rows i-1 and i (and not stored below their diagonal).
    for (int col = i; col <= q; ++col) g.Apply(&R_(i - 1, col), &R_(i, col));
    RotateColumns(J, i - 1, i, g);
  }
  // Row and column 0 of R dropped (q+1 square, upper triangular).
  for (int col = 0; col < q; ++col) R_.col(col).head(col + 1) = R_.col(col + 1).segment(1, col + 1);
  // Column 0 of J dropped: the active columns move down one; the last null
  // column (their order is free) fills the gap.
  const int k = nf_;
  for (int col = 0; col < q; ++col) J.col(col) = J.col(col + 1);
  if (k - 1 > q) J.col(q) = J.col(k - 1);
  // Row pos dropped: the last row takes its place.
  const int last = k - 1;
  if (pos != last) {
    J.row(pos).head(last) = J.row(last).head(last);
    const int moved = free_[static_cast<size_t>(last)];
    free_[static_cast<size_t>(pos)] = moved;
    position_[static_cast<size_t>(moved)] = pos;
  }
  nf_ = last;
  x_[v] = c < n_ ? qp.lb[v] : qp.ub[v];
  position_[static_cast<size_t>(v)] = -1;
  side_[static_cast<size_t>(v)] = static_cast<signed char>(c < n_ ? -1 : 1);
  fixed_[static_cast<size_t>(nb_)] = v;
  u_fixed_[nb_] = u_c;
  ++nb_;
  is_active_[static_cast<size_t>(c)] = 1;
}

bool GoldfarbIdnani::FreeVariable(const QpView& qp, int b) {
  // Appending variable v to G_FF = L L^T: L' = [L 0; l^T lambda] with
  // l = L^{-1} h (h = G_Fv), lambda^2 = eta - l^T l (eta = G_vv). With
  // J = L^{-T} Q, Q^T l = J^T h =: y, so J' = [J, -J y / lambda; 0,
  // 1 / lambda] keeps J'^T G' J' = I without L, and the active normals gain
  // the row w^T = (n_v^T - y_1^T R) / lambda below [R; 0]. Rotating that row
  // into rows 0..q-1 (applied to the columns of J' as well) restores the
  // triangle.
  const int v = fixed_[static_cast<size_t>(b)];
  const int k = nf_;
  auto h = h_column_.head(k);
  for (int i = 0; i < k; ++i) h[i] = qp.H(free_[static_cast<size_t>(i)], v);
  auto y = jt_h_.head(k);
  y.noalias() = J_.topLeftCorner(k, k).transpose() * h;
  const double eta = qp.H(v, v);
  const double lambda2 = eta - y.squaredNorm();
  if (!(lambda2 > tolerance::kFreedPivot * std::abs(eta)) || !std::isfinite(lambda2)) return false;
  const double lambda = std::sqrt(lambda2);
  auto column = j_times_v_.head(k);
  column.noalias() = J_.topLeftCorner(k, k) * y;
  J_.col(k).head(k) = -column / lambda;
  J_.row(k).head(k).setZero();
  J_(k, k) = 1.0 / lambda;
  auto w = new_row_.head(q_);
  for (int j = 0; j < q_; ++j) {
    const double normal = NormalOn(qp, active_[static_cast<size_t>(j)], v);
    w[j] = (normal - y.head(j + 1).dot(R_.col(j).head(j + 1))) / lambda;
  }
  nf_ = k + 1;
  for (int j = 0; j < q_; ++j) {
    const Givens g(R_(j, j), w[j]);
    R_(j, j) = g.h;
    w[j] = 0.0;
    for (int col = j + 1; col < q_; ++col) g.Apply(&R_(j, col), &w[col]);
    RotateColumns(J_.topLeftCorner(nf_, nf_), j, k, g);
  }
  free_[static_cast<size_t>(k)] = v;
  position_[static_cast<size_t>(v)] = k;
  is_active_[static_cast<size_t>(FixedBound(b))] = 0;
  side_[static_cast<size_t>(v)] = 0;
  --nb_;
  fixed_[static_cast<size_t>(b)] = fixed_[static_cast<size_t>(nb_)];
  u_fixed_[b] = u_fixed_[nb_];
  r_fixed_[b] = r_fixed_[nb_];
  ++freed_;
  return true;
}

}  // namespace nmpc
