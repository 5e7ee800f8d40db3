#pragma once
// A sweep: one base scenario run many times with some of its keys varied,
// by a full grid, a Latin hypercube or random samples. Each run is the base
// scenario with the run's values applied as `testbench run --set` would
// apply them. Format: docs/sweep.md.

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "plant/input_error.hpp"
#include "src/scenario.hpp"

namespace nmpc {

enum class SweepDesign { kGrid, kLatinHypercube, kRandom };
const char* ToString(SweepDesign d);

struct SweepDistribution {
  enum class Kind { kUniform, kNormal, kLogUniform };
  Kind kind = Kind::kUniform;
  double low = 0.0, high = 1.0;  // uniform, log_uniform
  double mean = 0.0, std = 1.0;  // normal
  int count = 0;                 // grid only: the number of draws
  std::optional<std::uint64_t> seed;  // grid only: the draws' seed (default the sweep's)
};

// One varied quantity: a column of results.csv and the keys it sets.
struct SweepAxis {
  enum class Kind { kValues, kRange, kDistribution };
  std::string name;
  std::vector<std::string> keys;  // scenario key paths, as --set takes them
  bool relative = false;          // values multiply each key's value in the base scenario
  Kind kind = Kind::kValues;
  std::vector<std::string> values;  // kValues: the scalars as written
  double from = 0.0, to = 0.0, step = 0.0;  // kRange; step 0: continuous (not in a grid)
  SweepDistribution distribution;           // kDistribution
  SourceLocation where;                     // the axis's entry in the sweep file
  std::vector<double> base_values;          // relative: each key's value in the base
};

struct Sweep {
  std::string source_file;
  std::string name;
  std::string description;
  std::string base_file;  // resolved, absolute
  SweepDesign design = SweepDesign::kGrid;
  int samples = 0;  // latin_hypercube, random
  std::uint64_t seed = 1;
  std::vector<SweepAxis> axes;
  double min_pass_rate = 1.0;
  // map.png: the axes over which it is drawn (empty: the first two) and
  // what it shows ("pass" or a results.csv column).
  std::string map_x, map_y, map_metric = "pass";
};

// One run of the sweep: its index and, for each axis, the value as it
// appears in results.csv (the factor, for a relative axis).
struct SweepRun {
  int index = 0;
  std::vector<std::string> values;
};

// Throws InputError (FILE:LINE:COL) for anything wrong in the file, and for
// a base scenario that does not load.
Sweep LoadSweep(const std::string& path);
Sweep ParseSweep(const std::string& yaml_text, const std::string& name);

// Every run the design gives, in index order.
std::vector<SweepRun> DesignRuns(const Sweep& sweep);

// The overrides of one run: each axis's keys with its value (scaled for a
// relative axis), and `name` (SWEEP_INDEX).
std::vector<SetOverride> RunOverrides(const Sweep& sweep, const SweepRun& run);

// The run's scenario: the base loaded with RunOverrides. Throws InputError
// located at the axis whose value the scenario refuses.
Scenario LoadSweepRun(const Sweep& sweep, const SweepRun& run);

// The sweep with every default filled in, the base by absolute path.
std::string ResolvedSweepYaml(const Sweep& sweep);

// ---- Sampling: exposed for the tests. ----

// The uniform stream of axis `axis` under `seed`: values in (0, 1), the same
// on every platform (mt19937_64 through seed_seq, 53-bit mantissas).
class UnitStream {
 public:
  UnitStream(std::uint64_t seed, std::uint64_t axis);
  double Next();
  // A uniform integer in [0, n).
  std::size_t Below(std::size_t n);

 private:
  std::mt19937_64 generator_;
};

// The points of the unit cube the design uses: `samples` rows of `axes`
// coordinates in (0, 1). Latin hypercube: along each axis exactly one point
// in each stratum [j/samples, (j+1)/samples).
std::vector<std::vector<double>> LatinHypercube(int samples, int axes, std::uint64_t seed);
std::vector<std::vector<double>> RandomPoints(int samples, int axes, std::uint64_t seed);

// The standard normal's quantile function.
double NormalQuantile(double u);

// An axis's value at the unit coordinate u (its quantile).
double AxisQuantile(const SweepAxis& axis, double u);

// The Wilson score interval of `passed` of `n` at 95 %.
struct Interval {
  double lo = 0.0, hi = 0.0;
};
Interval Wilson95(int passed, int n);

}  // namespace nmpc
