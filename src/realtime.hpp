#pragma once
// Real-time practice for the programs on the rig path: memory locked and
// touched before the run, SCHED_FIFO and a CPU when the system permits.
// Each returns an empty string on success, or a warning that says what
// failed, why, and what the program does instead.

#include <string>

namespace nmpc {

// mlockall(MCL_CURRENT | MCL_FUTURE), then touches `stack_bytes` of stack
// so that its pages are resident before the run.
std::string LockAndPrefaultMemory(std::size_t stack_bytes = 256 * 1024);
// The calling thread at SCHED_FIFO `priority` (1..99); 0 leaves it alone.
std::string UseFifoScheduling(int priority);
// The calling thread pinned to `cpu`; negative leaves it alone.
std::string PinToCpu(int cpu);
// The calling thread kept off `cpu` (the real-time thread's): every other
// CPU it may use now. Negative, or no other CPU, leaves it alone.
std::string AvoidCpu(int cpu);

}  // namespace nmpc
