#include "controller/shooting.hpp"

#include "controller/terminal_cost.hpp"
#include "plant/angle.hpp"
#include "plant/contract.hpp"

#include <algorithm>
#include <cmath>

namespace nmpc {
namespace {
// x_{k+1}'s and u_k's share of V(u), the same wherever a cost is summed.
double StageCost(const CostWeights& w, const State& x_next, double u) {
  if (!w.periodic_theta && !(w.energy_weight > 0.0))
    return (x_next - w.reference).cwiseAbs2().dot(w.q) + w.r * u * u;
  const double e = EnergyResidual(w, x_next, nullptr);
  return CostResidual(w, x_next, nullptr).cwiseAbs2().dot(w.q) + w.energy_weight * e * e + w.r * u * u;
}

// The Gauss-Newton terms of each stage's state cost at the trajectory in ws
// (ShootingWorkspace::stage_weight and the rest). For the quadratic theta
// term they are Q and Q (x_k - reference), the same numbers as the
// quadratic cost's own expressions.
void StageTerms(const CostWeights& w, ShootingWorkspace* ws) {
  const int n = ws->horizon;
  for (int k = 1; k <= n; ++k) {
    const State x = ws->x.col(k);
    if (!w.periodic_theta) {
      ws->stage_weight[static_cast<size_t>(k)] = w.q;
      ws->stage_gradient[static_cast<size_t>(k)] = w.q.cwiseProduct(x - w.reference);
    } else {
      State j;
      const State phi = CostResidual(w, x, &j);
      ws->stage_weight[static_cast<size_t>(k)] = w.q.cwiseProduct(j).cwiseProduct(j);
      ws->stage_gradient[static_cast<size_t>(k)] = w.q.cwiseProduct(j).cwiseProduct(phi);
    }
    if (w.energy_weight > 0.0) {
      State de;
      const double e = EnergyResidual(w, x, &de);
      ws->stage_energy[static_cast<size_t>(k)] = std::sqrt(w.energy_weight) * de;
      ws->stage_gradient[static_cast<size_t>(k)] += (w.energy_weight * e) * de;
    }
  }
  if (!w.has_terminal) return;
  State j;
  const State phi = TerminalResidual(w, ws->x.col(n), &j);
  ws->terminal_hessian = j.asDiagonal() * w.terminal * j.asDiagonal();
  ws->terminal_gradient = j.asDiagonal() * (w.terminal * phi);
}

// Gradient, Hessian and position sensitivities from the trajectory and the
// A_k, B_k in ws; H and S (N x N) wherever the caller keeps them.
void Condense(const CostWeights& w, const Eigen::Ref<const Eigen::VectorXd>& u, ShootingWorkspace* ws,
              Eigen::Ref<Eigen::MatrixXd> H, Eigen::Ref<Eigen::MatrixXd> S);
}  // namespace

CostWeights CostWeightsOf(const NmpcConfig& config, const EulerModel& model) {
  CostWeights w;
  w.q << config.q[0], config.q[1], config.q[2], config.q[3];
  w.r = config.r;
  w.periodic_theta = config.theta_cost == ThetaCost::kPeriodic;
  w.energy_weight = config.q_energy;
  w.energy_inertia = model.constants().a1 / model.constants().g;
  if (config.position_bound == PositionBound::kStoppingPoint) {
    // The rig's acceleration at full drive, cart and pendulum as one mass: u_max F / M =
    // u_max k1 a1 / b (lumped_constants.cpp: k1 = F / (m l), a1 = J / (m l),
    // b = M J / (m l)^2).
    const LumpedConstants& k = model.constants();
    const double braking = config.braking_fraction * config.u_max * k.k1 * k.a1 / k.b;
    w.stopping_gain = 0.5 / braking;
  }
  if (config.terminal_cost == TerminalCost::kLqr) {
    w.has_terminal = true;
    w.terminal = UprightRiccatiMatrix(model, w.q, w.r) - StateMatrix(w.q.asDiagonal());
  }
  return w;
}

State CostResidual(const CostWeights& w, const State& x, State* jacobian_diagonal) {
  State phi = x - w.reference;
  if (jacobian_diagonal) jacobian_diagonal->setOnes();
  if (w.periodic_theta) {
    const double half = 0.5 * phi[kTheta];
    phi[kTheta] = 2.0 * std::sin(half);
    if (jacobian_diagonal) (*jacobian_diagonal)[kTheta] = std::cos(half);
  }
  return phi;
}

double EnergyResidual(const CostWeights& w, const State& x, State* gradient) {
  if (!(w.energy_weight > 0.0)) {
    if (gradient) gradient->setZero();
    return 0.0;
  }
  const double omega = x[kOmega];
  if (gradient) *gradient << 0.0, -std::sin(x[kTheta]), 0.0, w.energy_inertia * omega;
  return 0.5 * w.energy_inertia * omega * omega + std::cos(x[kTheta]) - 1.0;
}

State TerminalResidual(const CostWeights& w, const State& x, State* jacobian_diagonal) {
  // phi with theta wrapped first: T couples theta with p, v and omega, and
  // 2 sin(theta / 2) changes sign with a whole turn, so unwrapped the term
  // would not be 2 pi-periodic. It jumps at theta = pi (hanging), where a
  // plan's end is far from the LQR's region anyway.
  State wrapped = x;
  wrapped[kTheta] = WrapAngle(x[kTheta]);
  CostWeights periodic = w;
  periodic.periodic_theta = true;
  return CostResidual(periodic, wrapped, jacobian_diagonal);
}

double TerminalCost(const CostWeights& w, const State& x) {
  if (!w.has_terminal) return 0.0;
  const State phi = TerminalResidual(w, x, nullptr);
  return phi.dot(w.terminal * phi);
}

double BoundedPosition(const CostWeights& w, const State& x) {
  if (w.stopping_gain == 0.0) return x[kP];
  return x[kP] + w.stopping_gain * x[kV] * std::abs(x[kV]);
}

double BoundedPositionSlope(const CostWeights& w, const State& x) {
  return 2.0 * w.stopping_gain * std::abs(x[kV]);
}

ShootingWorkspace::ShootingWorkspace(int n, int substeps_per_sample)
    : horizon(NMPC_DEMAND_SIZE(n, 1, "ShootingWorkspace: horizon")),
      x(4, n + 1),
      substeps(EulerModel::kRecord, n * NMPC_DEMAND_SIZE(substeps_per_sample, 1, "ShootingWorkspace: substeps")),
      A(static_cast<size_t>(n)),
      B(static_cast<size_t>(n)),
      P(static_cast<size_t>(n) + 1),
      adjoint(static_cast<size_t>(n) + 1),
      hessian(n, n),
      gradient(n),
      position_sensitivity(Eigen::MatrixXd::Zero(n, n)),  // the zeros above the diagonal are never written
      forward_sensitivity(n, 4),
      stage_weight(static_cast<size_t>(n) + 1, State::Zero()),
      stage_gradient(static_cast<size_t>(n) + 1, State::Zero()),
      stage_energy(static_cast<size_t>(n) + 1, State::Zero()) {}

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
  if (w.has_terminal)
    for (int b = 0; b < count; ++b) cost[b] += TerminalCost(w, states[b]);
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
  // Adjoint mu_k = Q_k phi_k + A_k^T mu_{k+1} and Riccati-like P_k, k = N..1,
  // with each stage's Gauss-Newton terms (StageTerms), x_N's terminal term
  // added.
  ws->adjoint[n] = ws->stage_gradient[static_cast<size_t>(n)];
  ws->P[n] = ws->stage_weight[static_cast<size_t>(n)].asDiagonal();
  if (w.energy_weight > 0.0) ws->P[n] += ws->stage_energy[static_cast<size_t>(n)] * ws->stage_energy[static_cast<size_t>(n)].transpose();
  if (w.has_terminal) {
    ws->adjoint[n] += ws->terminal_gradient;
    ws->P[n] += ws->terminal_hessian;
  }
  for (int k = n - 1; k >= 1; --k) {
    ws->adjoint[k].noalias() = ws->stage_gradient[static_cast<size_t>(k)];
    ws->adjoint[k].noalias() += ws->A[k].transpose() * ws->adjoint[k + 1];
    StateMatrix pa;
    pa.noalias() = ws->P[k + 1] * ws->A[k];
    ws->P[k].noalias() = ws->A[k].transpose() * pa;
    ws->P[k].diagonal() += ws->stage_weight[static_cast<size_t>(k)];
    if (w.energy_weight > 0.0) ws->P[k] += ws->stage_energy[static_cast<size_t>(k)] * ws->stage_energy[static_cast<size_t>(k)].transpose();
  }

  // dV/du_j = 2 r u_j + 2 B_j^T mu_{j+1}
  for (int j = 0; j < n; ++j) ws->gradient[j] = 2.0 * (w.r * u[j] + ws->B[j].dot(ws->adjoint[j + 1]));

  // Column i of the Hessian (entries 0..i) and row i of the position
  // sensitivities come from one forward sweep: G_{i+1} = [A_i G_i, B_i]
  // holds d x_{i+1} / d u_j for j <= i, so H(j, i) = 2 G_{i+1}(j)^T P_{i+1} B_i
  // (+ 2 r on the diagonal) and S(i, j) = G_{i+1}(p, j) (with a stopping
  // gain, + dy/dv G_{i+1}(v, j)). Each step is one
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
    for (int j = 0; j < i; ++j) H(i, j) = h[j];
    gp[i] = B[kP];
    gt[i] = B[kTheta];
    gv[i] = B[kV];
    gw[i] = B[kOmega];
    H(i, i) = 2.0 * B.dot(pb) + 2.0 * w.r;
    // Row i of S: d y_{i+1} / d u_j = G(p, j) + dy/dv G(v, j).
    if (w.stopping_gain == 0.0) {
      for (int j = 0; j <= i; ++j) S(i, j) = gp[j];
    } else {
      const double slope = BoundedPositionSlope(w, ws->x.col(i + 1));
      for (int j = 0; j <= i; ++j) S(i, j) = gp[j] + slope * gv[j];
    }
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
  if (w.has_terminal) cost += TerminalCost(w, ws->x.col(n));
  ws->cost = cost;
  StageTerms(w, ws);
  Condense(w, u, ws, hessian, position_sensitivity);
}

bool RiccatiRecursion(const ShootingWorkspace& ws, const CostWeights& w, const double* u,
                      std::vector<Eigen::RowVector4d>* gains, double* feedforward) {
  // P_N = Q, p_N = Q e_N; for k = N-1..0, with P, p those of k+1:
  //   s_k = r + B^T P B,  K_k = -B^T P A / s_k,  kappa_k = -(r u_k + B^T p) / s_k,
  //   P_k = Q + A^T P A - (A^T P B)(B^T P A) / s_k,  p_k = Q e_k + A^T (p + P B kappa_k).
  // Q_k and Q_k e_k are each stage's Gauss-Newton terms (StageTerms), x_N's
  // terminal term added.
  const int n = ws.horizon;
  StateMatrix P = ws.stage_weight[static_cast<size_t>(n)].asDiagonal();
  if (w.energy_weight > 0.0) P += ws.stage_energy[static_cast<size_t>(n)] * ws.stage_energy[static_cast<size_t>(n)].transpose();
  if (w.has_terminal) P += ws.terminal_hessian;
  State p = State::Zero();
  if (u) {
    p = ws.stage_gradient[static_cast<size_t>(n)];
    if (w.has_terminal) p += ws.terminal_gradient;
  }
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
    if (u) p = ws.stage_gradient[static_cast<size_t>(k)] + A.transpose() * (p + pb * kappa);
    StateMatrix next = A.transpose() * P * A - bpa.transpose() * bpa / s;
    next.diagonal() += ws.stage_weight[static_cast<size_t>(k)];
    if (w.energy_weight > 0.0) next += ws.stage_energy[static_cast<size_t>(k)] * ws.stage_energy[static_cast<size_t>(k)].transpose();
    P = 0.5 * (next + next.transpose());  // symmetric against rounding
  }
  return positive;
}

void LqrGains(const ShootingWorkspace& ws, const CostWeights& w, std::vector<Eigen::RowVector4d>* gains) {
  RiccatiRecursion(ws, w, nullptr, gains, nullptr);
}

}  // namespace nmpc
