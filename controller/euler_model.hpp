#pragma once
// The controller's discrete-time model (the paper's Section IV-A): eq. (17)
// advanced by M explicit Euler substeps of delta = Delta / M with the input
// held, and its exact Jacobians through the substeps.

#include "plant/cartpole_ode.hpp"

namespace nmpc {

class EulerModel {
 public:
  EulerModel(const LumpedConstants& constants, double sample_s, int substeps);

  // x_{k+1} = f(x_k, u_k); when `entering` is given, the state entering each
  // substep goes there (4 x M, column-major), for JacobiansAlong.
  State Step(const State& x, double u, double* entering = nullptr) const;
  // A = df/dx and B = df/du along substep states recorded by Step: the
  // substeps' Jacobians are independent of each other here, unlike in
  // StepWithJacobians, where each waits for the state before it.
  void JacobiansAlong(const double* entering, double u, StateMatrix* A, State* B) const;
  // Same, with A = df/dx and B = df/du (and the substep states, when given).
  void StepWithJacobians(const State& x, double u, State* next, StateMatrix* A, State* B,
                         double* entering = nullptr) const;

  const LumpedConstants& constants() const { return constants_; }
  double sample_s() const { return sample_s_; }
  int substeps() const { return substeps_; }

 private:
  LumpedConstants constants_;
  double sample_s_;
  int substeps_;
  double delta_;
};

}  // namespace nmpc
