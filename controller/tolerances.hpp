#pragma once
// The numerical tolerances of the QP solver and the SQP, each with why it has
// its value. User-facing accuracies (feasibility, KKT, iteration caps) are
// options instead (GoldfarbIdnaniOptions, NmpcConfig).

#include <limits>

namespace nmpc::tolerance {

inline constexpr double kEpsilon = std::numeric_limits<double>::epsilon();

// Goldfarb-Idnani: a constraint normal n+ counts as linearly dependent on the
// active ones when the part of J^T n+ outside their span, |d_2|^2, is below
// this fraction of |d|^2 (and a dual direction entry below it counts as
// zero). J is orthonormal in G's metric, so d is O(|n+|) and rounding in the
// updates of J leaves relative errors of a few hundred epsilon.
inline constexpr double kLinearDependence = 1e3 * kEpsilon;

// Goldfarb-Idnani's warm start: a multiplier of the guessed active set is
// wrong only below -kNegativeMultiplier (1 + the largest multiplier); the
// equality solve that yields them leaves rounding-level negatives that are
// no reason to drop a constraint.
inline constexpr double kNegativeMultiplier = 1e-12;

// G_FF = L L^T counts as positive definite only while every pivot of L
// exceeds kCholeskyPivot sqrt(max |G_ii|): below that, the minimum and the
// factors J = L^{-T} Q lose all their digits.
inline constexpr double kCholeskyPivot = 1e-12;

// Freeing a fixed variable appends it to L: its pivot lambda^2 = eta - |y|^2
// (eta its diagonal entry of G) must exceed kFreedPivot eta, the square of
// kCholeskyPivot: the same test, on the squared pivot.
inline constexpr double kFreedPivot = kCholeskyPivot * kCholeskyPivot;

// Goldfarb-Idnani: iterative refinement steps on the final active set when
// the answer misses its accuracy promise. Each step gains the digits that
// the factors' accuracy allows; two reach rounding level when the factors
// are sound, and more would not rescue factors that are not.
inline constexpr int kRefinementSteps = 2;

// The SQP's l1 penalty 1/mu = |lambda|_inf + kPenaltyMargin: the paper's
// mu = 1 / (|lambda*|_inf + 0.1), after Nocedal & Wright (18.35). The margin
// keeps the penalty exact when the multipliers are zero.
inline constexpr double kPenaltyMargin = 0.1;

}  // namespace nmpc::tolerance
