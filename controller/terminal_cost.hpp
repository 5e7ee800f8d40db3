#pragma once
// The upright LQR's Riccati matrix, for the NMPC's terminal cost
// (TerminalCost::kLqr in nmpc_config.hpp).
//
// P solves the discrete algebraic Riccati equation of the controller's own
// sample map linearised at upright rest (x = 0, u = 0; A, B through the
// Euler substeps):
//   P = Q + A^T P A - A^T P B (r + B^T P B)^{-1} B^T P A,
// so that x^T P x is the cost of balancing from x for ever with the LQR,
// sum_{k>=0} x_k^T Q x_k + r u_k^2 (x_0's own term included). Computed once
// at construction, by the fixed-point iteration of the finite-horizon
// recursion from P = Q, which converges for a stabilisable (A, B) and
// detectable (A, Q^{1/2}).

#include "controller/euler_model.hpp"

namespace nmpc {

// P for diag(q), q finite and >= 0, and r finite and > 0 (a contract). The
// iteration stops when an update changes no entry by more than
// kRiccatiTolerance of P's largest, or after kMaxRiccatiIterations (it then
// returns the last iterate, which the tests check against the equation).
StateMatrix UprightRiccatiMatrix(const EulerModel& model, const State& q, double r);

// The LQR gain of P (finite; r finite and > 0): u = K x,
// K = -(r + B^T P B)^{-1} B^T P A.
Eigen::RowVector4d UprightLqrGain(const EulerModel& model, const StateMatrix& p, double r);

}  // namespace nmpc
