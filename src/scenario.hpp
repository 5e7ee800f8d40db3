#pragma once
// A scenario: which plant from which parameter file (and which single
// parameters differ in the plant only), the controller's settings, timing,
// the network link, the initial state, events at given times, and the
// expectations that decide pass or fail. Format: scenarios/README.md.

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "controller/nmpc_config.hpp"
#include "plant/cartpole_ode.hpp"
#include "plant/input_error.hpp"
#include "plant/physical_parameters.hpp"
#include "src/excitation.hpp"
#include "src/plausibility.hpp"
#include "src/sim_link.hpp"

namespace nmpc {

enum class DelayMode { kFixed, kMeasured };
enum class Transport { kVirtual, kUdp };
const char* ToString(DelayMode m);

struct ScenarioEvent {
  enum class Kind {
    kTipImpulse,
    kCartPush,
    kSensorNoise,
    kEncoderGlitch,
    kSetPoint,
    kBlackout,
    kEncoderStuck,
    kMeasurementNan,
    kComputeOverrun,
  };
  // What measurement_nan puts in place of the measurement.
  enum class BadValue { kNan, kPlusInf, kMinusInf };
  // Which measurement measurement_nan replaces.
  enum class Measurement { kBoth, kCart, kPendulum };
  Kind kind = Kind::kTipImpulse;
  double t_s = 0.0;
  // tip_impulse, cart_push; and how long blackout, encoder_stuck,
  // measurement_nan and compute_overrun last
  double force_N = 0.0;
  double duration_s = 0.0;
  double direction_deg = 0.0;  // tip_impulse: in the x-z plane, from +x towards +z
  int sign = 1;                // cart_push: +1 towards +x, -1 towards -x
  // sensor_noise
  bool enabled = true;
  double p_noise_counts = 0.0;
  double theta_noise_counts = 0.0;
  // encoder_glitch, encoder_stuck
  bool axis_cart = true;
  int counts = 0;
  // set_point
  double p_m = 0.0;
  // measurement_nan
  BadValue value = BadValue::kNan;
  Measurement measurement = Measurement::kBoth;
  // compute_overrun
  double compute_delay_s = 0.0;
  // Whether run time t (s) lies in the event's window [t_s, t_s + duration_s).
  bool Covers(double t) const { return t + 1e-12 >= t_s && t + 1e-12 < t_s + duration_s; }
};

const char* ToString(ScenarioEvent::Kind k);

// A prediction-error expectation (docs/prediction.md): the error of the
// controller's model `horizon` samples ahead is at most `limit`.
struct PredictionLimit {
  int horizon = 1;
  double limit = 0.0;
};

struct Expectations {
  std::optional<double> upright_within_s;  // the final upright stretch starts by then
  std::optional<double> hold_upright_s;    // ... and lasts at least this long
  double upright_tolerance_rad = 0.05;
  std::optional<double> max_abs_u;
  std::optional<double> max_abs_p;
  std::optional<double> max_position_violation;
  std::optional<double> max_deadline_misses;
  std::optional<double> max_solve_time_ms;
  // Fault scenarios (scenarios/faults/).
  std::optional<double> min_deadline_misses;
  std::optional<double> min_fallbacks;
  std::optional<double> max_fallbacks;
  std::optional<double> min_watchdog_samples;
  std::optional<double> max_watchdog_samples;
  std::optional<double> watchdog_zero_within_s;  // the motor is never driven this long after the last command
  std::optional<double> min_end_stop_hits;
  std::optional<StopReason> stop_reason;         // why the controller stopped the motor (none: it never did)
  std::optional<double> stop_within_s;           // ... and by when
  std::optional<double> stop_zero_within_s;      // the motor at zero from this long after the stop to the end
  // Prediction error against the measurement (src/prediction_error.hpp).
  std::optional<PredictionLimit> max_prediction_error_p_m;
  std::optional<PredictionLimit> max_prediction_error_theta_rad;
  std::optional<PredictionLimit> rms_prediction_error_p_m;
  std::optional<PredictionLimit> rms_prediction_error_theta_rad;
};

// The watchdog's default for a controller configuration: (max(K, 2) + 1)
// Delta, K the plan's inputs sent (at most the horizon). A plan is in force
// max(K, 2) Delta from the tick it answers (entry 0 holds through the next
// tick), so the board uses it to its end, holds 0 once it has run out, and
// trips one period later (docs/controller.md, "Lost commands").
double DefaultWatchdogTimeout(const NmpcConfig& controller);

struct Scenario {
  std::string source_file;
  std::string name;
  std::string description;
  std::uint64_t seed = 1;
  double duration_s = 10.0;

  std::string plant_model = "bullet";  // "bullet" or "reference"
  std::string parameters_file;         // resolved path
  PhysicalParameters parameters;       // the file: the controller's nominal model
  PhysicalParameters plant_parameters;  // the file plus the overrides: the plant
  std::vector<std::pair<std::string, double>> overrides;

  NmpcConfig controller;

  DelayMode delay_mode = DelayMode::kFixed;
  double compute_delay_s = 0.0;
  double physics_rate_hz = 5000.0;

  LinkConfig link;
  double watchdog_timeout_s = DefaultWatchdogTimeout(NmpcConfig{});  // the scenario's controller's, unless set
  // BOARD_INFO's pwm_full_scale of the simulated board and the emulator:
  // the COMMAND value for 100 % duty, so u is applied as round(u * it) / it.
  std::int32_t pwm_full_scale = 1000000;
  // The controller re-arms a tripped board after this many consecutive
  // frames reporting TRIPPED; 0: never (src/controller_loop.hpp).
  int rearm_after_frames = 0;
  Transport transport = Transport::kVirtual;
  // kUdp only: both programs run with --keep-cpu-awake on their CPUs.
  bool keep_cpus_awake = false;
  // The controller's plausibility check (src/plausibility.hpp); absent keys
  // take the defaults of the controller's parameter file.
  PlausibilityLimits plausibility;

  bool sensor_noise = false;
  double p_noise_counts = 0.0;
  double theta_noise_counts = 0.0;

  State initial_state = State::Zero();
  // An identification experiment's open-loop input in place of the NMPC's
  // command (src/excitation.hpp); signal none: the NMPC controls.
  ExcitationConfig excitation;
  std::vector<ScenarioEvent> events;
  Expectations expect;
};

// A command-line override: "controller.horizon=80".
struct SetOverride {
  std::string path;
  std::string value;
};

// Throws InputError (FILE:LINE:COL, or "--set ..." for an override) for
// anything wrong in the file, in the parameter file it names, or in `sets`.
Scenario LoadScenario(const std::string& path, const std::vector<SetOverride>& sets = {});
// The same from text: `name` stands in for the file, in messages and as
// the folder that a relative plant.parameters is found from.
Scenario ParseScenario(const std::string& yaml_text, const std::string& name,
                       const std::vector<SetOverride>& sets = {});

// nmpc-controller's configuration: a scenario file whose controller,
// timing, link (rearm_after_frames), initial_state (the pose at count 0)
// and set_point events the controller uses (the other sections are checked
// and ignored), with `parameters_file` as its parameter file; no file
// (`config_path` empty) gives every default. Throws InputError as
// LoadScenario.
Scenario LoadControllerConfig(const std::string& config_path, const std::string& parameters_file);

// The scenario with every default filled in, as YAML: running it again gives
// the same run.
std::string ResolvedScenarioYaml(const Scenario& sc);

// A dotted key path as --set takes it, split at its dots.
std::vector<std::string> SplitKeyPath(const std::string& path);

// Every key as a markdown reference (the part of scenarios/README.md between
// <!-- keys:begin --> and <!-- keys:end -->): type, unit, default, range or
// values, what it does. From the same tables the loader reads by.
std::string ScenarioKeyReference();

}  // namespace nmpc
