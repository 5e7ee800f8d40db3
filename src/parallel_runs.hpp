#pragma once
// Independent runs on a pool of threads, with a progress callback on the
// calling thread: the runner behind `testbench sweep` and `testbench suite`.

#include <cstddef>
#include <functional>

namespace nmpc {

// Runs done, failures so far, runs in all, seconds since the start.
using RunsProgressFn = std::function<void(int done, int failed, int total, double elapsed_s)>;

// Calls run(i) for every i in [0, count) on `jobs` threads (0: every core;
// never more threads than runs); run(i) returns whether run i passed. The
// calling thread calls `progress` (when given) at the start, after each run
// and every 0.5 s, and once more at the end. The first exception a run
// throws keeps runs not yet started from starting and is rethrown once the
// others have finished.
void RunInParallel(size_t count, int jobs, const std::function<bool(size_t i)>& run,
                   const RunsProgressFn& progress = {});

}  // namespace nmpc
