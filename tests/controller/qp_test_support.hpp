#pragma once
// Shared by the QP solver tests: random strictly convex QPs with a known
// interior point, the exact optimum by enumerating active sets (small
// problems), and the KKT residuals of a solution.

#include <Eigen/Core>
#include <random>

#include "controller/qp_problem.hpp"

namespace nmpc {

// n variables, m rows; each bound present with probability bound_prob. Every
// constraint holds with margin at a random interior point.
QpProblem RandomQp(std::mt19937& rng, int n, int m, double bound_prob);

// The optimum by enumerating active sets: the feasible KKT point with
// non-negative multipliers (unique for a strictly convex QP). Empty when the
// QP is infeasible.
Eigen::VectorXd SolveByEnumeration(const QpProblem& qp);

struct Kkt {
  double stationarity, primal, dual, complementarity;
};
Kkt KktResiduals(const QpProblem& qp, const QpSolution& s);

}  // namespace nmpc
