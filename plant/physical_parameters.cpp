#include "plant/physical_parameters.hpp"

#include <array>
#include <string_view>

#include <fmt/format.h>

#include "plant/lumped_constants.hpp"
#include "plant/parameter_keys.hpp"
#include "plant/yaml_reader.hpp"

namespace nmpc {
namespace {

// The file's sections in the order they are read. The numeric keys come
// from NumericParameterKeys(); `encoders` holds the two integer resolutions,
// which are not among them.
constexpr std::array<std::string_view, 6> kSections = {"cart", "pendulum", "motor", "drive", "encoders", "rail"};

// Reads, through `r`, every numeric key of `section` ("" for the top level),
// in the table's order.
void ReadNumbers(MapReader& r, std::string_view section, PhysicalParameters& p) {
  for (const ParameterKey& k : NumericParameterKeys()) {
    const std::string_view name = k.name;
    const size_t dot = name.find('.');
    const std::string_view in = dot == std::string_view::npos ? std::string_view() : name.substr(0, dot);
    if (in != section) continue;
    double& slot = k.at(p);
    slot = r.Number(std::string(dot == std::string_view::npos ? name : name.substr(dot + 1)), slot, k.range);
  }
}

// Every complaint about the file at once (yaml_reader.hpp).
PhysicalParameters Parse(const YAML::Node& root, const std::string& file) {
  PhysicalParameters p;
  Diagnostics diagnostics;
  MapReader top(root, file, "", nullptr, &diagnostics);
  ReadNumbers(top, "", p);
  for (const std::string_view section : kSections) {
    const std::string key(section);
    if (!top.Has(key)) continue;
    MapReader r = top.Child(key);
    ReadNumbers(r, section, p);
    if (section == "encoders") {
      EncoderParameters& c = p.encoders;
      c.cart_counts_per_rev = r.Integer("cart_counts_per_rev", c.cart_counts_per_rev, 4, 1 << 24);
      c.pendulum_counts_per_rev = r.Integer("pendulum_counts_per_rev", c.pendulum_counts_per_rev, 4, 1 << 24);
    }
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
