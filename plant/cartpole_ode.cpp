#include "plant/cartpole_ode.hpp"

#include <cmath>

namespace nmpc {

State CartPoleRhs(const LumpedConstants& c, const State& x, double u) {
  return CartPoleRhs(c, x, std::sin(x[kTheta]), std::cos(x[kTheta]), u);
}

void CartPoleRhsJacobians(const LumpedConstants& c, const State& x, double u, State* xdot,
                          StateMatrix* dgdx, State* dgdu) {
  CartPoleRhsJacobians(c, x, std::sin(x[kTheta]), std::cos(x[kTheta]), u, xdot, dgdx, dgdu);
}

}  // namespace nmpc
