#include "src/identify.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <Eigen/Dense>
#include <ceres/ceres.h>
#include <fmt/format.h>

#include "plant/lumped_constants.hpp"
#include "plant/parameter_keys.hpp"
#include "src/identification_model.hpp"

namespace nmpc {
namespace {

// The first solve's weights, before the fit's own error is known: an error
// of 1 mm in p counts as much as one of 10 mrad in theta.
constexpr double kInitialSigmaP = 1e-3;
constexpr double kInitialSigmaTheta = 1e-2;
// A parameter whose column of the reduced information matrix is below this
// fraction of the largest has no influence on the data.
constexpr double kNoInfluence = 1e-14;
// The reduced information matrix, scaled to a unit diagonal, is rank-
// deficient when its smallest eigenvalue is below this fraction of its
// largest: a combination of the parameters has no influence (Ceres'
// covariance refuses such a matrix at 1e-14 of the full problem's).
constexpr double kDependent = 1e-12;

// The free parameters as Ceres sees them: x_i = value_i / scale_i, scale the
// nominal value (1 for a nominal 0), so that every coordinate is of order 1.
struct FreeParameters {
  std::vector<const ParameterKey*> keys;
  std::vector<double> scale;
  PhysicalParameters nominal;

  PhysicalParameters Apply(const double* x) const {
    PhysicalParameters p = nominal;
    for (size_t i = 0; i < keys.size(); ++i) keys[i]->at(p) = x[i] * scale[i];
    return p;
  }
};

struct Weights {
  double sigma_p = kInitialSigmaP;
  double sigma_theta = kInitialSigmaTheta;
};

// The residuals of one segment: (p_model - p) / sigma_p and (theta_model -
// theta) / sigma_theta at every sample; parameters[0] the free parameters,
// parameters[1] the segment's initial state.
class SegmentError {
 public:
  SegmentError(const RecordedSegment& segment, const FreeParameters& free, const Weights& weights,
               const IdentifyOptions& options)
      : segment_(segment), free_(free), weights_(weights), options_(options) {}

  bool operator()(double const* const* parameters, double* residuals) const {
    IdentificationModel c;
    try {
      c = DeriveIdentificationModel(free_.Apply(parameters[0]), options_.smoothing);
    } catch (const InputError&) {
      return false;  // a step to a set the model refuses: Ceres shortens it
    }
    const State x0 = Eigen::Map<const State>(parameters[1]);
    SimulateSegment(c, segment_, x0, options_.substeps, &p_, &theta_);
    for (size_t j = 0; j < segment_.size(); ++j) {
      residuals[2 * j] = (p_[j] - segment_.p[j]) / weights_.sigma_p;
      residuals[2 * j + 1] = (theta_[j] - segment_.theta[j]) / weights_.sigma_theta;
      if (!std::isfinite(residuals[2 * j]) || !std::isfinite(residuals[2 * j + 1])) return false;
    }
    return true;
  }

 private:
  const RecordedSegment& segment_;
  const FreeParameters& free_;
  const Weights& weights_;
  const IdentifyOptions& options_;
  // Scratch; Ceres evaluates the residual blocks of one problem on one
  // thread here (num_threads = 1).
  mutable std::vector<double> p_, theta_;
};

struct Fit {
  ceres::Problem problem;
  std::vector<double> x;                       // the free parameters, scaled
  std::vector<std::array<double, 4>> states;   // each segment's initial state
};

PredictionError ErrorOf(const std::vector<RecordedSegment>& segments, const FreeParameters& free, const Fit& fit,
                        const IdentifyOptions& options) {
  const IdentificationModel c = DeriveIdentificationModel(free.Apply(fit.x.data()), options.smoothing);
  const int substeps = options.substeps;
  double sp = 0.0, st = 0.0;
  long n = 0;
  std::vector<double> p, theta;
  for (size_t s = 0; s < segments.size(); ++s) {
    const State x0 = Eigen::Map<const State>(fit.states[s].data());
    SimulateSegment(c, segments[s], x0, substeps, &p, &theta);
    for (size_t j = 0; j < segments[s].size(); ++j) {
      sp += (p[j] - segments[s].p[j]) * (p[j] - segments[s].p[j]);
      st += (theta[j] - segments[s].theta[j]) * (theta[j] - segments[s].theta[j]);
      ++n;
    }
  }
  return {std::sqrt(sp / static_cast<double>(n)), std::sqrt(st / static_cast<double>(n))};
}

ceres::Solver::Summary Solve(Fit& fit, int max_iterations) {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_SCHUR;  // the segments' states eliminated
  o.max_num_iterations = max_iterations;
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  o.function_tolerance = 1e-10;
  o.parameter_tolerance = 1e-10;
  ceres::Solver::Summary summary;
  ceres::Solve(o, &fit.problem, &summary);
  return summary;
}

// What the covariances are made of, at the current point, from the
// weighted Jacobian J and residuals r: the reduced information matrix S of
// the free parameters (the segments' states eliminated: the Schur
// complement of J^T J) and each segment's score on them, profiled over its
// own state, a_g = (J_gx - J_gs (J_gs^T J_gs)^-1 J_gs^T J_gx)^T r_g.
struct Information {
  Eigen::MatrixXd reduced;
  std::vector<Eigen::VectorXd> scores;   // one a segment
  std::vector<Eigen::MatrixXd> shares;   // each segment's own reduced information; they sum to `reduced`
};

Information EvaluateInformation(Fit& fit, const std::vector<RecordedSegment>& segments) {
  std::vector<double*> blocks{fit.x.data()};
  for (auto& s : fit.states) blocks.push_back(s.data());
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  eo.num_threads = 1;
  std::vector<double> r;
  ceres::CRSMatrix crs;
  fit.problem.Evaluate(eo, nullptr, &r, nullptr, &crs);  // rows in the order the blocks were added
  const Eigen::Index k = static_cast<Eigen::Index>(fit.x.size());
  Information info;
  info.reduced = Eigen::MatrixXd::Zero(k, k);
  int row0 = 0;
  for (size_t g = 0; g < segments.size(); ++g) {
    const int n = static_cast<int>(2 * segments[g].size());
    const Eigen::Index state0 = k + 4 * static_cast<Eigen::Index>(g);
    Eigen::MatrixXd Jx = Eigen::MatrixXd::Zero(n, k), Js = Eigen::MatrixXd::Zero(n, 4);
    for (int i = 0; i < n; ++i)
      for (int e = crs.rows[row0 + i]; e < crs.rows[row0 + i + 1]; ++e) {
        const Eigen::Index c = crs.cols[e];
        if (c < k) {
          Jx(i, c) = crs.values[e];
        } else {
          Js(i, c - state0) = crs.values[e];
        }
      }
    const Eigen::Map<const Eigen::VectorXd> rg(r.data() + row0, n);
    const Eigen::Matrix4d Hss = Js.transpose() * Js;
    const Eigen::MatrixXd Hxs = Jx.transpose() * Js;
    const Eigen::LDLT<Eigen::Matrix4d> ss(Hss);
    info.shares.push_back(Jx.transpose() * Jx - Hxs * ss.solve(Hxs.transpose()));
    info.reduced += info.shares.back();
    info.scores.push_back(Jx.transpose() * rg - Hxs * ss.solve(Js.transpose() * rg));
    row0 += n;
  }
  return info;
}

}  // namespace

const char* ToString(Determination d) {
  switch (d) {
    case Determination::kDetermined: return "determined";
    case Determination::kPoorlyDetermined: return "poorly_determined";
    case Determination::kNotDetermined: return "not_determined";
  }
  return "unknown";
}

std::vector<RecordedSegment> CutSegments(const RunRecording& run, double segment_s) {
  std::vector<RecordedSegment> out;
  const auto& s = run.samples;
  const size_t length = static_cast<size_t>(std::max(2.0, std::round(segment_s / run.sample_s)));
  // Sample j needs row j + 1 for its input.
  for (size_t start = 0; start + 1 < s.size(); start += length) {
    const size_t end = std::min(start + length, s.size() - 1);
    if (end - start < std::max<size_t>(2, length / 2)) break;
    RecordedSegment seg;
    seg.run = run.name;
    seg.t0 = s[start].t;
    bool finite = true;
    for (size_t j = start; j < end; ++j) {
      seg.dt.push_back(s[j + 1].t - s[j].t);
      seg.p.push_back(s[j].p_measured);
      seg.theta.push_back(s[j].theta_measured);
      seg.u.push_back(s[j + 1].u);
      finite = finite && std::isfinite(seg.p.back()) && std::isfinite(seg.theta.back());
    }
    if (finite) out.push_back(std::move(seg));  // a measurement missing: the segment is left out
  }
  return out;
}

void SimulateSegment(const IdentificationModel& c, const RecordedSegment& segment, const State& x0, int substeps,
                     std::vector<double>* p, std::vector<double>* theta) {
  p->resize(segment.size());
  theta->resize(segment.size());
  State x = x0;
  for (size_t j = 0; j < segment.size(); ++j) {
    (*p)[j] = x[kP];
    (*theta)[j] = x[kTheta];
    const double h = segment.dt[j] / substeps;
    const double u = segment.u[j];
    for (int i = 0; i < substeps; ++i) {
      const State k1 = IdentificationRhs(c, x, u);
      const State k2 = IdentificationRhs(c, x + 0.5 * h * k1, u);
      const State k3 = IdentificationRhs(c, x + 0.5 * h * k2, u);
      const State k4 = IdentificationRhs(c, x + h * k3, u);
      x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
  }
}

IdentifyResult Identify(const std::vector<RecordedSegment>& segments, const PhysicalParameters& nominal,
                        const IdentifyOptions& options) {
  if (options.free_keys.empty()) throw InputError({"--free", 0, 0}, "no parameter to fit");
  FreeParameters free;
  free.nominal = nominal;
  for (const std::string& key : options.free_keys) {
    const ParameterKey* k = FindParameterKey(key);
    if (k == nullptr) {
      const bool integer = key == "encoders.cart_counts_per_rev" || key == "encoders.pendulum_counts_per_rev";
      throw InputError({"--free", 0, 0},
                       integer ? fmt::format("'{}' is an integer (the encoder's resolution), not a fitted parameter", key)
                               : fmt::format("'{}' is not a parameter of the parameter file (docs/parameters.md)", key));
    }
    if (std::find(free.keys.begin(), free.keys.end(), k) != free.keys.end()) {
      throw InputError({"--free", 0, 0}, fmt::format("'{}' is named twice", key));
    }
    free.keys.push_back(k);
    const double v = ValueOf(*k, nominal);
    free.scale.push_back(v != 0.0 ? std::abs(v) : 1.0);
  }
  if (segments.empty()) throw InputError({}, "the runs hold no segment to fit (each needs at least two samples)");
  (void)DeriveLumpedConstants(nominal);  // the nominal set must be one the model takes

  Fit fit;
  Weights weights;
  const int k = static_cast<int>(free.keys.size());
  fit.x.resize(static_cast<size_t>(k));
  for (int i = 0; i < k; ++i) fit.x[i] = ValueOf(*free.keys[i], nominal) / free.scale[i];
  fit.states.resize(segments.size());
  IdentifyResult result;
  for (size_t s = 0; s < segments.size(); ++s) {
    const RecordedSegment& seg = segments[s];
    fit.states[s] = {seg.p[0], seg.theta[0], (seg.p[1] - seg.p[0]) / seg.dt[0],
                     (seg.theta[1] - seg.theta[0]) / seg.dt[0]};
    // Central differences: the residuals come from the project's own
    // double-precision model (DeriveLumpedConstants, CartPoleRhs), so the fit
    // is of exactly the model the controller runs, with no templated copy of
    // it to keep in step; a segment's simulation is cheap.
    auto* cost = new ceres::DynamicNumericDiffCostFunction<SegmentError, ceres::CENTRAL>(
        new SegmentError(seg, free, weights, options));
    cost->AddParameterBlock(k);
    cost->AddParameterBlock(4);
    cost->SetNumResiduals(static_cast<int>(2 * seg.size()));
    fit.problem.AddResidualBlock(cost, nullptr, fit.x.data(), fit.states[s].data());
    result.samples += static_cast<int>(seg.size());
  }
  result.segments = static_cast<int>(segments.size());
  result.residuals = 2 * result.samples;
  for (int i = 0; i < k; ++i) {
    const Range& r = free.keys[i]->range;
    // A positive parameter stays above a millionth of its scale.
    const double lo = r.lo_open ? 1e-6 : r.lo / free.scale[i];
    if (std::isfinite(lo)) fit.problem.SetParameterLowerBound(fit.x.data(), i, lo);
    if (std::isfinite(r.hi)) fit.problem.SetParameterUpperBound(fit.x.data(), i, r.hi / free.scale[i]);
  }

  // 1. Before: the nominal parameters, only the segments' states fitted.
  fit.problem.SetParameterBlockConstant(fit.x.data());
  ceres::Solver::Summary summary = Solve(fit, options.max_iterations);
  result.iterations += static_cast<int>(summary.iterations.size());
  result.before = ErrorOf(segments, free, fit, options);
  // 2. The parameters too, at the initial weights.
  fit.problem.SetParameterBlockVariable(fit.x.data());
  summary = Solve(fit, options.max_iterations);
  result.iterations += static_cast<int>(summary.iterations.size());
  // 3. Again, each channel weighted by its own error of step 2, so that the
  // weighted residuals have unit variance.
  const PredictionError mid = ErrorOf(segments, free, fit, options);
  weights.sigma_p = std::max(mid.rms_p_m, 1e-12);
  weights.sigma_theta = std::max(mid.rms_theta_rad, 1e-12);
  summary = Solve(fit, options.max_iterations);
  result.iterations += static_cast<int>(summary.iterations.size());
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  result.termination = summary.message;
  result.after = ErrorOf(segments, free, fit, options);
  result.sigma_p_m = weights.sigma_p;
  result.sigma_theta_rad = weights.sigma_theta;
  result.identified = free.Apply(fit.x.data());

  // 4. The covariance. Parameters without influence are held (a subset
  // manifold) so that Ceres' covariance of the others is full rank.
  const Information info = EvaluateInformation(fit, segments);
  const Eigen::MatrixXd& S = info.reduced;
  const double largest = S.diagonal().cwiseAbs().maxCoeff();
  std::vector<int> held;
  for (int i = 0; i < k; ++i)
    if (!(S(i, i) > kNoInfluence * largest)) held.push_back(i);
  std::string no_influence;
  for (int i : held) no_influence += fmt::format("{}{}", no_influence.empty() ? "" : ", ", free.keys[i]->name);
  // Dependent keys: while the others' matrix is singular, hold the key that
  // weighs most in its null direction.
  std::vector<std::string> dependent;
  for (;;) {
    std::vector<int> kept;
    for (int i = 0; i < k; ++i)
      if (std::find(held.begin(), held.end(), i) == held.end()) kept.push_back(i);
    if (kept.size() < 2) break;
    const Eigen::Index n = static_cast<Eigen::Index>(kept.size());
    Eigen::MatrixXd R(n, n);
    for (Eigen::Index a = 0; a < n; ++a)
      for (Eigen::Index b = 0; b < n; ++b)
        R(a, b) = S(kept[a], kept[b]) / std::sqrt(S(kept[a], kept[a]) * S(kept[b], kept[b]));
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(R);
    if (eig.eigenvalues()[0] >= kDependent * eig.eigenvalues()[n - 1]) break;
    const Eigen::VectorXd null = eig.eigenvectors().col(0);
    Eigen::Index worst = 0;
    null.cwiseAbs().maxCoeff(&worst);
    std::string names;
    for (Eigen::Index a = 0; a < n; ++a)
      if (std::abs(null[a]) > 0.1) names += fmt::format("{}{}", names.empty() ? "" : ", ", free.keys[kept[a]]->name);
    dependent.push_back(fmt::format("only a combination of {} is determined: {} held at the fit's value, the "
                                    "others' standard deviations given it",
                                    names, free.keys[kept[worst]]->name));
    held.push_back(kept[worst]);
  }
  const int unknowns = (k - static_cast<int>(held.size())) + 4 * result.segments;
  result.residual_variance_factor =
      result.residuals > unknowns ? 2.0 * summary.final_cost / (result.residuals - unknowns) : 1.0;

  result.parameters.resize(static_cast<size_t>(k));
  result.correlation = Eigen::MatrixXd::Constant(k, k, std::numeric_limits<double>::quiet_NaN());
  for (int i = 0; i < k; ++i) {
    ParameterEstimate& e = result.parameters[i];
    e.key = free.keys[i]->name;
    e.nominal = ValueOf(*free.keys[i], nominal);
    e.estimate = ValueOf(*free.keys[i], result.identified);
    e.std_dev = std::numeric_limits<double>::quiet_NaN();
    e.classical_std_dev = e.std_dev;
    e.determination = Determination::kNotDetermined;
  }
  if (!no_influence.empty()) {
    result.covariance_note = fmt::format("no influence on the data: {} (held at the nominal value)", no_influence);
  }
  for (const std::string& d : dependent) result.covariance_note += (result.covariance_note.empty() ? "" : "; ") + d;
  if (static_cast<int>(held.size()) == k) return result;
  if (!held.empty()) fit.problem.SetManifold(fit.x.data(), new ceres::SubsetManifold(k, held));

  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  const std::vector<std::pair<const double*, const double*>> block{{fit.x.data(), fit.x.data()}};
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> C(k, k);
  if (!covariance.Compute(block, &fit.problem) || !covariance.GetCovarianceBlock(fit.x.data(), fit.x.data(), C.data())) {
    // Dependent columns among the rest: the null direction of S names them.
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(S);
    const Eigen::VectorXd null = eig.eigenvectors().col(0);
    std::string names;
    for (int i = 0; i < k; ++i)
      if (std::abs(null[i]) > 0.1) names += fmt::format("{}{}", names.empty() ? "" : ", ", free.keys[i]->name);
    result.covariance_note += fmt::format("{}the covariance is rank-deficient: {} together are not determined "
                                          "by the data (only a combination of them is)",
                                          result.covariance_note.empty() ? "" : "; ", names);
    return result;
  }
  C *= result.residual_variance_factor;

  // 5. The cluster-robust covariance, the segments as clusters, in its
  // jackknife form (CR3; Cameron and Miller 2015):
  //   V = (G - 1) / G  sum_g d_g d_g^T,   d_g = (S - S_g)^-1 a_g,
  // d_g the one-step change of the estimate when segment g is left out (S_g
  // its share of S, a_g its score). The sandwich S^-1 (sum_g a_g a_g^T) S^-1
  // with the residuals r_g replaced by (I - H_gg)^-1 r_g, H_gg the segment's
  // block of the hat matrix, is the same matrix. Valid when a segment's
  // residuals are correlated, as a plant that differs from the model in kind
  // makes them; the classical C assumes them white. The jackknife's
  // correction matters with few segments (a 30 s run has 15), where the
  // plain sandwich comes out too small (docs/identify.md has the figures).
  // The scores sum to zero at the optimum, so V has rank G - 1 at most: it
  // needs more segments than determined parameters.
  std::vector<int> kept;
  for (int i = 0; i < k; ++i)
    if (std::find(held.begin(), held.end(), i) == held.end()) kept.push_back(i);
  const Eigen::Index n = static_cast<Eigen::Index>(kept.size());
  const int clusters = result.segments;
  result.clusters = clusters;
  Eigen::MatrixXd V = Eigen::MatrixXd::Zero(k, k);
  if (clusters > n) {
    Eigen::MatrixXd Skk(n, n);
    for (Eigen::Index a = 0; a < n; ++a)
      for (Eigen::Index b = 0; b < n; ++b) Skk(a, b) = S(kept[a], kept[b]);
    Eigen::MatrixXd jackknife = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd a(n);
    Eigen::MatrixXd share(n, n);
    for (size_t g = 0; g < info.scores.size(); ++g) {
      for (Eigen::Index i = 0; i < n; ++i) {
        a[i] = info.scores[g][kept[i]];
        for (Eigen::Index j = 0; j < n; ++j) share(i, j) = info.shares[g](kept[i], kept[j]);
      }
      const Eigen::VectorXd d = (Skk - share).ldlt().solve(a);
      jackknife.noalias() += d * d.transpose();
    }
    // Finite unless one segment alone determines a parameter (S - S_g singular).
    const Eigen::MatrixXd Vkk = (clusters - 1.0) / clusters * jackknife;
    if (Vkk.allFinite()) {
      result.small_sample_factor = (clusters - 1.0) / clusters;
      for (Eigen::Index i = 0; i < n; ++i)
        for (Eigen::Index j = 0; j < n; ++j) V(kept[i], kept[j]) = Vkk(i, j);
      result.cluster_robust = true;
    }
  }
  if (!result.cluster_robust) {
    for (int i = 0; i < k; ++i)
      for (int j = 0; j < k; ++j) V(i, j) = C(i, j);
    result.covariance_note += fmt::format("{}{} segments are too few for the cluster-robust covariance of {} "
                                          "parameters (it needs more than {}, none of which alone determines a "
                                          "parameter): the standard deviations are the classical ones, which "
                                          "assume white residuals",
                                          result.covariance_note.empty() ? "" : "; ", clusters, n, n);
  }

  for (int i : kept) {
    ParameterEstimate& e = result.parameters[i];
    e.std_dev = std::sqrt(std::max(V(i, i), 0.0)) * free.scale[i];
    e.classical_std_dev = std::sqrt(std::max(C(i, i), 0.0)) * free.scale[i];
    e.determination = e.std_dev > kPoorlyDeterminedRelativeStd * std::abs(e.estimate)
                          ? Determination::kPoorlyDetermined
                          : Determination::kDetermined;
    for (int j : kept) result.correlation(i, j) = V(i, j) / std::sqrt(V(i, i) * V(j, j));
  }
  return result;
}

}  // namespace nmpc
