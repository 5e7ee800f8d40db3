#pragma once
// The controller's plausibility check on its own input, one place for both
// `testbench run` and nmpc-controller (ControllerLoop calls it on every
// frame): a measured cart position beyond the rail, or a speed implied by
// two consecutive finite measurements beyond what the rig can move, cannot
// be the plant; it is an encoder or wiring fault, and the loop stops the
// motor (a zero COMMAND, then DISARM; it never resumes by itself). A
// non-finite measurement is not judged here: the controller's bounded
// command path answers it (a fallback, counted) for up to
// max_non_finite_s, after which the loop stops the motor too.
//
// The speeds are differences over the board's clock (dt from the frames'
// board times, so a lost frame lengthens the span), against the last finite
// measurement: a stretch of non-finite frames does not shorten it.

#include <cstdint>

#include "plant/physical_parameters.hpp"

namespace nmpc {

struct PlausibilityLimits {
  bool enabled = true;
  double max_abs_p_m = 0.85;                   // |p| beyond this is not on the rail
  double max_speed_m_per_s = 11.25;            // |dp/dt| between two measurements
  double max_angular_speed_rad_per_s = 65.7;   // |dtheta/dt| between two measurements
  double max_non_finite_s = 0.1;               // board time since the last finite measurement
};

// The defaults of a parameter file (docs/controller.md, "Plausibility"):
// the end stops plus kRailMargin; the cart's no-load speed at the full
// supply voltage, V_s / K_e * r; the pendulum's speed at the bottom of a fall
// from upright at rest, sqrt(4 g m_p l_c / J_p), plus the jump that an end
// stop's impact at that cart speed gives it, (1 + e) v_max m_p l_c / J_p.
PlausibilityLimits DefaultPlausibilityLimits(const PhysicalParameters& p);

// Room beyond the end stops for the belt's stretch and the stops' give.
inline constexpr double kRailMargin = 0.05;

enum class StopReason : std::uint8_t {
  kNone,
  kCartPosition,   // |p| > max_abs_p_m
  kCartSpeed,      // |dp/dt| > max_speed_m_per_s
  kPendulumSpeed,  // |dtheta/dt| > max_angular_speed_rad_per_s
  kNonFinite,      // non-finite for longer than max_non_finite_s
};
const char* ToString(StopReason reason);

struct PlausibilityVerdict {
  StopReason reason = StopReason::kNone;
  double value = 0.0;  // what broke the bound (m, m/s, rad/s or s)
  double bound = 0.0;
};

class PlausibilityCheck {
 public:
  explicit PlausibilityCheck(const PlausibilityLimits& limits) : limits_(limits) {}
  // One frame's decoded measurement at board time `board_time_us` (never
  // decreasing). Allocates nothing.
  PlausibilityVerdict Check(double p, double theta, std::uint64_t board_time_us) noexcept;
  const PlausibilityLimits& limits() const { return limits_; }

 private:
  PlausibilityLimits limits_;
  bool have_finite_ = false;
  bool have_frame_ = false;
  double p_ = 0.0, theta_ = 0.0;
  std::uint64_t finite_us_ = 0;  // board time of the last finite measurement (or of the first frame)
};

}  // namespace nmpc
