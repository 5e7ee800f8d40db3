#pragma once
// The numeric keys of a parameter file (docs/parameters.md) by their dotted
// names, with where each lives in PhysicalParameters and the range it must
// lie in: the one table that the loader (plant/physical_parameters.cpp)
// reads them through and that `testbench identify --free` may name. The two
// encoder resolutions are integers and are not among them.

#include <string>
#include <vector>

#include "plant/physical_parameters.hpp"
#include "plant/yaml_reader.hpp"

namespace nmpc {

struct ParameterKey {
  const char* name;  // "pendulum.rod_mass_kg"; top-level keys have no dot
  double& (*at)(PhysicalParameters& p);
  Range range;  // the loader refuses a value outside it
};

const std::vector<ParameterKey>& NumericParameterKeys();
// nullptr when `name` is not one of them.
const ParameterKey* FindParameterKey(const std::string& name);
double ValueOf(const ParameterKey& key, const PhysicalParameters& p);

}  // namespace nmpc
