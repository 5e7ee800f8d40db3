// libFuzzer target for the scenario loader (scenarios/README.md), built and
// run by scripts/fuzz.sh with ASan and UBSan from the repository's root, so
// that `plant.parameters: params/rig.yaml` names the shipped parameter file.
//
// For any text: ParseScenario either returns a scenario or throws
// InputError, nothing else; and a scenario it accepts resolves
// (ResolvedScenarioYaml) to a document that loads again and resolves to
// the same text: the run folder's scenario.yaml reproduces the run.

#include <cstdint>
#include <cstdlib>
#include <string>

#include "plant/input_error.hpp"
#include "src/scenario.hpp"

namespace {

void Check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nmpc::Scenario sc;
  try {
    sc = nmpc::ParseScenario(text, "scenarios/fuzz.yaml");
  } catch (const nmpc::InputError&) {
    return 0;
  }
  const std::string resolved = nmpc::ResolvedScenarioYaml(sc);
  const nmpc::Scenario again = nmpc::ParseScenario(resolved, "scenarios/fuzz.yaml");
  Check(nmpc::ResolvedScenarioYaml(again) == resolved);
  return 0;
}
