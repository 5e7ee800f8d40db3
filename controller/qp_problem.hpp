#pragma once
// A strictly convex QP in the form the NMPC produces:
//   minimise 1/2 z^T H z + g^T z
//   subject to lb <= z <= ub          (simple bounds, +-inf where absent)
//              C z <= d               (general rows)
// Bounds are kept apart from the general rows because most constraints of the
// NMPC are bounds and a solver can treat them in O(1) instead of O(n).

#include <Eigen/Core>
#include <vector>

namespace nmpc {

struct QpProblem {
  QpProblem(int num_variables, int num_rows)
      : H(num_variables, num_variables),
        g(num_variables),
        lb(num_variables),
        ub(num_variables),
        C(num_rows, num_variables),
        d(num_rows) {}
  int num_variables() const { return static_cast<int>(g.size()); }
  int num_rows() const { return static_cast<int>(d.size()); }

  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  Eigen::VectorXd lb, ub;
  Eigen::MatrixXd C;
  Eigen::VectorXd d;
  // Optional structure, a promise about C: rows r and r + P (r < P, 2P rows
  // in all) have opposite coefficients on the first mirrored_columns columns
  // and equal ones on the rest, as the NMPC's rows +-p_k - s <= p_max do. A
  // solver may then evaluate each pair with one product. P = 0: no promise.
  int mirrored_pairs = 0;
  int mirrored_columns = 0;
  // A further promise: the mirrored block is lower triangular, C(r, j) = 0
  // for r < j < mirrored_columns (the NMPC's p_k depends on u_0..u_{k-1}).
  bool mirrored_lower_triangular = false;
  // A promise of the caller that H, g and C hold finite numbers only (it
  // checked the parts it changed, as the SQP does once per linearisation
  // for the QP and its second-order correction): a solver may skip its own
  // pass over them. d, lb and ub are checked regardless.
  bool finite_matrices = false;
};

// A read-only view of a QP in the same form, whose matrices may be blocks of
// larger storage (a solver sized for n variables can then solve a smaller
// problem without allocating). Bind only to contiguous-column blocks, or
// Eigen::Ref makes a copy.
struct QpView {
  using MatrixRef = Eigen::Ref<const Eigen::MatrixXd>;
  using VectorRef = Eigen::Ref<const Eigen::VectorXd>;
  QpView(const QpProblem& qp)  // NOLINT: implicit on purpose
      : QpView(qp.H, qp.g, qp.lb, qp.ub, qp.C, qp.d) {
    mirrored_pairs = qp.mirrored_pairs;
    mirrored_columns = qp.mirrored_columns;
    mirrored_lower_triangular = qp.mirrored_lower_triangular;
    finite_matrices = qp.finite_matrices;
  }
  QpView(MatrixRef H_, VectorRef g_, VectorRef lb_, VectorRef ub_, MatrixRef C_, VectorRef d_)
      : H(H_), g(g_), lb(lb_), ub(ub_), C(C_), d(d_) {}
  int num_variables() const { return static_cast<int>(g.size()); }
  int num_rows() const { return static_cast<int>(d.size()); }

  MatrixRef H;
  VectorRef g, lb, ub;
  MatrixRef C;
  VectorRef d;
  int mirrored_pairs = 0;  // as in QpProblem
  int mirrored_columns = 0;
  bool mirrored_lower_triangular = false;
  bool finite_matrices = false;
};

enum class QpStatus {
  kOptimal,
  kInfeasible,      // the constraints admit no point (detected by the dual)
  kIterationLimit,  // max_iterations active-set changes without an answer
  kNotConvex,       // H is not numerically positive definite
  kNonFinite,       // non-finite data or iterates
};

const char* ToString(QpStatus s);

struct QpSolution {
  QpSolution(int num_variables, int num_rows)
      : z(num_variables), lambda_lower(num_variables), lambda_upper(num_variables),
        lambda_rows(num_rows), hz(num_variables), active(static_cast<size_t>(num_variables)) {}
  Eigen::VectorXd z;
  // Multipliers >= 0 with H z + g - lambda_lower + lambda_upper + C^T lambda_rows = 0.
  Eigen::VectorXd lambda_lower, lambda_upper, lambda_rows;
  Eigen::VectorXd hz;  // H z: formed for the objective, and kept (an SQP needs it too)
  double objective = 0.0;
  int iterations = 0;      // active-set changes (adds plus drops)
  int active_count = 0;
  // Indices of the active constraints (first active_count entries), in the
  // solver's numbering: [0, n) lower bounds, [n, 2n) upper bounds, [2n, 2n+m)
  // rows. Feed them back as a warm start.
  std::vector<int> active;
  QpStatus status = QpStatus::kIterationLimit;
};

}  // namespace nmpc
