#pragma once
// State estimation by the paper's finite differences (19):
//   v_k = (p_k - p_{k-1}) / Delta,  omega_k = (theta_k - theta_{k-1}) / Delta.
// The angle handed to the controller is wrapped to (-pi, pi], so that the
// NMPC never tries to unwind whole turns; the angular difference is wrapped
// too, so a measurement that wraps (or one that counts whole turns) gives no
// velocity spike as long as |omega| Delta < pi.

#include "plant/angle.hpp"  // WrapAngle, which Update applies
#include "plant/cartpole_ode.hpp"

namespace nmpc {

class StateEstimator {
 public:
  // sample_s finite and > 0 (a contract).
  explicit StateEstimator(double sample_s);
  void Reset() { has_previous_ = false; }
  // First call after Reset: velocities are zero (the rig starts at rest).
  // dt is the time since the previous frame (a lost frame makes it 2 Delta);
  // dt <= 0 means the nominal Delta.
  State Update(double p, double theta, double dt = 0.0);

 private:
  double sample_s_;
  bool has_previous_ = false;
  double p_prev_ = 0.0, theta_prev_ = 0.0;
};

}  // namespace nmpc
