#pragma once
// Finiteness of every entry of a matrix or vector, for the checks on the
// control path's large blocks (the QP's H and C): a kernel, tested against
// std::isfinite entry by entry. x * 0 is 0 for finite x and NaN for an
// infinity or a NaN, so a sum decides without a comparison per entry;
// several running sums keep the adds independent (a strided Eigen::Ref
// would get only one). Exact: nothing can overflow, given IEEE arithmetic
// (no -ffast-math). For any direct-access Eigen object with contiguous
// columns: Matrix, Map, Ref, Block. docs/controller.md has its figures.

#include <Eigen/Core>
#include <algorithm>

namespace nmpc {

namespace detail {
// The sums over column j's rows [first_row(j), rows).
template <class Derived, class FirstRow>
bool ColumnsFinite(const Eigen::DenseBase<Derived>& m, FirstRow first_row) {
  const Derived& d = m.derived();
  static_assert(Derived::InnerStrideAtCompileTime == 1 || Derived::InnerStrideAtCompileTime == Eigen::Dynamic);
  const Eigen::Index rows = Derived::IsRowMajor ? d.cols() : d.rows();
  const Eigen::Index cols = Derived::IsRowMajor ? d.rows() : d.cols();
  // Eight sums: pairs of them become one vector register each (the
  // compiler's straight-line vectoriser), four independent vector adds.
  double s[8] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  for (Eigen::Index j = 0; j < cols; ++j) {
    const double* p = d.data() + j * d.outerStride();
    Eigen::Index i = first_row(j);
    for (; i + 8 <= rows; i += 8) {
      for (int k = 0; k < 8; ++k) s[k] += p[i + k] * 0.0;
    }
    for (; i < rows; ++i) s[0] += p[i] * 0.0;
  }
  return ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7])) == 0.0;
}
}  // namespace detail

template <class Derived>
bool AllFinite(const Eigen::DenseBase<Derived>& m) {
  return detail::ColumnsFinite(m, [](Eigen::Index) { return Eigen::Index{0}; });
}

}  // namespace nmpc
