#pragma once
// Timing of single calls. Each repetition runs one iteration, and its time is
// the steady clock read just before and just after the call and nothing else.
//
// The harness's own timer would add to every figure here:
// - Google Benchmark's timer reads the process CPU clock, which is a system
//   call, when it starts and when it stops;
// - PauseTiming and ResumeTiming read it once more each.
// An empty body measured 2.0 us a repetition with the plain timer and 3.8 us
// with a pause in it. The manual time of an empty body is 0.04 us (measured
// on this machine, 2026-12-15).
// So set-up runs untimed, outside the two clock reads; no pause is needed.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <vector>

namespace nmpc::bench {

inline double Max(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

// The 99th percentile, nearest rank: the value that 99 % of the
// repetitions do not exceed.
inline double P99(const std::vector<double>& v) {
  std::vector<double> sorted(v);
  std::sort(sorted.begin(), sorted.end());
  const auto rank = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(sorted.size())));
  return sorted[std::max<std::size_t>(rank, 1) - 1];
}

// Runs call() once and makes its wall time the iteration's (manual) time.
template <class Call>
void TimeOneCall(benchmark::State& state, Call&& call) {
  const auto t0 = std::chrono::steady_clock::now();
  call();
  const auto t1 = std::chrono::steady_clock::now();
  state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
}

}  // namespace nmpc::bench

// One call a repetition, timed by TimeOneCall; the median, 99th percentile
// and max over `repetitions` of them.
#define NMPC_PER_CALL_OPTIONS(unit, repetitions)                                     \
  Unit(unit)->Iterations(1)->Repetitions(repetitions)->UseManualTime()               \
      ->ComputeStatistics("p99", ::nmpc::bench::P99)       \
      ->ComputeStatistics("max", ::nmpc::bench::Max)->ReportAggregatesOnly(true)
