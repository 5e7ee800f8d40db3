#include "src/plausibility.hpp"

#include <cmath>

#include "plant/lumped_constants.hpp"

namespace nmpc {

PlausibilityLimits DefaultPlausibilityLimits(const PhysicalParameters& p) {
  const RigidDriveModel d = DeriveRigidDriveModel(p);
  PlausibilityLimits l;
  l.max_abs_p_m = p.rail.end_stop_m + kRailMargin;
  l.max_speed_m_per_s = p.drive.supply_voltage_V / p.motor.back_emf_constant_Vs_per_rad * p.drive.pulley_radius_m;
  const double moment = d.pendulum_mass_kg * d.com_distance_m;  // m_p l_c
  const double fall = std::sqrt(4.0 * p.gravity_m_per_s2 * moment / d.pivot_inertia_kgm2);
  const double impact = (1.0 + p.rail.restitution) * l.max_speed_m_per_s * moment / d.pivot_inertia_kgm2;
  l.max_angular_speed_rad_per_s = fall + impact;
  return l;
}

const char* ToString(StopReason reason) {
  switch (reason) {
    case StopReason::kNone: return "none";
    case StopReason::kCartPosition: return "cart_position";
    case StopReason::kCartSpeed: return "cart_speed";
    case StopReason::kPendulumSpeed: return "pendulum_speed";
    case StopReason::kNonFinite: return "non_finite_measurement";
  }
  return "unknown";
}

PlausibilityVerdict PlausibilityCheck::Check(double p, double theta, std::uint64_t board_time_us) noexcept {
  PlausibilityVerdict v;
  if (!have_frame_) finite_us_ = board_time_us;
  have_frame_ = true;
  if (!limits_.enabled) return v;
  if (!std::isfinite(p) || !std::isfinite(theta)) {
    const double stale_s = static_cast<double>(board_time_us - finite_us_) * 1e-6;
    // Compared in whole microseconds, as the board counts them.
    if (board_time_us - finite_us_ > static_cast<std::uint64_t>(std::llround(limits_.max_non_finite_s * 1e6))) {
      v = {StopReason::kNonFinite, stale_s, limits_.max_non_finite_s};
    }
    return v;
  }
  if (std::abs(p) > limits_.max_abs_p_m) {
    v = {StopReason::kCartPosition, std::abs(p), limits_.max_abs_p_m};
  } else if (have_finite_ && board_time_us > finite_us_) {
    const double span = static_cast<double>(board_time_us - finite_us_) * 1e-6;
    const double speed = std::abs(p - p_) / span;
    const double angular = std::abs(theta - theta_) / span;
    if (speed > limits_.max_speed_m_per_s) {
      v = {StopReason::kCartSpeed, speed, limits_.max_speed_m_per_s};
    } else if (angular > limits_.max_angular_speed_rad_per_s) {
      v = {StopReason::kPendulumSpeed, angular, limits_.max_angular_speed_rad_per_s};
    }
  }
  p_ = p;
  theta_ = theta;
  finite_us_ = board_time_us;
  have_finite_ = true;
  return v;
}

}  // namespace nmpc
