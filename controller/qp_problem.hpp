#pragma once
// A strictly convex QP:
//   minimise 1/2 z^T H z + g^T z
//   subject to lb <= z <= ub          (simple bounds, +-inf where absent)
//              C z <= d               (general rows)
// Bounds are kept apart from the general rows because most constraints of the
// NMPC are bounds, and a solver can treat a bound in O(1) instead of O(n).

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
  Eigen::VectorXd lb;
  Eigen::VectorXd ub;
  Eigen::MatrixXd C;
  Eigen::VectorXd d;
};

// A read-only view of a QP in the same form, whose matrices may be blocks of
// larger storage (a solver sized for n variables can then solve a smaller
// problem without allocating). Bind only to contiguous-column blocks, or
// Eigen::Ref makes a copy.
struct QpView {
  using MatrixRef = Eigen::Ref<const Eigen::MatrixXd>;
  using VectorRef = Eigen::Ref<const Eigen::VectorXd>;
  QpView(const QpProblem& qp)  // NOLINT: implicit on purpose
      : QpView(qp.H, qp.g, qp.lb, qp.ub, qp.C, qp.d) {}
  QpView(MatrixRef H_, VectorRef g_, VectorRef lb_, VectorRef ub_, MatrixRef C_, VectorRef d_)
      : H(H_), g(g_), lb(lb_), ub(ub_), C(C_), d(d_) {}
  int num_variables() const { return static_cast<int>(g.size()); }
  int num_rows() const { return static_cast<int>(d.size()); }

  MatrixRef H;
  VectorRef g;
  VectorRef lb;
  VectorRef ub;
  MatrixRef C;
  VectorRef d;
};

enum class QpStatus {
  kOptimal,
  kInfeasible,      // the constraints admit no point (detected by the dual)
  kIterationLimit,  // max_iterations active-set changes without an answer
  kNotConvex,       // H is not numerically positive definite
  kNonFinite,       // non-finite data or iterates
  kInvalidInput,    // sizes that do not fit the solver or each other (a caller's bug)
  kDeadline,        // the control step's deadline came first: the solve was abandoned
};

const char* ToString(QpStatus s);

struct QpSolution {
  QpSolution(int num_variables, int num_rows)
      : z(num_variables),
        lambda_lower(num_variables),
        lambda_upper(num_variables),
        lambda_rows(num_rows),
        hz(num_variables),
        active(static_cast<size_t>(num_variables)) {}
  Eigen::VectorXd z;
  // Multipliers >= 0 with H z + g - lambda_lower + lambda_upper + C^T lambda_rows = 0.
  Eigen::VectorXd lambda_lower;
  Eigen::VectorXd lambda_upper;
  Eigen::VectorXd lambda_rows;
  Eigen::VectorXd hz;  // H z: formed for the objective, and kept (an SQP needs it too)
  double objective = 0.0;
  int iterations = 0;  // active-set changes (adds plus drops)
  int active_count = 0;
  // Indices of the active constraints (first active_count entries), in the
  // solver's numbering: [0, n) lower bounds, [n, 2n) upper bounds, [2n, 2n+m)
  // rows. Feed them back as a warm start.
  std::vector<int> active;
  QpStatus status = QpStatus::kIterationLimit;
};

}  // namespace nmpc
