#pragma once
// The full sensitivity matrix of a rollout, for tests and reference
// solvers (reference/ipopt_reference.cpp): the controller never
// forms it (shooting.hpp condenses without it).

#include <Eigen/Core>

#include "controller/euler_model.hpp"

namespace nmpc {

// S (4N x N): block (k-1, j) = d x_k / d u_j, by the chain rule (14) written
// out densely along EulerModel::StepWithJacobians. Allocates.
Eigen::MatrixXd DenseSensitivities(const EulerModel& model, const State& x0, const Eigen::VectorXd& u);

}  // namespace nmpc
