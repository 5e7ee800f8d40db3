#pragma once
// An independent solution of the NMPC's NLP by Ipopt (interior point, exact
// Hessian of the Lagrangian by differences), for the tests and the studies
// (tools/); never linked into the controller or the programs of the loop.
// Cost and constraints come from a plain rollout, derivatives from the
// dense sensitivities, so it shares only the model (17) and the Euler map
// with the SQP, not its condensing, QP or line search. Allocates freely.

#include <Eigen/Core>

#include "controller/euler_model.hpp"
#include "controller/nmpc_config.hpp"

namespace nmpc {

struct IpoptReferenceResult {
  bool solved = false;
  Eigen::VectorXd z;  // u_0..u_{N-1}, s
  double objective = 0.0;
  int status = -1;  // Ipopt::SolverReturn
};

IpoptReferenceResult SolveWithIpopt(const EulerModel& model, const NmpcConfig& config,
                                    const State& x0, const Eigen::VectorXd& z_start);

}  // namespace nmpc
