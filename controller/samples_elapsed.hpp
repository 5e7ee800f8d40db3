#pragma once
// The whole number of samples an interval spans, for the warm start's shift
// and the estimator's predictions: dt rounded to samples of sample_s, within
// [1, most]. An interval that is not positive or not finite counts as one
// sample. The ratio is clamped before it is rounded, so that no interval,
// however long, wraps the conversion to int.

#include <algorithm>
#include <cmath>

namespace nmpc {

inline int SamplesElapsed(double dt, double sample_s, int most) noexcept {
  if (!(dt > 0.0) || !std::isfinite(dt)) return 1;
  return static_cast<int>(std::lround(std::clamp(dt / sample_s, 1.0, static_cast<double>(most))));
}

}  // namespace nmpc
