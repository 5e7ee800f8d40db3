#include "controller/euler_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "plant/contract.hpp"

namespace nmpc {
namespace {
// The angle increment h = delta omega up to which AdvanceAngle's series
// reach rounding level: to h^8 up to kShortSeries (|omega| = 10 rad/s at
// delta = 2.5 ms; the next terms below 3e-20), to h^12 up to kLongSeries
// (40 rad/s; below 1e-22). Beyond, the library's sin and cos.
constexpr double kShortSeries = 0.025;
constexpr double kLongSeries = 0.1;

// (sin, cos) of theta_new from those of theta_old. The increment is the
// difference of the two stored angles, not delta omega, so that the pair
// follows the rounded angle the state holds, not the unrounded sum.
inline void AdvanceAngle(double theta_old, double theta_new, double* s, double* c) {
  const double h = theta_new - theta_old;
  if (std::abs(h) > kLongSeries) {
    *s = std::sin(theta_new);
    *c = std::cos(theta_new);
    return;
  }
  // Taylor series, grouped by powers h^2, h^4, h^8 (Estrin): the rollout is
  // a chain of dependent substeps, so the series' latency counts, not its
  // flops.
  // The coefficients are the reciprocal factorials, multiplied: a division
  // by 6 would cost three times the latency of a product, and several per
  // substep queue on the one divider (the substep's 1 / d needs it too).
  constexpr double k3 = 1.0 / 6.0, k5 = 1.0 / 120.0, k7 = 1.0 / 5040.0, k9 = 1.0 / 362880.0, k11 = 1.0 / 39916800.0;
  constexpr double k4 = 1.0 / 24.0, k6 = 1.0 / 720.0, k8 = 1.0 / 40320.0, k10 = 1.0 / 3628800.0, k12 = 1.0 / 479001600.0;
  const double h2 = h * h, h4 = h2 * h2;
  double sin_h, cos_h_minus_1;
  if (std::abs(h) <= kShortSeries) {
    sin_h = h * ((1.0 - h2 * k3) + h4 * (k5 - h2 * k7));
    cos_h_minus_1 = h2 * ((-0.5 + h2 * k4) + h4 * (-k6 + h2 * k8));
  } else {
    const double h8 = h4 * h4;
    sin_h = h * ((1.0 - h2 * k3) + h4 * (k5 - h2 * k7) + h8 * (k9 - h2 * k11));
    cos_h_minus_1 = h2 * ((-0.5 + h2 * k4) + h4 * (-k6 + h2 * k8) + h8 * (-k10 + h2 * k12));
  }
  const double s0 = *s, c0 = *c;
  *s = s0 + (s0 * cos_h_minus_1 + c0 * sin_h);
  *c = c0 + (c0 * cos_h_minus_1 - s0 * sin_h);
}

void Record(double* out, const State& x, double s, double c) {
  for (int j = 0; j < 4; ++j) out[j] = x[j];
  out[4] = s;
  out[5] = c;
}
}  // namespace

EulerModel::EulerModel(const LumpedConstants& constants, double sample_s, int substeps)
    : constants_(constants), sample_s_(sample_s), substeps_(substeps), delta_(sample_s / substeps) {
  NMPC_DEMAND(std::isfinite(sample_s) && sample_s > 0.0, "EulerModel: sample_s = {} s, must be finite and > 0",
              sample_s);
  NMPC_DEMAND(substeps >= 1, "EulerModel: substeps = {}, must be >= 1", substeps);
}

namespace {
// One substep of x (s, c: sin and cos of its theta), recorded first when
// `record` is given; the angle pair advanced unless `last` (nothing needs it).
//
// Eq. (17) is regrouped here (cartpole_ode.hpp has it as written) so that
// the dependent chain from one substep's omega to the next is short:
// with w1 = drive - s omega^2 (drive = k1 u - k2 v) and w2 = g s - k3 omega,
//   d vdot     = (a1 drive + g c s) - omega (a1 s omega + k3 c),
//   d omegadot = (c drive + a2 g s) - omega (c s omega + a2 k3),
// the bracketed parts and delta / d waiting on nothing that omega feeds
// within the substep (6 dependent operations instead of 9).
inline void Substep(const LumpedConstants& k, double delta, double u, bool last, State* x, double* s, double* c,
                    double* record) {
  if (record) Record(record, *x, *s, *c);
  const double v = (*x)[kV], w = (*x)[kOmega], sn = *s, co = *c;
  const double drive = k.k1 * u - k.k2 * v;
  const double scale = delta / (k.b - co * co);
  const double v_rate = (k.a1 * drive + k.g * co * sn) - w * (k.a1 * sn * w + k.k3 * co);
  const double w_rate = (co * drive + k.a2 * k.g * sn) - w * (co * sn * w + k.a2 * k.k3);
  const double theta_old = (*x)[kTheta];
  (*x)[kP] += delta * v;
  (*x)[kTheta] += delta * w;
  (*x)[kV] = v + v_rate * scale;
  (*x)[kOmega] = w + w_rate * scale;
  if (!last) AdvanceAngle(theta_old, (*x)[kTheta], s, c);
}
}  // namespace

EulerModel::SinCos EulerModel::SinCosOf(const State& x) { return {std::sin(x[kTheta]), std::cos(x[kTheta])}; }

State EulerModel::Step(const State& x, double u, double* entering, SinCos* angle) const {
  State xi = x;
  StepTogether(1, &xi, &u, entering ? &entering : nullptr, angle);
  return xi;
}

namespace {
// The side-by-side loops take their count at compile time; a call picks
// the instance from a table of them, one per count in [1, kMaxTogether], and
// does nothing for a count outside it.
template <class Fn, std::size_t kSize>
Fn ForCount(const Fn (&table)[kSize], int count) {
  static_assert(kSize == EulerModel::kMaxTogether);
  return count >= 1 && count <= static_cast<int>(kSize) ? table[count - 1] : nullptr;
}

// StepTogether for a count known at compile time, so that the loop over the
// states unrolls (one state, the usual case, then costs what a plain loop
// over the substeps does).
template <int kCount>
void StepSideBySide(const LumpedConstants& k, double delta, int substeps, State* x, const double* u,
                    double* const* entering, EulerModel::SinCos* angle) {
  // The states in local copies: the records are written through pointers
  // that could alias the caller's states, which would force every substep
  // to store its state and load it back (on the dependent chain).
  double s[kCount], c[kCount];
  State xs[kCount];
  for (int b = 0; b < kCount; ++b) {
    xs[b] = x[b];
    const EulerModel::SinCos a = angle ? angle[b] : EulerModel::SinCosOf(xs[b]);
    s[b] = a.s;
    c[b] = a.c;
  }
  const int advance = angle ? substeps : substeps - 1;
  for (int i = 0; i < substeps; ++i) {
    const bool last = i >= advance;
    for (int b = 0; b < kCount; ++b) {
      Substep(k, delta, u[b], last, &xs[b], &s[b], &c[b],
              entering && entering[b] ? entering[b] + EulerModel::kRecord * i : nullptr);
    }
  }
  for (int b = 0; b < kCount; ++b) x[b] = xs[b];
  for (int b = 0; angle && b < kCount; ++b) angle[b] = {s[b], c[b]};
}
}  // namespace

void EulerModel::StepTogether(int count, State* x, const double* u, double* const* entering, SinCos* angle) const {
  // Each state's substeps in order, side by side with the others'; Step is
  // this with one state, so each result is Step's to the bit.
  static constexpr decltype(&StepSideBySide<1>) kInstances[] = {StepSideBySide<1>, StepSideBySide<2>,
                                                                 StepSideBySide<3>, StepSideBySide<4>};
  const auto step = ForCount(kInstances, count);
  if (!step) return;
  if (input_offset_ == 0.0) {
    step(constants_, delta_, substeps_, x, u, entering, angle);
    return;
  }
  double inputs[kMaxTogether];
  for (int b = 0; b < count; ++b) inputs[b] = Input(u[b]);
  step(constants_, delta_, substeps_, x, inputs, entering, angle);
}

namespace {
// [A B] <- (I + delta G_x) [A B] + [0 delta G_u] through the substeps. G_x's
// rows for p and theta are unit rows (pdot = v, thetadot = omega), its rows
// for v and omega do not depend on p, and so A's column for p stays e_p:
// the product is kept for the other four columns (theta, v, omega and u)
// only, by rows of four, 10 multiply-adds a column in all. StepWithJacobians
// chains it with the rollout; it is the reference that the lanes of
// JacobiansAlongTogether are tested against.
struct SubstepChain {
  // Row r, column c: d x_r / d [theta, v, omega, u]_c so far. Each row is
  // one array over the four columns, so that the update is vector
  // arithmetic (the columns are independent); per entry it is the scalar
  // recurrence, to the bit.
  Eigen::Array4d p = Eigen::Array4d::Zero();
  Eigen::Array4d theta = Eigen::Vector4d::Unit(0).array();
  Eigen::Array4d v = Eigen::Vector4d::Unit(1).array();
  Eigen::Array4d omega = Eigen::Vector4d::Unit(2).array();

  // G_x and G_u by their entries that are neither 0 nor 1 (the rows for v
  // and omega).
  EIGEN_ALWAYS_INLINE void Apply(double delta, const RhsPartials<double>& g) {
    const Eigen::Array4d dv = g.v_theta * theta + g.v_v * v + g.v_omega * omega;
    const Eigen::Array4d dw = g.omega_theta * theta + g.omega_v * v + g.omega_omega * omega;
    p += delta * v;
    theta += delta * omega;
    v += delta * dv;
    omega += delta * dw;
    v[3] += delta * g.v_u;
    omega[3] += delta * g.omega_u;
  }

  void Write(StateMatrix* A, State* B) const {
    A->col(kP) = State::Unit(kP);
    for (int c = 0; c < 3; ++c) A->col(c + 1) << p[c], theta[c], v[c], omega[c];
    *B << p[3], theta[3], v[3], omega[3];
  }
};
}  // namespace

void EulerModel::JacobiansAlong(const double* entering, double u, StateMatrix* A, State* B) const {
  JacobiansAlongTogether(1, &entering, &u, &A, &B);
}

namespace {
// d [p, theta, v, omega] / d [theta, v, omega, u] through the substeps (A's
// column for p stays e_p, as in SubstepChain) for several samples at once,
// one per lane of the Eigen array T: the update of SubstepChain, entry by
// entry and lane by lane, with the substep's partial derivatives computed
// for all lanes by the same vector operations. (SubstepChain vectorises
// across the columns and leaves the partials scalar: the faster for one
// sample, the slower for several, docs/controller.md.)
template <class T>
struct LaneChain {
  T e[4][4];  // [row p, theta, v, omega][column theta, v, omega, u]

  LaneChain() {
    for (auto& row : e)
      for (T& x : row) x = T::Zero();
    e[kTheta][0] = e[kV][1] = e[kOmega][2] = T::Ones();
  }

  EIGEN_ALWAYS_INLINE void Apply(double delta, const RhsPartials<T>& g) {
    for (int c = 0; c < 4; ++c) {
      const T dv = g.v_theta * e[kTheta][c] + g.v_v * e[kV][c] + g.v_omega * e[kOmega][c];
      const T dw = g.omega_theta * e[kTheta][c] + g.omega_v * e[kV][c] + g.omega_omega * e[kOmega][c];
      e[kP][c] += delta * e[kV][c];
      e[kTheta][c] += delta * e[kOmega][c];
      e[kV][c] += delta * dv;
      e[kOmega][c] += delta * dw;
    }
    e[kV][3] += delta * g.v_u;
    e[kOmega][3] += delta * g.omega_u;
  }

  // Lane l's A and B, laid out as SubstepChain::Write lays them.
  void Write(int l, StateMatrix* A, State* B) const {
    A->col(kP) = State::Unit(kP);
    for (int c = 0; c < 3; ++c) A->col(c + 1) << e[kP][c][l], e[kTheta][c][l], e[kV][c][l], e[kOmega][c][l];
    *B << e[kP][3][l], e[kTheta][3][l], e[kV][3][l], e[kOmega][3][l];
  }
};

// value(l) in lane l of T (the last sample's repeated when T has more
// lanes than there are samples).
template <class T, int kCount, class Value>
T InLanes(const Value& value) {
  T x;
  for (int l = 0; l < static_cast<int>(T::SizeAtCompileTime); ++l) x[l] = value(std::min(l, kCount - 1));
  return x;
}

// One sample's Jacobians by SubstepChain.
void JacobiansOfOne(const LumpedConstants& k, double delta, int substeps, const double* const* entering,
                    const double* u, StateMatrix* const* A, State* const* B) {
  SubstepChain chain;
  for (int i = 0; i < substeps; ++i) {
    const double* record = entering[0] + EulerModel::kRecord * i;
    chain.Apply(delta, CartPoleRhsPartials(k, record[kV], record[kOmega], record[4], record[5], u[0]));
  }
  chain.Write(A[0], B[0]);
}

// JacobiansAlongTogether for a count known at compile time, the samples in
// the lanes of T.
template <class T, int kCount>
void JacobiansInLanes(const LumpedConstants& k, double delta, int substeps, const double* const* entering,
                      const double* u, StateMatrix* const* A, State* const* B) {
  const T input = InLanes<T, kCount>([&](int l) { return u[l]; });
  LaneChain<T> chain;
  for (int i = 0; i < substeps; ++i) {
    const int at = EulerModel::kRecord * i;
    auto entry = [&](int j) { return InLanes<T, kCount>([&](int l) { return entering[l][at + j]; }); };
    chain.Apply(delta, CartPoleRhsPartials(k, entry(kV), entry(kOmega), entry(4), entry(5), input));
  }
  for (int b = 0; b < kCount; ++b) chain.Write(b, A[b], B[b]);
}
}  // namespace

void EulerModel::JacobiansAlongTogether(int count, const double* const* entering, const double* u,
                                        StateMatrix* const* A, State* const* B) const {
  // One sample by SubstepChain, more in vector lanes (the last lane
  // repeats the third sample for three); each result is one sample's alone
  // to the bit.
  static constexpr decltype(&JacobiansOfOne) kInstances[] = {JacobiansOfOne, JacobiansInLanes<Eigen::Array2d, 2>,
                                                             JacobiansInLanes<Eigen::Array4d, 3>,
                                                             JacobiansInLanes<Eigen::Array4d, 4>};
  const auto jacobians = ForCount(kInstances, count);
  if (!jacobians) return;
  if (input_offset_ == 0.0) {
    jacobians(constants_, delta_, substeps_, entering, u, A, B);
    return;
  }
  double inputs[kMaxTogether];
  for (int b = 0; b < count; ++b) inputs[b] = Input(u[b]);
  jacobians(constants_, delta_, substeps_, entering, inputs, A, B);
}

void EulerModel::StepWithJacobians(const State& x, double u_command, State* next, StateMatrix* A, State* B) const {
  const double u = Input(u_command);
  // x_{i+1} = x_i + delta g(x_i, u): the chain rule through the substeps gives
  // [A B] <- (I + delta G_x) [A B] + [0 delta G_u].
  SubstepChain chain;
  State xi = x;
  SinCos a = SinCosOf(x);
  for (int i = 0; i < substeps_; ++i) {
    chain.Apply(delta_, CartPoleRhsPartials(constants_, xi[kV], xi[kOmega], a.s, a.c, u));
    Substep(constants_, delta_, u, i + 1 >= substeps_, &xi, &a.s, &a.c, nullptr);  // Step's arithmetic
  }
  *next = xi;
  chain.Write(A, B);
}

State EulerModel::Advance(const State& x, double u_command, double duration_s) const {
  if (!(duration_s > 0.0)) return x;
  const double u = Input(u_command);
  const int steps = static_cast<int>(std::ceil(duration_s / delta_));
  const double h = duration_s / steps;
  State xi = x;
  for (int i = 0; i < steps; ++i) xi += h * CartPoleRhs(constants_, xi, u);
  return xi;
}

}  // namespace nmpc
