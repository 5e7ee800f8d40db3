// libFuzzer target for `--set KEY.PATH=VALUE` overrides, built and run by
// scripts/fuzz.sh with ASan and UBSan from the repository's root.
//
// Each line of the input is one override, split at its first '=' as
// `testbench run` splits them (a line without one, or starting with one,
// is refused before loading, so it is skipped here), applied to
// scenarios/tip_disturbance.yaml. For any overrides: the loader returns a
// scenario or throws InputError, nothing else; and an accepted scenario's
// resolved text loads again to the same text.

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "plant/input_error.hpp"
#include "src/scenario.hpp"

namespace {

constexpr const char* kBase = "scenarios/tip_disturbance.yaml";

void Check(bool ok) {
  if (!ok) std::abort();
}

const std::string& BaseText() {
  static const std::string text = [] {
    std::ifstream in(kBase, std::ios::binary);
    Check(static_cast<bool>(in));
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }();
  return text;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  std::vector<nmpc::SetOverride> sets;
  std::istringstream lines(input);
  for (std::string line; std::getline(lines, line);) {
    const size_t eq = line.find('=');
    if (eq == std::string::npos || eq == 0) continue;
    sets.push_back({line.substr(0, eq), line.substr(eq + 1)});
  }
  nmpc::Scenario sc;
  try {
    sc = nmpc::ParseScenario(BaseText(), kBase, sets);
  } catch (const nmpc::InputError&) {
    return 0;
  }
  const std::string resolved = nmpc::ResolvedScenarioYaml(sc);
  const nmpc::Scenario again = nmpc::ParseScenario(resolved, kBase);
  Check(nmpc::ResolvedScenarioYaml(again) == resolved);
  return 0;
}
