// Bad scenario and parameter files: each gives FILE:LINE:COL and what is wrong.

#include "src/scenario.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include <fmt/format.h>

namespace nmpc {
namespace {

namespace fs = std::filesystem;

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("nmpc_scenario_test_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
  std::string Write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name) << text;
    return (path / name).string();
  }
};

std::string ErrorOf(const std::string& file) {
  try {
    LoadScenario(file);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

const char* kParams = "cart:\n  mass_kg: 1.0\n";

std::string ErrorOfSet(const std::string& key, const std::string& value) {
  try {
    LoadScenario("scenarios/swing_up.yaml", {{key, value}});
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Scenario, LoadsTheShippedSwingUp) {
  const Scenario sc = LoadScenario("scenarios/reference_swing_up.yaml");
  EXPECT_EQ(sc.plant_model, "reference");
  EXPECT_DOUBLE_EQ(sc.duration_s, 10.0);
  EXPECT_NEAR(sc.initial_state[kTheta], M_PI, 1e-15);
  EXPECT_EQ(sc.controller.horizon, 60);
}

TEST(Scenario, BadInputNamesFileLineAndColumn) {
  TempDir d;
  d.Write("p.yaml", kParams);
  struct Bad {
    const char* text;
    const char* expected;
  } cases[] = {
      {"plant: {model: reference, parameters: p.yaml}\nduraton_s: 3\n", "s.yaml:2:1: unknown key 'duraton_s'"},
      {"plant: {model: reference, parameters: p.yaml}\nduration_s: -1\n", "s.yaml:2:13: 'duration_s' = -1 is out of range"},
      {"plant: {model: reference, parameters: p.yaml}\nduration_s: .nan\n", "s.yaml:2:13: 'duration_s' must be finite"},
      {"plant: {model: reference, parameters: p.yaml}\nduration_s: ten\n", "s.yaml:2:13: 'duration_s' must be a number"},
      {"plant: {model: reference, parameters: p.yaml}\nduration_s: 2\nduration_s: 3\n", "s.yaml:3:1: duplicate key 'duration_s'"},
      {"plant: {model: mujoco, parameters: p.yaml}\n", "s.yaml:1:16: 'plant.model' = 'mujoco' is not one of"},
      {"plant: {model: reference, parameters: missing.yaml}\n", "s.yaml:1:39: parameter file"},
      {"plant: {model: reference, parameters: p.yaml}\ncontroller:\n  q: [1, 2]\n", "s.yaml:3:6: 'controller.q' must be a list of 4"},
      {"plant: {model: reference, parameters: p.yaml}\ncontroller:\n  warm_start: closed_loop\n",
       "s.yaml:3:15: 'controller.warm_start' = 'closed_loop' is not one of"},
      {"plant: [1, 2\n", "s.yaml:"},
  };
  for (const Bad& b : cases) {
    const std::string msg = ErrorOf(d.Write("s.yaml", b.text));
    EXPECT_NE(msg.find(b.expected), std::string::npos) << "got: " << msg << "\nwanted: " << b.expected;
  }
}

// A cart push goes along the rail: 'towards', or the sign of direction_deg's
// cosine; the resolved file names it by 'towards' and reads back the same.
TEST(Scenario, CartPushTakesTowardsOrTheSignOfDirectionDeg) {
  TempDir d;
  d.Write("p.yaml", kParams);
  struct Case {
    const char* keys;
    int sign;
  } cases[] = {{"", 1}, {", towards: +x", 1}, {", towards: -x", -1}, {", direction_deg: 180", -1},
               {", direction_deg: 0", 1}, {", direction_deg: -100", -1}, {", direction_deg: 89", 1}};
  for (const Case& c : cases) {
    const std::string file = d.Write(
        "s.yaml", std::string("plant: {model: bullet, parameters: p.yaml}\nevents:\n  - {type: cart_push, t_s: 1, "
                              "force_N: 2, duration_s: 0.1") + c.keys + "}\n");
    const Scenario sc = LoadScenario(file);
    ASSERT_EQ(sc.events.size(), 1u);
    EXPECT_EQ(sc.events[0].sign, c.sign) << c.keys;
    const std::string resolved = ResolvedScenarioYaml(sc);
    EXPECT_NE(resolved.find(c.sign > 0 ? "towards: +x" : "towards: -x"), std::string::npos) << resolved;
    EXPECT_EQ(LoadScenario(d.Write("r.yaml", resolved)).events[0].sign, c.sign) << c.keys;
  }
  const std::string both = d.Write("s.yaml", "plant: {model: bullet, parameters: p.yaml}\nevents:\n"
                                             "  - {type: cart_push, t_s: 1, force_N: 2, duration_s: 0.1, towards: +x, direction_deg: 0}\n");
  EXPECT_NE(ErrorOf(both).find("s.yaml:3:69: "), std::string::npos) << ErrorOf(both);
  EXPECT_NE(ErrorOf(both).find("give 'towards' or 'direction_deg', not both"), std::string::npos);
  const std::string bad = d.Write("s.yaml", "plant: {model: bullet, parameters: p.yaml}\nevents:\n"
                                            "  - {type: cart_push, t_s: 1, force_N: 2, duration_s: 0.1, towards: up}\n");
  EXPECT_NE(ErrorOf(bad).find("'events[0].towards' = 'up' is not one of: +x, -x"), std::string::npos) << ErrorOf(bad);
}

// A small u_max with the EKF's default bias bound: what the loader accepts,
// its resolved scenario.yaml (every key written out) loads again; the bound
// is refused only where it is used, with the EKF. (Found by the scenario
// fuzzer: the bound's range was tied to u_max, so the resolved file of an
// accepted scenario was refused.)
TEST(Scenario, ResolvedFileOfASmallUMaxLoadsAgain) {
  TempDir d;
  d.Write("p.yaml", kParams);
  // With the finite differences: the EKF's default ekf_bias_max (0.15)
  // is refused below, and the resolved file writes it out all the same.
  const Scenario sc = LoadScenario(d.Write("s.yaml", "plant: {model: bullet, parameters: p.yaml}\n"
                                                      "controller:\n  u_max: 0.1\n  estimator: finite_difference\n"));
  const std::string resolved = ResolvedScenarioYaml(sc);
  EXPECT_EQ(ResolvedScenarioYaml(LoadScenario(d.Write("r.yaml", resolved))), resolved);
  const std::string ekf = d.Write("s.yaml", "plant: {model: bullet, parameters: p.yaml}\n"
                                            "controller:\n  u_max: 0.1\n  estimator: ekf\n");
  EXPECT_NE(ErrorOf(ekf).find("s.yaml:3:3: "), std::string::npos) << ErrorOf(ekf);  // the controller section
  EXPECT_NE(ErrorOf(ekf).find("bias_max outside [0, u_max)"), std::string::npos) << ErrorOf(ekf);
}

// scenarios/README.md's key reference is the loader's own: the text between
// the markers is what ScenarioKeyReference prints (`testbench keys`).
TEST(Scenario, ReadmeKeyReferenceIsTheLoadersTables) {
  std::ifstream in("scenarios/README.md");
  ASSERT_TRUE(in) << "run from the source folder";
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string begin = "<!-- keys:begin -->", end = "<!-- keys:end -->";
  const size_t a = text.find(begin), b = text.find(end);
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  EXPECT_EQ(text.substr(a + begin.size(), b - a - begin.size()), ScenarioKeyReference() + "\n")
      << "scenarios/README.md is out of date: put `./build/src/testbench keys` between the markers";
}

// Every controller range the reference gives agrees with the controller's
// own validation (ValidateNmpcConfig): a closed bound loads, an open bound
// is refused at the key itself.
TEST(Scenario, ControllerRangesAgreeWithTheController) {
  const std::string ref = ScenarioKeyReference();
  const size_t from = ref.find("## `controller`"), to = ref.find("## `timing`");
  std::istringstream rows(ref.substr(from, to - from));
  std::string row;
  int bounds = 0;
  TempDir d;
  const std::string base = d.Write(
      "s.yaml", "plant: {model: reference, parameters: " + fs::absolute("scenarios/params/rig.yaml").string() + "}\n");
  auto load = [&base](const std::string& key, const std::string& value) -> std::string {
    try {
      LoadScenario(base, {{"controller." + key, value}});
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  while (std::getline(rows, row)) {
    if (row.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    for (size_t at = 1; at < row.size();) {
      const size_t next = row.find(" | ", at);
      cells.push_back(row.substr(at + (row[at] == ' ' ? 1 : 0), next == std::string::npos ? std::string::npos : next - at - 1));
      if (next == std::string::npos) break;
      at = next + 2;
    }
    ASSERT_GE(cells.size(), 5u) << row;
    const std::string key = cells[0].substr(1, cells[0].size() - 2);
    if (cells[1] != "number" && cells[1] != "integer") continue;
    std::string range = cells[4].substr(0, cells[4].find(';'));
    auto number = [](std::string t) {
      if (t == "π") return fmt::format("{:.17g}", std::numbers::pi);
      if (t == "sample_s") return std::string("0.025");
      if (t == "u_max") return std::string("0.5");
      return t;
    };
    auto check = [&](const std::string& value, bool open) {
      const std::string msg = load(key, value);
      if (open) {
        EXPECT_NE(msg.find("'controller." + key + "' = " + value + " is out of range"), std::string::npos)
            << key << " = " << value << ": " << msg;
      } else {
        EXPECT_EQ(msg, "") << key << " = " << value;
      }
      ++bounds;
    };
    if (range.rfind("> ", 0) == 0 || range.rfind("≥ ", 0) == 0) {
      check(number(range.substr(range.find(' ') + 1)), range[0] == '>');
    } else if (range.front() == '[' || range.front() == '(') {
      const size_t comma = range.find(", ");
      check(number(range.substr(1, comma - 1)), range.front() == '(');
      check(number(range.substr(comma + 2, range.size() - comma - 3)), range.back() == ')');
    } else {
      ADD_FAILURE() << key << ": no range in " << row;
    }
  }
  EXPECT_GE(bounds, 20);
}

TEST(Scenario, BadParameterFileIsReportedInThatFile) {
  TempDir d;
  d.Write("p.yaml", "cart:\n  mass_kg: 1.0\npendulum:\n  rod_length_m: 0\n");
  const std::string msg = ErrorOf(d.Write("s.yaml", "plant: {model: reference, parameters: p.yaml}\n"));
  EXPECT_NE(msg.find("p.yaml:4:17: 'pendulum.rod_length_m' = 0 is out of range"), std::string::npos) << msg;
}

// Every error at once, in file order, those of the parameter file it names
// after the scenario's own: the example of a misspelt key before a
// missing section, a bad choice with its nearest value, an event whose type
// is unknown (its other keys not judged against another type's), a good
// event's unknown key, two overrides, and a --set whose value is bad.
TEST(Scenario, EveryErrorOfAFileAtOnceInFileOrder) {
  TempDir d;
  d.Write("p.yaml", "cart:\n  mas_kg: 1.0\npendulum:\n  rod_length_m: -1\n");
  const std::string text =
      "controler:\n"                                // 1
      "  horizon: 60\n"                             // 2
      "plant: {model: bulet, parameters: p.yaml}\n"  // 3
      "events:\n"                                   // 4
      "  - {type: earthquake, t_s: 1, magnitude: 9}\n"
      "  - {type: set_point, t_s: 1, p_m: 0.1, p_n: 2}\n"
      "expect:\n"                                   // 7
      "  max_abs_u: -1\n";
  const std::string msg = ErrorOf(d.Write("s.yaml", text));
  const std::string dir = d.path.string() + "/";
  const std::string want = fmt::format(
      "{0}s.yaml:1:1: unknown key 'controler'; did you mean 'controller'?\n"
      "{0}s.yaml:3:16: 'plant.model' = 'bulet' is not one of: bullet, reference; did you mean 'bullet'?\n"
      "{0}s.yaml:5:12: 'events[0].type' = 'earthquake' is not one of: tip_impulse, cart_push, sensor_noise, "
      "encoder_glitch, set_point, blackout, encoder_stuck, measurement_nan, compute_overrun\n"
      "{0}s.yaml:6:41: unknown key 'events[1].p_n'; did you mean 'events[1].p_m'?\n"
      "{0}s.yaml:8:14: 'expect.max_abs_u' = -1 is out of range [0, inf]\n"
      "{0}p.yaml:2:3: unknown key 'cart.mas_kg'; did you mean 'cart.mass_kg'?\n"
      "{0}p.yaml:4:17: 'pendulum.rod_length_m' = -1 is out of range (0, inf]",
      dir);
  EXPECT_EQ(msg, want);
  // Three bad overrides of a good file: each named where it is given.
  d.Write("good.yaml", kParams);
  const std::string overrides = ErrorOf(d.Write(
      "o.yaml", "plant:\n  parameters: good.yaml\n  overrides:\n"
                "    pendulum.rod_mass_kg: -0.1\n    cart.mas_kg: 1\n    cart.mass_kg: 0\n"));
  EXPECT_NE(overrides.find("o.yaml:4:27: in plant.overrides: 'pendulum.rod_mass_kg' = -0.1 is out of range"),
            std::string::npos) << overrides;
  EXPECT_NE(overrides.find("o.yaml:6:19: in plant.overrides: 'cart.mass_kg' = 0 is out of range"), std::string::npos)
      << overrides;
  EXPECT_NE(overrides.find("o.yaml:5:18: in plant.overrides: unknown key 'cart.mas_kg'; did you mean 'cart.mass_kg'?"), std::string::npos)
      << overrides;
  // A --set's complaint names the --set, after the file's own.
  try {
    LoadScenario("tests/suite/bad/several.yaml", {{"controller.horizon", "0"}});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    ASSERT_EQ(e.diagnostics().size(), 6u) << e.what();
    EXPECT_EQ(e.diagnostics().back().where.file, "--set controller.horizon=0") << e.what();
    EXPECT_EQ(e.diagnostics().back().what, "'controller.horizon' = 0 is out of range [1, 1000]") << e.what();
  }
}

// --set reaches a plant override by the parameter's dotted name, as the
// file's plant.overrides mapping names it.
TEST(Scenario, SetTakesAPlantOverrideByItsDottedName) {
  const Scenario by_set =
      LoadScenario("scenarios/swing_up.yaml", {{"plant.overrides.pendulum.rod_mass_kg", "0.15"}});
  EXPECT_EQ(by_set.plant_parameters.pendulum.rod_mass_kg, 0.15);
  EXPECT_EQ(by_set.parameters.pendulum.rod_mass_kg, 0.12);
  const Scenario in_file = LoadScenario("scenarios/model_mismatch.yaml");
  ASSERT_FALSE(in_file.overrides.empty());
  const auto& [key, value] = in_file.overrides.front();
  const Scenario again = LoadScenario("scenarios/model_mismatch.yaml",
                                      {{"plant.overrides." + key, fmt::format("{}", value * 1.5)}});
  EXPECT_EQ(again.overrides.front().second, value * 1.5);
  EXPECT_NE(ErrorOfSet("plant.overrides.pendulum.no_such_key", "1").find("--set plant.overrides.pendulum.no_such_key=1"),
            std::string::npos);
}

}  // namespace
}  // namespace nmpc
