#include "src/identification_model.hpp"

#include <cmath>

#include "plant/input_error.hpp"

namespace nmpc {

IdentificationModel DeriveIdentificationModel(const PhysicalParameters& p, const CoulombSmoothing& smoothing) {
  for (const double v : {smoothing.cart_velocity_m_per_s, smoothing.pivot_rate_rad_per_s}) {
    if (!(std::isfinite(v) && v > 0.0)) throw InputError({}, "Coulomb friction's smoothing velocity must be > 0");
  }
  IdentificationModel m;
  m.eq17 = DeriveLumpedConstants(p);
  const RigidDriveModel d = DeriveRigidDriveModel(p);
  const double ml = d.pendulum_mass_kg * d.com_distance_m;
  m.kc = p.cart.coulomb_friction_N / ml;
  m.kp = p.pendulum.coulomb_friction_Nm / ml;
  m.smoothing = smoothing;
  return m;
}

State IdentificationRhs(const IdentificationModel& m, const State& x, double u) {
  const LumpedConstants& c = m.eq17;
  const double s = std::sin(x[kTheta]);
  const double co = std::cos(x[kTheta]);
  const double v = x[kV];
  const double w = x[kOmega];
  // The same operations in the same order as CartPoleRhs, the friction terms
  // last: with kc = kp = 0 each subtracts an exact 0.
  const double w1 = c.k1 * u - w * w * s - c.k2 * v - m.kc * std::tanh(v / m.smoothing.cart_velocity_m_per_s);
  const double w2 = c.g * s - c.k3 * w - m.kp * std::tanh(w / m.smoothing.pivot_rate_rad_per_s);
  const double inv_d = 1.0 / (c.b - co * co);
  State xdot;
  xdot << v, w, (c.a1 * w1 + w2 * co) * inv_d, (w1 * co + c.a2 * w2) * inv_d;
  return xdot;
}

}  // namespace nmpc
