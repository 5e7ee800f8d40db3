#pragma once
// The model `testbench identify` fits (docs/identify.md, "Model"): the
// controller's eq. (17) plus Coulomb friction on the cart and at the pivot,
// which eq. (17) leaves out and every rig has. Each is smoothed as
// F_c tanh(v / v_s): a sign function would make the simulation error
// non-differentiable in the parameters and the initial state (the fit
// differentiates it numerically) and stiffen RK4 without bound. The
// controller keeps eq. (17) itself (plant/cartpole_ode.hpp); this model is
// for identification only.
//
// A force F on the cart enters eq. (17)'s w1 as F / (m_p l_c), a torque T
// at the pivot its w2 as T / (m_p l_c) (docs/model.md), so that
//   w1 = k1 u - w^2 sin th - k2 v - kc tanh(v / v_s),
//   w2 = g sin th - k3 w - kp tanh(w / w_s),
// kc = F_c / (m_p l_c), kp = T_c / (m_p l_c); with F_c = T_c = 0 this is
// eq. (17) to the bit.

#include "plant/bullet_plant.hpp"
#include "plant/cartpole_ode.hpp"
#include "plant/lumped_constants.hpp"
#include "plant/physical_parameters.hpp"

namespace nmpc {

// The velocities below which the Coulomb terms fade linearly. The Bullet
// plant's own (plant/bullet_plant.hpp), so that on that plant the model's
// friction law is the plant's; on a rig they are small against the
// excitation's speeds (docs/identify.md gives the reasoning).
struct CoulombSmoothing {
  double cart_velocity_m_per_s = BulletPlantOptions{}.coulomb_velocity_scale_m_per_s;  // v_s
  double pivot_rate_rad_per_s = BulletPlantOptions{}.coulomb_rate_scale_rad_per_s;     // w_s
};

struct IdentificationModel {
  LumpedConstants eq17;
  double kc = 0.0;  // [m/s^2] cart Coulomb friction F_c / (m_p l_c)
  double kp = 0.0;  // [m/s^2] pivot Coulomb friction T_c / (m_p l_c)
  CoulombSmoothing smoothing;
};

// Throws InputError as DeriveLumpedConstants does, and for a smoothing
// velocity that is not finite and positive.
IdentificationModel DeriveIdentificationModel(const PhysicalParameters& p, const CoulombSmoothing& smoothing);

// xdot = g(x, u) of the identification model.
State IdentificationRhs(const IdentificationModel& m, const State& x, double u);

}  // namespace nmpc
