#include "tests/controller/qp_test_support.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <vector>

namespace nmpc {

constexpr double kInf = std::numeric_limits<double>::infinity();

QpProblem RandomQp(std::mt19937& rng, int n, int m, double bound_prob) {
  std::normal_distribution<double> N01;
  std::uniform_real_distribution<double> U01;
  QpProblem qp(n, m);
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = N01(rng);
  qp.H = M * M.transpose() + 0.5 * Eigen::MatrixXd::Identity(n, n);
  for (int i = 0; i < n; ++i) qp.g[i] = 3.0 * N01(rng);
  // A feasible interior point x0; every constraint holds there with margin.
  Eigen::VectorXd x0(n);
  for (int i = 0; i < n; ++i) x0[i] = 0.5 * N01(rng);
  for (int i = 0; i < n; ++i) {
    qp.lb[i] = U01(rng) < bound_prob ? x0[i] - 0.1 - U01(rng) : -kInf;
    qp.ub[i] = U01(rng) < bound_prob ? x0[i] + 0.1 + U01(rng) : kInf;
  }
  for (int r = 0; r < m; ++r) {
    for (int j = 0; j < n; ++j) qp.C(r, j) = N01(rng);
    qp.d[r] = qp.C.row(r).dot(x0) + 0.05 + U01(rng);
  }
  return qp;
}

namespace {

// Every constraint as a row a^T x <= b.
void Stack(const QpProblem& qp, Eigen::MatrixXd* A, Eigen::VectorXd* b) {
  const int n = qp.num_variables();
  std::vector<Eigen::VectorXd> rows;
  std::vector<double> rhs;
  for (int i = 0; i < n; ++i) {
    if (std::isfinite(qp.lb[i])) { rows.push_back(-Eigen::VectorXd::Unit(n, i)); rhs.push_back(-qp.lb[i]); }
    if (std::isfinite(qp.ub[i])) { rows.push_back(Eigen::VectorXd::Unit(n, i)); rhs.push_back(qp.ub[i]); }
  }
  for (int r = 0; r < qp.num_rows(); ++r) { rows.push_back(qp.C.row(r).transpose()); rhs.push_back(qp.d[r]); }
  A->resize(static_cast<Eigen::Index>(rows.size()), n);
  b->resize(static_cast<Eigen::Index>(rows.size()));
  for (size_t i = 0; i < rows.size(); ++i) { A->row(static_cast<Eigen::Index>(i)) = rows[i].transpose(); (*b)[static_cast<Eigen::Index>(i)] = rhs[i]; }
}

}  // namespace

Eigen::VectorXd SolveByEnumeration(const QpProblem& qp) {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  Stack(qp, &A, &b);
  const int n = qp.num_variables();
  const int mt = static_cast<int>(A.rows());
  double best = kInf;
  Eigen::VectorXd best_x;
  for (long mask = 0; mask < (1L << mt); ++mask) {
    std::vector<int> act;
    for (int i = 0; i < mt; ++i) if (mask & (1L << i)) act.push_back(i);
    if (static_cast<int>(act.size()) > n) continue;
    const int q = static_cast<int>(act.size());
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + q, n + q);
    Eigen::VectorXd rhs(n + q);
    K.topLeftCorner(n, n) = qp.H;
    rhs.head(n) = -qp.g;
    for (int j = 0; j < q; ++j) {
      K.block(0, n + j, n, 1) = A.row(act[j]).transpose();
      K.block(n + j, 0, 1, n) = A.row(act[j]);
      rhs[n + j] = b[act[j]];
    }
    Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
    if (lu.rank() < n + q) continue;
    const Eigen::VectorXd sol = lu.solve(rhs);
    const Eigen::VectorXd x = sol.head(n);
    if (((A * x - b).array() > 1e-9).any()) continue;
    if ((sol.tail(q).array() < -1e-9).any()) continue;
    const double f = 0.5 * x.dot(qp.H * x) + qp.g.dot(x);
    if (f < best) { best = f; best_x = x; }
  }
  return best_x;
}

Kkt KktResiduals(const QpProblem& qp, const QpSolution& s) {
  Kkt k{};
  const Eigen::VectorXd grad = qp.H * s.z + qp.g - s.lambda_lower + s.lambda_upper +
                               qp.C.transpose() * s.lambda_rows;
  k.stationarity = grad.lpNorm<Eigen::Infinity>();
  const int n = qp.num_variables();
  for (int i = 0; i < n; ++i) {
    if (std::isfinite(qp.lb[i])) {
      k.primal = std::max(k.primal, qp.lb[i] - s.z[i]);
      k.complementarity = std::max(k.complementarity, std::abs(s.lambda_lower[i] * (s.z[i] - qp.lb[i])));
    } else {
      k.complementarity = std::max(k.complementarity, std::abs(s.lambda_lower[i]));
    }
    if (std::isfinite(qp.ub[i])) {
      k.primal = std::max(k.primal, s.z[i] - qp.ub[i]);
      k.complementarity = std::max(k.complementarity, std::abs(s.lambda_upper[i] * (qp.ub[i] - s.z[i])));
    } else {
      k.complementarity = std::max(k.complementarity, std::abs(s.lambda_upper[i]));
    }
  }
  const Eigen::VectorXd slack = qp.d - qp.C * s.z;
  for (int r = 0; r < qp.num_rows(); ++r) {
    k.primal = std::max(k.primal, -slack[r]);
    k.complementarity = std::max(k.complementarity, std::abs(s.lambda_rows[r] * slack[r]));
  }
  k.dual = std::max({-s.lambda_lower.minCoeff(), -s.lambda_upper.minCoeff(),
                     s.lambda_rows.size() ? -s.lambda_rows.minCoeff() : 0.0, 0.0});
  return k;
}

}  // namespace nmpc
