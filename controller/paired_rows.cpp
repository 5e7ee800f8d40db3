#include "controller/paired_rows.hpp"

#include <algorithm>

namespace nmpc {

PairedRows::PairedRows(int max_rows, int max_variables)
    : opposite_(static_cast<size_t>(max_variables)),
      first_(static_cast<size_t>(max_variables)),
      a_(max_rows / 2),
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

bool PairedRows::DetectPairs(const MatrixRef& C, Eigen::Ref<Eigen::VectorXd> squared_norms) {
  double* norms = squared_norms.data();
  std::fill(norms, norms + pairs_, 0.0);
  for (int j = 0; j < columns_; ++j) {
    const double* upper = C.col(j).data();
    const double* lower = upper + pairs_;
    int first = 0;
    while (first < pairs_ && upper[first] == 0.0) ++first;
    for (int i = 0; i < first; ++i)
      if (lower[i] != 0.0) return false;
    // The first non-zero entry decides the column's kind, the rest must
    // follow it: an exact comparison, so a NaN never pairs.
    const bool opposite = first == pairs_ || lower[first] == -upper[first];
    const double sign = opposite ? -1.0 : 1.0;
    int mismatches = 0;
    for (int i = first; i < pairs_; ++i) {
      mismatches += lower[i] != sign * upper[i];
      norms[i] += upper[i] * upper[i];
    }
    if (mismatches != 0) return false;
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
