// The EKF against independent truths: trajectories of the CVODE reference
// plant (the continuous model, without the Euler model's discretisation)
// driven by a known constant input disturbance, measured through the rig's
// quantising encoders with known Gaussian noise. The filter must recover the
// disturbance and the state within the accuracy stated here, and its errors
// must agree with its own covariance.

#include "controller/ekf_estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <stdexcept>

#include "plant/angle.hpp"
#include "plant/encoder.hpp"
#include "plant/physical_parameters.hpp"
#include "plant/reference_plant.hpp"
#include "tests/plant/contract_expect.hpp"

namespace nmpc {
namespace {

constexpr double kSample = 0.025;
constexpr int kSubsteps = 10;

LumpedConstants Model() { return DeriveLumpedConstants(PhysicalParameters{}); }

// The rig's encoders (4096 counts a revolution, the cart's on a 30 mm
// pulley) with one count of Gaussian noise each, as the swing-up grid has.
struct Sensors {
  explicit Sensors(unsigned seed) : rng(seed) {
    const PhysicalParameters p;
    cart.emplace(p.encoders.cart_counts_per_rev, p.drive.pulley_radius_m);
    pendulum.emplace(p.encoders.pendulum_counts_per_rev);
  }
  void Reset(const State& x) {
    cart->Reset(x[kP]);
    pendulum->Reset(x[kTheta]);
  }
  double P(const State& x) { return cart->Measure(x[kP]) + cart->step() * noise(rng); }
  double Theta(const State& x) { return pendulum->Measure(x[kTheta]) + pendulum->step() * noise(rng); }
  std::mt19937 rng;
  std::normal_distribution<double> noise{0.0, 1.0};
  std::optional<QuadratureEncoder> cart, pendulum;
};

// The stated accuracy with the default settings, 4 s after the start, at
// every sample of an excited motion (docs/controller.md, "Estimation"): the
// bias within 0.01 PWM (2 % of u_max), v within 0.02 m/s, omega within
// 0.4 rad/s (the default's process noise on omega lets it follow a model
// that is off by tens of per cent, at the price of about 0.1 rad/s of
// noise), the velocity's mean error below 1 mm/s, and every error within 4
// standard deviations of the filter's own covariance.
constexpr double kBiasAccuracy = 0.01;
constexpr double kVelocityAccuracy = 0.02;
constexpr double kAngularVelocityAccuracy = 0.4;
constexpr double kMeanVelocityAccuracy = 1e-3;
constexpr double kSigmas = 4.0;

struct Errors {
  double bias = 0.0, v = 0.0, omega = 0.0, p = 0.0, theta = 0.0;  // largest after the settling time
  double bias_sigmas = 0.0, v_sigmas = 0.0, omega_sigmas = 0.0;   // largest |error| / std
  double mean_v = 0.0;  // the mean signed error of v
};

// The reference plant from x0 under u_k + bias, u_k a known excitation,
// with the EKF (given `settings`) estimating it; errors after settle_s.
Errors Track(const State& x0, double bias, const EkfSettings& settings, double amplitude, double settle_s,
             double duration_s, unsigned seed) {
  ReferencePlant plant(Model());
  plant.Reset(x0);
  Sensors sensors(seed);
  sensors.Reset(x0);
  EkfEstimator ekf(Model(), kSample, kSubsteps, settings);
  Errors e;
  int averaged = 0;
  double u = 0.0;
  const int steps = static_cast<int>(std::lround(duration_s / kSample));
  for (int k = 0; k <= steps; ++k) {
    const State x = plant.state();
    const State est = ekf.Update(sensors.P(x), sensors.Theta(x), 0.0, u);
    if (k * kSample >= settle_s) {
      const EkfMatrix& P = ekf.workspace().covariance;
      const double eb = std::abs(ekf.bias() - bias), ev = std::abs(est[kV] - x[kV]),
                   ew = std::abs(est[kOmega] - x[kOmega]);
      e.bias = std::max(e.bias, eb);
      e.mean_v += est[kV] - x[kV];
      ++averaged;
      e.v = std::max(e.v, ev);
      e.omega = std::max(e.omega, ew);
      e.p = std::max(e.p, std::abs(est[kP] - x[kP]));
      e.theta = std::max(e.theta, std::abs(WrapAngle(est[kTheta] - x[kTheta])));
      e.bias_sigmas = std::max(e.bias_sigmas, eb / std::sqrt(P(kBias, kBias)));
      e.v_sigmas = std::max(e.v_sigmas, ev / std::sqrt(P(kV, kV)));
      e.omega_sigmas = std::max(e.omega_sigmas, ew / std::sqrt(P(kOmega, kOmega)));
    }
    // A known excitation: two incommensurate sines, the sum within +-amplitude.
    const double t = k * kSample;
    u = amplitude * (0.6 * std::sin(2.0 * std::numbers::pi * 0.7 * t) + 0.4 * std::sin(2.0 * std::numbers::pi * 1.9 * t));
    plant.Advance(kSample, u + bias);
  }
  e.mean_v /= averaged;
  return e;
}

TEST(EkfEstimator, RecoversAConstantBiasAndTheStateOfTheReferencePlant) {
  // Hanging, shaken by the cart; biases of either sign and none.
  State x0;
  x0 << 0.0, std::numbers::pi - 0.2, 0.0, 0.0;
  for (double bias : {0.06, -0.04, 0.0}) {
    for (unsigned seed : {1u, 2u, 3u}) {
      const Errors e = Track(x0, bias, EkfSettings{}, 0.2, 4.0, 12.0, seed);
      EXPECT_LT(e.bias, kBiasAccuracy) << "bias " << bias << " seed " << seed;
      EXPECT_LT(e.v, kVelocityAccuracy) << "bias " << bias << " seed " << seed;
      EXPECT_LT(e.omega, kAngularVelocityAccuracy) << "bias " << bias << " seed " << seed;
      EXPECT_LT(std::abs(e.mean_v), kMeanVelocityAccuracy) << "bias " << bias << " seed " << seed;
      EXPECT_LT(e.p, 5.0 * EkfSettings{}.position_std_m);
      EXPECT_LT(e.theta, 5.0 * EkfSettings{}.angle_std_rad);
      EXPECT_LT(e.bias_sigmas, kSigmas) << "bias " << bias << " seed " << seed;
      EXPECT_LT(e.v_sigmas, kSigmas) << "bias " << bias << " seed " << seed;
      EXPECT_LT(e.omega_sigmas, kSigmas) << "bias " << bias << " seed " << seed;
    }
  }
}

TEST(EkfEstimator, TracksAFullSwingThroughTheWrap) {
  // Released near upright with a push: the pendulum falls and swings
  // through hanging and over the top, its angle wrapping; the bias stays
  // recovered and the angular velocity tracked.
  State x0;
  x0 << 0.0, 0.3, 0.0, 6.0;
  const Errors e = Track(x0, 0.05, EkfSettings{}, 0.1, 4.0, 10.0, 4);
  EXPECT_LT(e.bias, kBiasAccuracy);
  EXPECT_LT(e.omega, kAngularVelocityAccuracy);
  EXPECT_LT(e.theta, 5.0 * EkfSettings{}.angle_std_rad);
}

TEST(EkfEstimator, WithoutTheBiasStateTheVelocityEstimateIsOffset) {
  // The same trajectory with the bias state frozen at zero (bias_max = 0):
  // the filter then explains the missing force by the velocity's random
  // walk, and its velocity estimate lags by a steady offset that the bias
  // state removes.
  State x0;
  x0 << 0.0, std::numbers::pi - 0.2, 0.0, 0.0;
  EkfSettings frozen;
  frozen.bias_max = 0.0;
  frozen.bias_noise = 0.0;
  for (double bias : {0.06, -0.06}) {
    const Errors without = Track(x0, bias, frozen, 0.2, 4.0, 12.0, 1);
    const Errors with = Track(x0, bias, EkfSettings{}, 0.2, 4.0, 12.0, 1);
    EXPECT_GT(std::abs(without.mean_v), 5.0 * kMeanVelocityAccuracy) << bias;
    EXPECT_LT(std::abs(with.mean_v), kMeanVelocityAccuracy) << bias;
    EXPECT_NEAR(without.bias, std::abs(bias), 1e-12) << "the frozen filter estimates no bias";
  }
}

TEST(EkfEstimator, PredictsOverLostFramesAndBadMeasurements) {
  // On the Euler model itself, without noise: a lost frame (dt = 2 Delta)
  // is predicted over both samples, a non-finite measurement is skipped
  // (prediction only), and the estimate stays on the trajectory.
  const EulerModel model(Model(), kSample, kSubsteps);
  EkfEstimator ekf(Model(), kSample, kSubsteps, EkfSettings{});
  State x;
  x << 0.1, std::numbers::pi - 0.3, 0.0, 0.0;
  EXPECT_FALSE(ekf.Update(NAN, 0.0, 0.0, 0.0).allFinite()) << "no estimate before a finite measurement";
  ekf.Update(x[kP], x[kTheta], 0.0, 0.0);
  double u = 0.0;
  for (int k = 1; k <= 200; ++k) {
    u = 0.15 * std::sin(0.2 * k);
    x = model.Step(x, u);
    double dt = 0.0;
    if (k % 17 == 0) {  // this frame is lost: the next one comes two samples on
      x = model.Step(x, u);
      dt = 2.0 * kSample;
    }
    const bool bad = k % 23 == 0;
    const State est = ekf.Update(bad ? NAN : x[kP], bad ? 0.0 : x[kTheta], dt, u);
    ASSERT_TRUE(est.allFinite()) << k;
    if (k > 80) {
      EXPECT_NEAR(est[kP], x[kP], 1e-3) << k;
      EXPECT_NEAR(est[kV], x[kV], 0.01) << k;
      EXPECT_NEAR(est[kOmega], x[kOmega], 0.05) << k;
    }
  }
  EXPECT_NEAR(ekf.bias(), 0.0, 5e-3);
  EXPECT_EQ(ekf.workspace().restarts, 0);
}

TEST(EkfEstimator, RestartsWhenItGoesNonFiniteAndStaysBounded) {
  EkfEstimator ekf(Model(), kSample, kSubsteps, EkfSettings{});
  const double nasty[] = {0.0, 1e300, -1e300, NAN, INFINITY, 0.7, 1e-300};
  for (double p : nasty) {
    for (double th : nasty) {
      const State est = ekf.Update(p, th, 0.0, 0.3);
      if (est.allFinite()) {
        EXPECT_LE(std::abs(ekf.bias()), EkfSettings{}.bias_max);
        EXPECT_LE(std::abs(est[kTheta]), std::numbers::pi);
      }
    }
  }
  // And after the storm, good measurements give a good estimate again.
  for (int k = 0; k < 20; ++k) ekf.Update(0.05, 0.01, 0.0, 0.0);
  const State est = ekf.Update(0.05, 0.01, 0.0, 0.0);
  EXPECT_NEAR(est[kP], 0.05, 1e-3);
  EXPECT_NEAR(est[kTheta], 0.01, 1e-2);
}

TEST(EkfEstimator, ContractsAtConstruction) {
  auto make = [](auto change) {
    EkfSettings s;
    change(s);
    return EkfModel(Model(), kSample, kSubsteps, s);
  };
  EXPECT_CONTRACT_VIOLATION(make([](EkfSettings& s) { s.position_std_m = 0.0; }),
                            "EKF: the measurement standard deviations must be positive");
  EXPECT_CONTRACT_VIOLATION(make([](EkfSettings& s) { s.angle_std_rad = NAN; }),
                            "EKF: the measurement standard deviations must be positive");
  EXPECT_CONTRACT_VIOLATION(make([](EkfSettings& s) { s.velocity_noise = -1.0; }),
                            "EKF: the velocity process noises must be positive");
  EXPECT_CONTRACT_VIOLATION(make([](EkfSettings& s) { s.angular_velocity_noise = INFINITY; }),
                            "EKF: the velocity process noises must be positive");
  EXPECT_CONTRACT_VIOLATION(make([](EkfSettings& s) { s.bias_noise = -0.1; }),
                            "EKF: bias_noise must be finite and >= 0");
  EXPECT_CONTRACT_VIOLATION(make([](EkfSettings& s) { s.bias_max = NAN; }), "EKF: bias_max must be finite and >= 0");
  EXPECT_NO_THROW(make([](EkfSettings& s) { s.bias_noise = 0.0; }));
  EXPECT_CONTRACT_VIOLATION(EkfModel(Model(), 0.0, kSubsteps, EkfSettings{}),
                            "EulerModel: sample_s = 0 s, must be finite and > 0");
}

}  // namespace
}  // namespace nmpc
