#pragma once
// Physical parameters fitted to recorded runs (`testbench identify`,
// docs/identify.md). The model is the controller's eq. (17), with the
// lumped constants derived from the parameter file, plus smoothed Coulomb
// friction on the cart and at the pivot (src/identification_model). Each run is cut into segments; each segment is
// simulated from an initial state of its own (fitted with the parameters)
// under the recorded input, and the simulation error of p and theta at
// every sample is the residual: simulation error over segments, which
// multiple shooting would be with the segments' continuity dropped (the
// recorded p and theta tie each segment to the data instead). Ceres solves
// the least-squares problem. Each estimate's standard deviation and their
// correlations are the cluster-robust (sandwich) covariance's, the segments
// as clusters, valid when a segment's residuals are correlated; Ceres'
// Covariance gives the classical one, which assumes them white.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "plant/cartpole_ode.hpp"
#include "plant/physical_parameters.hpp"
#include "src/identification_model.hpp"
#include "render/run_recording.hpp"

namespace nmpc {

// One stretch of a run: p and theta at t_j, and the PWM on the motor over
// [t_j, t_j + dt_j).
struct RecordedSegment {
  std::string run;
  double t0 = 0.0;
  std::vector<double> dt, p, theta, u;
  size_t size() const { return p.size(); }
};

// Cuts a run into segments of `segment_s` (the last one, when shorter than
// half of that, is dropped, and so is one with a non-finite measurement).
// p and theta are what the encoders read (log.csv's p_meas and theta_meas;
// an nmpc-controller log's p and theta), as a rig gives them. The duty on the motor over [t_j, t_{j+1}) is
// the one that row j+1 of log.csv reports (u_applied at t_{j+1}): the
// command answering frame j reaches the board within the sample (in a
// testbench run at t_j itself, after tick j; on the rig after the loop
// delay), so row j's own u_applied is the command before it.
std::vector<RecordedSegment> CutSegments(const RunRecording& run, double segment_s);

// The identification model's p and theta at every sample of `segment` from
// x0, by RK4 with `substeps` steps a sample and the input held over each
// sample.
void SimulateSegment(const IdentificationModel& c, const RecordedSegment& segment, const State& x0, int substeps,
                     std::vector<double>* p, std::vector<double>* theta);

struct IdentifyOptions {
  std::vector<std::string> free_keys;  // dotted keys (plant/parameter_keys.hpp)
  double segment_s = 2.0;
  int substeps = 4;                    // RK4 steps a sample
  int max_iterations = 200;            // Levenberg-Marquardt iterations a solve
  CoulombSmoothing smoothing;          // of the model's Coulomb friction
};

enum class Determination {
  kDetermined,
  kPoorlyDetermined,  // standard deviation above kPoorlyDeterminedRelativeStd of the estimate
  kNotDetermined,     // no influence on the data (or none independent of the others): no standard deviation
};
const char* ToString(Determination d);

// A standard deviation above this fraction of the estimate's magnitude is
// reported as poorly determined: the data pin the parameter down no better
// than to its own size.
inline constexpr double kPoorlyDeterminedRelativeStd = 0.5;

struct ParameterEstimate {
  std::string key;
  double nominal = 0.0;
  double estimate = 0.0;
  double std_dev = 0.0;            // cluster-robust (segments as clusters); NaN when not determined
  double classical_std_dev = 0.0;  // Ceres' covariance scaled by the residual variance: white residuals
  Determination determination = Determination::kDetermined;
};

// Root-mean-square simulation error over every sample of every segment.
struct PredictionError {
  double rms_p_m = 0.0;
  double rms_theta_rad = 0.0;
};

struct IdentifyResult {
  std::vector<ParameterEstimate> parameters;  // in the order of free_keys
  Eigen::MatrixXd correlation;                // of std_dev's covariance; NaN where not determined
  PhysicalParameters identified;              // the nominal set with the estimates
  PredictionError before, after;  // the nominal parameters (segment states fitted), the estimates
  int segments = 0;
  int samples = 0;
  int residuals = 0;
  double sigma_p_m = 0.0;      // the residuals' weights: the fit's own RMS error per channel
  double sigma_theta_rad = 0.0;
  double residual_variance_factor = 1.0;  // 2 F / (m - n) of the final, weighted fit: scales the classical
  int clusters = 0;                       // segments, the cluster-robust covariance's clusters
  bool cluster_robust = false;            // std_dev is cluster-robust (false: too few segments, classical)
  double small_sample_factor = 1.0;       // the jackknife's (G - 1) / G
  int iterations = 0;                     // Levenberg-Marquardt iterations of all solves
  bool converged = false;
  std::string termination;                // Ceres' message of the last solve
  std::string covariance_note;            // empty when the covariance was full rank
};

// Throws InputError for an unknown or integer free key, a duplicate, no
// segments, or a nominal set the model cannot use.
IdentifyResult Identify(const std::vector<RecordedSegment>& segments, const PhysicalParameters& nominal,
                        const IdentifyOptions& options);

}  // namespace nmpc
