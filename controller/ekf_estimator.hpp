#pragma once
// An extended Kalman filter on the controller's Euler model (euler_model.hpp)
// with an input disturbance: the state is xi = [p, theta, v, omega, d],
// where the model is driven by u + d, d a force bias in the input's units
// (PWM; k1 d is the acceleration it causes). The disturbance model is the
// standard one of offset-free MPC (Muske and Badgwell 2002; Pannocchia and
// Rawlings 2003): d_{k+1} = d_k + w_d, so that whatever constant force the
// model misses is estimated and the plan, on the model driven by u + d,
// compensates it.
//
// Prediction over one sample under the input u held (Simon 2006, 13.2):
//   xi^- = [f(x, u + d); d],   F = [A B; 0 1]  (A, B: f's Jacobians at x, u + d),
//   P^-  = F P F^T + W,        W = diag(0, 0, q_v^2, q_omega^2, q_d^2) Delta.
// Correction with the encoders, y = [p, theta] = H xi + noise, R = diag(r_p^2, r_theta^2):
//   e = y - H xi^- (theta's entry wrapped),  S = H P^- H^T + R,  K = P^- H^T S^-1,
//   xi = xi^- + K e,  P = (I - K H) P^- (I - K H)^T + K R K^T  (Joseph form).
// theta is wrapped to (-pi, pi] after the correction and d is kept within
// +-bias_max.
//
// Model (EkfModel: fixed at construction) and state (EkfWorkspace) apart;
// every size is fixed at compile time, so nothing allocates, and Predict,
// Correct and Update throw nothing.

#include <span>

#include <Eigen/Core>

#include "controller/euler_model.hpp"
#include "controller/nmpc_config.hpp"

namespace nmpc {

constexpr int kEkfSize = 5;
constexpr int kBias = 4;  // d's index in the filter's state
using EkfVector = Eigen::Matrix<double, kEkfSize, 1>;
using EkfMatrix = Eigen::Matrix<double, kEkfSize, kEkfSize>;
// At most this many samples are predicted over between two measurements
// (lost frames); a longer gap is predicted as this many.
constexpr int kEkfMaxSamplesPredicted = 8;

// What never changes: the Euler model and the noise model.
class EkfModel {
 public:
  // Throws std::invalid_argument unless every standard deviation is
  // positive and finite (bias_noise may be zero: a constant, unknown bias),
  // bias_max finite and >= 0, and the model's sample time and substeps valid.
  EkfModel(const LumpedConstants& constants, double sample_s, int substeps, const EkfSettings& settings);

  const EulerModel& model() const { return model_; }
  const EkfSettings& settings() const { return settings_; }
  double sample_s() const { return model_.sample_s(); }
  // W and R as above, and the covariance a filter starts with.
  const EkfMatrix& process_covariance() const { return process_; }
  const Eigen::Matrix2d& measurement_covariance() const { return measurement_; }
  const EkfMatrix& initial_covariance() const { return initial_; }

 private:
  EulerModel model_;
  EkfSettings settings_;
  EkfMatrix process_;
  Eigen::Matrix2d measurement_;
  EkfMatrix initial_;
};

// What does: the estimate and its covariance.
struct EkfWorkspace {
  EkfVector mean = EkfVector::Zero();
  EkfMatrix covariance = EkfMatrix::Zero();
  bool started = false;  // a measurement has been taken since the reset
  long restarts = 0;     // the filter went non-finite and restarted from a measurement
};

// The filter's three phases. Start: from a first measurement, at rest and
// without bias (the rig starts at rest), with the initial covariance.
void EkfStart(const EkfModel& m, double p, double theta, EkfWorkspace* ws) noexcept;
// One sample ahead under the input u held.
void EkfPredict(const EkfModel& m, double u, EkfWorkspace* ws) noexcept;
// The encoders' p and theta (finite).
void EkfCorrect(const EkfModel& m, double p, double theta, EkfWorkspace* ws) noexcept;

// The filter as the control step uses it, with StateEstimator's interface.
class EkfEstimator {
 public:
  EkfEstimator(const LumpedConstants& constants, double sample_s, int substeps, const EkfSettings& settings)
      : model_(constants, sample_s, substeps, settings) {}
  void Reset() { ws_ = EkfWorkspace{}; }
  // The measurement taken dt after the previous one (dt <= 0: one sample;
  // a lost frame makes it two, and the filter predicts over both), with
  // u[i] the input on the motor over the i-th sample since then (the last
  // entry for any further sample; u non-empty). Returns [p, theta, v,
  // omega] with theta wrapped. A non-finite measurement is not used: the
  // filter predicts only and returns the prediction; before any finite one
  // it returns NaNs. If the filter goes non-finite, it restarts from the
  // next measurement (counted in restarts()).
  State Update(double p, double theta, double dt, std::span<const double> u) noexcept;
  // The same with one input held over every sample.
  State Update(double p, double theta, double dt, double u) noexcept {
    return Update(p, theta, dt, std::span<const double>(&u, 1));
  }
  // How many samples Update predicts over for dt (before the first
  // measurement it predicts none).
  int SamplesOver(double dt) const noexcept;
  // The estimated input disturbance d (PWM), zero before the first update.
  double bias() const { return ws_.started ? ws_.mean[kBias] : 0.0; }
  const EkfWorkspace& workspace() const { return ws_; }
  const EkfModel& model() const { return model_; }

 private:
  EkfModel model_;
  EkfWorkspace ws_;
};

}  // namespace nmpc
