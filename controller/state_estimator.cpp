#include "controller/state_estimator.hpp"

#include <cmath>
#include <limits>

#include "plant/contract.hpp"

namespace nmpc {

StateEstimator::StateEstimator(double sample_s) : sample_s_(sample_s) {
  NMPC_DEMAND(std::isfinite(sample_s) && sample_s > 0.0, "StateEstimator: sample_s = {} s, must be finite and > 0",
              sample_s);
}

State StateEstimator::Update(double p, double theta, double dt) {
  const double span = dt > 0.0 ? dt : sample_s_;
  State x;
  if (!std::isfinite(p) || !std::isfinite(theta)) {
    // A bad sample must not poison the next difference: keep the last good one.
    x.setConstant(std::numeric_limits<double>::quiet_NaN());
    return x;
  }
  x[kP] = p;
  x[kTheta] = WrapAngle(theta);
  if (has_previous_) {
    x[kV] = (p - p_prev_) / span;
    x[kOmega] = WrapAngle(theta - theta_prev_) / span;
  } else {
    x[kV] = 0.0;
    x[kOmega] = 0.0;
  }
  p_prev_ = p;
  theta_prev_ = theta;
  has_previous_ = true;
  return x;
}

}  // namespace nmpc
