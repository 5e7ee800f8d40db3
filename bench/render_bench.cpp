// Render plus encode of a 10 s run at 1280x720, 30 fps (300 frames):
//   ./build/bench/render_bench
// The run is simulated once before timing; each repetition renders it all.
// BM_RenderVideo is the video as `testbench render` makes it, its CPU time
// that of the whole process (every thread); the counters are each stage's
// wall time a frame in the thread that runs it. BM_RenderVideoPhases is the
// profile of docs/video.md: every drawing phase finished before the next,
// so that each is timed alone (slower as a whole, the phases not overlapping).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>
#include <vector>

#include "render/render_video.hpp"
#include "src/run_scenario.hpp"

namespace nmpc {
namespace {

double Max(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

const RunRecording& Recording() {
  static const RunRecording rec = [] {
    const std::string dir = (std::filesystem::temp_directory_path() / "nmpc_render_bench_run").string();
    Scenario sc = LoadScenario(NMPC_SOURCE_DIR "/scenarios/swing_up.yaml");
    RunExtras extras;
    extras.figures = false;
    RunScenario(sc, dir, {}, extras);
    return LoadRunRecording(dir);
  }();
  return rec;
}

void Report(benchmark::State& state, const RenderVideoTimes& t) {
  const double ms = 1e3 / static_cast<double>(t.frames);
  state.counters["frames"] = static_cast<double>(t.frames);
  state.counters["draw_ms"] = t.draw_s * ms;
  state.counters["wait_ms"] = t.wait_s * ms;
  state.counters["convert_ms"] = t.encoder.convert_s * ms;
  state.counters["encode_ms"] = t.encoder.encode_s * ms;
  if (t.draw.scene > 0) {
    state.counters["scene_ms"] = t.draw.scene * ms;
    state.counters["overlays_ms"] = t.draw.overlays * ms;
    state.counters["resolve_ms"] = t.draw.resolve * ms;
    state.counters["readback_ms"] = t.draw.readback * ms;
  }
}

void BM_RenderVideo_10s_720p30(benchmark::State& state) {
  const RunRecording& rec = Recording();
  const std::string out = (std::filesystem::temp_directory_path() / "nmpc_render_bench.mp4").string();
  RenderVideoOptions o;  // 1280x720, 30 fps, libx264
  RenderVideoTimes t;
  for (auto _ : state) t = RenderVideo(rec, out, o);
  Report(state, t);
}

void BM_RenderVideoPhases_10s_720p30(benchmark::State& state) {
  const RunRecording& rec = Recording();
  const std::string out = (std::filesystem::temp_directory_path() / "nmpc_render_bench_phases.mp4").string();
  RenderVideoOptions o;
  o.profile_phases = true;
  RenderVideoTimes t;
  for (auto _ : state) t = RenderVideo(rec, out, o);
  Report(state, t);
}

BENCHMARK(BM_RenderVideo_10s_720p30)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3)
    ->MeasureProcessCPUTime()->UseRealTime()->ComputeStatistics("max", Max)->ReportAggregatesOnly(true);
BENCHMARK(BM_RenderVideoPhases_10s_720p30)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(1)
    ->MeasureProcessCPUTime()->UseRealTime();

}  // namespace
}  // namespace nmpc

BENCHMARK_MAIN();
