// Goldfarb-Idnani over long sequences of QPs whose data change from one to
// the next, each warm-started from the answer to the one before, as the SQP
// and the control loop use it. Every warm answer must meet the solver's own
// accuracy promise, the one the cold solve of the same QP meets: a warm path
// whose factors drifted through many fixings and freeings must not return a
// less accurate optimum.

#include "controller/goldfarb_idnani.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "controller/nmpc_config.hpp"
#include "controller/shooting.hpp"
#include "plant/physical_parameters.hpp"
#include "tests/controller/nmpc_qp_support.hpp"
#include "tests/controller/qp_test_support.hpp"

namespace nmpc {
namespace {

// The solver's promise (goldfarb_idnani.hpp): stationarity within
// kkt_tolerance (1 + |g|_inf), the constraints within feasibility_tol
// (1 + |b|), multipliers non-negative.
void ExpectPromiseKept(const QpProblem& qp, const QpSolution& s, const GoldfarbIdnaniOptions& o, const char* what,
                       int label) {
  const Kkt k = KktResiduals(qp, s);
  const double bound_scale = 1.0 + std::max({qp.d.cwiseAbs().maxCoeff(),
                                             qp.lb.cwiseAbs().maxCoeff(), qp.ub.cwiseAbs().maxCoeff()});
  EXPECT_LE(k.stationarity, o.kkt_tolerance * (1.0 + qp.g.lpNorm<Eigen::Infinity>())) << what << " " << label;
  EXPECT_LE(k.primal, o.feasibility_tol * bound_scale) << what << " " << label;
  EXPECT_EQ(k.dual, 0.0) << what << " " << label;
}

// A random strictly convex QP that drifts: every entry moves by a relative
// `step` from the last one; H stays symmetric positive definite.
struct DriftingQp {
  DriftingQp(std::mt19937& rng, int n, int m) : qp(RandomQp(rng, n, m, 0.8)), base_h(qp.H) {}
  void Drift(std::mt19937& rng, double step) {
    std::normal_distribution<double> N(0.0, 1.0);
    const int n = qp.num_variables();
    Eigen::MatrixXd E(n, n);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) E(i, j) = N(rng);
    base_h += step * (E + E.transpose()) * (base_h.norm() / n);
    base_h = 0.5 * (base_h + base_h.transpose());
    // Kept positive definite, and as ill-conditioned as it drifted to.
    const double least = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(base_h).eigenvalues().minCoeff();
    if (least < 1e-3) base_h.diagonal().array() += 1e-3 - least;
    qp.H = base_h;
    for (int i = 0; i < n; ++i) qp.g[i] += step * 10.0 * N(rng);
    for (int r = 0; r < qp.num_rows(); ++r) {
      for (int j = 0; j < n; ++j) qp.C(r, j) += step * N(rng);
      qp.d[r] += step * N(rng);
    }
  }
  QpProblem qp;
  Eigen::MatrixXd base_h;
};

TEST(GoldfarbIdnaniSequence, WarmAnswersAreAsAccurateAsColdOnesOnDriftingQps) {
  std::mt19937 rng(2024);
  const int n = 30, m = 40;
  DriftingQp drifting(rng, n, m);
  const GoldfarbIdnaniOptions options{2000};
  GoldfarbIdnani cold(n, m, options), warm(n, m, options);
  QpSolution cold_answer(n, m), warm_answer(n, m);
  std::vector<int> guess;
  int solved = 0;
  for (int k = 0; k < 400; ++k) {
    drifting.Drift(rng, 0.02);
    const QpProblem& qp = drifting.qp;
    if (cold.Solve(qp, &cold_answer) != QpStatus::kOptimal) {  // the drift can make it infeasible
      guess.clear();
      continue;
    }
    ++solved;
    ExpectPromiseKept(qp, cold_answer, options, "cold", k);
    ASSERT_EQ(warm.Solve(qp, &warm_answer, guess.data(), static_cast<int>(guess.size())), QpStatus::kOptimal) << k;
    ExpectPromiseKept(qp, warm_answer, options, "warm", k);
    EXPECT_LT((warm_answer.z - cold_answer.z).lpNorm<Eigen::Infinity>(), 1e-7 * (1.0 + cold_answer.z.norm())) << k;
    guess.assign(warm_answer.active.begin(), warm_answer.active.begin() + warm_answer.active_count);
  }
  EXPECT_GT(solved, 300);
}

TEST(GoldfarbIdnaniSequence, WarmAnswersAreAsAccurateAsColdOnesAlongASwing) {
  // The QPs of a whole swing: from hanging, each sample's plan shifted,
  // four SQP iterates a sample (full steps, clipped), the model advanced by
  // the first input; every QP warm-started from the one before (shifted at
  // each sample, as the controller shifts it), and its second-order
  // correction re-solved from that answer.
  const NmpcConfig cfg;
  const EulerModel model(DeriveLumpedConstants(PhysicalParameters{}), cfg.sample_s, cfg.euler_substeps);
  const int n = cfg.num_variables(), m = 2 * cfg.horizon;
  const GoldfarbIdnaniOptions options{cfg.max_qp_iterations};
  GoldfarbIdnaniOptions roomy = options;  // the reference, with room for a cold start of any length
  roomy.max_iterations = 4000;
  GoldfarbIdnani cold(n, m, roomy), warm(n, m, options);
  QpSolution cold_answer(n, m), warm_answer(n, m), corrected(n, m);
  State x = State(0.0, std::numbers::pi, 0.0, 0.0);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(cfg.horizon);
  std::vector<int> guess;
  int fixed = 0, freed = 0;
  for (int sample = 0; sample < 80; ++sample) {
    for (int it = 0; it < 4; ++it) {
      QpProblem qp = NmpcQpAt(model, cfg, x, u);
      ASSERT_EQ(cold.Solve(qp, &cold_answer), QpStatus::kOptimal) << sample;
      ExpectPromiseKept(qp, cold_answer, options, "cold", sample);
      ASSERT_EQ(warm.Solve(qp, &warm_answer, guess.data(), static_cast<int>(guess.size())), QpStatus::kOptimal)
          << sample;
      ExpectPromiseKept(qp, warm_answer, options, "warm", sample);
      fixed += warm.fixed_by_guess();
      freed += warm.freed();
      guess.assign(warm_answer.active.begin(), warm_answer.active.begin() + warm_answer.active_count);
      // A second-order correction's QP: the rows moved by a curvature term.
      QpProblem shifted = qp;
      for (int r = 0; r < cfg.horizon; ++r) {
        const double e = 1e-3 * std::sin(0.3 * r + sample);
        shifted.d[r] -= e;
        shifted.d[cfg.horizon + r] += e;
      }
      if (warm.Resolve(shifted, &corrected, guess.data(), static_cast<int>(guess.size())) == QpStatus::kOptimal)
        ExpectPromiseKept(shifted, corrected, options, "resolved", sample);
      u = (u + warm_answer.z.head(cfg.horizon)).cwiseMax(-cfg.u_max).cwiseMin(cfg.u_max);
    }
    x = model.Step(x, u[0]);
    std::rotate(u.data(), u.data() + 1, u.data() + cfg.horizon);  // shifted, the last input repeated
    u[cfg.horizon - 1] = u[cfg.horizon - 2];
    guess = ShiftedActiveSet(guess, cfg.horizon, 1);
  }
  EXPECT_GT(fixed, 1000) << "the swing should saturate the inputs";
  EXPECT_GT(freed, 20) << "the warm start should be wrong often enough to free variables";
}

}  // namespace
}  // namespace nmpc
