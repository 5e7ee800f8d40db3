#pragma once
// An incremental quadrature encoder: it counts edges of a disc with
// `counts_per_rev` quadrature counts per shaft revolution, relative to where
// the shaft was at reset. Counting is floor-based, as a real counter is:
// the count changes exactly when an edge is crossed, in either direction.

#include <cstdint>

namespace nmpc {

class QuadratureEncoder {
 public:
  // `metres_per_rad` converts shaft angle to the measured quantity (1 for an
  // angle; the pulley radius for the cart, whose encoder is on the motor).
  // counts_per_rev >= 1 and metres_per_rad finite and > 0 (a contract).
  QuadratureEncoder(int counts_per_rev, double metres_per_rad = 1.0);

  void Reset(double quantity);  // the shaft is here at count 0
  std::int64_t Count(double quantity) const;
  // Measured quantity for a count: the reset value plus whole counts.
  double Decode(std::int64_t count) const;
  double Measure(double quantity) const { return Decode(Count(quantity)); }
  // Resolution of the measured quantity (one count).
  double step() const { return step_; }
  int counts_per_rev() const { return counts_per_rev_; }

 private:
  int counts_per_rev_;
  double step_;  // quantity per count
  double origin_ = 0.0;
};

// The rig's two encoders: the cart's on the motor shaft, the pendulum's on the pivot.
struct EncoderPair {
  QuadratureEncoder cart;
  QuadratureEncoder pendulum;
};

}  // namespace nmpc
