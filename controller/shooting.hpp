#pragma once
// Single shooting over the horizon: the rollout x_{k+1} = f(x_k, u_k) from a
// known x_0, the cost V(u) of eq. (3), and its Gauss-Newton linearisation.
//
// Sensitivities follow the chain rule (14), ds_{k+1,j} = A_k s_{k,j}, but the
// condensed Hessian H = 2 (S^T Qbar S + R I) is never formed from S: with
// P_N = Q, P_k = Q + A_k^T P_{k+1} A_k, column i of H is
//   H_ji = 2 (d x_{i+1} / d u_j)^T P_{i+1} B_i (j <= i),  plus 2 r when j = i,
// from one forward sweep of the sensitivities, which costs O(N^2 n^2)
// instead of the O(N^3 n) of the dense product (J^T J over 4N rows). The
// gradient comes from the adjoint recursion. Only the cart-position rows of
// S, which the constraints need, are kept.
//
// Indices: u_k for k = 0..N-1; x_k for k = 0..N, x_0 given; the cost sums
// x_k^T Q x_k for k = 1..N and r u_k^2 for k = 0..N-1 (the paper's; with a
// periodic theta term and a terminal term, CostWeights below). Q enters
// through each stage's Gauss-Newton weight, so Q above is that weight.

#include <vector>

#include <Eigen/Core>

#include "controller/euler_model.hpp"
#include "controller/nmpc_config.hpp"

namespace nmpc {

using Trajectory = Eigen::Matrix<double, 4, Eigen::Dynamic>;  // column k = x_k
// Column k M + i: EulerModel::Step's record of substep i of sample k (M substeps).
using SubstepStates = Eigen::Matrix<double, EulerModel::kRecord, Eigen::Dynamic>;

// The stage cost of x_k (k = 1..N) is phi(x_k)^T Q phi(x_k) with the
// residual phi(x) = x - reference, whose theta entry is 2 sin(theta / 2)
// when periodic_theta (ThetaCost::kPeriodic); x_N adds phi(x_N)^T T
// phi(x_N) when has_terminal. The Gauss-Newton Hessian takes J^T Q J with
// J = dphi/dx = diag(1, cos(theta / 2), 1, 1).
struct CostWeights {
  State q = State::Zero();          // diag(Q)
  double r = 0.0;
  State reference = State::Zero();  // the cost penalises x - reference (a cart set-point)
  bool periodic_theta = false;
  // The pendulum's energy term q_e e(x)^2, e = energy_inertia omega^2 / 2 +
  // cos(theta) - 1 (the energy above upright rest over m_p l_c g: 0 upright
  // at rest, -2 hanging at rest); energy_inertia = a1 / g = J_p / (m_p l_c g).
  double energy_weight = 0.0;
  double energy_inertia = 0.0;
  bool has_terminal = false;
  StateMatrix terminal = StateMatrix::Zero();  // T, symmetric positive semidefinite
  // The position rows bound y(x) = p + stopping_gain v |v|, the cart's
  // stopping point at the deceleration 1 / (2 stopping_gain)
  // (PositionBound::kStoppingPoint); zero: y = p, the paper's rows.
  double stopping_gain = 0.0;
};

// The weights of a configuration (Q, R, the theta and energy terms;
// reference zero),
// with the terminal weight T = P - Q from the upright LQR of `model`
// (terminal_cost.hpp) when the configuration asks for it.
CostWeights CostWeightsOf(const NmpcConfig& config, const EulerModel& model);

// phi(x) and the diagonal of its Jacobian (diag(1, cos(theta / 2), 1, 1),
// or ones when theta's term is quadratic).
State CostResidual(const CostWeights& w, const State& x, State* jacobian_diagonal);
// The energy residual e(x) and its gradient (zero weight: zero).
double EnergyResidual(const CostWeights& w, const State& x, State* gradient);
// x_N's terminal residual: phi with theta wrapped to (-pi, pi] and its
// entry 2 sin(theta / 2) whatever the stage term (so that the term is 2
// pi-periodic), and its Jacobian's diagonal.
State TerminalResidual(const CostWeights& w, const State& x, State* jacobian_diagonal);
// x_N's terminal term phi^T T phi (zero without one).
double TerminalCost(const CostWeights& w, const State& x);
// What the position rows bound, y(x) = p + stopping_gain v |v| (p itself,
// to the bit, when the gain is zero), and dy/dv = 2 stopping_gain |v|
// (dy/dp = 1).
double BoundedPosition(const CostWeights& w, const State& x);
double BoundedPositionSlope(const CostWeights& w, const State& x);

// Everything one linearisation produces; sized once for a horizon N.
struct ShootingWorkspace {
  ShootingWorkspace(int horizon, int substeps_per_sample);
  int horizon;
  Trajectory x;                        // 4 x (N+1)
  SubstepStates substeps;              // kRecord x (N M)
  std::vector<StateMatrix> A;          // N, A_k = df/dx at (x_k, u_k)
  std::vector<State> B;                // N
  std::vector<StateMatrix> P;          // N+1 (entries 1..N used)
  std::vector<State> adjoint;          // N+1 (entries 1..N used)
  Eigen::MatrixXd hessian;             // N x N
  Eigen::VectorXd gradient;            // N
  // N x N: row k-1 = d y_k / d u, y the bounded position (BoundedPosition;
  // p_k itself without a stopping gain); lower triangular, zeros above from
  // construction.
  Eigen::MatrixXd position_sensitivity;
  // N x 4 scratch of the condensing sweep: column r holds d x_r / d u_j
  // over j, contiguous, so that the sweep is vector arithmetic across j.
  Eigen::Matrix<double, Eigen::Dynamic, 4> forward_sensitivity;
  // The state costs' Gauss-Newton terms at the linearisation, entries
  // 1..N: the diagonal of J^T Q J and half the gradient J^T Q phi; and x_N's
  // terminal term's, J^T T J and J^T T phi (zero without one).
  std::vector<State> stage_weight;
  std::vector<State> stage_gradient;
  // With an energy term, J^T Q J gains the rank-one part v v^T with
  // v = sqrt(q_e) de/dx, entries 1..N (zero without one).
  std::vector<State> stage_energy;
  StateMatrix terminal_hessian = StateMatrix::Zero();
  State terminal_gradient = State::Zero();
  double cost = 0.0;
};

// Rollout and cost only; fills `x` (4 x (N+1)) and, when given, the substep
// records (kRecord x N M). Allocates nothing.
double Rollout(const EulerModel& model, const CostWeights& w, const State& x0,
               const Eigen::Ref<const Eigen::VectorXd>& u, Trajectory* x,
               SubstepStates* substeps = nullptr);

// Rollouts of `count` (at most EulerModel::kMaxTogether) input sequences
// u[b][0..N-1] from one x0, advanced side by side (EulerModel::StepTogether):
// trajectory, records when substeps[b] is given, and cost of each, all equal
// to Rollout's to the bit. For a line search's trial points. Allocates nothing.
void RolloutTogether(const EulerModel& model, const CostWeights& w, const State& x0, int count,
                     const double* const* u, Trajectory* const* x, SubstepStates* const* substeps, double* cost);

// Rollout, cost, gradient, Gauss-Newton Hessian and position sensitivities.
void Linearize(const EulerModel& model, const CostWeights& w, const State& x0,
               const Eigen::Ref<const Eigen::VectorXd>& u, ShootingWorkspace* ws);

// The same from a rollout of u already in ws->x and ws->substeps (as Rollout
// leaves them): no state recursion, and the substeps' Jacobians independent.
void LinearizeAlong(const EulerModel& model, const CostWeights& w,
                    const Eigen::Ref<const Eigen::VectorXd>& u, ShootingWorkspace* ws);

// Both with the N x N Hessian and position sensitivities written into the
// caller's storage instead of ws->hessian and ws->position_sensitivity,
// which are left as they were: the SQP passes blocks of its QP, so that they
// reach the solver without a copy. Every entry of the Hessian is written,
// and the position sensitivities' lower triangle with the diagonal; the
// strictly upper triangle is not (p_k does not depend on u_j, j >= k) and
// must hold zeros already, as InitNmpcQp leaves a QP's block and as
// ws->position_sensitivity holds them from construction, so that no
// linearisation spends time zeroing them.
void Linearize(const EulerModel& model, const CostWeights& w, const State& x0,
               const Eigen::Ref<const Eigen::VectorXd>& u, ShootingWorkspace* ws,
               Eigen::Ref<Eigen::MatrixXd> hessian, Eigen::Ref<Eigen::MatrixXd> position_sensitivity);
void LinearizeAlong(const EulerModel& model, const CostWeights& w,
                    const Eigen::Ref<const Eigen::VectorXd>& u, ShootingWorkspace* ws,
                    Eigen::Ref<Eigen::MatrixXd> hessian, Eigen::Ref<Eigen::MatrixXd> position_sensitivity);

// Time-varying LQR gains along the linearisation in ws (its A_k, B_k) for
// the weights w: from any stage k on, u_j = K_j dx_j minimises the linear-
// quadratic problem dx_{j+1} = A_j dx_j + B_j u_j with cost sum_{j>k}
// dx_j^T Q dx_j + r u_j^2 (the Riccati recursion, O(N) 4x4 products).
// `gains` must hold N entries; allocates nothing.
void LqrGains(const ShootingWorkspace& ws, const CostWeights& w, std::vector<Eigen::RowVector4d>* gains);

// The Riccati recursion behind LqrGains and LqStep: the gains K_k and, when
// u (N inputs) is given, the feedforward kappa_k of the problem with the
// cost taken about the trajectory in ws and u (N entries), so that
// du_k = K_k dx_k + kappa_k minimises the Gauss-Newton QP without its
// inequalities (lq_step.hpp). False when some r + B^T P B is not positive
// and finite. Allocates nothing.
bool RiccatiRecursion(const ShootingWorkspace& ws, const CostWeights& w, const double* u,
                      std::vector<Eigen::RowVector4d>* gains, double* feedforward);

}  // namespace nmpc
