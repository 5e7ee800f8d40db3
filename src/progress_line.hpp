#pragma once
// The progress line of the programs that run many runs (testbench sweep and
// suite), on stderr: on a terminal one line redrawn in place, with a bar;
// otherwise a line at every tenth of the runs, for logs.

#include <string>

#include "src/parallel_runs.hpp"

namespace nmpc {

// "1m05s", or "1h02m" from an hour up.
std::string DurationText(double seconds);

// `noun` counts the runs ("runs", "scenarios").
RunsProgressFn ProgressLine(const std::string& noun);

}  // namespace nmpc
