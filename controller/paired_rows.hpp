#pragma once
// A kernel for C x when C's rows come in opposite pairs, as the NMPC's
// position rows +-(p_k + S_k du) - ds do: C = [A_o A_e; -A_o A_e] up to a
// permutation of the columns (each column's lower half is its upper half
// negated, "opposite", or equal to it, "equal"). Then
//   C x = [a + e; -a + e],  a = A_o x_o,  e = A_e x_e,
// half the products of the plain C x, and fewer again when the upper half
// has leading zeros in a column (S is lower triangular: p_k does not depend
// on u_j for j >= k), which are skipped. Tested against the plain products.
//
// Sized at construction; Detect and the products allocate nothing.

#include <vector>

#include <Eigen/Core>

namespace nmpc {

class PairedRows {
 public:
  using MatrixRef = Eigen::Ref<const Eigen::MatrixXd>;

  PairedRows(int max_rows, int max_variables);

  // Whether C's rows pair as above (an even number of rows, at least two);
  // the products below are for this C until the next Detect. It also
  // writes each row's squared norm |C_r|^2 to the first m entries of
  // squared_norms, in the same pass when the rows pair (a pair's two rows
  // have one norm, and the leading zeros add nothing). One pass, O(m n).
  bool Detect(const MatrixRef& C, Eigen::Ref<Eigen::VectorXd> squared_norms);
  bool paired() const { return paired_; }

  // out = C x.
  void Product(const MatrixRef& C, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> out);
  // out -= sum over i < count of (t z[i]) C.col(columns[i]).
  void SubtractColumns(const MatrixRef& C, const int* columns, const double* z, double t, int count,
                       Eigen::Ref<Eigen::VectorXd> out);

 private:
  void Combine(Eigen::Ref<Eigen::VectorXd> out, double sign);  // out = sign * [a + e; -a + e]
  // Detect's pass when the rows may pair: false at the first column that
  // does not; the upper half's norms in squared_norms.head(pairs_).
  bool DetectPairs(const MatrixRef& C, Eigen::Ref<Eigen::VectorXd> squared_norms);

  int pairs_ = 0;
  int columns_ = 0;
  bool paired_ = false;
  std::vector<signed char> opposite_;  // per column: 1 opposite, 0 equal
  std::vector<int> first_;             // per column: its first non-zero row in the upper half
  Eigen::VectorXd a_;                  // A_o x_o
  Eigen::VectorXd e_;                  // A_e x_e
};

}  // namespace nmpc
