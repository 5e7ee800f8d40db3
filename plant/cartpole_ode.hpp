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

// The entries of dg/dx and dg/du that are neither 0 nor 1: those of the
// rows for v and omega (pdot = v and thetadot = omega give unit rows).
template <class T>
struct RhsPartials {
  T v_theta, v_v, v_omega, v_u;
  T omega_theta, omega_v, omega_omega, omega_u;
};

// RhsPartials at (v, omega, sin theta, cos theta, u), for T = double or an
// Eigen array that holds several states lane by lane: element-wise the same
// operations in the same order, so that each lane is the double result to
// the bit. CartPoleRhsJacobians takes its entries from here, and the
// controller's Jacobian chains use them directly (no 4 x 4 matrix). Must
// inline: it is the inner loop of those chains, and as a call it returns the
// eight results through memory (figures in docs/model.md).
template <class T>
RhsPartials<T> CartPoleRhsPartials(const LumpedConstants& c, const T& v, const T& w, const T& s, const T& co,
                                   const T& u);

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

template <class T>
EIGEN_ALWAYS_INLINE RhsPartials<T> CartPoleRhsPartials(const LumpedConstants& c, const T& v, const T& w, const T& s,
                                                       const T& co, const T& u) {
  const T w1 = c.k1 * u - w * w * s - c.k2 * v;
  const T w2 = c.g * s - c.k3 * w;
  const T d = c.b - co * co;
  const T inv_d = 1.0 / d;
  const T n3 = c.a1 * w1 + w2 * co;
  const T n4 = w1 * co + c.a2 * w2;

  // Partial derivatives of w1, w2 and d.
  const T dw1_dth = -w * w * co;
  const double dw1_dv = -c.k2;
  const T dw1_dw = -2.0 * w * s;
  const T dw2_dth = c.g * co;
  const double dw2_dw = -c.k3;
  const T dd_dth = 2.0 * co * s;

  const T dn3_dth = c.a1 * dw1_dth + dw2_dth * co - w2 * s;
  const T dn4_dth = dw1_dth * co - w1 * s + c.a2 * dw2_dth;

  RhsPartials<T> g;
  g.v_theta = (dn3_dth - n3 * inv_d * dd_dth) * inv_d;
  g.v_v = c.a1 * dw1_dv * inv_d;
  g.v_omega = (c.a1 * dw1_dw + co * dw2_dw) * inv_d;
  g.v_u = c.a1 * c.k1 * inv_d;
  g.omega_theta = (dn4_dth - n4 * inv_d * dd_dth) * inv_d;
  g.omega_v = dw1_dv * co * inv_d;
  g.omega_omega = (dw1_dw * co + c.a2 * dw2_dw) * inv_d;
  g.omega_u = co * c.k1 * inv_d;
  return g;
}

inline void CartPoleRhsJacobians(const LumpedConstants& c, const State& x, double s, double co, double u,
                                 State* xdot, StateMatrix* dgdx, State* dgdu) {
  *xdot = CartPoleRhs(c, x, s, co, u);
  const RhsPartials<double> g = CartPoleRhsPartials(c, x[kV], x[kOmega], s, co, u);
  StateMatrix& A = *dgdx;
  A.setZero();
  A(kP, kV) = 1.0;
  A(kTheta, kOmega) = 1.0;
  A(kV, kTheta) = g.v_theta;
  A(kV, kV) = g.v_v;
  A(kV, kOmega) = g.v_omega;
  A(kOmega, kTheta) = g.omega_theta;
  A(kOmega, kV) = g.omega_v;
  A(kOmega, kOmega) = g.omega_omega;
  (*dgdu) << 0.0, 0.0, g.v_u, g.omega_u;
}

}  // namespace nmpc
