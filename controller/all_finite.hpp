#pragma once
// Finiteness of every entry of a matrix or vector, for the checks on the
// control path's large blocks (the QP's H and C, the linearisation).
// x * 0 is 0 for finite x and NaN for an infinity or a NaN, so sums decide;
// Eigen's allFinite() compares entry by entry and took ~10 us a step on the
// 61 x 61 and 120 x 61 blocks. Four running sums keep the adds independent
// (a strided Eigen::Ref would get only one). Exact: nothing can overflow,
// given IEEE arithmetic (no -ffast-math). For any direct-access Eigen object
// with contiguous columns: Matrix, Map, Ref, Block.

#include <Eigen/Core>

namespace nmpc {

template <class Derived>
bool AllFinite(const Eigen::DenseBase<Derived>& m) {
  const Derived& d = m.derived();
  static_assert(Derived::InnerStrideAtCompileTime == 1 || Derived::InnerStrideAtCompileTime == Eigen::Dynamic);
  const Eigen::Index rows = Derived::IsRowMajor ? d.cols() : d.rows();
  const Eigen::Index cols = Derived::IsRowMajor ? d.rows() : d.cols();
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  for (Eigen::Index j = 0; j < cols; ++j) {
    const double* p = d.data() + j * d.outerStride();
    Eigen::Index i = 0;
    for (; i + 4 <= rows; i += 4) {
      s0 += p[i] * 0.0;
      s1 += p[i + 1] * 0.0;
      s2 += p[i + 2] * 0.0;
      s3 += p[i + 3] * 0.0;
    }
    for (; i < rows; ++i) s0 += p[i] * 0.0;
  }
  return (s0 + s1) + (s2 + s3) == 0.0;
}

}  // namespace nmpc
