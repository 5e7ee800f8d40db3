#pragma once
// The NMPC's QP as the SQP poses it, for the QP solver's tests: built fresh
// (allocating) at a state and plan, and the warm start's shift of an active
// set by whole samples, as Sqp::ShiftWarmStart shifts it.

#include <vector>

#include <Eigen/Core>

#include "controller/euler_model.hpp"
#include "controller/nmpc_config.hpp"
#include "controller/qp_problem.hpp"

namespace nmpc {

// The QP of the SQP iteration at the plan u (N inputs, slack zero) from x0:
// N + 1 variables, the input bounds, the 2N position rows.
QpProblem NmpcQpAt(const EulerModel& model, const NmpcConfig& config, const State& x0, const Eigen::VectorXd& u);

// The active set of an N-sample NMPC QP with every constraint on u_k and
// p_k moved to k - samples (those that fall off the front dropped); the
// slack's bound kept.
std::vector<int> ShiftedActiveSet(const std::vector<int>& active, int horizon, int samples);

}  // namespace nmpc
