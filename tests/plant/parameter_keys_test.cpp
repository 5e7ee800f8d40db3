// The parameter keys' table (plant/parameter_keys.cpp), through which the
// loader reads the numeric keys: each key names the member its name says
// (against a list spelled out here), no two share a member, and the loader
// fills each key's member from that key alone.

#include "plant/parameter_keys.hpp"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <utility>
#include <vector>

namespace nmpc {
namespace {

std::string Doc(const std::string& dotted, double v) {
  const size_t dot = dotted.find('.');
  if (dot == std::string::npos) return fmt::format("{}: {}\n", dotted, v);
  return fmt::format("{}:\n  {}: {}\n", dotted.substr(0, dot), dotted.substr(dot + 1), v);
}

TEST(ParameterKeys, EachNamesTheMemberItsNameSays) {
  PhysicalParameters p;
  const std::vector<std::pair<const char*, const double*>> members = {
      {"gravity_m_per_s2", &p.gravity_m_per_s2},
      {"cart.mass_kg", &p.cart.mass_kg},
      {"cart.viscous_friction_Ns_per_m", &p.cart.viscous_friction_Ns_per_m},
      {"cart.coulomb_friction_N", &p.cart.coulomb_friction_N},
      {"pendulum.rod_length_m", &p.pendulum.rod_length_m},
      {"pendulum.rod_mass_kg", &p.pendulum.rod_mass_kg},
      {"pendulum.tip_mass_kg", &p.pendulum.tip_mass_kg},
      {"pendulum.viscous_friction_Nms_per_rad", &p.pendulum.viscous_friction_Nms_per_rad},
      {"pendulum.coulomb_friction_Nm", &p.pendulum.coulomb_friction_Nm},
      {"motor.resistance_ohm", &p.motor.resistance_ohm},
      {"motor.inductance_H", &p.motor.inductance_H},
      {"motor.torque_constant_Nm_per_A", &p.motor.torque_constant_Nm_per_A},
      {"motor.back_emf_constant_Vs_per_rad", &p.motor.back_emf_constant_Vs_per_rad},
      {"motor.rotor_inertia_kgm2", &p.motor.rotor_inertia_kgm2},
      {"drive.supply_voltage_V", &p.drive.supply_voltage_V},
      {"drive.pulley_radius_m", &p.drive.pulley_radius_m},
      {"drive.belt_stiffness_N_per_m", &p.drive.belt_stiffness_N_per_m},
      {"drive.belt_damping_Ns_per_m", &p.drive.belt_damping_Ns_per_m},
      {"rail.end_stop_m", &p.rail.end_stop_m},
      {"rail.restitution", &p.rail.restitution},
  };
  EXPECT_EQ(NumericParameterKeys().size(), members.size());
  for (const auto& [name, member] : members) {
    const ParameterKey* k = FindParameterKey(name);
    ASSERT_NE(k, nullptr) << name;
    EXPECT_EQ(&k->at(p), member) << name;
  }
}

TEST(ParameterKeys, EachPointsAtTheSlotTheLoaderFills) {
  const PhysicalParameters defaults;
  EXPECT_EQ(NumericParameterKeys().size(), 20u);
  for (const ParameterKey& k : NumericParameterKeys()) {
    // A value the range accepts and no default has.
    const double v = k.range.hi <= 1.0 ? 0.4321 : ValueOf(k, defaults) * 1.37 + 0.011;
    const PhysicalParameters p = ParsePhysicalParameters(Doc(k.name, v), "t.yaml");
    EXPECT_EQ(ValueOf(k, p), v) << k.name;
    for (const ParameterKey& other : NumericParameterKeys()) {
      if (&other != &k) {
        EXPECT_EQ(ValueOf(other, p), ValueOf(other, defaults)) << k.name << " moved " << other.name;
      }
    }
  }
  EXPECT_EQ(FindParameterKey("encoders.cart_counts_per_rev"), nullptr);
  EXPECT_EQ(FindParameterKey("cart.nonsense"), nullptr);
}

}  // namespace
}  // namespace nmpc
