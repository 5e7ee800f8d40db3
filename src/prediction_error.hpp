#pragma once
// How far the controller's model predicts from what the plant then did
// (docs/prediction.md): from the state the NMPC planned from at sample k,
// the controller's own model (EulerModel with that step's input offset) is
// run forward under the inputs the motor actually got, u_applied over
// samples k..k+h-1, and its p and theta are compared with the measurement
// (and, in a simulated run, the plant's true state) at sample k+h. A
// simulated run also has the model's error alone: the same from the
// plant's true state at k.
//
// Applied rather than planned inputs: the plan of sample k is revised at
// k+1, k+2, ..., so comparing the plan's own prediction with what happened
// would mix those revisions (and the clipping, the watchdog, the lost
// commands) into the model's error. Under the applied inputs the only
// differences left are the model's and the estimate's.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "controller/euler_model.hpp"
#include "src/loop_records.hpp"

namespace nmpc {

// One sample of a run as the prediction needs it.
struct PredictionSample {
  double t = 0.0;                   // t_k
  bool start = false;               // the controller planned from `estimate` at this sample
  State estimate = State::Zero();   // x_0 of the plan (at t_k + the delay compensation)
  double input_offset = 0.0;        // the model's input offset in that step (the EKF's bias)
  double u_applied = 0.0;           // PWM on the motor from t_k on
  // When, after t_k, the motor's input changes from this sample's
  // u_applied to the next's: the arrival of the command answering sample k,
  // or sample_s when none arrives within the sample.
  double switch_s = 0.0;
  bool measured = false;            // p_meas and theta_meas are a measurement
  double p_meas = 0.0, theta_meas = 0.0;
  bool has_truth = false;           // a simulated run: the plant's state at t_k
  State truth = State::Zero();
};

// The rows of a run. A testbench run (`rig_log` false) has the plant's
// truth and the commands' arrivals at the board; nmpc-controller's rows
// (`rig_log` true) have neither, so the input switches at the frame-to-
// command latency, the earliest the command could reach the board.
std::vector<PredictionSample> PredictionSamplesOf(const std::vector<LoopSample>& log, double sample_s,
                                                  bool rig_log);

// The horizons every report has, in samples.
std::vector<int> StandardPredictionHorizons();

struct ErrorStats {
  long samples = 0;
  double rms_p = 0.0, max_p = 0.0;          // m
  double rms_theta = 0.0, max_theta = 0.0;  // rad (the difference wrapped to (-pi, pi])
};

struct HorizonError {
  int horizon = 0;      // samples ahead
  ErrorStats measured;  // from the estimate, against the measurement at k + h
  ErrorStats truth;     // from the estimate, against the plant's true state (samples 0 without truth)
  // From the plant's true state at k (no input offset), against its true
  // state at k + h: the model's own error, without the estimate's.
  ErrorStats model;
};

struct PredictionReport {
  std::vector<HorizonError> horizons;  // increasing
  // The signed errors (predicted minus measured) of every start sample, one
  // row a sample, NaN where none was formed: [horizon index][sample].
  std::vector<std::vector<double>> p_error, theta_error;
  std::vector<double> t;  // the samples' times
  // The statistics at `horizon`; nullptr when it was not computed.
  const HorizonError* At(int horizon) const;
};

// The state the model predicts at t_{k+h} from sample k (k + h < size,
// samples[k].start): from the estimate at t_k + delay_compensation_s, one
// Step a whole sample under one input, otherwise Advance over each piece.
State PredictFrom(const EulerModel& model, const std::vector<PredictionSample>& samples, size_t k, int h,
                  double delay_compensation_s);

// `model` is the controller's (constants, sample_s, substeps); horizons
// >= 1 (StandardPredictionHorizons and any an expectation names).
PredictionReport ComputePredictionError(const std::vector<PredictionSample>& samples, const EulerModel& model,
                                        double delay_compensation_s, std::vector<int> horizons);

// summary.json's metrics.prediction_error (docs/run-folder.md).
nlohmann::json PredictionJson(const PredictionReport& r, bool truth);
// prediction.csv: t, then p_err_hH and theta_err_hH for each horizon H
// (empty where no prediction was formed). Throws WriteError.
void WritePredictionCsv(const std::string& path, const PredictionReport& r);

}  // namespace nmpc
