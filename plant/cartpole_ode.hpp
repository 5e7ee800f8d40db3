#pragma once
// The paper's continuous-time model, eq. (17), and its exact Jacobians.
// State x = [p, theta, v, omega]: theta = 0 upright, theta = pi hanging, and
// positive theta leans the pendulum towards -p (the tip sits at
// p - L sin(theta), height L cos(theta)); u is the PWM command.

#include <Eigen/Core>

#include "plant/lumped_constants.hpp"

namespace nmpc {

using State = Eigen::Matrix<double, 4, 1>;
using StateMatrix = Eigen::Matrix<double, 4, 4>;

enum StateIndex : int { kP = 0, kTheta = 1, kV = 2, kOmega = 3 };

// xdot = g(x, u)
State CartPoleRhs(const LumpedConstants& c, const State& x, double u);

// xdot and its Jacobians dg/dx (4x4) and dg/du (4x1).
void CartPoleRhsJacobians(const LumpedConstants& c, const State& x, double u, State* xdot,
                          StateMatrix* dgdx, State* dgdu);

// The same with sin(theta) and cos(theta) supplied by the caller (an
// integrator that advances them by angle addition instead of calling sin
// and cos at every substep); theta itself is not read. Defined here, inline:
// they are the integrators' inner loop.
inline State CartPoleRhs(const LumpedConstants& c, const State& x, double s, double co, double u);
inline void CartPoleRhsJacobians(const LumpedConstants& c, const State& x, double s, double co, double u,
                                 State* xdot, StateMatrix* dgdx, State* dgdu);

inline State CartPoleRhs(const LumpedConstants& c, const State& x, double s, double co, double u) {
  const double v = x[kV];
  const double w = x[kOmega];
  const double w1 = c.k1 * u - w * w * s - c.k2 * v;
  const double w2 = c.g * s - c.k3 * w;
  const double inv_d = 1.0 / (c.b - co * co);
  State xdot;
  xdot << v, w, (c.a1 * w1 + w2 * co) * inv_d, (w1 * co + c.a2 * w2) * inv_d;
  return xdot;
}

inline void CartPoleRhsJacobians(const LumpedConstants& c, const State& x, double s, double co, double u,
                                 State* xdot, StateMatrix* dgdx, State* dgdu) {
  const double v = x[kV];
  const double w = x[kOmega];
  const double w1 = c.k1 * u - w * w * s - c.k2 * v;
  const double w2 = c.g * s - c.k3 * w;
  const double d = c.b - co * co;
  const double inv_d = 1.0 / d;
  const double n3 = c.a1 * w1 + w2 * co;
  const double n4 = w1 * co + c.a2 * w2;
  (*xdot) << v, w, n3 * inv_d, n4 * inv_d;

  // Partial derivatives of w1, w2 and d.
  const double dw1_dth = -w * w * co;
  const double dw1_dv = -c.k2;
  const double dw1_dw = -2.0 * w * s;
  const double dw2_dth = c.g * co;
  const double dw2_dw = -c.k3;
  const double dd_dth = 2.0 * co * s;

  const double dn3_dth = c.a1 * dw1_dth + dw2_dth * co - w2 * s;
  const double dn4_dth = dw1_dth * co - w1 * s + c.a2 * dw2_dth;

  StateMatrix& A = *dgdx;
  A.setZero();
  A(kP, kV) = 1.0;
  A(kTheta, kOmega) = 1.0;
  A(kV, kTheta) = (dn3_dth - n3 * inv_d * dd_dth) * inv_d;
  A(kV, kV) = c.a1 * dw1_dv * inv_d;
  A(kV, kOmega) = (c.a1 * dw1_dw + co * dw2_dw) * inv_d;
  A(kOmega, kTheta) = (dn4_dth - n4 * inv_d * dd_dth) * inv_d;
  A(kOmega, kV) = dw1_dv * co * inv_d;
  A(kOmega, kOmega) = (dw1_dw * co + c.a2 * dw2_dw) * inv_d;

  (*dgdu) << 0.0, 0.0, c.a1 * c.k1 * inv_d, co * c.k1 * inv_d;
}

}  // namespace nmpc
