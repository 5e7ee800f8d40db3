// `testbench identify` as a user meets it: a fit from a run folder that
// writes a parameter file the loader reads (the fitted value in it, the
// other keys and the comments of the nominal file kept) and its JSON report;
// and bad input (an unknown or integer key, a missing parameter file, a
// malformed run folder, an output folder that does not exist) reported
// precisely, exit 2, nothing written.

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "plant/physical_parameters.hpp"
#include "tests/src/cli_support.hpp"

namespace {

namespace fs = std::filesystem;

using Result = nmpc::test::CommandResult;
using nmpc::test::Slurp;

Result RunTestbench(const std::string& args) { return nmpc::test::RunCommand(TESTBENCH_BINARY, args); }

// Per process: ctest runs each test of this file as a process of its own,
// side by side.
fs::path Scratch(const std::string& name) {
  return nmpc::test::FreshFolder("identify_cli_" + std::to_string(::getpid()) + "_" + name);
}

size_t Entries(const fs::path& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

// A short excitation run on the CVODE plant with a heavier pendulum rod.
class IdentifyCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = Scratch("runs");
    const Result r = RunTestbench("run scenarios/excitation.yaml --no-figures --set plant.model=reference "
                                  "--set duration_s=8 --set plant.overrides.pendulum.rod_mass_kg=0.144 --out " +
                                  (dir_ / "run").string());
    ASSERT_EQ(r.code, 0) << r.output;
  }
  static fs::path run() { return dir_ / "run"; }
  static fs::path dir_;
};
fs::path IdentifyCli::dir_;

// scenarios/params/rig.yaml as the CVODE plant is: eq. (17) has no Coulomb
// friction, so the file's is zero (the fit's model has it).
fs::path CvodeParameters(const fs::path& dir) {
  std::string text = Slurp("scenarios/params/rig.yaml");
  for (const std::string key : {"coulomb_friction_N: ", "coulomb_friction_Nm: "}) {
    const size_t at = text.find(key);
    const size_t end = at == std::string::npos ? at : text.find('\n', at);
    EXPECT_NE(end, std::string::npos) << key;
    if (end != std::string::npos) text = text.substr(0, at + key.size()) + "0" + text.substr(end);
  }
  const fs::path file = dir / "cvode.yaml";
  std::ofstream(file) << text;
  return file;
}

TEST_F(IdentifyCli, WritesAParameterFileTheLoaderReadsAndItsReport) {
  const fs::path out = Scratch("good");
  const fs::path params = CvodeParameters(Scratch("params"));
  const Result r = RunTestbench("identify " + run().string() + " --parameters " + params.string() +
                                " --free pendulum.rod_mass_kg --out " + (out / "identified.yaml").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("pendulum.rod_mass_kg"), std::string::npos) << r.output;
  EXPECT_EQ(Entries(out), 2u);  // the two files, no temporaries
  const nmpc::PhysicalParameters p = nmpc::LoadPhysicalParameters((out / "identified.yaml").string());
  EXPECT_NEAR(p.pendulum.rod_mass_kg, 0.144, 0.144 * 1e-3);
  const nmpc::PhysicalParameters nominal = nmpc::LoadPhysicalParameters(params.string());
  EXPECT_EQ(nominal.cart.coulomb_friction_N, 0.0);
  EXPECT_EQ(p.cart.coulomb_friction_N, nominal.cart.coulomb_friction_N);
  EXPECT_EQ(p.drive.belt_stiffness_N_per_m, nominal.drive.belt_stiffness_N_per_m);
  const std::string text = Slurp(out / "identified.yaml");
  EXPECT_NE(text.find("# Physical parameters of the reference rig"), std::string::npos) << text;
  EXPECT_NE(text.find("# Identified by testbench identify"), std::string::npos) << text;

  const nlohmann::json j = nlohmann::json::parse(Slurp(out / "identified.json"));
  ASSERT_EQ(j["parameters"].size(), 1u);
  EXPECT_EQ(j["parameters"][0]["key"], "pendulum.rod_mass_kg");
  EXPECT_EQ(j["parameters"][0]["estimate"].get<double>(), p.pendulum.rod_mass_kg);
  EXPECT_GT(j["parameters"][0]["std"].get<double>(), 0.0);
  EXPECT_GT(j["parameters"][0]["classical_std"].get<double>(), 0.0);
  EXPECT_EQ(j["covariance"]["std"], "cluster_robust");
  EXPECT_EQ(j["covariance"]["clusters"].get<int>(), j["segments"].get<int>());
  EXPECT_LT(j["prediction_error"]["after"]["rms_p_m"].get<double>(),
            j["prediction_error"]["before"]["rms_p_m"].get<double>());

  // A scenario runs on it unchanged.
  const Result again = RunTestbench("run scenarios/excitation.yaml --no-figures --set duration_s=1 --set plant.parameters=" +
                                    fs::absolute(out / "identified.yaml").string() + " --out " + (out / "rerun").string());
  EXPECT_EQ(again.code, 0) << again.output;
}

struct Bad {
  std::string args;     // after "identify RUN"
  std::string message;  // in the output
};

TEST_F(IdentifyCli, RefusesBadInputPreciselyAndWritesNothing) {
  const fs::path out = Scratch("bad");
  const std::string o = " --out " + (out / "identified.yaml").string();
  const std::string params = " --parameters scenarios/params/rig.yaml";
  const Bad cases[] = {
      {params + " --free pendulum.mass_kg" + o,
       "--free: 'pendulum.mass_kg' is not a parameter of the parameter file"},
      {params + " --free encoders.cart_counts_per_rev" + o, "--free: 'encoders.cart_counts_per_rev' is an integer"},
      {params + " --free cart.mass_kg,cart.mass_kg" + o, "--free: 'cart.mass_kg' is named twice"},
      {params + " --free cart.mass_kg,,motor.resistance_ohm" + o, "--free: 'cart.mass_kg,,motor.resistance_ohm': an empty key"},
      {" --parameters scenarios/params/missing.yaml --free cart.mass_kg" + o, "scenarios/params/missing.yaml"},
      {params + " --free cart.mass_kg --out " + (out / "no" / "such" / "x.yaml").string(), "cannot"},
  };
  for (const Bad& b : cases) {
    const Result r = RunTestbench("identify " + run().string() + b.args);
    EXPECT_EQ(r.code, 2) << b.args << "\n" << r.output;
    EXPECT_NE(r.output.find(b.message), std::string::npos) << b.args << "\n" << r.output;
    EXPECT_EQ(Entries(out), 0u) << b.args;
  }
  // A malformed run folder: a log.csv with a row short of fields.
  const fs::path broken = Scratch("broken");
  fs::copy(run(), broken / "run");
  {
    std::ofstream f(broken / "run" / "log.csv", std::ios::app);
    f << "1,2,3\n";
  }
  const Result r = RunTestbench("identify " + (broken / "run").string() + params + " --free cart.mass_kg" + o);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("log.csv:"), std::string::npos) << r.output;
  EXPECT_EQ(Entries(out), 0u);
}

}  // namespace
