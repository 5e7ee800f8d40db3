#pragma once
// The angle wrap that every layer uses (the estimator, the controller's
// balancing test, the run report, the video's read-outs): header-only, so
// that render, which links no model library, reaches it too.

#include <cmath>
#include <numbers>

namespace nmpc {

// theta mapped to (-pi, pi], as fmod(theta + pi, 2 pi) - pi moved into
// range: pi and -pi both give pi, a zero of either sign gives +0, NaN and
// infinities give NaN. The sum theta + pi is rounded, so the result is
// within an ulp of 2 pi of the exact wrap for |theta| <= pi, and within
// ulp(theta) plus the number of turns times the rounding of 2 pi (2.4e-16)
// beyond, as an angle: an input within that of +-pi may come back at
// either end of the range.
inline double WrapAngle(double theta) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double w = std::fmod(theta + std::numbers::pi, kTwoPi);
  if (w <= 0.0) w += kTwoPi;  // fmod keeps the sign of its argument
  return w - std::numbers::pi;
}

}  // namespace nmpc
