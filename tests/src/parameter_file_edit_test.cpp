// The parameter keys' table (src/parameter_keys.cpp) against the loader:
// each key's slot is the one the loader fills from that key; and the edited
// parameter file (src/parameter_file_edit.cpp) against the loader and the
// original text: the new values read back exactly, every other line kept.

#include <gtest/gtest.h>

#include <fmt/format.h>

#include "src/parameter_file_edit.hpp"
#include "src/parameter_keys.hpp"

namespace nmpc {
namespace {

std::string Doc(const std::string& dotted, double v) {
  const size_t dot = dotted.find('.');
  if (dot == std::string::npos) return fmt::format("{}: {}\n", dotted, v);
  return fmt::format("{}:\n  {}: {}\n", dotted.substr(0, dot), dotted.substr(dot + 1), v);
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
