// The edited parameter file (src/parameter_file_edit.cpp) against the
// loader and the original text: the new values read back exactly, every
// other line kept.

#include <gtest/gtest.h>

#include "src/parameter_file_edit.hpp"

namespace nmpc {
namespace {

const char* kFile =
    "# A rig.\n"
    "gravity_m_per_s2: 9.81\n"
    "\n"
    "cart:\n"
    "  mass_kg: 1.0   # the carriage\n"
    "  viscous_friction_Ns_per_m: 0.6\n"
    "\n"
    "# The pendulum.\n"
    "pendulum:\n"
    "  rod_mass_kg: 0.12\n";

TEST(ParameterFileEdit, ReplacesValuesInPlaceAndAddsMissingKeys) {
  const ParameterFileEdit e = EditParameterFile(
      kFile, "rig.yaml",
      {{"cart.viscous_friction_Ns_per_m", 0.912345678901234}, {"cart.mass_kg", 1.25},
       {"pendulum.tip_mass_kg", 0.031}, {"motor.torque_constant_Nm_per_A", 0.054}},
      {"Identified.", ""});
  EXPECT_FALSE(e.rewritten);
  EXPECT_EQ(e.text,
            "# Identified.\n"
            "#\n"
            "# A rig.\n"
            "gravity_m_per_s2: 9.81\n"
            "\n"
            "cart:\n"
            "  mass_kg: 1.25   # the carriage\n"
            "  viscous_friction_Ns_per_m: 0.912345678901234\n"
            "\n"
            "# The pendulum.\n"
            "pendulum:\n"
            "  rod_mass_kg: 0.12\n"
            "  tip_mass_kg: 0.031\n"
            "\n"
            "motor:\n"
            "  torque_constant_Nm_per_A: 0.054\n");
  const PhysicalParameters p = ParsePhysicalParameters(e.text, "out.yaml");
  EXPECT_EQ(p.cart.viscous_friction_Ns_per_m, 0.912345678901234);
  EXPECT_EQ(p.motor.torque_constant_Nm_per_A, 0.054);
}

TEST(ParameterFileEdit, FallsBackToTheWholeSetForALayoutItCannotEdit) {
  const ParameterFileEdit e =
      EditParameterFile("cart: {mass_kg: 1.1}\n", "flow.yaml", {{"cart.viscous_friction_Ns_per_m", 0.7}}, {});
  EXPECT_TRUE(e.rewritten);
  const PhysicalParameters p = ParsePhysicalParameters(e.text, "out.yaml");
  EXPECT_EQ(p.cart.mass_kg, 1.1);
  EXPECT_EQ(p.cart.viscous_friction_Ns_per_m, 0.7);
  const PhysicalParameters defaults;
  EXPECT_EQ(p.pendulum.rod_mass_kg, defaults.pendulum.rod_mass_kg);
}

}  // namespace
}  // namespace nmpc
