#include "controller/euler_model.hpp"

namespace nmpc {

EulerModel::EulerModel(const LumpedConstants& constants, double sample_s, int substeps)
    : constants_(constants), sample_s_(sample_s), substeps_(substeps), delta_(sample_s / substeps) {}

State EulerModel::Step(const State& x, double u, double* entering) const {
  State xi = x;
  for (int i = 0; i < substeps_; ++i) {
    if (entering) Eigen::Map<State>(entering + 4 * i) = xi;
    xi += delta_ * CartPoleRhs(constants_, xi, u);
  }
  return xi;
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
    CartPoleRhsJacobians(constants_, Eigen::Map<const State>(entering + 4 * i), u, &xdot, &gx, &gu);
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
  for (int i = 0; i < substeps_; ++i) {
    if (entering) Eigen::Map<State>(entering + 4 * i) = xi;
    CartPoleRhsJacobians(constants_, xi, u, &xdot, &gx, &gu);
    ChainSubstep(delta_, gx, gu, &ab);
    xi += delta_ * xdot;
  }
  *next = xi;
  *A = ab.leftCols<4>();
  *B = ab.col(4);
}

}  // namespace nmpc
