#include "src/scenario.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>

#include <fmt/format.h>

#include "plant/yaml_reader.hpp"

namespace nmpc {
namespace fs = std::filesystem;

const char* ToString(ScenarioEvent::Kind k) {
  switch (k) {
    case ScenarioEvent::Kind::kTipImpulse: return "tip_impulse";
    case ScenarioEvent::Kind::kCartPush: return "cart_push";
    case ScenarioEvent::Kind::kSensorNoise: return "sensor_noise";
    case ScenarioEvent::Kind::kEncoderGlitch: return "encoder_glitch";
    case ScenarioEvent::Kind::kSetPoint: return "set_point";
  }
  return "unknown";
}

namespace {

std::vector<std::string> Split(const std::string& path) {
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

ScenarioEvent ReadEvent(MapReader& r, double duration) {
  ScenarioEvent e;
  const std::string type = r.Choice("type", "", {"tip_impulse", "cart_push", "sensor_noise", "encoder_glitch", "set_point"});
  e.t_s = r.Number("t_s", Range{0.0, duration, false, false});
  if (type == "tip_impulse" || type == "cart_push") {
    e.kind = type == "tip_impulse" ? ScenarioEvent::Kind::kTipImpulse : ScenarioEvent::Kind::kCartPush;
    e.force_N = r.Number("force_N", Range{0.0, 1e4, false, false});
    e.duration_s = r.Number("duration_s", Range{0.0, 10.0, true, false});
    if (e.kind == ScenarioEvent::Kind::kTipImpulse) {
      e.direction_deg = r.Number("direction_deg", 0.0, Range{-360.0, 360.0, false, false});
    } else if (r.Has("direction_deg")) {
      // Also accepted for a push: the sign of the angle's cosine.
      if (r.Has("towards")) throw InputError(r.LocationOfKey("towards"), "give 'towards' or 'direction_deg', not both");
      const double deg = r.Number("direction_deg", Range{-360.0, 360.0, false, false});
      e.sign = std::cos(deg * std::numbers::pi / 180.0) >= 0.0 ? 1 : -1;
    } else {
      e.sign = r.Choice("towards", "+x", {"+x", "-x"}) == "+x" ? 1 : -1;
    }
  } else if (type == "sensor_noise") {
    e.kind = ScenarioEvent::Kind::kSensorNoise;
    e.enabled = r.Flag("enabled", true);
    e.p_noise_counts = r.Number("p_noise_counts", 0.0, Range{0.0, 1e4, false, false});
    e.theta_noise_counts = r.Number("theta_noise_counts", 0.0, Range{0.0, 1e4, false, false});
  } else if (type == "encoder_glitch") {
    e.kind = ScenarioEvent::Kind::kEncoderGlitch;
    e.axis_cart = r.Choice("axis", "", {"cart", "pendulum"}) == "cart";
    e.counts = r.Integer("counts", 0, -1000000, 1000000);
  } else {
    e.kind = ScenarioEvent::Kind::kSetPoint;
    e.p_m = r.Number("p_m", Range{-2.0, 2.0, false, false});
  }
  r.Finish();
  return e;
}

LinkDirection ReadDirection(MapReader& r) {
  LinkDirection d;
  d.latency_s = r.Number("latency_s", 0.0, Range{0.0, 1.0, false, false});
  const std::string j = r.Choice("jitter", "none", {"none", "uniform", "exponential"});
  d.jitter = j == "none" ? LinkDirection::Jitter::kNone
             : j == "uniform" ? LinkDirection::Jitter::kUniform
                              : LinkDirection::Jitter::kExponential;
  d.jitter_s = r.Number("jitter_s", 0.0, Range{0.0, 1.0, false, false});
  d.loss_probability = r.Number("loss_probability", 0.0, Range{0.0, 1.0, false, true});
  r.Finish();
  return d;
}

}  // namespace

Scenario LoadScenario(const std::string& path, const std::vector<SetOverride>& sets) {
  Scenario sc;
  sc.source_file = path;
  YAML::Node root = LoadYamlFile(path);
  InjectedValues injected;
  for (const SetOverride& s : sets) {
    const std::string origin = fmt::format("--set {}={}", s.path, s.value);
    const SourceLocation where{origin, 0, 0};
    if (!root.IsMap()) break;  // the reader below reports the document itself
    const YAML::Node value = LoadYamlString(s.value, origin);
    if (s.path.empty()) throw InputError(where, "expected KEY.PATH=VALUE");
    Inject(root, Split(s.path), value, where);
    injected.push_back({value, origin});
  }

  MapReader top(root, path, "", &injected);
  sc.name = top.Text("name", fs::path(path).stem().string());
  sc.description = top.Text("description", "");
  sc.seed = static_cast<std::uint64_t>(top.Integer("seed", 1, 0, 2147483647));
  sc.duration_s = top.Number("duration_s", sc.duration_s, Range{0.0, 3600.0, true, false});

  {
    MapReader plant = top.Child("plant");
    sc.plant_model = plant.Choice("model", sc.plant_model, {"bullet", "reference"});
    const std::string params = plant.Text("parameters", "");
    if (params.empty()) throw InputError(plant.location(), "missing required key 'plant.parameters'");
    fs::path p(params);
    if (p.is_relative()) p = fs::path(path).parent_path() / p;
    sc.parameters_file = p.lexically_normal().string();
    if (!fs::is_regular_file(sc.parameters_file)) {
      throw InputError(plant.LocationOfKey("parameters"),
                       fmt::format("parameter file '{}' not found", sc.parameters_file));
    }
    sc.parameters = LoadPhysicalParameters(sc.parameters_file);
    sc.plant_parameters = sc.parameters;
    if (plant.Has("overrides")) {
      // Single parameters that differ in the plant only: merged into the
      // file's tree and validated as part of it, located in the scenario.
      YAML::Node merged = YAML::Clone(LoadYamlFile(sc.parameters_file));
      if (!merged.IsMap()) merged = YAML::Node(YAML::NodeType::Map);
      MapReader ov = plant.Child("overrides");
      const YAML::Node raw = plant.Raw("overrides");
      InjectedValues marks;
      for (auto it = raw.begin(); it != raw.end(); ++it) {
        const std::string key = it->first.Scalar();
        const double v = ov.Number(key, Range{});
        sc.overrides.emplace_back(key, v);
        const std::vector<std::string> parts = Split(key);
        if (parts.size() > 2 || parts.back().empty()) {
          throw InputError(ov.LocationOfKey(key), fmt::format("'{}' is not a parameter", key));
        }
        Inject(merged, parts, it->second, ov.LocationOfKey(key));
      }
      ov.Finish();
      try {
        sc.plant_parameters = ParsePhysicalParameters(YAML::Dump(merged), sc.parameters_file);
      } catch (const InputError& e) {
        // Only an override can be wrong here; point at the first one the
        // message names, or at the section.
        SourceLocation where = plant.LocationOfKey("overrides");
        for (const auto& [key, v] : sc.overrides) {
          if (e.detail().find("'" + key + "'") != std::string::npos) where = ov.LocationOfKey(key);
        }
        throw InputError(where, "in plant.overrides: " + e.detail());
      }
    }
    plant.Finish();
  }

  if (top.Has("controller")) {
    MapReader r = top.Child("controller");
    NmpcConfig& k = sc.controller;
    k.horizon = r.Integer("horizon", k.horizon, 1, 1000);
    k.sample_s = r.Number("sample_s", k.sample_s, Range{1e-4, 1.0, false, false});
    k.euler_substeps = r.Integer("euler_substeps", k.euler_substeps, 1, 10000);
    if (r.Has("q")) {
      const YAML::Node q = r.Raw("q");
      if (!q.IsSequence() || q.size() != 4) {
        throw InputError(r.LocationOfKey("q"), "'controller.q' must be a list of 4 weights [p, theta, v, omega]");
      }
      for (size_t i = 0; i < 4; ++i) {
        double v = 0.0;
        if (!q[i].IsScalar() || !YAML::convert<double>::decode(q[i], v) || !std::isfinite(v) || v < 0.0) {
          throw InputError(r.Locate(q[i]), "'controller.q' entries must be finite numbers >= 0");
        }
        k.q[i] = v;
      }
    }
    k.r = r.Number("r", k.r, Range::Positive());
    k.u_max = r.Number("u_max", k.u_max, Range{0.0, 1.0, true, false});
    k.p_max = r.Number("p_max", k.p_max, Range::Positive());
    k.slack_l1 = r.Number("slack_l1", k.slack_l1, Range::Positive());
    k.slack_l2 = r.Number("slack_l2", k.slack_l2, Range::Positive());
    k.delay_compensation_s = r.Number("delay_compensation_s", k.delay_compensation_s, Range{0.0, 1.0, false, true});
    k.warm_start = r.Choice("warm_start", "feedback", {"feedback", "shift"}) == "shift" ? WarmStart::kShift
                                                                                      : WarmStart::kFeedback;
    k.feedback_angle_rad = r.Number("feedback_angle_rad", k.feedback_angle_rad, Range{0.0, std::numbers::pi, true, false});
    k.max_sqp_iterations = r.Integer("max_sqp_iterations", k.max_sqp_iterations, 1, 1000);
    k.kkt_tolerance = r.Number("kkt_tolerance", k.kkt_tolerance, Range::NonNegative());
    k.max_qp_iterations = r.Integer("max_qp_iterations", k.max_qp_iterations, 1, 100000);
    r.Finish();
  }

  if (top.Has("timing")) {
    MapReader r = top.Child("timing");
    const std::string mode = r.Choice("compute_delay", "fixed", {"fixed", "measured"});
    sc.delay_mode = mode == "fixed" ? DelayMode::kFixed : DelayMode::kMeasured;
    sc.compute_delay_s = r.Number("compute_delay_s", 0.0, Range{0.0, sc.controller.sample_s, false, false});
    sc.physics_rate_hz = r.Number("physics_rate_hz", sc.physics_rate_hz, Range{100.0, 1e6, false, false});
    r.Finish();
  }

  if (top.Has("link")) {
    MapReader r = top.Child("link");
    if (r.Has("uplink")) {
      MapReader u = r.Child("uplink");
      sc.link.uplink = ReadDirection(u);
    }
    if (r.Has("downlink")) {
      MapReader d = r.Child("downlink");
      sc.link.downlink = ReadDirection(d);
    }
    sc.watchdog_timeout_s = r.Number("watchdog_timeout_s", sc.watchdog_timeout_s, Range{0.001, 10.0, false, false});
    r.Finish();
  }

  if (top.Has("sensors")) {
    MapReader r = top.Child("sensors");
    sc.sensor_noise = r.Flag("noise", false);
    sc.p_noise_counts = r.Number("p_noise_counts", 0.0, Range{0.0, 1e4, false, false});
    sc.theta_noise_counts = r.Number("theta_noise_counts", 0.0, Range{0.0, 1e4, false, false});
    r.Finish();
  }

  if (top.Has("initial_state")) {
    MapReader r = top.Child("initial_state");
    sc.initial_state[kP] = r.Number("p_m", 0.0, Range{-10.0, 10.0, false, false});
    sc.initial_state[kTheta] = r.Number("theta_rad", 0.0, Range{-100.0, 100.0, false, false});
    sc.initial_state[kV] = r.Number("v_m_per_s", 0.0, Range{-100.0, 100.0, false, false});
    sc.initial_state[kOmega] = r.Number("omega_rad_per_s", 0.0, Range{-1000.0, 1000.0, false, false});
    r.Finish();
  }
  if (std::abs(sc.initial_state[kP]) >= sc.plant_parameters.rail.end_stop_m) {
    throw InputError(top.LocationOfKey("initial_state"), "initial cart position is at or beyond the end stops");
  }

  if (top.Has("events")) {
    const YAML::Node list = top.Raw("events");
    if (!list.IsSequence()) throw InputError(top.LocationOfKey("events"), "'events' must be a list");
    for (size_t i = 0; i < list.size(); ++i) {
      MapReader r(list[i], path, fmt::format("events[{}]", i), &injected);
      ScenarioEvent e = ReadEvent(r, sc.duration_s);
      if ((e.kind == ScenarioEvent::Kind::kTipImpulse || e.kind == ScenarioEvent::Kind::kCartPush) &&
          sc.plant_model != "bullet") {
        throw InputError(r.location(), fmt::format("events[{}]: a {} needs plant.model: bullet", i, ToString(e.kind)));
      }
      sc.events.push_back(e);
    }
  }

  if (top.Has("expect")) {
    MapReader r = top.Child("expect");
    Expectations& e = sc.expect;
    auto opt = [&](const char* key, std::optional<double>* out) {
      if (r.Has(key)) *out = r.Number(key, Range::NonNegative());
    };
    opt("upright_within_s", &e.upright_within_s);
    opt("hold_upright_s", &e.hold_upright_s);
    e.upright_tolerance_rad = r.Number("upright_tolerance_rad", e.upright_tolerance_rad, Range::Positive());
    opt("max_abs_u", &e.max_abs_u);
    opt("max_abs_p", &e.max_abs_p);
    opt("max_position_violation", &e.max_position_violation);
    opt("max_deadline_misses", &e.max_deadline_misses);
    opt("max_solve_time_ms", &e.max_solve_time_ms);
    r.Finish();
  }
  top.Finish();
  const std::string why = ValidateNmpcConfig(sc.controller);
  if (!why.empty()) throw InputError(top.LocationOfKey("controller"), why);
  return sc;
}

std::string ResolvedScenarioYaml(const Scenario& sc) {
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y << YAML::BeginMap;
  y << YAML::Key << "name" << YAML::Value << sc.name;
  if (!sc.description.empty()) y << YAML::Key << "description" << YAML::Value << sc.description;
  y << YAML::Key << "seed" << YAML::Value << sc.seed;
  y << YAML::Key << "duration_s" << YAML::Value << sc.duration_s;
  y << YAML::Key << "plant" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "model" << YAML::Value << sc.plant_model;
  y << YAML::Key << "parameters" << YAML::Value << fs::absolute(sc.parameters_file).string();
  if (!sc.overrides.empty()) {
    y << YAML::Key << "overrides" << YAML::Value << YAML::BeginMap;
    for (const auto& [k, v] : sc.overrides) y << YAML::Key << k << YAML::Value << v;
    y << YAML::EndMap;
  }
  y << YAML::EndMap;
  const NmpcConfig& c = sc.controller;
  y << YAML::Key << "controller" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "horizon" << YAML::Value << c.horizon;
  y << YAML::Key << "sample_s" << YAML::Value << c.sample_s;
  y << YAML::Key << "euler_substeps" << YAML::Value << c.euler_substeps;
  y << YAML::Key << "q" << YAML::Value << YAML::Flow << YAML::BeginSeq << c.q[0] << c.q[1] << c.q[2] << c.q[3] << YAML::EndSeq;
  y << YAML::Key << "r" << YAML::Value << c.r;
  y << YAML::Key << "u_max" << YAML::Value << c.u_max;
  y << YAML::Key << "p_max" << YAML::Value << c.p_max;
  y << YAML::Key << "slack_l1" << YAML::Value << c.slack_l1;
  y << YAML::Key << "slack_l2" << YAML::Value << c.slack_l2;
  y << YAML::Key << "delay_compensation_s" << YAML::Value << c.delay_compensation_s;
  y << YAML::Key << "warm_start" << YAML::Value << (c.warm_start == WarmStart::kShift ? "shift" : "feedback");
  y << YAML::Key << "feedback_angle_rad" << YAML::Value << c.feedback_angle_rad;
  y << YAML::Key << "max_sqp_iterations" << YAML::Value << c.max_sqp_iterations;
  y << YAML::Key << "kkt_tolerance" << YAML::Value << c.kkt_tolerance;
  y << YAML::Key << "max_qp_iterations" << YAML::Value << c.max_qp_iterations;
  y << YAML::EndMap;
  y << YAML::Key << "timing" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "compute_delay" << YAML::Value << (sc.delay_mode == DelayMode::kFixed ? "fixed" : "measured");
  y << YAML::Key << "compute_delay_s" << YAML::Value << sc.compute_delay_s;
  y << YAML::Key << "physics_rate_hz" << YAML::Value << sc.physics_rate_hz;
  y << YAML::EndMap;
  auto dir = [&](const char* name, const LinkDirection& d) {
    y << YAML::Key << name << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "latency_s" << YAML::Value << d.latency_s;
    y << YAML::Key << "jitter" << YAML::Value
      << (d.jitter == LinkDirection::Jitter::kNone ? "none" : d.jitter == LinkDirection::Jitter::kUniform ? "uniform" : "exponential");
    y << YAML::Key << "jitter_s" << YAML::Value << d.jitter_s;
    y << YAML::Key << "loss_probability" << YAML::Value << d.loss_probability;
    y << YAML::EndMap;
  };
  y << YAML::Key << "link" << YAML::Value << YAML::BeginMap;
  dir("uplink", sc.link.uplink);
  dir("downlink", sc.link.downlink);
  y << YAML::Key << "watchdog_timeout_s" << YAML::Value << sc.watchdog_timeout_s;
  y << YAML::EndMap;
  y << YAML::Key << "sensors" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "noise" << YAML::Value << sc.sensor_noise;
  y << YAML::Key << "p_noise_counts" << YAML::Value << sc.p_noise_counts;
  y << YAML::Key << "theta_noise_counts" << YAML::Value << sc.theta_noise_counts;
  y << YAML::EndMap;
  y << YAML::Key << "initial_state" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "p_m" << YAML::Value << sc.initial_state[kP];
  y << YAML::Key << "theta_rad" << YAML::Value << sc.initial_state[kTheta];
  y << YAML::Key << "v_m_per_s" << YAML::Value << sc.initial_state[kV];
  y << YAML::Key << "omega_rad_per_s" << YAML::Value << sc.initial_state[kOmega];
  y << YAML::EndMap;
  y << YAML::Key << "events" << YAML::Value << YAML::BeginSeq;
  for (const ScenarioEvent& e : sc.events) {
    y << YAML::BeginMap << YAML::Key << "type" << YAML::Value << ToString(e.kind) << YAML::Key << "t_s" << YAML::Value << e.t_s;
    switch (e.kind) {
      case ScenarioEvent::Kind::kTipImpulse:
        y << YAML::Key << "force_N" << YAML::Value << e.force_N << YAML::Key << "duration_s" << YAML::Value << e.duration_s
          << YAML::Key << "direction_deg" << YAML::Value << e.direction_deg;
        break;
      case ScenarioEvent::Kind::kCartPush:
        y << YAML::Key << "force_N" << YAML::Value << e.force_N << YAML::Key << "duration_s" << YAML::Value << e.duration_s
          << YAML::Key << "towards" << YAML::Value << (e.sign > 0 ? "+x" : "-x");
        break;
      case ScenarioEvent::Kind::kSensorNoise:
        y << YAML::Key << "enabled" << YAML::Value << e.enabled << YAML::Key << "p_noise_counts" << YAML::Value << e.p_noise_counts
          << YAML::Key << "theta_noise_counts" << YAML::Value << e.theta_noise_counts;
        break;
      case ScenarioEvent::Kind::kEncoderGlitch:
        y << YAML::Key << "axis" << YAML::Value << (e.axis_cart ? "cart" : "pendulum") << YAML::Key << "counts" << YAML::Value << e.counts;
        break;
      case ScenarioEvent::Kind::kSetPoint:
        y << YAML::Key << "p_m" << YAML::Value << e.p_m;
        break;
    }
    y << YAML::EndMap;
  }
  y << YAML::EndSeq;
  const Expectations& x = sc.expect;
  y << YAML::Key << "expect" << YAML::Value << YAML::BeginMap;
  auto opt = [&](const char* key, const std::optional<double>& v) {
    if (v) y << YAML::Key << key << YAML::Value << *v;
  };
  opt("upright_within_s", x.upright_within_s);
  opt("hold_upright_s", x.hold_upright_s);
  y << YAML::Key << "upright_tolerance_rad" << YAML::Value << x.upright_tolerance_rad;
  opt("max_abs_u", x.max_abs_u);
  opt("max_abs_p", x.max_abs_p);
  opt("max_position_violation", x.max_position_violation);
  opt("max_deadline_misses", x.max_deadline_misses);
  opt("max_solve_time_ms", x.max_solve_time_ms);
  y << YAML::EndMap;
  y << YAML::EndMap;
  return std::string(y.c_str()) + "\n";
}

}  // namespace nmpc
