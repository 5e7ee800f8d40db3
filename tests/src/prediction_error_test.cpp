// The prediction error (src/prediction_error.hpp): the offline simulation
// against the model's own step and a second integrator, and the error of
// whole runs whose plant is, and is not, the controller's model.

#include "src/prediction_error.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "plant/lumped_constants.hpp"
#include "plant/physical_parameters.hpp"
#include "src/run_report.hpp"
#include "src/run_scenario.hpp"

namespace nmpc {
namespace {

constexpr double kDt = 0.025;

EulerModel RigModel() {
  const Scenario sc = LoadScenario("scenarios/reference_swing_up.yaml");
  return EulerModel(DeriveLumpedConstants(sc.parameters), kDt, 10);
}

// Samples of a made-up run: varying inputs, each interval switching at
// `switch_s`, a start at sample 0 from a swinging state.
std::vector<PredictionSample> MadeUp(size_t n, double switch_s) {
  std::vector<PredictionSample> s(n);
  for (size_t i = 0; i < n; ++i) {
    s[i].t = static_cast<double>(i) * kDt;
    s[i].u_applied = 0.4 * std::sin(0.7 * static_cast<double>(i));
    s[i].switch_s = switch_s;
  }
  s[0].start = true;
  s[0].estimate << 0.1, 2.5, -0.3, 4.0;
  s[0].input_offset = 0.03;
  return s;
}

// x advanced over [0, duration) by classical RK4 in steps of `h` on
// eq. (17) with the input u + offset.
State Rk4(const LumpedConstants& c, State x, double u, double duration, double h) {
  const int steps = static_cast<int>(std::lround(duration / h));
  const double d = duration / steps;
  for (int i = 0; i < steps; ++i) {
    const State k1 = CartPoleRhs(c, x, u), k2 = CartPoleRhs(c, x + 0.5 * d * k1, u),
                k3 = CartPoleRhs(c, x + 0.5 * d * k2, u), k4 = CartPoleRhs(c, x + d * k3, u);
    x += d / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return x;
}

TEST(PredictFrom, WholeSamplesAreTheModelsOwnSteps) {
  const EulerModel model = RigModel();
  const std::vector<PredictionSample> s = MadeUp(20, kDt);  // no switch within a sample
  EulerModel m = model;
  m.set_input_offset(0.03);
  State x = s[0].estimate;
  for (int h = 1; h < 20; ++h) {
    x = m.Step(x, s[static_cast<size_t>(h - 1)].u_applied);
    ASSERT_EQ(PredictFrom(model, s, 0, h, 0.0), x) << "h = " << h;  // to the bit
  }
}

TEST(PredictFrom, SwitchesTheInputWhenTheCommandArrives) {
  // Against RK4 at a 0.1 ms step with the input switching 7 ms into each
  // sample, the model at 250 substeps (0.1 ms) so that its Euler error is
  // small beside the effect of switching at the wrong time (the sample's
  // start, or its end).
  const EulerModel rig = RigModel();
  const EulerModel model(rig.constants(), kDt, 250);
  const double sw = 0.007, offset = 0.03;
  const std::vector<PredictionSample> s = MadeUp(12, sw);
  const auto reference = [&](double switch_at) {
    State x = s[0].estimate;
    for (size_t i = 0; i < 10; ++i) {
      x = Rk4(model.constants(), x, s[i].u_applied + offset, switch_at, 1e-4);
      x = Rk4(model.constants(), x, s[i + 1].u_applied + offset, kDt - switch_at, 1e-4);
    }
    return x;
  };
  const State predicted = PredictFrom(model, s, 0, 10, 0.0);
  const double right = (predicted - reference(sw)).head<2>().norm();
  const double early = (predicted - reference(1e-4)).head<2>().norm();
  const double late = (predicted - reference(kDt - 1e-4)).head<2>().norm();
  EXPECT_LT(right, 1e-3);
  EXPECT_GT(early, 10.0 * right);
  EXPECT_GT(late, 10.0 * right);
}

TEST(PredictFrom, StartsAfterTheDelayCompensation) {
  // From the estimate at t_k + d: the model runs d less long; with the
  // input held over the whole window that is one Advance less.
  const EulerModel model = RigModel();
  std::vector<PredictionSample> s = MadeUp(4, kDt);
  for (PredictionSample& p : s) p.u_applied = 0.2;
  EulerModel m = model;
  m.set_input_offset(0.03);
  const double d = 0.009;
  State x = m.Advance(s[0].estimate, 0.2, kDt - d);
  x = m.Step(x, 0.2);
  EXPECT_EQ(PredictFrom(model, s, 0, 2, d), x);
}

PredictionReport RunAndMeasure(const std::vector<SetOverride>& sets) {
  const Scenario sc = LoadScenario("scenarios/reference_swing_up.yaml", sets);
  NmpcController controller(DeriveLumpedConstants(sc.parameters), sc.controller);
  const std::vector<LoopSample> log = RunScenarioLoop(sc, controller);
  return ComputeMetrics(log, sc).prediction;
}

TEST(PredictionError, SmallOnTheModelsOwnPlantAndGrowsWithTheHorizon) {
  // The CVODE plant with the nominal parameters, no noise (the shipped
  // swing-up): from the true state what is left is the Euler
  // discretisation; from the estimate, also the estimate's error at k,
  // which the unstable upright amplifies (time constant ~0.15 s).
  const PredictionReport r = RunAndMeasure({});
  ASSERT_EQ(r.horizons.size(), 4u);
  ErrorStats last;
  for (const HorizonError& h : r.horizons) {
    SCOPED_TRACE(h.horizon);
    EXPECT_EQ(h.truth.samples, 400 - h.horizon);
    EXPECT_EQ(h.model.samples, 400 - h.horizon);
    EXPECT_EQ(h.measured.samples, 400 - h.horizon);
    EXPECT_GT(h.truth.rms_theta, last.rms_theta);
    EXPECT_GT(h.truth.rms_p, last.rms_p);
    EXPECT_GT(h.model.rms_theta, last.max_theta);  // `last` carries the model's rms here
    last.rms_theta = h.truth.rms_theta;
    last.rms_p = h.truth.rms_p;
    last.max_theta = h.model.rms_theta;
    EXPECT_LT(h.model.rms_theta, h.truth.rms_theta);  // the estimate's error adds to the model's
  }
  const HorizonError* h1 = r.At(1);
  const HorizonError* h10 = r.At(10);
  ASSERT_TRUE(h1 && h10);
  EXPECT_LT(h1->model.max_theta, 2e-3);   // a few 1e-4 rad of Euler error a sample, at most 1.6e-3
  EXPECT_LT(h10->model.rms_theta, 0.01);
  EXPECT_LT(h1->truth.max_theta, 5e-3);   // 2 counts of the pendulum encoder (1.5e-3 rad)
  EXPECT_LT(h10->truth.rms_theta, 0.02);
}

TEST(PredictionError, ClearlyLargerWithAHeavierPendulum) {
  // Pendulum mass x1.3 in the plant only (rod and tip, as the sweeps vary
  // it): the pendulum's own frequency (J_p / (m_p l_c)) stays, the cart's
  // coupling to it changes, so p shows it most. The model's own error in p
  // grows six- to sevenfold; from the estimate the EKF's input-disturbance
  // state takes up part of the mismatch, and the error still grows
  // three-fold in p and by a sixth in theta at h = 10. Further ahead the
  // measured theta error is the swing's own divergence more than the
  // model's (at h = 60 the heavier pendulum's is the smaller), so theta
  // from the estimate is checked at h = 10 only.
  const PredictionReport nominal = RunAndMeasure({});
  const PredictionReport heavy = RunAndMeasure({{"plant.overrides.pendulum.rod_mass_kg", "0.156"},
                                                {"plant.overrides.pendulum.tip_mass_kg", "0.039"}});
  for (int h : {10, 30}) {
    SCOPED_TRACE(h);
    EXPECT_GT(heavy.At(h)->model.rms_p, 4.0 * nominal.At(h)->model.rms_p);
    EXPECT_GT(heavy.At(h)->model.rms_theta, 1.3 * nominal.At(h)->model.rms_theta);
    EXPECT_GT(heavy.At(h)->measured.rms_p, 2.0 * nominal.At(h)->measured.rms_p);
    if (h == 10) {
      EXPECT_GT(heavy.At(h)->measured.rms_theta, 1.1 * nominal.At(h)->measured.rms_theta);
    }
  }
}

TEST(PredictionError, ExpectationFailsBelowTheMeasuredValue) {
  Scenario sc = LoadScenario("scenarios/reference_swing_up.yaml");
  sc.duration_s = 3.0;
  NmpcController controller(DeriveLumpedConstants(sc.parameters), sc.controller);
  const std::vector<LoopSample> log = RunScenarioLoop(sc, controller);
  const double measured = ComputeMetrics(log, sc).prediction.At(10)->measured.max_theta;
  ASSERT_GT(measured, 0.0);
  const auto verdict = [&](double limit) {
    Scenario s = sc;
    s.expect = Expectations{};
    s.expect.max_prediction_error_theta_rad = PredictionLimit{10, limit};
    bool pass = false;
    const nlohmann::json summary = MakeSummary(s, ComputeMetrics(log, s), &pass);
    EXPECT_EQ(summary["expectations"][0]["value"].get<double>(), measured);
    EXPECT_EQ(summary["expectations"][0]["horizon"].get<int>(), 10);
    return pass;
  };
  EXPECT_TRUE(verdict(measured));
  EXPECT_FALSE(verdict(std::nextafter(measured, 0.0)));
}

TEST(PredictionError, AHorizonBeyondTheRunFails) {
  Scenario sc = LoadScenario("scenarios/reference_swing_up.yaml");
  sc.duration_s = 0.5;  // 20 samples
  sc.expect = Expectations{};
  sc.expect.rms_prediction_error_p_m = PredictionLimit{25, 1.0};
  NmpcController controller(DeriveLumpedConstants(sc.parameters), sc.controller);
  const std::vector<LoopSample> log = RunScenarioLoop(sc, controller);
  bool pass = true;
  const nlohmann::json summary = MakeSummary(sc, ComputeMetrics(log, sc), &pass);
  EXPECT_FALSE(pass);
  EXPECT_EQ(summary["expectations"][0]["value"].get<double>(), -1.0);
}

}  // namespace
}  // namespace nmpc

