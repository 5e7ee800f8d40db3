#include "src/sweep.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <numeric>
#include <set>

#include <fmt/format.h>

#include "plant/yaml_reader.hpp"

namespace nmpc {
namespace fs = std::filesystem;

const char* ToString(SweepDesign d) {
  switch (d) {
    case SweepDesign::kGrid: return "grid";
    case SweepDesign::kLatinHypercube: return "latin_hypercube";
    case SweepDesign::kRandom: return "random";
  }
  return "grid";
}

namespace {

const char* ToString(SweepDistribution::Kind k) {
  switch (k) {
    case SweepDistribution::Kind::kUniform: return "uniform";
    case SweepDistribution::Kind::kNormal: return "normal";
    case SweepDistribution::Kind::kLogUniform: return "log_uniform";
  }
  return "uniform";
}

// The shortest text that reads back as the same double.
std::string Exact(double v) { return fmt::format("{}", v); }

// The fewest decimals that write `x` exactly, or -1 when more than 15.
int Decimals(double x) {
  for (int d = 0; d <= 15; ++d) {
    if (std::stod(fmt::format("{:.{}f}", x, d)) == x) return d;
  }
  return -1;
}

// The points of a stepped range: from + i step up to `to` (included when it
// falls on the grid), each rounded to the decimals of from and step, so that
// 0.1 steps give 0.3, not 0.30000000000000004.
std::vector<std::string> RangePoints(const SweepAxis& a) {
  const long n = static_cast<long>(std::floor((a.to - a.from) / a.step + 1e-9)) + 1;
  const int df = Decimals(a.from), ds = Decimals(a.step);
  std::vector<std::string> points;
  for (long i = 0; i < n; ++i) {
    double v = a.from + static_cast<double>(i) * a.step;
    if (df >= 0 && ds >= 0) v = std::stod(fmt::format("{:.{}f}", v, std::max(df, ds)));
    points.push_back(Exact(v));
  }
  return points;
}

// The finite list of an axis's values (a grid's, and a discrete axis's in
// the other designs): empty for a continuous axis.
std::vector<std::string> Entries(const SweepAxis& a, std::uint64_t sweep_seed, std::size_t axis_index,
                                 bool grid) {
  switch (a.kind) {
    case SweepAxis::Kind::kValues: return a.values;
    case SweepAxis::Kind::kRange: return a.step > 0.0 ? RangePoints(a) : std::vector<std::string>{};
    case SweepAxis::Kind::kDistribution: {
      if (!grid) return {};
      UnitStream s(a.distribution.seed.value_or(sweep_seed), axis_index);
      std::vector<std::string> draws;
      for (int i = 0; i < a.distribution.count; ++i) draws.push_back(Exact(AxisQuantile(a, s.Next())));
      return draws;
    }
  }
  return {};
}

// Key paths as --set takes them: dot-separated, list entries by index.
bool ValidKeyPath(const std::string& k) {
  if (k.empty() || k.front() == '.' || k.back() == '.' || k.find("..") != std::string::npos) return false;
  return std::all_of(k.begin(), k.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.'; });
}

// The number at `parts` in `node`, if there is one.
std::optional<double> NumberAt(YAML::Node node, const std::vector<std::string>& parts, size_t from) {
  for (size_t i = from; i < parts.size(); ++i) {
    if (node.IsSequence()) {
      char* end = nullptr;
      const unsigned long idx = std::strtoul(parts[i].c_str(), &end, 10);
      if (*end != '\0' || idx >= node.size()) return std::nullopt;
      node.reset(node[idx]);
    } else if (node.IsMap() && node[parts[i]].IsDefined()) {
      node.reset(node[parts[i]]);
    } else {
      return std::nullopt;
    }
  }
  double v = 0.0;
  if (!node.IsScalar() || !YAML::convert<double>::decode(node, v) || !std::isfinite(v)) return std::nullopt;
  return v;
}

// A key's value in the base scenario, for a relative axis: the resolved
// scenario's, or for a plant override the base's override or else the
// parameter file's value.
std::optional<double> BaseValue(const Scenario& base, const std::string& key) {
  const std::string prefix = "plant.overrides.";
  if (key.rfind(prefix, 0) == 0) {
    const std::string param = key.substr(prefix.size());
    for (const auto& [k, v] : base.overrides)
      if (k == param) return v;
    return NumberAt(LoadYamlFile(base.parameters_file), SplitKeyPath(param), 0);
  }
  return NumberAt(YAML::Load(ResolvedScenarioYaml(base)), SplitKeyPath(key), 0);
}

SweepDistribution ReadDistribution(MapReader& r, SweepDesign design) {
  SweepDistribution d;
  const std::string type = r.Choice("type", "", {"uniform", "normal", "log_uniform"});
  if (type == "normal") {
    d.kind = SweepDistribution::Kind::kNormal;
    d.mean = r.Number("mean", Range{});
    d.std = r.Number("std", Range::Positive());
  } else {
    d.kind = type == "uniform" ? SweepDistribution::Kind::kUniform : SweepDistribution::Kind::kLogUniform;
    d.low = r.Number("low", d.kind == SweepDistribution::Kind::kLogUniform ? Range::Positive() : Range{});
    d.high = r.Number("high", Range{});
    if (!(d.high > d.low)) throw InputError(r.LocationOfKey("high"), fmt::format("'{}' must be above low", r.KeyPath("high")));
  }
  if (design == SweepDesign::kGrid) {
    if (!r.Has("count")) throw InputError(r.location(), fmt::format("a grid needs '{}': the number of draws", r.KeyPath("count")));
    d.count = r.Integer("count", 0, 1, 1000000);
    if (r.Has("seed")) d.seed = static_cast<std::uint64_t>(r.Integer("seed", 0, 0, 2147483647));
  } else {
    for (const char* k : {"count", "seed"}) {
      if (r.Has(k)) {
        throw InputError(r.LocationOfKey(k),
                         fmt::format("'{}' is for a grid; here the sweep's samples and seed decide", r.KeyPath(k)));
      }
    }
  }
  r.Finish();
  return d;
}

SweepAxis ReadAxis(MapReader& r, const Sweep& sw, size_t index) {
  SweepAxis a;
  a.where = r.location();
  if (!r.Has("key")) throw InputError(r.location(), fmt::format("missing required key '{}'", r.KeyPath("key")));
  const YAML::Node key = r.Raw("key");
  const auto add_key = [&](const YAML::Node& k) {
    if (!k.IsScalar() || !ValidKeyPath(k.Scalar())) {
      throw InputError(r.Locate(k), "a key is a scenario key path such as controller.horizon or "
                                    "plant.overrides.pendulum.rod_mass_kg");
    }
    a.keys.push_back(k.Scalar());
  };
  if (key.IsSequence()) {
    if (key.size() == 0) throw InputError(r.Locate(key), fmt::format("'{}' must name at least one key", r.KeyPath("key")));
    for (const YAML::Node& k : key) add_key(k);
  } else {
    add_key(key);
  }
  a.name = r.Text("name", a.keys.size() == 1 ? a.keys.front() : "");
  if (a.name.empty()) throw InputError(r.location(), fmt::format("'{}' is required when an axis sets several keys", r.KeyPath("name")));
  if (!ValidKeyPath(a.name) || a.name == "index" || a.name == "pass" || a.name == "margin") {
    throw InputError(r.LocationOfKey("name"), fmt::format("'{}' = '{}' cannot name a column (letters, digits, _ and .; "
                                                          "not index, pass or margin)", r.KeyPath("name"), a.name));
  }
  a.relative = r.Flag("relative", false);
  const int given = static_cast<int>(r.Has("values")) + static_cast<int>(r.Has("range")) + static_cast<int>(r.Has("distribution"));
  if (given != 1) throw InputError(r.location(), fmt::format("vary[{}]: give exactly one of values, range, distribution", index));
  if (r.Has("values")) {
    a.kind = SweepAxis::Kind::kValues;
    const YAML::Node list = r.Raw("values");
    if (!list.IsSequence() || list.size() == 0) {
      throw InputError(r.LocationOfKey("values"), fmt::format("'{}' must be a list of at least one value", r.KeyPath("values")));
    }
    for (const YAML::Node& v : list) {
      if (!v.IsScalar()) throw InputError(r.Locate(v), fmt::format("'{}' entries must be single values", r.KeyPath("values")));
      double x = 0.0;
      if (a.relative && (!YAML::convert<double>::decode(v, x) || !std::isfinite(x))) {
        throw InputError(r.Locate(v), "a relative axis takes numbers (factors)");
      }
      a.values.push_back(v.Scalar());
    }
  } else if (r.Has("range")) {
    a.kind = SweepAxis::Kind::kRange;
    MapReader g = r.Child("range");
    a.from = g.Number("from", Range{});
    a.to = g.Number("to", Range{});
    if (!(a.to >= a.from)) throw InputError(g.LocationOfKey("to"), fmt::format("'{}' must not be below from", g.KeyPath("to")));
    if (g.Has("step")) {
      a.step = g.Number("step", Range::Positive());
      if ((a.to - a.from) / a.step > 1e6) throw InputError(g.LocationOfKey("step"), "more than a million points");
    } else if (sw.design == SweepDesign::kGrid) {
      throw InputError(g.location(), fmt::format("a grid needs '{}'", g.KeyPath("step")));
    }
    g.Finish();
  } else {
    a.kind = SweepAxis::Kind::kDistribution;
    MapReader d = r.Child("distribution");
    a.distribution = ReadDistribution(d, sw.design);
  }
  r.Finish();
  return a;
}

}  // namespace

UnitStream::UnitStream(std::uint64_t seed, std::uint64_t axis) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(axis), static_cast<std::uint32_t>(axis >> 32)};
  generator_.seed(seq);
}

double UnitStream::Next() {
  // The top 53 bits, centred in their cell: never 0 or 1.
  return (static_cast<double>(generator_() >> 11) + 0.5) * 0x1.0p-53;
}

std::size_t UnitStream::Below(std::size_t n) {
  return std::min(n - 1, static_cast<std::size_t>(Next() * static_cast<double>(n)));
}

std::vector<std::vector<double>> LatinHypercube(int samples, int axes, std::uint64_t seed) {
  std::vector<std::vector<double>> points(static_cast<size_t>(samples), std::vector<double>(static_cast<size_t>(axes)));
  const size_t n = static_cast<size_t>(samples);
  for (int j = 0; j < axes; ++j) {
    UnitStream s(seed, static_cast<std::uint64_t>(j));
    std::vector<size_t> stratum(n);
    std::iota(stratum.begin(), stratum.end(), size_t{0});
    for (size_t i = n; i > 1; --i) std::swap(stratum[i - 1], stratum[s.Below(i)]);  // Fisher-Yates
    for (size_t i = 0; i < n; ++i) {
      double u = (static_cast<double>(stratum[i]) + s.Next()) / static_cast<double>(n);
      // Rounding may reach the stratum's upper edge; keep it inside.
      u = std::min(u, std::nextafter((static_cast<double>(stratum[i]) + 1.0) / static_cast<double>(n), 0.0));
      points[i][static_cast<size_t>(j)] = u;
    }
  }
  return points;
}

std::vector<std::vector<double>> RandomPoints(int samples, int axes, std::uint64_t seed) {
  std::vector<std::vector<double>> points(static_cast<size_t>(samples), std::vector<double>(static_cast<size_t>(axes)));
  for (int j = 0; j < axes; ++j) {
    UnitStream s(seed, static_cast<std::uint64_t>(j));
    for (auto& p : points) p[static_cast<size_t>(j)] = s.Next();
  }
  return points;
}

double NormalQuantile(double u) {
  // Acklam's rational approximation (relative error 1.15e-9), then one
  // Halley step on erfc, which brings it to full double precision.
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                                 1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                 6.680131188771972e+01,  -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                 -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                 3.754408661907416e+00};
  constexpr double kLow = 0.02425;
  double x = 0.0;
  if (u < kLow) {
    const double q = std::sqrt(-2.0 * std::log(u));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else if (u <= 1.0 - kLow) {
    const double q = u - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  } else {
    const double q = std::sqrt(-2.0 * std::log(1.0 - u));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - u;
  const double step = e * std::sqrt(2.0 * std::numbers::pi) * std::exp(x * x / 2.0);
  return x - step / (1.0 + x * step / 2.0);
}

double AxisQuantile(const SweepAxis& axis, double u) {
  if (axis.kind == SweepAxis::Kind::kRange) return axis.from + u * (axis.to - axis.from);
  const SweepDistribution& d = axis.distribution;
  switch (d.kind) {
    case SweepDistribution::Kind::kUniform: return d.low + u * (d.high - d.low);
    case SweepDistribution::Kind::kLogUniform:
      return std::exp(std::log(d.low) + u * (std::log(d.high) - std::log(d.low)));
    case SweepDistribution::Kind::kNormal: return d.mean + d.std * NormalQuantile(u);
  }
  return 0.0;
}

Interval Wilson95(int passed, int n) {
  if (n <= 0) return {0.0, 1.0};
  constexpr double z = 1.959963984540054;  // the standard normal's 97.5 % quantile
  const double nn = static_cast<double>(n), p = static_cast<double>(passed) / nn;
  const double denom = 1.0 + z * z / nn;
  const double centre = (p + z * z / (2.0 * nn)) / denom;
  const double half = z / denom * std::sqrt(p * (1.0 - p) / nn + z * z / (4.0 * nn * nn));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

namespace {

Sweep LoadSweepFrom(const YAML::Node& root, const std::string& path) {
  Sweep sw;
  sw.source_file = path;
  MapReader top(root, path, "");
  sw.name = top.Text("name", fs::path(path).stem().string());
  if (!ValidKeyPath(sw.name) || sw.name.find('.') != std::string::npos) {
    throw InputError(top.LocationOfKey("name"), "'name' must be letters, digits and _");
  }
  sw.description = top.Text("description", "");
  const std::string base = top.Text("base", "");
  if (base.empty()) throw InputError(top.location(), "missing required key 'base' (the base scenario file)");
  fs::path bp(base);
  if (bp.is_relative()) bp = fs::path(path).parent_path() / bp;
  sw.base_file = fs::absolute(bp).lexically_normal().string();
  if (!fs::is_regular_file(sw.base_file)) {
    throw InputError(top.LocationOfKey("base"), fmt::format("base scenario '{}' not found", sw.base_file));
  }
  const std::string design = top.Choice("design", "grid", {"grid", "latin_hypercube", "random"});
  sw.design = design == "grid" ? SweepDesign::kGrid
              : design == "random" ? SweepDesign::kRandom
                                   : SweepDesign::kLatinHypercube;
  if (sw.design == SweepDesign::kGrid) {
    if (top.Has("samples")) throw InputError(top.LocationOfKey("samples"), "'samples' is for latin_hypercube and random; a grid takes every combination");
  } else {
    if (!top.Has("samples")) throw InputError(top.location(), fmt::format("missing required key 'samples' ({} takes that many runs)", design));
    sw.samples = top.Integer("samples", 0, 1, 10000000);
  }
  sw.seed = static_cast<std::uint64_t>(top.Integer("seed", 1, 0, 2147483647));
  if (!top.Has("vary")) throw InputError(top.location(), "missing required key 'vary' (the list of varied keys)");
  const YAML::Node vary = top.Raw("vary");
  if (!vary.IsSequence() || vary.size() == 0) throw InputError(top.LocationOfKey("vary"), "'vary' must be a list of at least one axis");
  std::set<std::string> names, keys;
  for (size_t i = 0; i < vary.size(); ++i) {
    MapReader r(vary[i], path, fmt::format("vary[{}]", i));
    SweepAxis a = ReadAxis(r, sw, i);
    if (!names.insert(a.name).second) throw InputError(a.where, fmt::format("vary[{}]: a second axis named '{}'", i, a.name));
    for (const std::string& k : a.keys) {
      if (!keys.insert(k).second) throw InputError(a.where, fmt::format("vary[{}]: '{}' is varied by another axis", i, k));
    }
    sw.axes.push_back(std::move(a));
  }
  if (top.Has("expect")) {
    MapReader e = top.Child("expect");
    sw.min_pass_rate = e.Number("min_pass_rate", 1.0, Range::Closed(0.0, 1.0));
    e.Finish();
  }
  if (top.Has("map")) {
    MapReader m = top.Child("map");
    sw.map_x = m.Text("x", "");
    sw.map_y = m.Text("y", "");
    sw.map_metric = m.Text("metric", "pass");
    for (const char* k : {"x", "y"}) {
      const std::string& v = *k == 'x' ? sw.map_x : sw.map_y;
      if (!v.empty() && !names.count(v)) throw InputError(m.LocationOfKey(k), fmt::format("'map.{}' = '{}' is not an axis's name", k, v));
    }
    m.Finish();
  }
  if (sw.map_x.empty()) sw.map_x = sw.axes[0].name;
  if (sw.map_y.empty() && sw.axes.size() > 1) sw.map_y = sw.axes[sw.axes[0].name == sw.map_x ? 1 : 0].name;
  top.Finish();

  // The base must load by itself; a relative axis needs its keys' values.
  const Scenario sc = LoadScenario(sw.base_file);
  if (sc.transport != Transport::kVirtual) {
    throw InputError(top.LocationOfKey("base"), "a sweep runs in virtual time: the base has link.transport: udp");
  }
  for (SweepAxis& a : sw.axes) {
    if (!a.relative) continue;
    for (const std::string& k : a.keys) {
      const std::optional<double> v = BaseValue(sc, k);
      if (!v) throw InputError(a.where, fmt::format("relative: '{}' has no numeric value in the base scenario", k));
      a.base_values.push_back(*v);
    }
  }
  return sw;
}

}  // namespace

Sweep LoadSweep(const std::string& path) { return LoadSweepFrom(LoadYamlFile(path), path); }

Sweep ParseSweep(const std::string& yaml_text, const std::string& name) {
  return LoadSweepFrom(LoadYamlString(yaml_text, name), name);
}

std::vector<SweepRun> DesignRuns(const Sweep& sw) {
  std::vector<SweepRun> runs;
  const size_t d = sw.axes.size();
  std::vector<std::vector<std::string>> entries(d);
  for (size_t j = 0; j < d; ++j) entries[j] = Entries(sw.axes[j], sw.seed, j, sw.design == SweepDesign::kGrid);
  if (sw.design == SweepDesign::kGrid) {
    // Row-major: the first axis varies slowest.
    size_t total = 1;
    for (const auto& e : entries) total *= e.size();
    for (size_t i = 0; i < total; ++i) {
      SweepRun r;
      r.index = static_cast<int>(i);
      r.values.resize(d);
      size_t rest = i;
      for (size_t j = d; j-- > 0;) {
        r.values[j] = entries[j][rest % entries[j].size()];
        rest /= entries[j].size();
      }
      runs.push_back(std::move(r));
    }
    return runs;
  }
  const auto points = sw.design == SweepDesign::kLatinHypercube ? LatinHypercube(sw.samples, static_cast<int>(d), sw.seed)
                                                                : RandomPoints(sw.samples, static_cast<int>(d), sw.seed);
  for (size_t i = 0; i < points.size(); ++i) {
    SweepRun r;
    r.index = static_cast<int>(i);
    for (size_t j = 0; j < d; ++j) {
      const double u = points[i][j];
      const auto& e = entries[j];
      if (e.empty()) {
        r.values.push_back(Exact(AxisQuantile(sw.axes[j], u)));
      } else {
        r.values.push_back(e[std::min(e.size() - 1, static_cast<size_t>(u * static_cast<double>(e.size())))]);
      }
    }
    runs.push_back(std::move(r));
  }
  return runs;
}

std::vector<SetOverride> RunOverrides(const Sweep& sw, const SweepRun& run) {
  std::vector<SetOverride> sets;
  for (size_t j = 0; j < sw.axes.size(); ++j) {
    const SweepAxis& a = sw.axes[j];
    for (size_t k = 0; k < a.keys.size(); ++k) {
      std::string text = run.values[j];
      if (a.relative) text = Exact(std::stod(text) * a.base_values[k]);
      sets.push_back({a.keys[k], text});
    }
  }
  sets.push_back({"name", fmt::format("{}_{:05d}", sw.name, run.index)});
  return sets;
}

Scenario LoadSweepRun(const Sweep& sw, const SweepRun& run) {
  const std::vector<SetOverride> sets = RunOverrides(sw, run);
  try {
    return LoadScenario(sw.base_file, sets);
  } catch (const InputError& e) {
    // Located at the axis whose value the scenario refuses.
    SourceLocation where{sw.source_file, 0, 0};
    // By the --set the message comes from, else by the key it names.
    bool found = false;
    for (const SweepAxis& a : sw.axes) {
      for (const std::string& k : a.keys) {
        if (!found && e.where().file.rfind(fmt::format("--set {}=", k), 0) == 0) {
          where = a.where;
          found = true;
        }
      }
    }
    for (const SetOverride& set : sets) {
      if (!found && e.detail().find("'" + set.path + "'") != std::string::npos) {
        for (const SweepAxis& a : sw.axes) {
          if (std::find(a.keys.begin(), a.keys.end(), set.path) != a.keys.end()) where = a.where;
        }
        found = true;
        // A key the scenario does not know has no line of its own.
        if (e.where().line == 0) {
          throw InputError(where, fmt::format("run {}: --set {}={}: {}", run.index, set.path, set.value, e.detail()));
        }
      }
    }
    throw InputError(where, fmt::format("run {}: {}", run.index, e.what()));
  }
}

std::string ResolvedSweepYaml(const Sweep& sw) {
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y << YAML::BeginMap;
  y << YAML::Key << "name" << YAML::Value << sw.name;
  if (!sw.description.empty()) y << YAML::Key << "description" << YAML::Value << sw.description;
  y << YAML::Key << "base" << YAML::Value << sw.base_file;
  y << YAML::Key << "design" << YAML::Value << ToString(sw.design);
  if (sw.design != SweepDesign::kGrid) y << YAML::Key << "samples" << YAML::Value << sw.samples;
  y << YAML::Key << "seed" << YAML::Value << sw.seed;
  y << YAML::Key << "vary" << YAML::Value << YAML::BeginSeq;
  for (const SweepAxis& a : sw.axes) {
    y << YAML::BeginMap;
    y << YAML::Key << "name" << YAML::Value << a.name;
    y << YAML::Key << "key" << YAML::Value << YAML::Flow << a.keys;
    y << YAML::Key << "relative" << YAML::Value << a.relative;
    switch (a.kind) {
      case SweepAxis::Kind::kValues:
        y << YAML::Key << "values" << YAML::Value << YAML::Flow << a.values;
        break;
      case SweepAxis::Kind::kRange:
        y << YAML::Key << "range" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "from" << YAML::Value
          << a.from << YAML::Key << "to" << YAML::Value << a.to;
        if (a.step > 0.0) y << YAML::Key << "step" << YAML::Value << a.step;
        y << YAML::EndMap;
        break;
      case SweepAxis::Kind::kDistribution: {
        const SweepDistribution& d = a.distribution;
        y << YAML::Key << "distribution" << YAML::Value << YAML::Flow << YAML::BeginMap;
        y << YAML::Key << "type" << YAML::Value << ToString(d.kind);
        if (d.kind == SweepDistribution::Kind::kNormal) {
          y << YAML::Key << "mean" << YAML::Value << d.mean << YAML::Key << "std" << YAML::Value << d.std;
        } else {
          y << YAML::Key << "low" << YAML::Value << d.low << YAML::Key << "high" << YAML::Value << d.high;
        }
        if (sw.design == SweepDesign::kGrid) {
          y << YAML::Key << "count" << YAML::Value << d.count;
          y << YAML::Key << "seed" << YAML::Value << d.seed.value_or(sw.seed);
        }
        y << YAML::EndMap;
        break;
      }
    }
    y << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::Key << "expect" << YAML::Value << YAML::BeginMap << YAML::Key << "min_pass_rate" << YAML::Value
    << sw.min_pass_rate << YAML::EndMap;
  y << YAML::Key << "map" << YAML::Value << YAML::BeginMap << YAML::Key << "x" << YAML::Value << sw.map_x;
  if (!sw.map_y.empty()) y << YAML::Key << "y" << YAML::Value << sw.map_y;
  y << YAML::Key << "metric" << YAML::Value << sw.map_metric << YAML::EndMap;
  y << YAML::EndMap;
  return std::string(y.c_str()) + "\n";
}

}  // namespace nmpc
