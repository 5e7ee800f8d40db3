#pragma once
// Can any controller recover a push at the pendulum's tip within the limits?
// A long-horizon optimal control problem on the paper's eq. (17), solved by
// Ipopt (multiple shooting, RK4 on a fine grid, exact Jacobians by forward
// differentiation, the Lagrangian's Hessian by differences of them):
//
//   minimise   s + input_weight * step * sum u_k^2
//   over       x_0..x_K, u_0..u_{K-1}, s
//   such that  x_0 = the balancing state at the push's onset,
//              x_{k+1} = RK4(x_k, u_k, push force while the push acts),
//              |u_k| <= u_max,  |p_k| <= s,  |theta_k| <= theta_limit  (k = 1..K),
//              theta_K = 0, v_K = 0, omega_K = 0 (upright at rest, anywhere).
//
// The angle limit (pi / 2 by default: the pendulum stays above the
// horizontal) makes it a catch: without it the solver also finds the
// pendulum going over the top, round, and caught on its next pass.
//
// s* is the smallest rail half-length on which the push can be caught and
// the pendulum brought to rest upright within the horizon; the push is
// recoverable within |p| <= p_max exactly when s* <= p_max (and Ipopt found
// a solution at all: none means the input bound alone cannot catch it). The
// input weight only picks one of the many inputs that reach s*; it raises
// s* by at most input_weight * horizon * u_max^2.
//
// The push: a horizontal force F (towards -x, as the scenarios' direction_deg
// 180) at the tip, at distance L from the pivot, enters Lagrange's equations
// as the generalised forces Q_p = F_x on the cart and Q_theta = -F_x L cos
// theta on the pendulum (the tip is at p - L sin theta): w1 += F_x / (m_p
// l_c), w2 -= F_x L cos(theta) / (m_p l_c) in eq. (17).
//
// For studies and tests only (allocates, calls Ipopt).

#include <Eigen/Core>

#include "plant/cartpole_ode.hpp"
#include "plant/lumped_constants.hpp"

namespace nmpc {

struct PushRecoveryProblem {
  LumpedConstants constants;
  double pendulum_moment_kgm = 0.0;  // m_p l_c
  double tip_arm_m = 0.0;            // L, pivot to the point pushed
  double u_max = 0.5;
  double horizon_s = 3.5;
  double step_s = 0.01;              // the grid; the push's duration is a whole number of steps
  double force_N = 0.0;              // towards -x at the tip
  double push_s = 0.05;
  // u = 0 for this long from the push's onset (a whole number of steps): 0
  // leaves the inputs free from the onset (any controller, even one that
  // knew the push in advance); one sample interval is a controller that
  // sees the push at its next sample; push_s, one that waits it out.
  double blind_s = 0.0;
  double input_weight = 1e-4;
  double theta_limit_rad = 1.5707963267948966;  // pi / 2
  State x0 = State::Zero();          // at the push's onset
};

struct PushRecoveryResult {
  bool solved = false;  // Ipopt converged (to its tolerance, or an acceptable point)
  int status = -1;      // Ipopt::SolverReturn
  double peak_p = 0.0;  // s*, the largest |p_k| of the solution
  Eigen::VectorXd u;    // u_0..u_{K-1}
  Eigen::MatrixXd x;    // 4 x (K + 1)
};

// Eq. (17) with the tip force: xdot at (x, u) under F_x at the tip.
State PushedRhs(const PushRecoveryProblem& pr, const State& x, double u, double fx);

// One RK4 step of PushedRhs over h with u and fx held.
State PushedRk4Step(const PushRecoveryProblem& pr, const State& x, double u, double fx, double h);

// Solves the problem from `start` (a solution of a nearby problem of the
// same grid) or, without one, from the clipped rollout of the upright LQR.
PushRecoveryResult SolvePushRecovery(const PushRecoveryProblem& pr, const PushRecoveryResult* start = nullptr);

}  // namespace nmpc
