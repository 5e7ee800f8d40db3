#pragma once
// The controller's discrete-time model (the paper's Section IV-A): eq. (17)
// advanced by M explicit Euler substeps of delta = Delta / M with the input
// held, and its exact Jacobians through the substeps.
//
// sin(theta) and cos(theta) are advanced through the substeps by angle
// addition, the increment's sine and cosine by their Taylor series
// (|omega delta| is a few hundredths of a radian; truncated at rounding
// level), a few multiply-adds where the library's sin and cos would be a
// large share of each substep (docs/controller.md). A step evaluates them
// once, or takes them from the caller (SinCos),
// which a rollout carries from sample to sample. The result differs from the
// plain substeps in the last bits only (tests/controller/euler_model_test.cpp).

#include "plant/cartpole_ode.hpp"

namespace nmpc {

class EulerModel {
 public:
  // sample_s finite and > 0, substeps >= 1 (a contract).
  EulerModel(const LumpedConstants& constants, double sample_s, int substeps);

  // What Step records of each substep: the entering state and sin, cos of
  // its theta.
  static constexpr int kRecord = 6;

  // sin and cos of a state's theta.
  struct SinCos {
    double s, c;
  };
  static SinCos SinCosOf(const State& x);

  // x_{k+1} = f(x_k, u_k); when `entering` is given, each substep's record
  // goes there (kRecord x M, column-major), for JacobiansAlong. When `angle`
  // is given it holds sin and cos of x's theta on entry (nothing evaluates
  // them) and of the result's on return, for the next step of a rollout.
  State Step(const State& x, double u, double* entering = nullptr, SinCos* angle = nullptr) const;
  // Step of up to kMaxTogether independent states at once, in place (x[b]
  // with u[b], recorded into entering[b] when that is not null): the
  // substeps of one state form a chain of dependent operations, so several
  // chains advanced side by side fill the pipeline that one leaves idle.
  // Each result equals Step's to the bit.
  static constexpr int kMaxTogether = 4;
  void StepTogether(int count, State* x, const double* u, double* const* entering,
                    SinCos* angle = nullptr) const;
  // A = df/dx and B = df/du along the substeps recorded by Step: the
  // substeps' Jacobians are independent of each other here, unlike in
  // StepWithJacobians, where each waits for the state before it.
  void JacobiansAlong(const double* entering, double u, StateMatrix* A, State* B) const;
  // JacobiansAlong of up to kMaxTogether samples at once (entering[b] with
  // u[b] into A[b], B[b]), one per lane of a vector: the samples' chains
  // through their substeps are independent, so each operation serves all
  // of them. Each result equals JacobiansAlong's to the bit.
  void JacobiansAlongTogether(int count, const double* const* entering, const double* u, StateMatrix* const* A,
                              State* const* B) const;
  // Step and its Jacobians chained substep by substep: the independent
  // reference that JacobiansAlong is tested against, and what the tests'
  // DenseSensitivities builds on. (Linearize rolls out first, then uses
  // JacobiansAlong.)
  void StepWithJacobians(const State& x, double u, State* next, StateMatrix* A, State* B) const;
  // x advanced by duration_s >= 0 under u held, by explicit Euler on eq.
  // (17) as written (CartPoleRhs, sin and cos at every step) in
  // ceil(duration_s / delta) equal steps, none longer than delta: for a
  // duration that is not a whole sample, such as the loop delay the
  // controller predicts over. Over one whole sample it is Step but for the
  // last bits. A duration of zero returns x.
  State Advance(const State& x, double u, double duration_s) const;

  // The model's input is u + offset wherever it is stepped or linearised:
  // an estimated input disturbance (EkfEstimator's force bias, in PWM
  // units), so that a plan of commands u compensates it. Zero by default;
  // with zero the arithmetic is that of u alone, to the bit.
  void set_input_offset(double offset) { input_offset_ = offset; }
  double input_offset() const { return input_offset_; }

  const LumpedConstants& constants() const { return constants_; }
  double sample_s() const { return sample_s_; }
  int substeps() const { return substeps_; }

 private:
  LumpedConstants constants_;
  double sample_s_;
  int substeps_;
  double delta_;
  double input_offset_ = 0.0;

  // u + input_offset_, and u itself (not u + 0.0, which would turn -0.0
  // into +0.0) when there is no offset.
  double Input(double u) const { return input_offset_ == 0.0 ? u : u + input_offset_; }
};

}  // namespace nmpc
