// libFuzzer target for the parameter-file loader (docs/parameters.md),
// built and run by scripts/fuzz.sh with ASan and UBSan.
//
// For any text: ParsePhysicalParameters either returns parameters or
// throws InputError, nothing else; and parameters it accepts give finite
// lumped constants of eq. (17) with b > 1 (the derivation's own contract),
// or an InputError naming the parameter.

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "plant/input_error.hpp"
#include "plant/lumped_constants.hpp"
#include "plant/physical_parameters.hpp"

namespace {

void Check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nmpc::PhysicalParameters p;
  try {
    p = nmpc::ParsePhysicalParameters(text, "fuzz.yaml");
  } catch (const nmpc::InputError&) {
    return 0;
  }
  try {
    const nmpc::LumpedConstants c = nmpc::DeriveLumpedConstants(p);
    for (double v : {c.a1, c.a2, c.b, c.k1, c.k2, c.k3, c.g}) Check(std::isfinite(v));
    Check(c.b > 1.0);
  } catch (const nmpc::InputError&) {
  }
  return 0;
}
