#include "src/cpu_keep_awake.hpp"

#include <sched.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstring>

#include <fmt/format.h>

namespace nmpc {
namespace {

// The spinner's stack: it calls nothing deep, and a small stack keeps what
// mlockall(MCL_FUTURE) locks for it small.
constexpr std::size_t kSpinnerStackBytes = 64 * 1024;
// The spinner's niceness when SCHED_IDLE is refused: the weakest normal one.
constexpr int kFallbackNice = 19;

// pthread_create's error (0 on success) for `routine(arg)` on `cpu` at
// SCHED_OTHER, whatever the caller's policy.
int CreateOnCpu(pthread_t& thread, int cpu, void* (*routine)(void*), void* arg) {
  pthread_attr_t attr;
  if (const int err = pthread_attr_init(&attr); err != 0) return err;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  sched_param param{};
  param.sched_priority = 0;
  int err = pthread_attr_setstacksize(&attr, kSpinnerStackBytes);
  if (err == 0) err = pthread_attr_setaffinity_np(&attr, sizeof set, &set);
  if (err == 0) err = pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
  if (err == 0) err = pthread_attr_setschedpolicy(&attr, SCHED_OTHER);
  if (err == 0) err = pthread_attr_setschedparam(&attr, &param);
  if (err == 0) err = pthread_create(&thread, &attr, routine, arg);
  pthread_attr_destroy(&attr);
  return err;
}

}  // namespace

CpuKeepAwake::CpuKeepAwake(int cpu) : cpu_(cpu) {
  if (cpu < 0) return;
  if (cpu >= CPU_SETSIZE) {
    warning_ = fmt::format("cannot keep CPU {} awake: CPUs are numbered below {}; the CPU may halt when idle", cpu,
                           CPU_SETSIZE);
    return;
  }
  // Every signal blocked while it is created, so that the spinner inherits
  // a full mask and the program's signals reach its other threads.
  sigset_t all, old;
  sigfillset(&all);
  pthread_sigmask(SIG_BLOCK, &all, &old);
  const int err = CreateOnCpu(thread_, cpu, &CpuKeepAwake::Spin, this);
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  if (err != 0) {
    warning_ = fmt::format("cannot start the spinner that keeps CPU {} awake ({}): the CPU may halt when idle", cpu,
                           std::strerror(err));
    return;
  }
  started_ = true;
  idle_error_.wait(kNotYet, std::memory_order_acquire);
  if (const int idle_err = idle_error_.load(std::memory_order_acquire); idle_err != 0) {
    warning_ = fmt::format("cannot run the spinner that keeps CPU {} awake at SCHED_IDLE ({}): it runs at "
                           "SCHED_OTHER nice {} instead, which SCHED_FIFO threads still preempt at once but "
                           "normal-priority ones on that CPU may wait for",
                           cpu, std::strerror(idle_err), kFallbackNice);
  }
}

CpuKeepAwake::~CpuKeepAwake() { Stop(); }

void* CpuKeepAwake::Spin(void* self) {
  auto* k = static_cast<CpuKeepAwake*>(self);
  k->tid_.store(gettid(), std::memory_order_release);
  sched_param param{};
  param.sched_priority = 0;
  const int err = pthread_setschedparam(pthread_self(), SCHED_IDLE, &param);
  if (err != 0) setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), kFallbackNice);
  k->idle_error_.store(err, std::memory_order_release);
  k->idle_error_.notify_one();
  while (!k->stop_.load(std::memory_order_relaxed)) CpuRelax();
  return nullptr;
}

void CpuKeepAwake::Stop() {
  if (!started_) return;
  stop_.store(true, std::memory_order_relaxed);
  pthread_join(thread_, nullptr);
  started_ = false;
  tid_.store(0, std::memory_order_release);
}

}  // namespace nmpc
