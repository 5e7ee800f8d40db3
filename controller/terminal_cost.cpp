#include "controller/terminal_cost.hpp"

#include <cmath>

#include "plant/contract.hpp"

namespace nmpc {
namespace {
// The recursion contracts with the square of the closed loop's slowest
// eigenvalue (~0.9 at this rig's weights): a few hundred iterations reach
// rounding level; the cap is far above that.
constexpr double kRiccatiTolerance = 1e-14;
constexpr int kMaxRiccatiIterations = 100000;

void UprightLinearisation(const EulerModel& model, StateMatrix* a, State* b) {
  State next;
  model.StepWithJacobians(State::Zero(), 0.0, &next, a, b);
}
}  // namespace

StateMatrix UprightRiccatiMatrix(const EulerModel& model, const State& q, double r) {
  NMPC_DEMAND(q.allFinite() && (q.array() >= 0.0).all() && std::isfinite(r) && r > 0.0,
              "UprightRiccatiMatrix: q = ({}, {}, {}, {}) must be finite and >= 0, r = {} finite and > 0", q[0], q[1],
              q[2], q[3], r);
  StateMatrix a;
  State b;
  UprightLinearisation(model, &a, &b);
  StateMatrix p = q.asDiagonal();
  for (int it = 0; it < kMaxRiccatiIterations; ++it) {
    const State pb = p * b;
    const Eigen::RowVector4d bpa = pb.transpose() * a;
    StateMatrix next = a.transpose() * p * a - bpa.transpose() * bpa / (r + b.dot(pb));
    next.diagonal() += q;
    next = 0.5 * (next + next.transpose());
    const double change = (next - p).cwiseAbs().maxCoeff();
    p = next;
    if (change <= kRiccatiTolerance * p.cwiseAbs().maxCoeff()) break;
  }
  return p;
}

Eigen::RowVector4d UprightLqrGain(const EulerModel& model, const StateMatrix& p, double r) {
  NMPC_DEMAND(p.allFinite() && std::isfinite(r) && r > 0.0, "UprightLqrGain: P must be finite, r = {} finite and > 0",
              r);
  StateMatrix a;
  State b;
  UprightLinearisation(model, &a, &b);
  const State pb = p * b;
  return -(pb.transpose() * a) / (r + b.dot(pb));
}

}  // namespace nmpc
