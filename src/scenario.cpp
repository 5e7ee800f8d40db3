#include "src/scenario.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>

#include <fmt/format.h>

#include "plant/yaml_reader.hpp"
#include "src/scenario_fields.hpp"

namespace nmpc {
namespace fs = std::filesystem;

std::vector<std::string> SplitKeyPath(const std::string& path) {
  std::vector<std::string> parts;
  size_t start = 0;
  for (;;) {
    const size_t dot = path.find('.', start);
    parts.push_back(path.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return parts;
}

namespace {

// The path of a --set key: its dotted parts, except that below
// plant.overrides the rest is one key, the parameter's own dotted name
// (plant.overrides.pendulum.rod_mass_kg).
std::vector<std::string> SetPath(const std::string& path) {
  std::vector<std::string> parts = SplitKeyPath(path);
  if (parts.size() > 3 && parts[0] == "plant" && parts[1] == "overrides") {
    for (size_t i = 3; i < parts.size(); ++i) parts[2] += "." + parts[i];
    parts.resize(3);
  }
  return parts;
}

// Puts `value` at the dotted `path` of `root`, creating mappings on the way.
void Inject(YAML::Node root, const std::vector<std::string>& parts, const YAML::Node& value,
            const SourceLocation& where) {
  YAML::Node node = root;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    if (parts[i].empty()) throw InputError(where, "empty key in path");
    if (node.IsSequence()) {
      // A list entry by its index: events.0.force_N
      char* end = nullptr;
      const unsigned long idx = std::strtoul(parts[i].c_str(), &end, 10);
      if (*end != '\0' || idx >= node.size()) {
        throw InputError(where, fmt::format("'{}' is not an index of the list (0..{})", parts[i], node.size() - 1));
      }
      node.reset(node[idx]);
      continue;
    }
    YAML::Node next = node[parts[i]];
    if (!next.IsDefined() || next.IsNull()) {
      node[parts[i]] = YAML::Node(YAML::NodeType::Map);
      next = node[parts[i]];
    } else if (!next.IsMap() && !next.IsSequence()) {
      throw InputError(where, fmt::format("'{}' is not a section", parts[i]));
    }
    node.reset(next);
  }
  node[parts.back()] = value;
}

// ---- The names of the enumerations: the only place each is spelled. ----

const std::vector<Named<std::string>>& PlantModels() {
  static const std::vector<Named<std::string>> names = {
      {"bullet", "bullet", "high-fidelity, docs/plant.md"},
      {"reference", "reference", "CVODE, eq. (17)"}};
  return names;
}

const std::vector<Named<WarmStart>>& WarmStarts() {
  static const std::vector<Named<WarmStart>> names = {
      {WarmStart::kFeedback, "feedback", "the shifted plan rolled out with the last plan's LQR gains"},
      {WarmStart::kShift, "shift", "the paper's open-loop shift"}};
  return names;
}

const std::vector<Named<ThetaCost>>& ThetaCosts() {
  static const std::vector<Named<ThetaCost>> names = {
      {ThetaCost::kPeriodic, "periodic", "q_θ 2(1 − cos θ), smooth and 2π-periodic"},
      {ThetaCost::kQuadratic, "quadratic", "the paper's q_θ θ², θ wrapped"}};
  return names;
}

const std::vector<Named<TerminalCost>>& TerminalCosts() {
  static const std::vector<Named<TerminalCost>> names = {
      {TerminalCost::kLqr, "lqr", "x_N's cost-to-go of the upright LQR"},
      {TerminalCost::kNone, "none", "the paper's"}};
  return names;
}

const std::vector<Named<Profile>>& Profiles() {
  static const std::vector<Named<Profile>> names = {
      {Profile::kDefault, "default", "the keys as given"},
      {Profile::kPaper, "paper", "the paper's formulation, to the bit"}};
  return names;
}

const std::vector<Named<PositionBound>>& PositionBounds() {
  static const std::vector<Named<PositionBound>> names = {
      {PositionBound::kStoppingPoint, "stopping_point",
       "\\|p + v\\|v\\|/(2 a_b)\\| ≤ p_max: where the cart stops braking at a_b"},
      {PositionBound::kPosition, "position", "the paper's \\|p\\| ≤ p_max"}};
  return names;
}

const std::vector<Named<Estimator>>& Estimators() {
  static const std::vector<Named<Estimator>> names = {
      {Estimator::kFiniteDifference, "finite_difference", "the paper's (19)"},
      {Estimator::kEkf, "ekf", "extended Kalman filter with an input-disturbance state, which the plan compensates"}};
  return names;
}

// A key of the EKF's settings (NmpcConfig::ekf).
auto Ekf(double EkfSettings::*at) {
  return [at](auto& c) -> auto& { return c.ekf.*at; };
}

const std::vector<Named<DelayMode>>& DelayModes() {
  static const std::vector<Named<DelayMode>> names = {
      {DelayMode::kFixed, "fixed", "bit-reproducible"},
      {DelayMode::kMeasured, "measured", "the real solve time"}};
  return names;
}

const std::vector<Named<LinkDirection::Jitter>>& Jitters() {
  static const std::vector<Named<LinkDirection::Jitter>> names = {
      {LinkDirection::Jitter::kNone, "none", ""},
      {LinkDirection::Jitter::kUniform, "uniform", "on [0, jitter_s]"},
      {LinkDirection::Jitter::kExponential, "exponential", "mean jitter_s"}};
  return names;
}

const std::vector<Named<Transport>>& Transports() {
  static const std::vector<Named<Transport>> names = {
      {Transport::kVirtual, "virtual", "the simulated board in virtual time, bit-reproducible"},
      {Transport::kUdp, "udp", "rig-emulator and nmpc-controller as two processes over loopback, in real time"}};
  return names;
}

const std::vector<Named<bool>>& Axes() {  // ScenarioEvent::axis_cart
  static const std::vector<Named<bool>> names = {{true, "cart", ""}, {false, "pendulum", ""}};
  return names;
}

const std::vector<Named<int>>& PushDirections() {  // ScenarioEvent::sign
  static const std::vector<Named<int>> names = {{1, "+x", ""}, {-1, "-x", ""}};
  return names;
}

const std::vector<Named<ScenarioEvent::BadValue>>& BadValues() {
  using V = ScenarioEvent::BadValue;
  static const std::vector<Named<V>> names = {{V::kNan, "nan", ""}, {V::kPlusInf, "+inf", ""},
                                              {V::kMinusInf, "-inf", ""}};
  return names;
}

const std::vector<Named<ScenarioEvent::Measurement>>& Measurements() {
  using M = ScenarioEvent::Measurement;
  static const std::vector<Named<M>> names = {{M::kBoth, "both", ""}, {M::kCart, "cart", ""},
                                              {M::kPendulum, "pendulum", ""}};
  return names;
}

const std::vector<Named<StopReason>>& StopReasons() {
  static const std::vector<Named<StopReason>> names = {
      {StopReason::kNone, ToString(StopReason::kNone), "the controller never stops the motor"},
      {StopReason::kCartPosition, ToString(StopReason::kCartPosition), ""},
      {StopReason::kCartSpeed, ToString(StopReason::kCartSpeed), ""},
      {StopReason::kPendulumSpeed, ToString(StopReason::kPendulumSpeed), ""},
      {StopReason::kNonFinite, ToString(StopReason::kNonFinite), ""}};
  return names;
}

const std::vector<Named<ExcitationSignal>>& ExcitationSignals() {
  static const std::vector<Named<ExcitationSignal>> names = {
      {ExcitationSignal::kNone, "none", "the NMPC controls"},
      {ExcitationSignal::kChirp, "chirp", "a sine from f_start_hz rising linearly to f_end_hz over sweep_s"},
      {ExcitationSignal::kPrbs, "prbs", "±amplitude by a 9-bit maximum-length sequence, a bit every bit_s, 511 bits"}};
  return names;
}

using Kind = ScenarioEvent::Kind;

struct EventKind {
  Kind kind;
  const char* name;
  const char* doc;
  bool bullet_only;
  bool virtual_only;  // the simulated board's link and compute model: not over link.transport: udp
};

const std::vector<EventKind>& EventKinds() {
  static const std::vector<EventKind> kinds = {
      {Kind::kTipImpulse, "tip_impulse", "A force at the pendulum's tip", true, false},
      {Kind::kCartPush, "cart_push", "A force on the cart along the rail", true, false},
      {Kind::kSensorNoise, "sensor_noise", "Gaussian noise on both encoders from then on", false, false},
      {Kind::kEncoderGlitch, "encoder_glitch",
       "Counts gained or missed on one encoder: a jump of `counts` in its reading, which stays. A jump of "
       "thousands of counts is the fault `encoder_jump` of issue 18 (scenarios/faults/stuck_then_jump.yaml)",
       false, false},
      {Kind::kSetPoint, "set_point", "A new target for the cart", false, false},
      {Kind::kBlackout, "blackout",
       "The link lost both ways (100 % loss): the frames of the ticks in [t_s, t_s + duration_s) and whatever "
       "the controller sends in that window never arrive",
       false, true},
      {Kind::kEncoderStuck, "encoder_stuck",
       "One encoder's count frozen at its reading of t_s for duration_s; then the true count again, a jump of "
       "however far that axis moved",
       false, false},
      {Kind::kMeasurementNan, "measurement_nan",
       "The controller's measurement input, after decoding, replaced by a non-finite value at the frames of "
       "[t_s, t_s + duration_s)",
       false, false},
      {Kind::kComputeOverrun, "compute_overrun",
       "The modelled compute delay set to compute_delay_s (above Δ) for the frames of the ticks in "
       "[t_s, t_s + duration_s): their commands arrive late (deadline misses); until one arrives the board "
       "applies the last plan's entries, holds 0 once they run out and trips at its watchdog",
       false, true}};
  return kinds;
}

const std::vector<Named<Kind>>& EventKindNames() {
  static const std::vector<Named<Kind>> names = [] {
    std::vector<Named<Kind>> n;
    for (const EventKind& k : EventKinds()) n.push_back({k.kind, k.name, ""});
    return n;
  }();
  return names;
}

// ---- The keys, section by section. ----

Range Closed(double lo, double hi) { return Range::Closed(lo, hi); }
auto InitialState(int i) {
  return [i](auto& sc) -> auto& { return sc.initial_state[i]; };
}

const Fields<Scenario>& TopFields() {
  static const Fields<Scenario> f = [] {
    Fields<Scenario> v;
    Field<Scenario> name;
    name.key = "name";
    name.type = "string";
    name.default_text = "file name";
    name.values = "names the default run folder `runs/<name>`";
    name.load = [](MapReader& r, Scenario& sc, const Scenario&) {
      sc.name = r.Text("name", fs::path(sc.source_file).stem().string());
    };
    name.emit = [](YAML::Emitter& y, const Scenario& sc) { y << YAML::Key << "name" << YAML::Value << sc.name; };
    v.push_back(name);
    Field<Scenario> description;
    description.key = "description";
    description.type = "string";
    description.default_text = "\"\"";
    description.load = [](MapReader& r, Scenario& sc, const Scenario&) { sc.description = r.Text("description", ""); };
    description.emit = [](YAML::Emitter& y, const Scenario& sc) {
      if (!sc.description.empty()) y << YAML::Key << "description" << YAML::Value << sc.description;
    };
    v.push_back(description);
    v.push_back(IntegerField("seed", &Scenario::seed, 0, 2147483647, "", "seeds the link and the sensor noise"));
    v.push_back(NumberField<Scenario>("duration_s", &Scenario::duration_s, Range{0.0, 3600.0, true, false}, "s", ""));
    return v;
  }();
  return f;
}

// The parameter file, and the single parameters that differ in the plant
// only: merged into the file's tree and validated as part of it, located
// in the scenario.
void LoadOverrides(MapReader& plant, Scenario& sc) {
  if (!plant.Has("overrides")) return;
  if (plant.Failed("parameters")) {  // nothing to override: that is reported
    plant.Raw("overrides");
    return;
  }
  YAML::Node merged = YAML::Clone(LoadYamlFile(sc.parameters_file));
  if (!merged.IsMap()) merged = YAML::Node(YAML::NodeType::Map);
  MapReader ov = plant.Child("overrides");
  const YAML::Node raw = plant.Raw("overrides");
  for (auto it = raw.begin(); it != raw.end(); ++it) {
    if (!it->first.IsScalar()) continue;  // the reader has said so
    const std::string key = it->first.Scalar();
    const double v = ov.Number(key, Range{});
    sc.overrides.emplace_back(key, v);
    const std::vector<std::string> parts = SplitKeyPath(key);
    if (ov.Failed(key)) continue;
    if (parts.size() > 2 || parts.back().empty()) {
      ov.Report(ov.LocationOfKey(key), fmt::format("'{}' is not a parameter", key), key);
      continue;
    }
    Inject(merged, parts, it->second, ov.LocationOfKey(key));
  }
  ov.Finish();
  try {
    sc.plant_parameters = ParsePhysicalParameters(YAML::Dump(merged), sc.parameters_file);
  } catch (const InputError& e) {
    // Only an override can be wrong here; point at the one each complaint
    // names first (a suggestion may name another), or at the section.
    for (const Diagnostic& d : e.diagnostics()) {
      SourceLocation where = plant.LocationOfKey("overrides");
      size_t first = std::string::npos;
      for (const auto& [key, v] : sc.overrides) {
        const size_t at = d.what.find("'" + key + "'");
        if (at < first) {
          first = at;
          where = ov.LocationOfKey(key);
        }
      }
      plant.Report(where, "in plant.overrides: " + d.what, "overrides");
    }
  }
}

const Fields<Scenario>& PlantFields() {
  static const Fields<Scenario> f = [] {
    Fields<Scenario> v;
    v.push_back(ChoiceField<Scenario>("model", &Scenario::plant_model, PlantModels(), ""));
    Field<Scenario> params;
    params.key = "parameters";
    params.type = "path";
    params.default_text = "required";
    params.values = "relative to the scenario file; format docs/parameters.md";
    params.load = [](MapReader& plant, Scenario& sc, const Scenario&) {
      const std::string text = plant.Text("parameters", "");
      if (text.empty()) throw InputError(plant.location(), "missing required key 'plant.parameters'");
      fs::path p(text);
      if (p.is_relative()) p = fs::path(sc.source_file).parent_path() / p;
      sc.parameters_file = p.lexically_normal().string();
      if (!fs::is_regular_file(sc.parameters_file)) {
        throw InputError(plant.LocationOfKey("parameters"),
                         fmt::format("parameter file '{}' not found", sc.parameters_file));
      }
      sc.parameters = LoadPhysicalParameters(sc.parameters_file);
      sc.plant_parameters = sc.parameters;
    };
    params.emit = [](YAML::Emitter& y, const Scenario& sc) {
      y << YAML::Key << "parameters" << YAML::Value << fs::absolute(sc.parameters_file).string();
    };
    v.push_back(params);
    Field<Scenario> overrides;
    overrides.key = "overrides";
    overrides.type = "mapping";
    overrides.default_text = "none";
    overrides.values =
        "`section.key: number` pairs that apply to the **plant only**; the controller keeps the file's values. "
        "Each is validated as the parameter file's key would be";
    overrides.load = [](MapReader& plant, Scenario& sc, const Scenario&) { LoadOverrides(plant, sc); };
    overrides.emit = [](YAML::Emitter& y, const Scenario& sc) {
      if (sc.overrides.empty()) return;
      y << YAML::Key << "overrides" << YAML::Value << YAML::BeginMap;
      for (const auto& [k, value] : sc.overrides) y << YAML::Key << k << YAML::Value << value;
      y << YAML::EndMap;
    };
    v.push_back(overrides);
    return v;
  }();
  return f;
}

const Fields<NmpcConfig>& ControllerFields() {
  using C = NmpcConfig;
  static const Fields<C> f = [] {
    Fields<C> v;
    v.push_back(IntegerField("horizon", &C::horizon, 1, 1000, "samples", "N"));
    v.push_back(NumberField<C>("sample_s", &C::sample_s, Closed(1e-4, 1.0), "s", "Δ"));
    v.push_back(IntegerField("euler_substeps", &C::euler_substeps, 1, 10000, "", "M, Euler substeps a sample"));
    Field<C> q;
    q.key = "q";
    q.type = "list of 4";
    const C defaults{};
    q.default_text = fmt::format("[{}, {}, {}, {}]", Pretty(defaults.q[0]), Pretty(defaults.q[1]), Pretty(defaults.q[2]),
                                 Pretty(defaults.q[3]));
    q.values = "each ≥ 0; weights on p, θ, v, ω";
    q.load = [](MapReader& r, C& k, const Scenario&) {
      if (!r.Has("q")) return;
      const YAML::Node node = r.Raw("q");
      if (!node.IsSequence() || node.size() != 4) {
        throw InputError(r.LocationOfKey("q"), "'controller.q' must be a list of 4 weights [p, theta, v, omega]");
      }
      for (size_t i = 0; i < 4; ++i) {
        double w = 0.0;
        if (!node[i].IsScalar() || !YAML::convert<double>::decode(node[i], w) || !std::isfinite(w) || w < 0.0) {
          throw InputError(r.Locate(node[i]), "'controller.q' entries must be finite numbers >= 0");
        }
        k.q[i] = w;
      }
    };
    q.emit = [](YAML::Emitter& y, const C& k) {
      y << YAML::Key << "q" << YAML::Value << YAML::Flow << YAML::BeginSeq << k.q[0] << k.q[1] << k.q[2] << k.q[3]
        << YAML::EndSeq;
    };
    v.push_back(q);
    v.push_back(NumberField<C>("r", &C::r, Range::Positive(), "", "R, the weight on u"));
    v.push_back(NumberField<C>("u_max", &C::u_max, Range{0.0, 1.0, true, false}, "PWM", "\\|u\\| ≤ u_max"));
    v.push_back(NumberField<C>("p_max", &C::p_max, Range::Positive(), "m", "soft limit (slack)"));
    v.push_back(ChoiceField<C>("position_bound", &C::position_bound, PositionBounds(),
                               "what the position rows bound; see docs/controller.md"));
    v.push_back(NumberField<C>("braking_fraction", &C::braking_fraction, Range::Positive(), "",
                               "with `stopping_point`: a_b over the model's full-drive acceleration u_max F / M"));
    v.push_back(NumberField<C>("slack_l1", &C::slack_l1, Range::Positive(), "", "exact-penalty weight on the slack"));
    v.push_back(NumberField<C>("slack_l2", &C::slack_l2, Range::Positive(), "", "quadratic weight on the slack"));
    v.push_back(NumberField<C>(
        "delay_compensation_s", &C::delay_compensation_s,
        NumberSpec{Range{}, [](const Scenario& sc) { return Range{0.0, sc.controller.sample_s, false, true}; },
                      "[0, sample_s)"},
        "s", "plan from the state predicted this far ahead"));
    v.push_back(IntegerField("plan_inputs_sent", &C::plan_inputs_sent, 1, kMaxPlanInputsSent, "inputs",
                             "K, the plan's inputs each COMMAND carries, which the board applies while commands "
                             "are lost (docs/protocol.md, \"The plan buffer\"); a shorter horizon sends all its "
                             "inputs; 1: the first input only"));
    v.push_back(IntegerField("command_copies", &C::command_copies, 1, kMaxCommandCopies, "",
                             "each COMMAND is sent this many times, the same datagram command_copy_spacing_s "
                             "apart; the board applies the first to arrive (docs/protocol.md, \"Copies of a "
                             "COMMAND\"); 1: once"));
    v.push_back(NumberField<C>(
        "command_copy_spacing_s", &C::command_copy_spacing_s,
        NumberSpec{Range{}, [](const Scenario& sc) { return Range{0.0, sc.controller.sample_s, true, true}; },
                   "(0, sample_s)"},
        "s", "from one copy of a COMMAND to the next; a frame that arrives first cancels the copies still due"));
    v.push_back(ChoiceField<C>("warm_start", &C::warm_start, WarmStarts(), "see docs/controller.md"));
    v.push_back(NumberField<C>("feedback_angle_rad", &C::feedback_angle_rad,
                               Range{0.0, std::numbers::pi, true, false}, "rad",
                               "the feedback is used while the last plan stays this close to upright"));
    v.push_back(IntegerField("max_sqp_iterations", &C::max_sqp_iterations, 1, 1000, "", "1 is a real-time iteration"));
    v.push_back(NumberField<C>("kkt_tolerance", &C::kkt_tolerance, Range::NonNegative(), "", "early exit"));
    v.push_back(IntegerField("max_qp_iterations", &C::max_qp_iterations, 1, 100000, "", "active-set changes per QP"));
    v.push_back(NumberField<C>("step_deadline_s", &C::step_deadline_s, Range::NonNegative(), "s",
                               "the step's hard deadline from its start, 0: none; with compute_delay: fixed "
                               "on the modelled clock (docs/controller.md, \"The step's deadline\")"));
    v.push_back(ChoiceField<C>("theta_cost", &C::theta_cost, ThetaCosts(), "the stage cost's θ term"));
    v.push_back(ChoiceField<C>("terminal_cost", &C::terminal_cost, TerminalCosts(), "added to x_N's stage cost"));
    v.push_back(NumberField<C>("q_energy", &C::q_energy, Range::NonNegative(), "",
                               "weight on the squared pendulum energy above upright rest (units of m_p l_c g)"));
    v.push_back(FlagField<C>("lqr_guess", &C::lqr_guess,
                             "also solve from the upright LQR's rollout; keep the plan of lower merit"));
    v.push_back(ChoiceField<C>("estimator", &C::estimator, Estimators(), "x_0's source; see docs/controller.md"));
    v.push_back(NumberField<C>("ekf_position_std_m", Ekf(&EkfSettings::position_std_m), Range::Positive(), "m",
                               "EKF: the cart encoder's noise"));
    v.push_back(NumberField<C>("ekf_angle_std_rad", Ekf(&EkfSettings::angle_std_rad), Range::Positive(), "rad",
                               "EKF: the pendulum encoder's noise"));
    v.push_back(NumberField<C>("ekf_velocity_noise", Ekf(&EkfSettings::velocity_noise), Range::Positive(),
                               "m/s/√s", "EKF: random-walk process noise on v"));
    v.push_back(NumberField<C>("ekf_angular_velocity_noise", Ekf(&EkfSettings::angular_velocity_noise),
                               Range::Positive(), "rad/s/√s", "EKF: random-walk process noise on ω"));
    v.push_back(NumberField<C>("ekf_bias_noise", Ekf(&EkfSettings::bias_noise), Range::NonNegative(), "PWM/√s",
                               "EKF: random-walk process noise on the input disturbance"));
    // Below u_max only where it matters, with the EKF (ValidateNmpcConfig):
    // a range tied to u_max here would refuse the default, written out in
    // the run folder's scenario.yaml, of a run with a small u_max.
    v.push_back(NumberField<C>("ekf_bias_max", Ekf(&EkfSettings::bias_max), Range::NonNegative(), "PWM",
                               "EKF: the input disturbance's estimate is kept within ±ekf_bias_max, "
                               "which must be below u_max when the EKF is used"));
    Field<C> profile = ChoiceField<C>("profile", &C::profile, Profiles(),
                                      "`paper` sets theta_cost, q_energy, lqr_guess, terminal_cost, position_bound and estimator to "
                                      "the paper's formulation, whatever they say; see docs/controller.md");
    profile.load = [load = profile.load](MapReader& r, C& k, const Scenario& sc) {
      load(r, k, sc);
      ApplyProfile(&k);
    };
    v.push_back(profile);
    return v;
  }();
  return f;
}

const Fields<Scenario>& TimingFields() {
  static const Fields<Scenario> f = [] {
    Fields<Scenario> v;
    v.push_back(ChoiceField<Scenario>("compute_delay", &Scenario::delay_mode, DelayModes(), ""));
    v.push_back(NumberField<Scenario>(
        "compute_delay_s", &Scenario::compute_delay_s,
        NumberSpec{Range{}, [](const Scenario& sc) { return Range::Closed(0.0, sc.controller.sample_s); },
                             "[0, sample_s]"},
        "s", "used when `fixed`"));
    v.push_back(NumberField<Scenario>("physics_rate_hz", &Scenario::physics_rate_hz, Closed(100.0, 1e6), "Hz",
                                      "Bullet plant only"));
    return v;
  }();
  return f;
}

// link.*.burst: the Gilbert-Elliott channel, a map of its three
// probabilities, each required.
Field<LinkDirection> BurstField() {
  Field<LinkDirection> f;
  f.key = "burst";
  f.type = "map";
  f.default_text = "none";
  f.values =
      "`{p_good_bad, p_bad_good, loss_in_bad}`, each required: burst loss, a two-state (Gilbert–Elliott) chain "
      "stepped once a datagram, from good to bad with p_good_bad ∈ [0, 1] and back with p_bad_good ∈ (0, 1], "
      "losing with loss_in_bad ∈ [0, 1] in the bad state and with loss_probability in the good one; bursts last "
      "1 / p_bad_good datagrams on average, p_good_bad / (p_good_bad + p_bad_good) of the time";
  f.load = [](MapReader& r, LinkDirection& d, const Scenario&) {
    if (!r.Has("burst")) return;
    MapReader b = r.Child("burst");
    d.burst.enabled = true;
    d.burst.p_good_bad = b.Number("p_good_bad", Closed(0.0, 1.0));
    d.burst.p_bad_good = b.Number("p_bad_good", Range{0.0, 1.0, true, false});
    d.burst.loss_in_bad = b.Number("loss_in_bad", Closed(0.0, 1.0));
    b.Finish();
  };
  f.emit = [](YAML::Emitter& y, const LinkDirection& d) {
    if (!d.burst.enabled) return;
    y << YAML::Key << "burst" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "p_good_bad"
      << YAML::Value << d.burst.p_good_bad << YAML::Key << "p_bad_good" << YAML::Value << d.burst.p_bad_good
      << YAML::Key << "loss_in_bad" << YAML::Value << d.burst.loss_in_bad << YAML::EndMap;
  };
  return f;
}

const Fields<LinkDirection>& LinkDirectionFields() {
  using D = LinkDirection;
  static const Fields<D> f = [] {
    Fields<D> v;
    v.push_back(NumberField<D>("latency_s", &D::latency_s, Closed(0.0, 1.0), "s", "fixed part"));
    v.push_back(ChoiceField<D>("jitter", &D::jitter, Jitters(), ""));
    v.push_back(NumberField<D>("jitter_s", &D::jitter_s, Closed(0.0, 1.0), "s", ""));
    v.push_back(NumberField<D>("loss_probability", &D::loss_probability, Range{0.0, 1.0, false, true}, "", ""));
    v.push_back(NumberField<D>("duplicate_probability", &D::duplicate_probability, Closed(0.0, 1.0), "",
                               "the datagram arrives twice (the receiver ignores the second: a copy of the COMMAND in force, or a stale frame)"));
    v.push_back(NumberField<D>("reorder_probability", &D::reorder_probability, Closed(0.0, 1.0), "",
                               "the datagram is held back by reorder_delay_s, so later ones overtake it"));
    v.push_back(NumberField<D>("reorder_delay_s", &D::reorder_delay_s, Closed(0.0, 1.0), "s", ""));
    v.push_back(NumberField<D>("corrupt_probability", &D::corrupt_probability, Closed(0.0, 1.0), "",
                               "one bit of the datagram flips (the receiver's CRC check drops it)"));
    v.push_back(BurstField());
    return v;
  }();
  return f;
}

}  // namespace

double DefaultWatchdogTimeout(const NmpcConfig& controller) {
  const int k = std::min(controller.plan_inputs_sent, controller.horizon);
  return static_cast<double>(std::max(k, 2) + 1) * controller.sample_s;
}

namespace {

const Fields<Scenario>& LinkFields() {
  static const Fields<Scenario> f = [] {
    Fields<Scenario> v;
    Field<Scenario> watchdog =
        NumberField<Scenario>("watchdog_timeout_s", &Scenario::watchdog_timeout_s, Closed(0.001, 10.0), "s",
                              "the board trips (PWM 0 until the controller re-arms it) when no command has arrived "
                              "for this long; by default one period after the plan of the last command has run out "
                              "(docs/controller.md, \"Lost commands\")");
    watchdog.default_text = "(max(K, 2) + 1) Δ: K `controller.plan_inputs_sent`, Δ `controller.sample_s`";
    v.push_back(watchdog);
    v.push_back(IntegerField("pwm_full_scale", &Scenario::pwm_full_scale, 1, 2147483647, "",
                             "the board's PWM resolution: the COMMAND value for 100 % duty"));
    v.push_back(ChoiceField<Scenario>("transport", &Scenario::transport, Transports(), ""));
    v.push_back(FlagField("keep_cpus_awake", &Scenario::keep_cpus_awake,
                          "`udp` only: rig-emulator and nmpc-controller each keep their CPU from idling "
                          "(`--keep-cpu-awake`: a SCHED_IDLE spinner, one core each at 100 % during the run), "
                          "for VMs whose idle CPUs halt and wake late"));
    v.push_back(IntegerField("rearm_after_frames", &Scenario::rearm_after_frames, 0, 1000000, "frames",
                             "the controller re-arms a tripped board after this many consecutive frames "
                             "reporting TRIPPED; 0: never (the board itself never resumes)"));
    return v;
  }();
  return f;
}

const Fields<ExcitationConfig>& ExcitationFields() {
  using X = ExcitationConfig;
  static const Fields<X> f = [] {
    Fields<X> v;
    v.push_back(ChoiceField<X>("signal", &X::signal, ExcitationSignals(), "what the motor gets"));
    v.push_back(NumberField<X>("amplitude", &X::amplitude, Range{0.0, 1.0, true, false}, "PWM",
                               "the signal's peak; the command is clamped to controller.u_max"));
    v.push_back(NumberField<X>("start_s", &X::start_s, Closed(0.0, 3600.0), "s", "0 before"));
    v.push_back(NumberField<X>("f_start_hz", &X::f_start_hz, Range{0.0, 100.0, true, false}, "Hz", "chirp"));
    v.push_back(NumberField<X>("f_end_hz", &X::f_end_hz, Range{0.0, 100.0, true, false}, "Hz", "chirp"));
    v.push_back(NumberField<X>("sweep_s", &X::sweep_s, Range{0.0, 3600.0, true, false}, "s",
                               "chirp: the sweep's length; 0 after it"));
    v.push_back(NumberField<X>("bit_s", &X::bit_s, Range{0.0, 10.0, true, false}, "s", "prbs: each bit held this long"));
    v.push_back(NumberField<X>("position_gain_per_m", &X::position_gain_per_m, Closed(0.0, 10.0), "PWM/m",
                               "subtracted per metre of measured p: keeps the cart within the rail"));
    return v;
  }();
  return f;
}

// A bound of the plausibility check: its default comes from the
// controller's parameter file (set before the section is read).
Field<Scenario> LimitField(const char* key, double PlausibilityLimits::*at, Range range, const char* unit,
                           const char* default_text, const std::string& doc) {
  Field<Scenario> f = NumberField<Scenario>(
      key, [at](auto& sc) -> auto& { return sc.plausibility.*at; }, range, unit, doc);
  f.default_text = default_text;
  return f;
}

const Fields<Scenario>& PlausibilityFields() {
  using L = PlausibilityLimits;
  static const Fields<Scenario> f = [] {
    Fields<Scenario> v;
    Field<Scenario> enabled;
    enabled.key = "enabled";
    enabled.type = "bool";
    enabled.default_text = "true";
    enabled.values = "false turns the check off";
    enabled.load = [](MapReader& r, Scenario& sc, const Scenario&) {
      sc.plausibility.enabled = r.Flag("enabled", sc.plausibility.enabled);
    };
    enabled.emit = [](YAML::Emitter& y, const Scenario& sc) {
      y << YAML::Key << "enabled" << YAML::Value << sc.plausibility.enabled;
    };
    v.push_back(enabled);
    v.push_back(LimitField("max_abs_p_m", &L::max_abs_p_m, Range::Positive(), "m", "rail.end_stop_m + 0.05",
                           "a measured \\|p\\| beyond it is off the rail"));
    v.push_back(LimitField("max_speed_m_per_s", &L::max_speed_m_per_s, Range::Positive(), "m/s",
                           "V_s / K_e · r (11.25 for params/rig.yaml)",
                           "the cart's no-load speed at the full supply voltage; \\|Δp\\| / Δt between two "
                           "finite measurements beyond it"));
    v.push_back(LimitField("max_angular_speed_rad_per_s", &L::max_angular_speed_rad_per_s, Range::Positive(),
                           "rad/s", "√(4 g m_p l_c / J_p) + (1 + e) v_max m_p l_c / J_p (65.7 for params/rig.yaml)",
                           "a fall from upright at rest plus an end stop's impact at max_speed's default; "
                           "\\|Δθ\\| / Δt beyond it"));
    v.push_back(LimitField("max_non_finite_s", &L::max_non_finite_s, Closed(0.0, 10.0), "s", "0.1",
                           "the measurement may stay non-finite this long (board time since the last finite "
                           "one; the fallbacks answer it), then the motor stops"));
    return v;
  }();
  return f;
}

const Fields<Scenario>& SensorFields() {
  static const Fields<Scenario> f = [] {
    Fields<Scenario> v;
    v.push_back(FlagField("noise", &Scenario::sensor_noise, "Gaussian noise on both encoders from the start"));
    v.push_back(NumberField<Scenario>("p_noise_counts", &Scenario::p_noise_counts, Closed(0.0, 1e4), "counts",
                                      "standard deviation on the cart encoder"));
    v.push_back(NumberField<Scenario>("theta_noise_counts", &Scenario::theta_noise_counts, Closed(0.0, 1e4), "counts",
                                      "on the pendulum encoder"));
    return v;
  }();
  return f;
}

const Fields<Scenario>& InitialStateFields() {
  static const Fields<Scenario> f = [] {
    Fields<Scenario> v;
    v.push_back(NumberField<Scenario>("p_m", InitialState(kP), Closed(-10.0, 10.0), "m", "inside the end stops"));
    v.push_back(
        NumberField<Scenario>("theta_rad", InitialState(kTheta), Closed(-100.0, 100.0), "rad", "0 upright, π hanging"));
    v.push_back(NumberField<Scenario>("v_m_per_s", InitialState(kV), Closed(-100.0, 100.0), "m/s", ""));
    v.push_back(NumberField<Scenario>("omega_rad_per_s", InitialState(kOmega), Closed(-1000.0, 1000.0), "rad/s", ""));
    return v;
  }();
  return f;
}

using E = ScenarioEvent;

// type and t_s, which every event has.
const Fields<E>& EventCommonFields() {
  static const Fields<E> f = [] {
    Fields<E> v;
    v.push_back(ChoiceField<E>("type", &E::kind, EventKindNames(), "below", true));
    v.push_back(NumberField<E>(
        "t_s", &E::t_s,
        NumberSpec{Range{}, [](const Scenario& sc) { return Range::Closed(0.0, sc.duration_s); }, "[0, duration_s]",
                      true},
        "s", "acts at the first sample at or after it"));
    return v;
  }();
  return f;
}

Field<E> ForceField() {
  return NumberField<E>("force_N", &E::force_N, NumberSpec{Closed(0.0, 1e4), {}, {}, true}, "N", "magnitude");
}
Field<E> ForceDurationField() {
  return NumberField<E>("duration_s", &E::duration_s, NumberSpec{Range{0.0, 10.0, true, false}, {}, {}, true}, "s",
                        "held this long");
}

Field<E> FaultDurationField() {
  return NumberField<E>("duration_s", &E::duration_s, NumberSpec{Range{0.0, 3600.0, true, false}, {}, {}, true}, "s",
                        "the fault lasts this long");
}

const Fields<E>& EventFields(Kind kind) {
  static const Fields<E> tip = {
      ForceField(), ForceDurationField(),
      NumberField<E>("direction_deg", &E::direction_deg, Closed(-360.0, 360.0), "deg",
                     "in the x–z plane from +x towards +z; 180 pushes towards −x")};
  static const Fields<E> cart = [] {
    Fields<E> v = {ForceField(), ForceDurationField()};
    // direction_deg is accepted instead: the sign of its cosine.
    Field<E> towards = ChoiceField<E>("towards", &E::sign, PushDirections(),
                                      "along the rail. Or `direction_deg` instead: +x when its cosine is ≥ 0, else −x");
    auto choose = towards.load;
    towards.load = [choose](MapReader& r, E& e, const Scenario& sc) {
      if (!r.Has("direction_deg")) return choose(r, e, sc);
      if (r.Has("towards")) throw InputError(r.LocationOfKey("towards"), "give 'towards' or 'direction_deg', not both");
      const double deg = r.Number("direction_deg", Range::Closed(-360.0, 360.0));
      e.sign = std::cos(deg * std::numbers::pi / 180.0) >= 0.0 ? 1 : -1;
    };
    v.push_back(towards);
    return v;
  }();
  static const Fields<E> noise = {
      FlagField("enabled", &E::enabled, ""),
      NumberField<E>("p_noise_counts", &E::p_noise_counts, Closed(0.0, 1e4), "counts", "standard deviation"),
      NumberField<E>("theta_noise_counts", &E::theta_noise_counts, Closed(0.0, 1e4), "counts", "standard deviation")};
  static const Fields<E> glitch = {
      ChoiceField<E>("axis", &E::axis_cart, Axes(), "", true),
      IntegerField("counts", &E::counts, -1000000, 1000000, "counts", "gained (or, negative, missed) from then on")};
  static const Fields<E> set_point = {
      NumberField<E>("p_m", &E::p_m, NumberSpec{Closed(-2.0, 2.0), {}, {}, true}, "m",
                     "the cart's new target; the cost then penalises p − p_m")};
  static const Fields<E> blackout = {FaultDurationField()};
  static const Fields<E> stuck = {ChoiceField<E>("axis", &E::axis_cart, Axes(), "", true), FaultDurationField()};
  static const Fields<E> nan = {
      ChoiceField<E>("value", &E::value, BadValues(), "what the measurement becomes"),
      ChoiceField<E>("measurement", &E::measurement, Measurements(), "p, θ or both"), FaultDurationField()};
  static const Fields<E> overrun = {
      NumberField<E>("compute_delay_s", &E::compute_delay_s,
                     NumberSpec{Range{}, [](const Scenario& sc) { return Range{sc.controller.sample_s, 10.0, true, false}; },
                                "(sample_s, 10]", true},
                     "s", "frame delivered to command sent"),
      FaultDurationField()};
  switch (kind) {
    case Kind::kTipImpulse: return tip;
    case Kind::kCartPush: return cart;
    case Kind::kSensorNoise: return noise;
    case Kind::kEncoderGlitch: return glitch;
    case Kind::kSetPoint: return set_point;
    case Kind::kBlackout: return blackout;
    case Kind::kEncoderStuck: return stuck;
    case Kind::kMeasurementNan: return nan;
    case Kind::kComputeOverrun: return overrun;
  }
  return tip;
}

const EventKind& EventKindOf(Kind kind) {
  for (const EventKind& k : EventKinds())
    if (k.kind == kind) return k;
  return EventKinds().front();
}

// A prediction-error expectation: a mapping {horizon: H, limit: L}, both
// required, nothing else.
Field<Expectations> PredictionErrorField(const char* key, std::optional<PredictionLimit> Expectations::*at,
                                         const char* unit, const std::string& doc) {
  constexpr int kLongestHorizon = 1000;  // samples: 25 s at the paper's Delta
  Field<Expectations> f;
  f.key = key;
  f.type = "mapping";
  f.unit = unit;
  f.default_text = "none";
  f.values = fmt::format("`{{horizon: H, limit: L}}`: H samples ahead, integer in [1, {}]; L ≥ 0; {}",
                         kLongestHorizon, doc);
  f.load = [key, at](MapReader& r, Expectations& x, const Scenario&) {
    if (!r.Has(key)) return;
    MapReader m = r.Child(key);
    if (!m.Has("horizon")) throw InputError(m.location(), fmt::format("missing required key '{}.horizon'", r.KeyPath(key)));
    PredictionLimit p;
    p.horizon = m.Integer("horizon", 1, 1, kLongestHorizon);
    p.limit = m.Number("limit", Range::NonNegative());
    m.Finish();
    x.*at = p;
  };
  f.emit = [key, at](YAML::Emitter& y, const Expectations& x) {
    if (!(x.*at)) return;
    y << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "horizon" << YAML::Value
      << (x.*at)->horizon << YAML::Key << "limit" << YAML::Value << (x.*at)->limit << YAML::EndMap;
  };
  return f;
}

const Fields<Expectations>& ExpectFields() {
  using X = Expectations;
  static const Fields<X> f = [] {
    Fields<X> v;
    const Range nn = Range::NonNegative();
    v.push_back(OptionalNumberField<X>("upright_within_s", &X::upright_within_s, nn, "s",
                                       "the final upright stretch (\\|θ\\| < tolerance, true angle) starts by then"));
    v.push_back(OptionalNumberField<X>("hold_upright_s", &X::hold_upright_s, nn, "s",
                                       "that stretch lasts at least this long"));
    v.push_back(NumberField<X>("upright_tolerance_rad", &X::upright_tolerance_rad, Range::Positive(), "rad",
                               "the tolerance for both"));
    v.push_back(OptionalNumberField<X>("max_abs_u", &X::max_abs_u, nn, "PWM",
                                       "\\|u\\| never exceeds it (commanded and applied)"));
    v.push_back(OptionalNumberField<X>("max_abs_p", &X::max_abs_p, nn, "m", "the true \\|p\\| never exceeds it"));
    v.push_back(OptionalNumberField<X>("max_position_violation", &X::max_position_violation, nn, "m",
                                       "max(\\|p\\| − p_max, 0) never exceeds it"));
    v.push_back(OptionalNumberField<X>("max_deadline_misses", &X::max_deadline_misses, nn, "samples",
                                       "commands arriving later than one sample after their measurement"));
    v.push_back(OptionalNumberField<X>("max_solve_time_ms", &X::max_solve_time_ms, nn, "ms",
                                       "the largest measured solve time (wall clock: not reproducible)"));
    v.push_back(OptionalNumberField<X>("min_deadline_misses", &X::min_deadline_misses, nn, "samples",
                                       "at least this many deadline misses"));
    v.push_back(OptionalNumberField<X>("min_fallbacks", &X::min_fallbacks, nn, "samples",
                                       "samples whose command is a fallback (shifted plan or zero): at least"));
    v.push_back(OptionalNumberField<X>("max_fallbacks", &X::max_fallbacks, nn, "samples", "... at most"));
    v.push_back(OptionalNumberField<X>("min_watchdog_samples", &X::min_watchdog_samples, nn, "samples",
                                       "samples at which the board was TRIPPED: at least"));
    v.push_back(OptionalNumberField<X>("max_watchdog_samples", &X::max_watchdog_samples, nn, "samples",
                                       "... at most"));
    v.push_back(OptionalNumberField<X>("watchdog_zero_within_s", &X::watchdog_zero_within_s, nn, "s",
                                       "no sample's motor is driven (PWM ≠ 0) when the newest command reached "
                                       "the board longer ago than this"));
    v.push_back(OptionalNumberField<X>("min_end_stop_hits", &X::min_end_stop_hits, nn, "",
                                       "impacts on the end stops (Bullet plant): at least"));
    Field<X> reason;
    reason.key = "stop_reason";
    reason.type = "string";
    reason.default_text = "none";
    std::string names;
    for (const Named<StopReason>& n : StopReasons()) names += fmt::format("{}`{}`", names.empty() ? "" : ", ", n.name);
    reason.values = names + "; why the controller's plausibility check stopped the motor (`none`: it never did)";
    reason.load = [](MapReader& r, X& x, const Scenario&) {
      if (!r.Has("stop_reason")) return;
      const std::string text = r.Choice("stop_reason", "", NamesOf(StopReasons()));
      for (const Named<StopReason>& n : StopReasons())
        if (text == n.name) x.stop_reason = n.value;
    };
    reason.emit = [](YAML::Emitter& y, const X& x) {
      if (x.stop_reason) y << YAML::Key << "stop_reason" << YAML::Value << ToString(*x.stop_reason);
    };
    v.push_back(reason);
    v.push_back(OptionalNumberField<X>("stop_within_s", &X::stop_within_s, nn, "s",
                                       "the controller stopped the motor by then (run time)"));
    v.push_back(OptionalNumberField<X>("stop_zero_within_s", &X::stop_zero_within_s, nn, "s",
                                       "the motor is at zero from this long after the stop's sample to the end"));
    const char* against = "the controller's model run from each sample's estimate under the applied inputs, "
                          "against the measurement H samples later (docs/prediction.md)";
    v.push_back(PredictionErrorField("max_prediction_error_p_m", &X::max_prediction_error_p_m, "m",
                                     fmt::format("the largest \\|p error\\|: {}", against)));
    v.push_back(PredictionErrorField("max_prediction_error_theta_rad", &X::max_prediction_error_theta_rad, "rad",
                                     "the largest \\|θ error\\| (wrapped), likewise"));
    v.push_back(PredictionErrorField("rms_prediction_error_p_m", &X::rms_prediction_error_p_m, "m",
                                     "the RMS p error, likewise"));
    v.push_back(PredictionErrorField("rms_prediction_error_theta_rad", &X::rms_prediction_error_theta_rad, "rad",
                                     "the RMS θ error, likewise"));
    return v;
  }();
  return f;
}

ScenarioEvent ReadEvent(MapReader& r, const Scenario& sc) {
  ScenarioEvent e;
  ReadFields(EventCommonFields(), r, e, sc);
  if (r.Failed("type")) return e;  // its other keys are the type's
  ReadFields(EventFields(e.kind), r, e, sc);
  r.Finish();
  return e;
}

// A section that may be left out: read when present, unknown keys refused.
template <class T>
void ReadSection(MapReader& parent, const char* key, const Fields<T>& fields, T& t, const Scenario& sc) {
  if (!parent.Has(key)) return;
  MapReader r = parent.Child(key);
  ReadFields(fields, r, t, sc);
  r.Finish();
}

template <class T>
void EmitSection(YAML::Emitter& y, const char* key, const Fields<T>& fields, const T& t) {
  y << YAML::Key << key << YAML::Value << YAML::BeginMap;
  EmitFields(fields, y, t);
  y << YAML::EndMap;
}

}  // namespace

const char* ToString(ScenarioEvent::Kind k) { return EventKindOf(k).name; }
const char* ToString(DelayMode m) { return NameOf(DelayModes(), m); }

namespace {

void ReadScenario(YAML::Node root, const std::string& path, const std::vector<SetOverride>& sets, Scenario& sc,
                  Diagnostics& diagnostics) {
  InjectedValues injected;
  for (const SetOverride& s : sets) {
    const std::string origin = fmt::format("--set {}={}", s.path, s.value);
    const SourceLocation where{origin, 0, 0};
    if (!root.IsMap()) break;  // the reader below reports the document itself
    const YAML::Node value = LoadYamlString(s.value, origin);
    if (s.path.empty()) throw InputError(where, "expected KEY.PATH=VALUE");
    Inject(root, SetPath(s.path), value, where);
    injected.push_back({value, origin});
  }

  MapReader top(root, path, "", &injected, &diagnostics);
  ReadFields(TopFields(), top, sc, sc);
  {
    MapReader plant = top.Child("plant");
    ReadFields(PlantFields(), plant, sc, sc);
    plant.Finish();
  }
  sc.plausibility = DefaultPlausibilityLimits(sc.parameters);
  ReadSection(top, "controller", ControllerFields(), sc.controller, sc);
  ReadSection(top, "timing", TimingFields(), sc, sc);
  sc.watchdog_timeout_s = DefaultWatchdogTimeout(sc.controller);
  if (top.Has("link")) {
    MapReader r = top.Child("link");
    ReadSection(r, "uplink", LinkDirectionFields(), sc.link.uplink, sc);
    ReadSection(r, "downlink", LinkDirectionFields(), sc.link.downlink, sc);
    ReadFields(LinkFields(), r, sc, sc);
    r.Finish();
  }
  ReadSection(top, "plausibility", PlausibilityFields(), sc, sc);
  ReadSection(top, "sensors", SensorFields(), sc, sc);
  ReadSection(top, "initial_state", InitialStateFields(), sc, sc);
  if (std::abs(sc.initial_state[kP]) >= sc.plant_parameters.rail.end_stop_m) {
    top.Report(top.LocationOfKey("initial_state"), "initial cart position is at or beyond the end stops");
  }
  ReadSection(top, "excitation", ExcitationFields(), sc.excitation, sc);
  if (top.Has("events")) {
    const YAML::Node list = top.Raw("events");
    if (!list.IsSequence()) top.Report(top.LocationOfKey("events"), "'events' must be a list", "events");
    for (size_t i = 0; list.IsSequence() && i < list.size(); ++i) {
      MapReader r(list[i], path, fmt::format("events[{}]", i), &injected, &diagnostics);
      ScenarioEvent e = ReadEvent(r, sc);
      if (r.Failed("type")) continue;
      if (EventKindOf(e.kind).bullet_only && sc.plant_model != "bullet") {
        r.Report(r.location(), fmt::format("events[{}]: a {} needs plant.model: bullet", i, ToString(e.kind)));
      }
      if (EventKindOf(e.kind).virtual_only && sc.transport != Transport::kVirtual) {
        r.Report(r.location(),
                 fmt::format("events[{}]: a {} needs link.transport: virtual (the simulated board's "
                             "link and compute model)",
                             i, ToString(e.kind)));
      }
      sc.events.push_back(e);
    }
  }
  ReadSection(top, "expect", ExpectFields(), sc.expect, sc);
  top.Finish();
  if (!diagnostics.empty()) return;  // the settings' joint check needs them all valid
  const std::string why = ValidateNmpcConfig(sc.controller);
  if (!why.empty()) throw InputError(top.LocationOfKey("controller"), why);
}

// Every complaint about the file at once, in file order: the readers
// collect them, and a check that throws ends the reading with its own.
Scenario LoadScenarioFrom(YAML::Node root, const std::string& path, const std::vector<SetOverride>& sets) {
  Scenario sc;
  sc.source_file = path;
  Diagnostics diagnostics;
  try {
    ReadScenario(root, path, sets, sc, diagnostics);
  } catch (const InputError& e) {
    diagnostics.Add(e);
  }
  diagnostics.ThrowIfAny();
  return sc;
}

}  // namespace

Scenario LoadScenario(const std::string& path, const std::vector<SetOverride>& sets) {
  return LoadScenarioFrom(LoadYamlFile(path), path, sets);
}

Scenario ParseScenario(const std::string& yaml_text, const std::string& name, const std::vector<SetOverride>& sets) {
  return LoadScenarioFrom(LoadYamlString(yaml_text, name), name, sets);
}

Scenario LoadControllerConfig(const std::string& config_path, const std::string& parameters_file) {
  YAML::Node root = config_path.empty() ? YAML::Node(YAML::NodeType::Map) : LoadYamlFile(config_path);
  if (!fs::is_regular_file(parameters_file)) {
    throw InputError({parameters_file, 0, 0}, "parameter file not found");
  }
  if (root.IsMap()) {
    // The parameter file is the command line's; the plant's own overrides
    // are the plant's business, not the controller's.
    if (!root["plant"].IsMap()) root["plant"] = YAML::Node(YAML::NodeType::Map);
    root["plant"]["parameters"] = fs::absolute(parameters_file).string();
    root["plant"].remove("overrides");
  }
  Scenario sc = LoadScenarioFrom(root, config_path.empty() ? parameters_file : config_path, {});
  if (config_path.empty()) sc.name = "rig";
  return sc;
}

std::string ResolvedScenarioYaml(const Scenario& sc) {
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y << YAML::BeginMap;
  EmitFields(TopFields(), y, sc);
  EmitSection(y, "plant", PlantFields(), sc);
  EmitSection(y, "controller", ControllerFields(), sc.controller);
  EmitSection(y, "timing", TimingFields(), sc);
  y << YAML::Key << "link" << YAML::Value << YAML::BeginMap;
  EmitSection(y, "uplink", LinkDirectionFields(), sc.link.uplink);
  EmitSection(y, "downlink", LinkDirectionFields(), sc.link.downlink);
  EmitFields(LinkFields(), y, sc);
  y << YAML::EndMap;
  EmitSection(y, "plausibility", PlausibilityFields(), sc);
  EmitSection(y, "sensors", SensorFields(), sc);
  EmitSection(y, "initial_state", InitialStateFields(), sc);
  if (sc.excitation.signal != ExcitationSignal::kNone) EmitSection(y, "excitation", ExcitationFields(), sc.excitation);
  y << YAML::Key << "events" << YAML::Value << YAML::BeginSeq;
  for (const ScenarioEvent& e : sc.events) {
    y << YAML::BeginMap;
    EmitFields(EventCommonFields(), y, e);
    EmitFields(EventFields(e.kind), y, e);
    y << YAML::EndMap;
  }
  y << YAML::EndSeq;
  EmitSection(y, "expect", ExpectFields(), sc.expect);
  y << YAML::EndMap;
  return std::string(y.c_str()) + "\n";
}

std::string ScenarioKeyReference() {
  std::string s;
  auto section = [&](const std::string& heading, const std::string& doc) {
    s += "\n## " + heading + "\n\n";
    if (!doc.empty()) s += doc + "\n\n";
  };
  section("Top level", "");
  s += FieldTable(TopFields());
  section("`plant`", "Required.");
  s += FieldTable(PlantFields());
  section("`controller`", "");
  s += FieldTable(ControllerFields());
  section("`timing`", "");
  s += FieldTable(TimingFields());
  section("`link`",
          "`uplink` (board → controller, sensor frames) and `downlink` (controller → board, commands) each take:");
  s += FieldTable(LinkDirectionFields());
  s += "\nand `link` itself (a late command is applied when it arrives; an older one arriving after a newer one "
       "is dropped):\n\n";
  s += FieldTable(LinkFields());
  section("`plausibility`",
          "The controller's check on its own input (src/plausibility.hpp), in `testbench run` and "
          "nmpc-controller alike: a measurement off the rail, or a speed between two finite measurements "
          "(over the frames' board times) beyond what the rig can move, stops the motor: a zero COMMAND, "
          "then DISARM, and it never resumes by itself; the reason goes to summary.json (`plausibility`) and "
          "log.csv (`status` `stopped`). The defaults come from the controller's parameter file; "
          "docs/controller.md, \"Plausibility\", derives them.");
  s += FieldTable(PlausibilityFields());
  section("`sensors`", "");
  s += FieldTable(SensorFields());
  section("`initial_state`", "");
  s += FieldTable(InitialStateFields());
  section("`excitation`",
          "An identification experiment (docs/identify.md, scenarios/excitation.yaml): with a `signal` other than "
          "`none` the controller's loop sends the signal minus position_gain_per_m × the measured p in place of "
          "the NMPC's command (the NMPC does not run; the log's status reads `open_loop`), through the same link, "
          "watchdog and plausibility check. Left out of the resolved scenario.yaml when `none`.");
  s += FieldTable(ExcitationFields());
  section("`events`", "A list; each entry has:");
  s += FieldTable(EventCommonFields());
  for (const EventKind& k : EventKinds()) {
    s += fmt::format("\n### `{}`\n\n{}{}{}.", k.name, k.doc, k.bullet_only ? ". Bullet plant only" : "",
                     k.virtual_only ? ". `link.transport: virtual` only" : "");
    const Fields<E>& fields = EventFields(k.kind);
    s += fields.empty() ? std::string(" No other keys.\n") : "\n\n" + FieldTable(fields);
  }
  section("`expect`",
          "Each is checked and reported in `summary.json` with its value, limit and verdict; the run passes when "
          "all hold.");
  s += FieldTable(ExpectFields());
  return s;
}

}  // namespace nmpc
