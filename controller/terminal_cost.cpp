#include "controller/terminal_cost.hpp"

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
  StateMatrix a;
  State b;
  UprightLinearisation(model, &a, &b);
  const State pb = p * b;
  return -(pb.transpose() * a) / (r + b.dot(pb));
}

}  // namespace nmpc
