#include "src/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

namespace nmpc {
namespace {

void TouchStack(std::size_t bytes) {
  // A frame of its own, written byte by byte so that no page is skipped.
  volatile unsigned char* block = static_cast<volatile unsigned char*>(__builtin_alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += 1024) block[i] = 0;
}

}  // namespace

std::string LockAndPrefaultMemory(std::size_t stack_bytes) {
  std::string warning;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    warning = fmt::format("cannot lock memory (mlockall: {}); pages may fault during the run", std::strerror(errno));
  }
  TouchStack(stack_bytes);
  return warning;
}

std::string UseFifoScheduling(int priority) {
  if (priority <= 0) return "";
  sched_param p{};
  p.sched_priority = priority;
  const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
  if (err != 0) {
    return fmt::format("cannot use SCHED_FIFO priority {} ({}): running at normal priority; give the program "
                       "CAP_SYS_NICE or an rtprio limit, or --rt-priority 0 to silence this",
                       priority, std::strerror(err));
  }
  return "";
}

std::string PinToCpu(int cpu) {
  if (cpu < 0) return "";
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  const int err = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  if (err != 0) return fmt::format("cannot pin to CPU {} ({}): running on any CPU", cpu, std::strerror(err));
  return "";
}

std::string AvoidCpu(int cpu) {
  if (cpu < 0) return "";
  cpu_set_t set;
  CPU_ZERO(&set);
  if (pthread_getaffinity_np(pthread_self(), sizeof set, &set) != 0 || cpu >= CPU_SETSIZE) return "";
  CPU_CLR(cpu, &set);
  if (CPU_COUNT(&set) == 0) return "";
  const int err = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  if (err != 0) return fmt::format("cannot keep off CPU {} ({}): running on any CPU", cpu, std::strerror(err));
  return "";
}

}  // namespace nmpc
