#include "controller/paired_rows.hpp"

namespace nmpc {

PairedRows::PairedRows(int max_rows, int max_variables)
    : opposite_(static_cast<size_t>(max_variables)),
      first_(static_cast<size_t>(max_variables)),
      a_(max_rows / 2),
      e_(max_rows / 2) {}

bool PairedRows::Detect(const MatrixRef& C) {
  const auto m = C.rows();
  paired_ = false;
  if (m < 2 || m % 2 != 0 || m / 2 > a_.size() || C.cols() > static_cast<Eigen::Index>(first_.size())) return false;
  pairs_ = static_cast<int>(m / 2);
  columns_ = static_cast<int>(C.cols());
  for (int j = 0; j < columns_; ++j) {
    const auto upper = C.col(j).head(pairs_);
    const auto lower = C.col(j).tail(pairs_);
    if (lower == -upper) {
      opposite_[static_cast<size_t>(j)] = 1;
    } else if (lower == upper) {
      opposite_[static_cast<size_t>(j)] = 0;
    } else {
      return false;
    }
    int first = 0;
    while (first < pairs_ && upper[first] == 0.0) ++first;
    first_[static_cast<size_t>(j)] = first;
  }
  paired_ = true;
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
