// testbench identify's fit (src/identify.cpp) against independent truths:
// its integrator against the CVODE reference plant, the parameters of
// plants whose values differ from the nominal file by known factors (the
// exact model on the CVODE plant; the Bullet plant, with its belt and motor
// inductance that the model leaves out and its Coulomb friction, which the
// model has), through the run folders the testbench writes and the reader
// the command uses; the standard deviations against the estimates' spread
// over runs that differ only in their sensor noise.

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <cstddef>
#include <cstdio>
#include <random>

#include <fmt/format.h>

#include "plant/lumped_constants.hpp"
#include "plant/reference_plant.hpp"
#include "render/run_recording.hpp"
#include "src/identify.hpp"
#include "src/run_scenario.hpp"
#include "src/scenario.hpp"

namespace nmpc {
namespace {

namespace fs = std::filesystem;

// The Bullet fit's stated accuracy: each estimate within this fraction of
// the plant's value (docs/identify.md has the figures), but the pivot's
// Coulomb friction, a torque of 0.5 mN m that the hanging pendulum's swing
// shows only faintly, within kBulletPivotCoulombTolerance.
constexpr double kBulletTolerance = 0.01;
constexpr double kBulletPivotCoulombTolerance = 0.15;
// Where the model is the plant's (CVODE) and the residuals are about white,
// the cluster-robust standard deviation estimates the same quantity as the
// classical one, from the scores of 15 segments (a 30 s run) instead of
// 2400 residuals: within this factor of it.
constexpr double kRobustAgreement = 3.0;
// The coverage check: runs that differ in their noise seed, and the bounds
// on the mean of z^2 = ((estimate - truth) / std)^2 over them and the
// parameters. With a standard deviation estimated from G = 15 segments, z
// is about Student's t with G - 1 degrees of freedom: E z^2 = 14 / 12, and
// the mean of 32 values (8 runs, 4 correlated parameters: about 16
// independent) has a standard deviation near 0.45. The bounds are about 3
// of those above the expectation and a standard deviation 2x too large
// below it.
constexpr int kSeeds = 8;
// The one-step jackknife against refits: the fit is nearly linear in the
// parameters over a segment's influence, so the two agree to second order.
constexpr double kOneStepTolerance = 0.05;
constexpr double kMeanZ2Low = 0.25;
constexpr double kMeanZ2High = 2.5;

// The excitation scenario with the plant's parameters scaled, run into a
// run folder; its segments as the command cuts them.
std::vector<RecordedSegment> ExcitationRun(const std::string& model, const std::map<std::string, double>& plant,
                                           int seed, const fs::path& dir, std::vector<SetOverride> sets = {}) {
  sets.push_back({"plant.model", model});
  sets.push_back({"seed", std::to_string(seed)});
  for (const auto& [key, v] : plant) sets.push_back({"plant.overrides." + key, fmt::format("{}", v)});
  const Scenario sc = LoadScenario("scenarios/excitation.yaml", sets);
  RunExtras extras;
  extras.figures = false;
  const RunOutcome r = RunScenario(sc, dir.string(), {}, extras);
  EXPECT_TRUE(r.pass) << dir;  // within the rail and u_max
  return CutSegments(LoadRunRecording(dir.string()), 2.0);
}

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / fmt::format("identify_test_{}_{}", name, ::getpid());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// The perturbation of issue 17: pendulum mass +20 % (rod and tip), cart
// friction x1.5, motor torque constant -10 %.
std::map<std::string, double> Perturbed() {
  return {{"pendulum.rod_mass_kg", 0.12 * 1.2},
          {"pendulum.tip_mass_kg", 0.03 * 1.2},
          {"cart.viscous_friction_Ns_per_m", 0.6 * 1.5},
          {"motor.torque_constant_Nm_per_A", 0.06 * 0.9}};
}

// The nominal file as the CVODE plant sees it: eq. (17) has no Coulomb
// friction, so the file's is zero.
PhysicalParameters CvodeNominal() {
  PhysicalParameters p = LoadPhysicalParameters("scenarios/params/rig.yaml");
  p.cart.coulomb_friction_N = 0.0;
  p.pendulum.coulomb_friction_Nm = 0.0;
  return p;
}

void Print(const std::string& what, const IdentifyResult& r, const std::map<std::string, double>& truth) {
  std::printf("%s\n", what.c_str());
  for (const ParameterEstimate& e : r.parameters) {
    const auto t = truth.find(e.key);
    if (t == truth.end() || !std::isfinite(e.std_dev)) continue;
    std::printf("  %-38s %+9.4f %%  %6.2f sigma (classical %6.2f), std %.3g classical %.3g\n", e.key.c_str(),
                100.0 * (e.estimate / t->second - 1.0), (e.estimate - t->second) / e.std_dev,
                (e.estimate - t->second) / e.classical_std_dev, e.std_dev, e.classical_std_dev);
  }
  std::printf("  p %.4g -> %.4g mm, theta %.4g -> %.4g mrad; %s\n", 1e3 * r.before.rms_p_m, 1e3 * r.after.rms_p_m,
              1e3 * r.before.rms_theta_rad, 1e3 * r.after.rms_theta_rad, r.covariance_note.c_str());
}

TEST(IdentifySimulation, MatchesTheCvodePlant) {
  const PhysicalParameters p = CvodeNominal();
  const LumpedConstants c = DeriveLumpedConstants(p);
  RecordedSegment seg;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int j = 0; j < 80; ++j) {
    seg.dt.push_back(0.025);
    seg.u.push_back(u(rng));
    seg.p.push_back(0.0);
    seg.theta.push_back(0.0);
  }
  State x0;
  x0 << 0.1, 2.5, -0.3, 1.5;
  ReferencePlant plant(c);
  plant.Reset(x0);
  std::vector<double> ps, ths;
  SimulateSegment(DeriveIdentificationModel(p, {}), seg, x0, 4, &ps, &ths);
  for (size_t j = 0; j < seg.size(); ++j) {
    EXPECT_NEAR(ps[j], plant.state()[kP], 2e-6) << j;
    EXPECT_NEAR(ths[j], plant.state()[kTheta], 2e-5) << j;
    plant.Advance(seg.dt[j], seg.u[j]);
  }
}

TEST(Identify, RecoversTheExactModelsParametersFromTheCvodePlant) {
  const PhysicalParameters nominal = CvodeNominal();
  const std::map<std::string, double> truth = Perturbed();
  const fs::path dir = TempDir("cvode");
  const std::vector<RecordedSegment> segments = ExcitationRun("reference", truth, 1, dir / "run");
  IdentifyOptions o;
  for (const auto& [key, v] : truth) o.free_keys.push_back(key);
  const IdentifyResult r = Identify(segments, nominal, o);
  Print("cvode", r, truth);
  // The model is the plant's; what differs is the encoders' quantisation
  // in the data (about white), which both covariances describe.
  EXPECT_TRUE(r.cluster_robust);
  for (const ParameterEstimate& e : r.parameters) {
    const double want = truth.at(e.key);
    EXPECT_EQ(e.determination, Determination::kDetermined) << e.key;
    EXPECT_LE(std::abs(e.estimate - want), 3.0 * e.std_dev) << e.key << " " << e.estimate << " +- " << e.std_dev;
    EXPECT_LE(std::abs(e.estimate / want - 1.0), 1e-3) << e.key << " " << e.estimate;
    EXPECT_LE(e.std_dev, kRobustAgreement * e.classical_std_dev) << e.key;
    EXPECT_GE(e.std_dev, e.classical_std_dev / kRobustAgreement) << e.key;
  }
  // A count of either encoder is 4.6e-5 m and 1.5e-3 rad.
  EXPECT_LT(r.after.rms_p_m, 4.6e-5);
  EXPECT_LT(r.after.rms_theta_rad, 1.5e-3);
  EXPECT_GT(r.before.rms_p_m, 10 * r.after.rms_p_m);

  // The torque constant and the winding's resistance act only as their
  // ratio (c1 and c2 both scale with K_t / R): one is held, reported not
  // determined, the others keep their standard deviations.
  o.free_keys = {"motor.torque_constant_Nm_per_A", "motor.resistance_ohm", "pendulum.rod_mass_kg",
                 "pendulum.tip_mass_kg", "cart.viscous_friction_Ns_per_m"};
  const IdentifyResult d = Identify(segments, nominal, o);
  int undetermined = 0;
  for (const ParameterEstimate& e : d.parameters) undetermined += e.determination == Determination::kNotDetermined;
  EXPECT_EQ(undetermined, 1);
  for (size_t i = 2; i < d.parameters.size(); ++i) {
    const ParameterEstimate& e = d.parameters[i];
    EXPECT_EQ(e.determination, Determination::kDetermined) << e.key;
    EXPECT_LE(std::abs(e.estimate - truth.at(e.key)), 3.0 * e.std_dev) << e.key << " " << e.estimate;
  }
  EXPECT_NE(d.covariance_note.find("only a combination of motor.torque_constant_Nm_per_A, motor.resistance_ohm"),
            std::string::npos)
      << d.covariance_note;
  // The ratio itself is the plant's.
  EXPECT_NEAR(d.parameters[0].estimate / d.parameters[1].estimate, 0.054 / 2.6, 1e-3 * 0.054 / 2.6);
  fs::remove_all(dir);
}

// Runs that differ only in the seed of their encoders' noise: the
// estimates' spread about the plant's values must be the one the standard
// deviations report.
TEST(Identify, StandardDeviationsMatchTheSpreadOverNoiseSeeds) {
  const PhysicalParameters nominal = CvodeNominal();
  const std::map<std::string, double> truth = Perturbed();
  const fs::path dir = TempDir("seeds");
  IdentifyOptions o;
  for (const auto& [key, v] : truth) o.free_keys.push_back(key);
  const std::vector<SetOverride> noise{
      {"sensors.noise", "true"}, {"sensors.p_noise_counts", "2"}, {"sensors.theta_noise_counts", "2"}};
  double sum_z2 = 0.0, sum_classical_z2 = 0.0;
  int count = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const IdentifyResult r =
        Identify(ExcitationRun("reference", truth, seed, dir / fmt::format("run{}", seed), noise), nominal, o);
    Print(fmt::format("cvode noise seed {}", seed), r, truth);
    EXPECT_TRUE(r.cluster_robust);
    for (const ParameterEstimate& e : r.parameters) {
      const double z = (e.estimate - truth.at(e.key)) / e.std_dev;
      const double zc = (e.estimate - truth.at(e.key)) / e.classical_std_dev;
      sum_z2 += z * z;
      sum_classical_z2 += zc * zc;
      ++count;
      EXPECT_LE(e.std_dev, kRobustAgreement * e.classical_std_dev) << seed << " " << e.key;
      EXPECT_GE(e.std_dev, e.classical_std_dev / kRobustAgreement) << seed << " " << e.key;
    }
  }
  const double mean_z2 = sum_z2 / count;
  std::printf("mean z^2 over %d: %.3f (classical %.3f)\n", count, mean_z2, sum_classical_z2 / count);
  EXPECT_GE(mean_z2, kMeanZ2Low);
  EXPECT_LE(mean_z2, kMeanZ2High);
  fs::remove_all(dir);
}

// The robust covariance is the jackknife's one-step form: against the
// jackknife itself, each segment left out in turn and the fit run again
// (a 16 s run, 8 segments, on the Bullet plant, whose residuals are
// correlated within a segment).
TEST(Identify, RobustStandardDeviationsAreTheLeaveOneSegmentOutJackknife) {
  const PhysicalParameters nominal = LoadPhysicalParameters("scenarios/params/rig.yaml");
  const fs::path dir = TempDir("jackknife");
  const std::vector<RecordedSegment> segments =
      ExcitationRun("bullet", Perturbed(), 1, dir / "run", {{"duration_s", "16"}});
  ASSERT_EQ(segments.size(), 8u);
  IdentifyOptions o;
  o.free_keys = {"pendulum.rod_mass_kg", "cart.viscous_friction_Ns_per_m", "motor.torque_constant_Nm_per_A"};
  const IdentifyResult all = Identify(segments, nominal, o);
  ASSERT_TRUE(all.cluster_robust);
  std::vector<double> sum2(o.free_keys.size(), 0.0);
  for (size_t g = 0; g < segments.size(); ++g) {
    std::vector<RecordedSegment> rest = segments;
    rest.erase(rest.begin() + static_cast<std::ptrdiff_t>(g));
    const IdentifyResult r = Identify(rest, nominal, o);
    for (size_t i = 0; i < sum2.size(); ++i) {
      const double d = r.parameters[i].estimate - all.parameters[i].estimate;
      sum2[i] += d * d;
    }
  }
  const double G = static_cast<double>(segments.size());
  for (size_t i = 0; i < sum2.size(); ++i) {
    const double jackknife = std::sqrt((G - 1.0) / G * sum2[i]);
    const ParameterEstimate& e = all.parameters[i];
    std::printf("  %-38s robust %.4g, jackknife %.4g, classical %.4g\n", e.key.c_str(), e.std_dev, jackknife,
                e.classical_std_dev);
    EXPECT_NEAR(e.std_dev, jackknife, kOneStepTolerance * jackknife) << e.key;
  }
  fs::remove_all(dir);
}

const char* const kNoInfluence = "drive.belt_stiffness_N_per_m";  // not in the model

// The Bullet plant with its belt, motor inductance, 5 kHz physics and the
// rig's Coulomb friction (0.2 N on the cart, 0.5 mN m at the pivot), the
// encoders' quantisation in the data. The nominal file's Coulomb friction
// is set off the plant's so that the fit does not start at the answer.
TEST(Identify, RecoversPerturbedParametersFromABulletRunWithCoulombFriction) {
  PhysicalParameters nominal = LoadPhysicalParameters("scenarios/params/rig.yaml");
  std::map<std::string, double> truth = Perturbed();
  truth["cart.coulomb_friction_N"] = nominal.cart.coulomb_friction_N;
  truth["pendulum.coulomb_friction_Nm"] = nominal.pendulum.coulomb_friction_Nm;
  nominal.cart.coulomb_friction_N *= 0.5;
  nominal.pendulum.coulomb_friction_Nm *= 2.0;
  const fs::path dir = TempDir("bullet");
  const std::vector<RecordedSegment> segments = ExcitationRun("bullet", Perturbed(), 1, dir / "run");
  IdentifyOptions o;
  for (const auto& [key, v] : truth) o.free_keys.push_back(key);
  o.free_keys.push_back(kNoInfluence);
  const IdentifyResult r = Identify(segments, nominal, o);
  Print("bullet", r, truth);
  for (const ParameterEstimate& e : r.parameters) {
    if (e.key == kNoInfluence) {
      EXPECT_EQ(e.determination, Determination::kNotDetermined);
      EXPECT_TRUE(std::isnan(e.std_dev));
      EXPECT_EQ(e.estimate, e.nominal);
      continue;
    }
    const double want = truth.at(e.key);
    const double tolerance =
        e.key == "pendulum.coulomb_friction_Nm" ? kBulletPivotCoulombTolerance : kBulletTolerance;
    EXPECT_EQ(e.determination, Determination::kDetermined) << e.key;
    EXPECT_LE(std::abs(e.estimate / want - 1.0), tolerance) << e.key << " " << e.estimate;
    EXPECT_LE(std::abs(e.estimate - want), 3.0 * e.std_dev) << e.key << " " << e.estimate << " +- " << e.std_dev;
  }
  EXPECT_NE(r.covariance_note.find(kNoInfluence), std::string::npos) << r.covariance_note;
  EXPECT_LT(r.after.rms_p_m, 0.1 * r.before.rms_p_m);
  EXPECT_LT(r.after.rms_theta_rad, 0.1 * r.before.rms_theta_rad);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace nmpc
