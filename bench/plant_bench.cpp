// Plant speed: one 25 ms control interval and 10 s of simulated time, for
// the Bullet plant (5 kHz physics) and the CVODE reference plant.
//   ./build/bench/plant_bench
// Each repetition times one call (by the steady clock around it alone,
// per_call.hpp); median and max over the repetitions.

#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

#include "bench/per_call.hpp"
#include "plant/bullet_plant.hpp"
#include "plant/lumped_constants.hpp"
#include "plant/reference_plant.hpp"

namespace nmpc {
namespace {

State Hanging() {
  State x;
  x << 0.0, std::numbers::pi - 0.2, 0.0, 0.0;
  return x;
}

template <class MakePlant>
void Run(benchmark::State& state, MakePlant make, double seconds) {
  auto plant = make();
  const int samples = static_cast<int>(std::lround(seconds / 0.025));
  for (auto _ : state) {
    plant->Reset(Hanging());
    bench::TimeOneCall(state, [&] {
      for (int k = 0; k < samples; ++k) plant->Advance(0.025, 0.3 * std::sin(0.1 * k));
    });
    benchmark::DoNotOptimize(plant->state());
  }
}

auto MakeBullet() { return std::make_unique<BulletPlant>(PhysicalParameters{}); }
auto MakeReference() { return std::make_unique<ReferencePlant>(DeriveLumpedConstants(PhysicalParameters{})); }

void BM_BulletPlant_ControlInterval(benchmark::State& s) { Run(s, MakeBullet, 0.025); }
void BM_BulletPlant_10s(benchmark::State& s) { Run(s, MakeBullet, 10.0); }
void BM_ReferencePlant_10s(benchmark::State& s) { Run(s, MakeReference, 10.0); }

void BM_BulletPlant_PhysicsStep(benchmark::State& state) {
  BulletPlant plant{PhysicalParameters{}};
  plant.Reset(Hanging());
  for (auto _ : state) {
    plant.Advance(plant.physics_step_s(), 0.2);
    benchmark::DoNotOptimize(plant.state());
  }
}

// Many steps a repetition (each far shorter than the clock reads), so the
// harness's own timer is fine here.
BENCHMARK(BM_BulletPlant_PhysicsStep)->Unit(benchmark::kNanosecond)->Repetitions(20)
    ->ComputeStatistics("max", bench::Max)->ReportAggregatesOnly(true);
BENCHMARK(BM_BulletPlant_ControlInterval)->NMPC_PER_CALL_OPTIONS(benchmark::kMicrosecond, 300);
BENCHMARK(BM_BulletPlant_10s)->NMPC_PER_CALL_OPTIONS(benchmark::kMillisecond, 15);
BENCHMARK(BM_ReferencePlant_10s)->NMPC_PER_CALL_OPTIONS(benchmark::kMillisecond, 15);

}  // namespace
}  // namespace nmpc

BENCHMARK_MAIN();
