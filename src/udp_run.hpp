#pragma once
// `testbench run` with link.transport: udp: the same scenario in real time
// over loopback, as two processes. rig-emulator (the board and the plant)
// and nmpc-controller (the controller) start side by side, the emulator's
// truth.csv and the controller's frames.csv are joined by seq into the run
// folder of a virtual-time run (log.csv, timing.csv, summary.json with the
// same expectations), and each program's own folder is kept inside it
// (emulator/, controller/).

#include <string>

#include "src/run_scenario.hpp"
#include "src/scenario.hpp"

namespace nmpc {

// Throws ToolError when a program cannot be started or fails (its log in
// the message), and what WriteRunFolder throws. `progress` (optional) gets
// the run's fraction done, read from the controller's frames.csv as it
// grows (in testbench's own process, off the controller's path), and 1
// when the controller has ended.
RunOutcome RunScenarioOverUdp(const Scenario& sc, const std::string& out_dir, const RunExtras& extras,
                              const ProgressFn& progress = {});

// The folder of the running program (rig-emulator and nmpc-controller live
// beside testbench).
std::string ProgramFolder();

}  // namespace nmpc
