#include "controller/paired_rows.hpp"

#include <algorithm>
#include <cmath>

#include "plant/contract.hpp"

namespace nmpc {

PairedRows::PairedRows(int max_rows, int max_variables)
    : opposite_(static_cast<size_t>(NMPC_DEMAND_SIZE(max_variables, 1, "PairedRows: max_variables"))),
      first_(static_cast<size_t>(max_variables)),
      a_(NMPC_DEMAND_SIZE(max_rows, 0, "PairedRows: max_rows") / 2),
      e_(max_rows / 2) {}

bool PairedRows::Detect(const MatrixRef& C, Eigen::Ref<Eigen::VectorXd> squared_norms) {
  const auto m = C.rows();
  auto norms = squared_norms.head(m);
  paired_ = m >= 2 && m % 2 == 0 && m / 2 <= a_.size() && C.cols() <= static_cast<Eigen::Index>(first_.size());
  if (paired_) {
    pairs_ = static_cast<int>(m / 2);
    columns_ = static_cast<int>(C.cols());
    paired_ = DetectPairs(C, norms);
  }
  if (paired_) {
    norms.tail(pairs_) = norms.head(pairs_);
  } else {
    norms.setZero();
    for (Eigen::Index j = 0; j < C.cols(); ++j) norms += C.col(j).cwiseAbs2();
  }
  return paired_;
}

namespace {

// Sum of |a_i - sign b_i| over [begin, end): zero exactly when a_i = sign b_i
// for every i, with finite entries (an infinity or a NaN gives a NaN).
// Four running sums, which the compiler makes vector adds: a comparison of
// doubles per entry would not vectorise (GCC 12).
double AbsoluteDifference(const double* a, const double* b, double sign, int begin, int end) {
  double s[4] = {0.0, 0.0, 0.0, 0.0};
  int i = begin;
  for (; i + 4 <= end; i += 4)
    for (int k = 0; k < 4; ++k) s[k] += std::abs(a[i + k] - sign * b[i + k]);
  for (; i < end; ++i) s[0] += std::abs(a[i] - sign * b[i]);
  return (s[0] + s[1]) + (s[2] + s[3]);
}

}  // namespace

bool PairedRows::DetectPairs(const MatrixRef& C, Eigen::Ref<Eigen::VectorXd> squared_norms) {
  const int pairs = pairs_;  // a local bound: the stores to norms cannot change it, so the loops vectorise
  double* norms = squared_norms.data();
  std::fill(norms, norms + pairs, 0.0);
  for (int j = 0; j < columns_; ++j) {
    const double* upper = C.col(j).data();
    const double* lower = upper + pairs;
    int first = 0;
    while (first < pairs && upper[first] == 0.0) ++first;
    // Below the upper half's leading zeros the lower half is zero too; the
    // first non-zero entry decides the column's kind, and the rest follow it
    // exactly (a NaN or an infinity never pairs).
    const bool opposite = first == pairs || lower[first] == -upper[first];
    const double sign = opposite ? -1.0 : 1.0;
    if (AbsoluteDifference(lower, upper, 0.0, 0, first) + AbsoluteDifference(lower, upper, sign, first, pairs) != 0.0)
      return false;
    for (int i = first; i < pairs; ++i) norms[i] += upper[i] * upper[i];
    opposite_[static_cast<size_t>(j)] = opposite ? 1 : 0;
    first_[static_cast<size_t>(j)] = first;
  }
  return true;
}

void PairedRows::Combine(Eigen::Ref<Eigen::VectorXd> out, double sign) {
  const auto a = a_.head(pairs_);
  const auto e = e_.head(pairs_);
  out.head(pairs_) += sign * (a + e);
  out.tail(pairs_) += sign * (e - a);
}

void PairedRows::Product(const MatrixRef& C, const Eigen::Ref<const Eigen::VectorXd>& x,
                         Eigen::Ref<Eigen::VectorXd> out) {
  out.setZero();
  a_.head(pairs_).setZero();
  e_.head(pairs_).setZero();
  for (int j = 0; j < columns_; ++j) {
    const int first = first_[static_cast<size_t>(j)];
    auto& sum = opposite_[static_cast<size_t>(j)] ? a_ : e_;
    sum.segment(first, pairs_ - first) += x[j] * C.col(j).segment(first, pairs_ - first);
  }
  Combine(out, 1.0);
}

void PairedRows::SubtractColumns(const MatrixRef& C, const int* columns, const double* z, double t, int count,
                                 Eigen::Ref<Eigen::VectorXd> out) {
  a_.head(pairs_).setZero();
  e_.head(pairs_).setZero();
  for (int i = 0; i < count; ++i) {
    const int j = columns[i];
    const int first = first_[static_cast<size_t>(j)];
    auto& sum = opposite_[static_cast<size_t>(j)] ? a_ : e_;
    sum.segment(first, pairs_ - first) += (t * z[i]) * C.col(j).segment(first, pairs_ - first);
  }
  Combine(out, -1.0);
}

}  // namespace nmpc
