#include "controller/ekf_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/LU>  // the 2 x 2 inverse

#include "controller/samples_elapsed.hpp"
#include "plant/angle.hpp"
#include "plant/contract.hpp"

namespace nmpc {
namespace {
// The start's uncertainty about what one measurement does not show: the
// velocities of a rig assumed at rest (the swing-up grid starts within
// 0.1 m/s and 0.5 rad/s of rest) and a bias anywhere within its limits.
constexpr double kStartVelocityStd = 0.1;         // m/s
constexpr double kStartAngularVelocityStd = 0.5;  // rad/s
bool Positive(double v) { return std::isfinite(v) && v > 0.0; }

const EkfSettings& Checked(const EkfSettings& s, double sample_s, int substeps) {
  std::string why;
  if (!Positive(sample_s) || substeps < 1) why = "sample_s must be positive and substeps >= 1";
  if (!Positive(s.position_std_m) || !Positive(s.angle_std_rad))
    why = "the measurement standard deviations must be positive";
  if (!Positive(s.velocity_noise) || !Positive(s.angular_velocity_noise))
    why = "the velocity process noises must be positive";
  if (!(std::isfinite(s.bias_noise) && s.bias_noise >= 0.0)) why = "bias_noise must be finite and >= 0";
  if (!(std::isfinite(s.bias_max) && s.bias_max >= 0.0)) why = "bias_max must be finite and >= 0";
  NMPC_DEMAND(why.empty(), "EKF: {}", why);
  return s;
}
}  // namespace

EkfModel::EkfModel(const LumpedConstants& constants, double sample_s, int substeps, const EkfSettings& settings)
    : model_(constants, sample_s, substeps), settings_(Checked(settings, sample_s, substeps)) {
  EkfVector w;
  w << 0.0, 0.0, settings_.velocity_noise * settings_.velocity_noise,
      settings_.angular_velocity_noise * settings_.angular_velocity_noise, settings_.bias_noise * settings_.bias_noise;
  process_ = (w * sample_s).asDiagonal();
  measurement_.setZero();
  measurement_(0, 0) = settings_.position_std_m * settings_.position_std_m;
  measurement_(1, 1) = settings_.angle_std_rad * settings_.angle_std_rad;
  EkfVector start;
  start << measurement_(0, 0), measurement_(1, 1), kStartVelocityStd * kStartVelocityStd,
      kStartAngularVelocityStd * kStartAngularVelocityStd, settings_.bias_max * settings_.bias_max;
  initial_ = start.asDiagonal();
}

void EkfStart(const EkfModel& m, double p, double theta, EkfWorkspace* ws) noexcept {
  ws->mean << p, WrapAngle(theta), 0.0, 0.0, 0.0;
  ws->covariance = m.initial_covariance();
  ws->started = true;
}

void EkfPredict(const EkfModel& m, double u, EkfWorkspace* ws) noexcept {
  const State x = ws->mean.head<4>();
  const double d = ws->mean[kBias];
  State next;
  StateMatrix A;
  State B;
  m.model().StepWithJacobians(x, u + d, &next, &A, &B);
  EkfMatrix F = EkfMatrix::Identity();
  F.topLeftCorner<4, 4>() = A;
  F.block<4, 1>(0, kBias) = B;
  ws->mean.head<4>() = next;
  EkfMatrix fp;
  fp.noalias() = F * ws->covariance;
  ws->covariance.noalias() = fp * F.transpose();
  ws->covariance += m.process_covariance();
}

void EkfCorrect(const EkfModel& m, double p, double theta, EkfWorkspace* ws) noexcept {
  // H picks p and theta: P H^T is P's first two columns, H P H^T its
  // leading 2 x 2 block.
  const EkfMatrix& P = ws->covariance;
  const Eigen::Matrix<double, kEkfSize, 2> pht = P.leftCols<2>();
  const Eigen::Matrix2d S = P.topLeftCorner<2, 2>() + m.measurement_covariance();
  Eigen::Vector2d e;
  e << p - ws->mean[kP], WrapAngle(theta - ws->mean[kTheta]);
  // K = P H^T S^-1; S is 2 x 2 symmetric positive definite.
  const Eigen::Matrix<double, kEkfSize, 2> K = pht * S.inverse();
  ws->mean.noalias() += K * e;
  ws->mean[kTheta] = WrapAngle(ws->mean[kTheta]);
  const double limit = m.settings().bias_max;
  ws->mean[kBias] = std::clamp(ws->mean[kBias], -limit, limit);
  // Joseph form: symmetric and positive semidefinite whatever the rounding.
  EkfMatrix ikh = EkfMatrix::Identity();
  ikh.leftCols<2>() -= K;
  EkfMatrix ip;
  ip.noalias() = ikh * P;
  EkfMatrix next;
  next.noalias() = ip * ikh.transpose();
  next.noalias() += K * m.measurement_covariance() * K.transpose();
  ws->covariance = 0.5 * (next + next.transpose());
}

int EkfEstimator::SamplesOver(double dt) const noexcept {
  return SamplesElapsed(dt, model_.sample_s(), kEkfMaxSamplesPredicted);
}

State EkfEstimator::Update(double p, double theta, double dt, std::span<const double> u) noexcept {
  const bool measured = std::isfinite(p) && std::isfinite(theta);
  if (!ws_.started) {
    if (!measured) return State::Constant(std::numeric_limits<double>::quiet_NaN());
    EkfStart(model_, p, theta, &ws_);
    return ws_.mean.head<4>();
  }
  const int samples = SamplesOver(dt);
  for (int i = 0; i < samples; ++i) {
    const double ui = u.empty() ? 0.0 : u[std::min(static_cast<std::size_t>(i), u.size() - 1)];
    EkfPredict(model_, std::isfinite(ui) ? ui : 0.0, &ws_);
  }
  if (measured) EkfCorrect(model_, p, theta, &ws_);
  if (!ws_.mean.allFinite() || !ws_.covariance.allFinite()) {
    // Nothing of a non-finite filter can be used: start again from this
    // measurement, or from the next finite one.
    ++ws_.restarts;
    const long restarts = ws_.restarts;
    ws_ = EkfWorkspace{};
    ws_.restarts = restarts;
    if (!measured) return State::Constant(std::numeric_limits<double>::quiet_NaN());
    EkfStart(model_, p, theta, &ws_);
  }
  State x = ws_.mean.head<4>();
  x[kTheta] = WrapAngle(x[kTheta]);  // a prediction alone leaves it unwrapped
  return x;
}

}  // namespace nmpc
