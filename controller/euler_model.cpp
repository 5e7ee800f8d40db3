#include "controller/euler_model.hpp"

#include <cmath>

namespace nmpc {
namespace {
// (sin, cos) of theta_new from those of theta_old. The increment is the
// difference of the two stored angles, not delta omega, so that the pair
// follows the rounded angle the state holds, not the unrounded sum.
inline void AdvanceAngle(double theta_old, double theta_new, double* s, double* c) {
  const double h = theta_new - theta_old;
  if (std::abs(h) > 0.1) {  // beyond the series' range (|omega| > 40 rad/s)
    *s = std::sin(theta_new);
    *c = std::cos(theta_new);
    return;
  }
  // Taylor series to h^11 and h^12 (next terms below 1e-22 for |h| <= 0.1),
  // grouped by powers h^2, h^4, h^8 (Estrin): the rollout is a chain of
  // dependent substeps, so the series' latency counts, not its flops.
  const double h2 = h * h, h4 = h2 * h2, h8 = h4 * h4;
  const double sin_h = h * ((1.0 - h2 / 6.0) + h4 * (1.0 / 120.0 - h2 / 5040.0) +
                            h8 * (1.0 / 362880.0 - h2 / 39916800.0));
  const double cos_h_minus_1 = h2 * ((-0.5 + h2 / 24.0) + h4 * (-1.0 / 720.0 + h2 / 40320.0) +
                                     h8 * (-1.0 / 3628800.0 + h2 / 479001600.0));
  const double s0 = *s, c0 = *c;
  *s = s0 + (s0 * cos_h_minus_1 + c0 * sin_h);
  *c = c0 + (c0 * cos_h_minus_1 - s0 * sin_h);
}

void Record(double* out, const State& x, double s, double c) {
  for (int j = 0; j < 4; ++j) out[j] = x[j];
  out[4] = s;
  out[5] = c;
}
}  // namespace

EulerModel::EulerModel(const LumpedConstants& constants, double sample_s, int substeps)
    : constants_(constants), sample_s_(sample_s), substeps_(substeps), delta_(sample_s / substeps) {}

namespace {
// One substep of x (s, c: sin and cos of its theta), recorded first when
// `record` is given; the angle pair advanced unless it is the sample's last.
inline void Substep(const LumpedConstants& k, double delta, double u, bool last, State* x, double* s, double* c,
                    double* record) {
  if (record) Record(record, *x, *s, *c);
  const State xdot = CartPoleRhs(k, *x, *s, *c, u);
  const double theta_old = (*x)[kTheta];
  *x += delta * xdot;
  if (!last) AdvanceAngle(theta_old, (*x)[kTheta], s, c);
}
}  // namespace

State EulerModel::Step(const State& x, double u, double* entering) const {
  State xi = x;
  double s = std::sin(x[kTheta]), c = std::cos(x[kTheta]);
  for (int i = 0; i < substeps_; ++i) {
    Substep(constants_, delta_, u, i + 1 == substeps_, &xi, &s, &c, entering ? entering + kRecord * i : nullptr);
  }
  return xi;
}

void EulerModel::StepTogether(int count, State* x, const double* u, double* const* entering) const {
  // The same operations as Step on each, so each result is Step's to the bit.
  double s[kMaxTogether], c[kMaxTogether];
  for (int b = 0; b < count; ++b) {
    s[b] = std::sin(x[b][kTheta]);
    c[b] = std::cos(x[b][kTheta]);
  }
  for (int i = 0; i < substeps_; ++i) {
    const bool last = i + 1 == substeps_;
    for (int b = 0; b < count; ++b) {
      Substep(constants_, delta_, u[b], last, &x[b], &s[b], &c[b],
              entering && entering[b] ? entering[b] + kRecord * i : nullptr);
    }
  }
}

namespace {
// [A B] <- (I + delta G_x) [A B] + [0 delta G_u], by rows: G_x's rows for p
// and theta are unit rows (pdot = v, thetadot = omega) and its rows for v and
// omega do not depend on p, so 14 multiply-adds a column replace a dense
// 4 x 4 product's 16 and the identity's sum.
void ChainSubstep(double delta, const StateMatrix& gx, const State& gu, Eigen::Matrix<double, 4, 5>* abp) {
  Eigen::Matrix<double, 4, 5>& ab = *abp;
  const Eigen::Matrix<double, 1, 5> dv =
      gx(kV, kTheta) * ab.row(kTheta) + gx(kV, kV) * ab.row(kV) + gx(kV, kOmega) * ab.row(kOmega);
  const Eigen::Matrix<double, 1, 5> dw = gx(kOmega, kTheta) * ab.row(kTheta) +
                                         gx(kOmega, kV) * ab.row(kV) + gx(kOmega, kOmega) * ab.row(kOmega);
  ab.row(kP) += delta * ab.row(kV);
  ab.row(kTheta) += delta * ab.row(kOmega);
  ab.row(kV) += delta * dv;
  ab.row(kOmega) += delta * dw;
  ab(kV, 4) += delta * gu[kV];
  ab(kOmega, 4) += delta * gu[kOmega];
}
}  // namespace

void EulerModel::JacobiansAlong(const double* entering, double u, StateMatrix* A, State* B) const {
  Eigen::Matrix<double, 4, 5> ab;  // [A B]
  ab.leftCols<4>().setIdentity();
  ab.col(4).setZero();
  State xdot, gu;
  StateMatrix gx;
  for (int i = 0; i < substeps_; ++i) {
    const double* record = entering + kRecord * i;
    CartPoleRhsJacobians(constants_, Eigen::Map<const State>(record), record[4], record[5], u, &xdot, &gx, &gu);
    ChainSubstep(delta_, gx, gu, &ab);
  }
  *A = ab.leftCols<4>();
  *B = ab.col(4);
}

void EulerModel::StepWithJacobians(const State& x, double u, State* next, StateMatrix* A,
                                   State* B, double* entering) const {
  // x_{i+1} = x_i + delta g(x_i, u): the chain rule through the substeps gives
  // [A B] <- (I + delta G_x) [A B] + [0 delta G_u].
  Eigen::Matrix<double, 4, 5> ab;  // [A B]
  ab.leftCols<4>().setIdentity();
  ab.col(4).setZero();
  State xi = x;
  State xdot, gu;
  StateMatrix gx;
  double s = std::sin(x[kTheta]), c = std::cos(x[kTheta]);
  for (int i = 0; i < substeps_; ++i) {
    if (entering) Record(entering + kRecord * i, xi, s, c);
    CartPoleRhsJacobians(constants_, xi, s, c, u, &xdot, &gx, &gu);
    ChainSubstep(delta_, gx, gu, &ab);
    const double theta_old = xi[kTheta];
    xi += delta_ * xdot;
    if (i + 1 < substeps_) AdvanceAngle(theta_old, xi[kTheta], &s, &c);
  }
  *next = xi;
  *A = ab.leftCols<4>();
  *B = ab.col(4);
}

}  // namespace nmpc
