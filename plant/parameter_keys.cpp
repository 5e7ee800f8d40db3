#include "plant/parameter_keys.hpp"

namespace nmpc {

const std::vector<ParameterKey>& NumericParameterKeys() {
  using P = PhysicalParameters;
  const Range pos = Range::Positive(), nonneg = Range::NonNegative();
  static const std::vector<ParameterKey> keys = {
      {"gravity_m_per_s2", [](P& p) -> double& { return p.gravity_m_per_s2; }, pos},
      {"cart.mass_kg", [](P& p) -> double& { return p.cart.mass_kg; }, pos},
      {"cart.viscous_friction_Ns_per_m", [](P& p) -> double& { return p.cart.viscous_friction_Ns_per_m; }, nonneg},
      {"cart.coulomb_friction_N", [](P& p) -> double& { return p.cart.coulomb_friction_N; }, nonneg},
      {"pendulum.rod_length_m", [](P& p) -> double& { return p.pendulum.rod_length_m; }, pos},
      {"pendulum.rod_mass_kg", [](P& p) -> double& { return p.pendulum.rod_mass_kg; }, pos},
      {"pendulum.tip_mass_kg", [](P& p) -> double& { return p.pendulum.tip_mass_kg; }, nonneg},
      {"pendulum.viscous_friction_Nms_per_rad",
       [](P& p) -> double& { return p.pendulum.viscous_friction_Nms_per_rad; }, nonneg},
      {"pendulum.coulomb_friction_Nm", [](P& p) -> double& { return p.pendulum.coulomb_friction_Nm; }, nonneg},
      {"motor.resistance_ohm", [](P& p) -> double& { return p.motor.resistance_ohm; }, pos},
      {"motor.inductance_H", [](P& p) -> double& { return p.motor.inductance_H; }, nonneg},
      {"motor.torque_constant_Nm_per_A", [](P& p) -> double& { return p.motor.torque_constant_Nm_per_A; }, pos},
      {"motor.back_emf_constant_Vs_per_rad",
       [](P& p) -> double& { return p.motor.back_emf_constant_Vs_per_rad; }, pos},
      {"motor.rotor_inertia_kgm2", [](P& p) -> double& { return p.motor.rotor_inertia_kgm2; }, pos},
      {"drive.supply_voltage_V", [](P& p) -> double& { return p.drive.supply_voltage_V; }, pos},
      {"drive.pulley_radius_m", [](P& p) -> double& { return p.drive.pulley_radius_m; }, pos},
      {"drive.belt_stiffness_N_per_m", [](P& p) -> double& { return p.drive.belt_stiffness_N_per_m; }, pos},
      {"drive.belt_damping_Ns_per_m", [](P& p) -> double& { return p.drive.belt_damping_Ns_per_m; }, nonneg},
      {"rail.end_stop_m", [](P& p) -> double& { return p.rail.end_stop_m; }, pos},
      {"rail.restitution", [](P& p) -> double& { return p.rail.restitution; }, Range::Closed(0.0, 1.0)},
  };
  return keys;
}

const ParameterKey* FindParameterKey(const std::string& name) {
  for (const ParameterKey& k : NumericParameterKeys())
    if (name == k.name) return &k;
  return nullptr;
}

double ValueOf(const ParameterKey& key, const PhysicalParameters& p) {
  PhysicalParameters copy = p;
  return key.at(copy);
}

}  // namespace nmpc
