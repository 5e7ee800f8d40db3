#include "controller/shooting.hpp"

#include <algorithm>
#include <cmath>

namespace nmpc {
namespace {
// x_{k+1}'s and u_k's share of V(u), the same wherever a cost is summed.
double StageCost(const CostWeights& w, const State& x_next, double u) {
  return (x_next - w.reference).cwiseAbs2().dot(w.q) + w.r * u * u;
}

// Gradient, Hessian and position sensitivities from the trajectory and the
// A_k, B_k in ws; H and S (N x N) wherever the caller keeps them.
void Condense(const CostWeights& w, const Eigen::Ref<const Eigen::VectorXd>& u, ShootingWorkspace* ws,
              Eigen::Ref<Eigen::MatrixXd> H, Eigen::Ref<Eigen::MatrixXd> S);
}  // namespace

CostWeights CostWeightsOf(const NmpcConfig& config) {
  CostWeights w;
  w.q << config.q[0], config.q[1], config.q[2], config.q[3];
  w.r = config.r;
  return w;
}

ShootingWorkspace::ShootingWorkspace(int n, int substeps_per_sample)
    : horizon(n),
      x(4, n + 1),
      substeps(EulerModel::kRecord, n * substeps_per_sample),
      A(static_cast<size_t>(n)),
      B(static_cast<size_t>(n)),
      P(static_cast<size_t>(n) + 1),
      adjoint(static_cast<size_t>(n) + 1),
      hessian(n, n),
      gradient(n),
      position_sensitivity(Eigen::MatrixXd::Zero(n, n)),  // the zeros above the diagonal are never written
      forward_sensitivity(n, 4) {}

double Rollout(const EulerModel& model, const CostWeights& w, const State& x0,
               const Eigen::Ref<const Eigen::VectorXd>& u, Trajectory* x,
               SubstepStates* substeps) {
  const double* inputs = u.data();
  double cost = 0.0;
  RolloutTogether(model, w, x0, 1, &inputs, &x, substeps ? &substeps : nullptr, &cost);
  return cost;
}

void RolloutTogether(const EulerModel& model, const CostWeights& w, const State& x0, int count,
                     const double* const* u, Trajectory* const* x, SubstepStates* const* substeps, double* cost) {
  const int n = static_cast<int>(x[0]->cols()) - 1;
  const int m = model.substeps();
  State states[EulerModel::kMaxTogether];
  EulerModel::SinCos angles[EulerModel::kMaxTogether];
  double inputs[EulerModel::kMaxTogether];
  double* records[EulerModel::kMaxTogether];
  for (int b = 0; b < count; ++b) {
    states[b] = x0;
    angles[b] = EulerModel::SinCosOf(x0);
    x[b]->col(0) = x0;
    cost[b] = 0.0;
  }
  for (int k = 0; k < n; ++k) {
    for (int b = 0; b < count; ++b) {
      inputs[b] = u[b][k];
      records[b] = substeps && substeps[b] ? substeps[b]->col(k * m).data() : nullptr;
    }
    model.StepTogether(count, states, inputs, records, angles);
    for (int b = 0; b < count; ++b) {
      x[b]->col(k + 1) = states[b];
      cost[b] += StageCost(w, states[b], inputs[b]);
    }
  }
}

void Linearize(const EulerModel& model, const CostWeights& w, const State& x0,
               const Eigen::Ref<const Eigen::VectorXd>& u, ShootingWorkspace* ws) {
  Linearize(model, w, x0, u, ws, ws->hessian, ws->position_sensitivity);
}

void Linearize(const EulerModel& model, const CostWeights& w, const State& x0,
               const Eigen::Ref<const Eigen::VectorXd>& u, ShootingWorkspace* ws,
               Eigen::Ref<Eigen::MatrixXd> hessian, Eigen::Ref<Eigen::MatrixXd> position_sensitivity) {
  // The rollout first, then the Jacobians along its records: the same
  // operations as chaining them substep by substep (the same values to the
  // bit), but the Jacobians do not wait on the rollout's dependent chain.
  Rollout(model, w, x0, u, &ws->x, &ws->substeps);
  LinearizeAlong(model, w, u, ws, hessian, position_sensitivity);
}

namespace {
void Condense(const CostWeights& w, const Eigen::Ref<const Eigen::VectorXd>& u, ShootingWorkspace* ws,
              Eigen::Ref<Eigen::MatrixXd> H, Eigen::Ref<Eigen::MatrixXd> S) {
  const int n = ws->horizon;
  const auto Q = w.q.asDiagonal();
  // Adjoint mu_k = Q x_k + A_k^T mu_{k+1} and Riccati-like P_k, k = N..1.
  ws->adjoint[n] = Q * (ws->x.col(n) - w.reference);
  ws->P[n] = Q;
  for (int k = n - 1; k >= 1; --k) {
    ws->adjoint[k].noalias() = Q * (ws->x.col(k) - w.reference);
    ws->adjoint[k].noalias() += ws->A[k].transpose() * ws->adjoint[k + 1];
    StateMatrix pa;
    pa.noalias() = ws->P[k + 1] * ws->A[k];
    ws->P[k].noalias() = ws->A[k].transpose() * pa;
    ws->P[k].diagonal() += w.q;
  }

  // dV/du_j = 2 r u_j + 2 B_j^T mu_{j+1}
  for (int j = 0; j < n; ++j) ws->gradient[j] = 2.0 * (w.r * u[j] + ws->B[j].dot(ws->adjoint[j + 1]));

  // Column i of the Hessian (entries 0..i) and row i of the position
  // sensitivities come from one forward sweep: G_{i+1} = [A_i G_i, B_i]
  // holds d x_{i+1} / d u_j for j <= i, so H(j, i) = 2 G_{i+1}(j)^T P_{i+1} B_i
  // (+ 2 r on the diagonal) and S(i, j) = G_{i+1}(p, j). Each step is one
  // 4 x 4 by 4 x i product of independent columns, and G fits in L1.
  //
  // G is kept by state component (four contiguous arrays over j), so that a
  // step is vector arithmetic across the columns j (Eigen's 4 x 4 product
  // of one column vectorises within the column only). A's column for p is
  // e_p (Write): its products are left out, 8 N^2 multiply-adds in all
  // instead of 10 N^2. The sums run in a fixed order,
  // ((a0 g0 + a1 g1) + a2 g2) + a3 g3 and
  // (g_p b_p + g_v b_v) + (g_theta b_theta + g_omega b_omega), where
  // 1 g_p = g_p and 0 g_p + x = x: leaving the column out changes no bit
  // (up to the sign of a zero).
  auto& G = ws->forward_sensitivity;  // N x 4, rows 0..i used at step i
  double* __restrict gp = G.col(kP).data();
  double* __restrict gt = G.col(kTheta).data();
  double* __restrict gv = G.col(kV).data();
  double* __restrict gw = G.col(kOmega).data();
  for (int i = 0; i < n; ++i) {
    const StateMatrix& A = ws->A[static_cast<size_t>(i)];
    const State& B = ws->B[static_cast<size_t>(i)];
    const State pb = ws->P[static_cast<size_t>(i + 1)] * B;
    const double pt = A(kP, kTheta), pv = A(kP, kV), pw = A(kP, kOmega);
    const double tt = A(kTheta, kTheta), tv = A(kTheta, kV), tw = A(kTheta, kOmega);
    const double vt = A(kV, kTheta), vv = A(kV, kV), vw = A(kV, kOmega);
    const double wt = A(kOmega, kTheta), wv = A(kOmega, kV), ww = A(kOmega, kOmega);
    const double bp = pb[kP], bt = pb[kTheta], bv = pb[kV], bw = pb[kOmega];
    double* __restrict h = &H(0, i);
    for (int j = 0; j < i; ++j) {
      const double dp = gp[j], dt = gt[j], dv = gv[j], dw = gw[j];
      const double np = ((dp + pt * dt) + pv * dv) + pw * dw;
      const double nt = (tt * dt + tv * dv) + tw * dw;
      const double nv = (vt * dt + vv * dv) + vw * dw;
      const double nw = (wt * dt + wv * dv) + ww * dw;
      gp[j] = np;
      gt[j] = nt;
      gv[j] = nv;
      gw[j] = nw;
      h[j] = 2.0 * ((np * bp + nv * bv) + (nt * bt + nw * bw));
    }
    for (int j = 0; j < i; ++j) {
      H(i, j) = h[j];
      S(i, j) = gp[j];
    }
    gp[i] = B[kP];
    gt[i] = B[kTheta];
    gv[i] = B[kV];
    gw[i] = B[kOmega];
    H(i, i) = 2.0 * B.dot(pb) + 2.0 * w.r;
    S(i, i) = B[kP];
  }
}
}  // namespace

void LinearizeAlong(const EulerModel& model, const CostWeights& w,
                    const Eigen::Ref<const Eigen::VectorXd>& u, ShootingWorkspace* ws) {
  LinearizeAlong(model, w, u, ws, ws->hessian, ws->position_sensitivity);
}

void LinearizeAlong(const EulerModel& model, const CostWeights& w,
                    const Eigen::Ref<const Eigen::VectorXd>& u, ShootingWorkspace* ws,
                    Eigen::Ref<Eigen::MatrixXd> hessian, Eigen::Ref<Eigen::MatrixXd> position_sensitivity) {
  const int n = ws->horizon;
  const int m = model.substeps();
  double cost = 0.0;
  // The samples' Jacobians four at a time, in vector lanes: their chains
  // through the substeps are independent, so each operation serves four.
  constexpr int kTogether = EulerModel::kMaxTogether;
  for (int k = 0; k < n; k += kTogether) {
    const int count = std::min(kTogether, n - k);
    const double* entering[kTogether];
    StateMatrix* A[kTogether];
    State* B[kTogether];
    for (int b = 0; b < count; ++b) {
      entering[b] = ws->substeps.col((k + b) * m).data();
      A[b] = &ws->A[static_cast<size_t>(k + b)];
      B[b] = &ws->B[static_cast<size_t>(k + b)];
    }
    model.JacobiansAlongTogether(count, entering, u.data() + k, A, B);
  }
  for (int k = 0; k < n; ++k) cost += StageCost(w, ws->x.col(k + 1), u[k]);
  ws->cost = cost;
  Condense(w, u, ws, hessian, position_sensitivity);
}

bool RiccatiRecursion(const ShootingWorkspace& ws, const CostWeights& w, const double* u,
                      std::vector<Eigen::RowVector4d>* gains, double* feedforward) {
  // P_N = Q, p_N = Q e_N; for k = N-1..0, with P, p those of k+1:
  //   s_k = r + B^T P B,  K_k = -B^T P A / s_k,  kappa_k = -(r u_k + B^T p) / s_k,
  //   P_k = Q + A^T P A - (A^T P B)(B^T P A) / s_k,  p_k = Q e_k + A^T (p + P B kappa_k).
  const auto Q = w.q.asDiagonal();
  StateMatrix P = Q;
  State p = State::Zero();
  if (u) p = Q * (ws.x.col(ws.horizon) - w.reference);
  bool positive = true;
  for (int k = ws.horizon - 1; k >= 0; --k) {
    const StateMatrix& A = ws.A[static_cast<size_t>(k)];
    const State& B = ws.B[static_cast<size_t>(k)];
    const State pb = P * B;
    const double s = w.r + B.dot(pb);
    positive = positive && s > 0.0 && std::isfinite(s);
    const Eigen::RowVector4d bpa = pb.transpose() * A;
    (*gains)[static_cast<size_t>(k)] = -bpa / s;
    double kappa = 0.0;
    if (u) {
      kappa = -(w.r * u[k] + B.dot(p)) / s;
      feedforward[k] = kappa;
    }
    if (k == 0) break;  // x_0 is given: P_0 and p_0 are not needed
    if (u) p = Q * (ws.x.col(k) - w.reference) + A.transpose() * (p + pb * kappa);
    StateMatrix next = A.transpose() * P * A - bpa.transpose() * bpa / s;
    next.diagonal() += w.q;
    P = 0.5 * (next + next.transpose());  // symmetric against rounding
  }
  return positive;
}

void LqrGains(const ShootingWorkspace& ws, const CostWeights& w, std::vector<Eigen::RowVector4d>* gains) {
  RiccatiRecursion(ws, w, nullptr, gains, nullptr);
}

}  // namespace nmpc
