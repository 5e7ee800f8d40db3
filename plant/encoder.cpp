#include "plant/encoder.hpp"

#include <cmath>
#include <numbers>

#include "plant/contract.hpp"

namespace nmpc {

QuadratureEncoder::QuadratureEncoder(int counts_per_rev, double metres_per_rad)
    : counts_per_rev_(counts_per_rev),
      step_(2.0 * std::numbers::pi * metres_per_rad / counts_per_rev) {
  NMPC_DEMAND(counts_per_rev >= 1 && std::isfinite(metres_per_rad) && metres_per_rad > 0.0,
              "QuadratureEncoder: {} counts per revolution and {} m/rad: need >= 1 and finite > 0", counts_per_rev,
              metres_per_rad);
}

void QuadratureEncoder::Reset(double quantity) { origin_ = quantity; }

std::int64_t QuadratureEncoder::Count(double quantity) const {
  return static_cast<std::int64_t>(std::floor((quantity - origin_) / step_));
}

double QuadratureEncoder::Decode(std::int64_t count) const {
  return origin_ + static_cast<double>(count) * step_;
}

}  // namespace nmpc
