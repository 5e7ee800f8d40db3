#include "plant/physical_parameters.hpp"

#include <fmt/format.h>

#include "plant/lumped_constants.hpp"
#include "plant/yaml_reader.hpp"

namespace nmpc {
namespace {


// Every complaint about the file at once (yaml_reader.hpp).
PhysicalParameters Parse(const YAML::Node& root, const std::string& file) {
  PhysicalParameters p;
  Diagnostics diagnostics;
  MapReader top(root, file, "", nullptr, &diagnostics);
  p.gravity_m_per_s2 = top.Number("gravity_m_per_s2", p.gravity_m_per_s2, Range::Positive());

  if (top.Has("cart")) {
    MapReader r = top.Child("cart");
    CartParameters& c = p.cart;
    c.mass_kg = r.Number("mass_kg", c.mass_kg, Range::Positive());
    c.viscous_friction_Ns_per_m =
        r.Number("viscous_friction_Ns_per_m", c.viscous_friction_Ns_per_m, Range::NonNegative());
    c.coulomb_friction_N = r.Number("coulomb_friction_N", c.coulomb_friction_N, Range::NonNegative());
    r.Finish();
  }
  if (top.Has("pendulum")) {
    MapReader r = top.Child("pendulum");
    PendulumParameters& c = p.pendulum;
    c.rod_length_m = r.Number("rod_length_m", c.rod_length_m, Range::Positive());
    c.rod_mass_kg = r.Number("rod_mass_kg", c.rod_mass_kg, Range::Positive());
    c.tip_mass_kg = r.Number("tip_mass_kg", c.tip_mass_kg, Range::NonNegative());
    c.viscous_friction_Nms_per_rad = r.Number("viscous_friction_Nms_per_rad",
                                              c.viscous_friction_Nms_per_rad, Range::NonNegative());
    c.coulomb_friction_Nm = r.Number("coulomb_friction_Nm", c.coulomb_friction_Nm, Range::NonNegative());
    r.Finish();
  }
  if (top.Has("motor")) {
    MapReader r = top.Child("motor");
    MotorParameters& c = p.motor;
    c.resistance_ohm = r.Number("resistance_ohm", c.resistance_ohm, Range::Positive());
    c.inductance_H = r.Number("inductance_H", c.inductance_H, Range::NonNegative());
    c.torque_constant_Nm_per_A =
        r.Number("torque_constant_Nm_per_A", c.torque_constant_Nm_per_A, Range::Positive());
    c.back_emf_constant_Vs_per_rad =
        r.Number("back_emf_constant_Vs_per_rad", c.back_emf_constant_Vs_per_rad, Range::Positive());
    c.rotor_inertia_kgm2 = r.Number("rotor_inertia_kgm2", c.rotor_inertia_kgm2, Range::Positive());
    r.Finish();
  }
  if (top.Has("drive")) {
    MapReader r = top.Child("drive");
    DriveParameters& c = p.drive;
    c.supply_voltage_V = r.Number("supply_voltage_V", c.supply_voltage_V, Range::Positive());
    c.pulley_radius_m = r.Number("pulley_radius_m", c.pulley_radius_m, Range::Positive());
    c.belt_stiffness_N_per_m =
        r.Number("belt_stiffness_N_per_m", c.belt_stiffness_N_per_m, Range::Positive());
    c.belt_damping_Ns_per_m =
        r.Number("belt_damping_Ns_per_m", c.belt_damping_Ns_per_m, Range::NonNegative());
    r.Finish();
  }
  if (top.Has("encoders")) {
    MapReader r = top.Child("encoders");
    EncoderParameters& c = p.encoders;
    c.cart_counts_per_rev = r.Integer("cart_counts_per_rev", c.cart_counts_per_rev, 4, 1 << 24);
    c.pendulum_counts_per_rev =
        r.Integer("pendulum_counts_per_rev", c.pendulum_counts_per_rev, 4, 1 << 24);
    r.Finish();
  }
  if (top.Has("rail")) {
    MapReader r = top.Child("rail");
    RailParameters& c = p.rail;
    c.end_stop_m = r.Number("end_stop_m", c.end_stop_m, Range::Positive());
    c.restitution = r.Number("restitution", c.restitution, Range::Closed(0.0, 1.0));
    r.Finish();
  }
  top.Finish();
  diagnostics.ThrowIfAny();

  // Derived-quantity checks need the whole set; report them at the section
  // whose values are to blame.
  try {
    (void)DeriveLumpedConstants(p);
  } catch (const InputError& e) {
    const SourceLocation where =
        top.Has("pendulum") ? top.LocationOfKey("pendulum") : top.location();
    throw InputError(where, e.detail());
  }
  return p;
}

}  // namespace

PhysicalParameters LoadPhysicalParameters(const std::string& path) {
  return Parse(LoadYamlFile(path), path);
}

PhysicalParameters ParsePhysicalParameters(const std::string& yaml_text, const std::string& name) {
  return Parse(LoadYamlString(yaml_text, name), name);
}

}  // namespace nmpc
