#pragma once
// Finiteness of every entry of a matrix or vector, for the checks on the
// control path's large blocks (the QP's H and C, the linearisation).
// x * 0 is 0 for finite x and NaN for an infinity or a NaN, so one
// vectorised sum decides; Eigen's allFinite() compares entry by entry and
// took ~10 us a step on the 61 x 61 and 120 x 61 blocks. Exact: no
// overflow is possible, and it needs IEEE arithmetic (no -ffast-math).

#include <Eigen/Core>

namespace nmpc {

template <class Derived>
bool AllFinite(const Eigen::DenseBase<Derived>& m) {
  return (m.derived().array() * 0.0).sum() == 0.0;
}

}  // namespace nmpc
