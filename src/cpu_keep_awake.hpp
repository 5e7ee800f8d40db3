#pragma once
// One CPU kept from idling, for the rig path's real-time programs.
//
// On a virtual machine without a cpuidle driver an idle virtual CPU halts
// (HLT), and the host takes long to wake it: the real-time thread that
// sleeps until its next frame or tick then wakes late. CpuKeepAwake runs a
// spinner thread pinned to the real-time thread's CPU at SCHED_IDLE, the
// lowest priority the kernel has, so that the CPU always has something to
// run and never halts, while any other thread on it (SCHED_FIFO, or a
// normal one) preempts the spinner at once. The cost: that CPU busy 100 %
// of the time, in power and heat, and in host time on a shared host.
//
// The spinner is created on its CPU at SCHED_OTHER (it never runs on
// another CPU, nor at the creator's SCHED_FIFO), with every signal blocked
// (signals go to the program's other threads), on a small stack of its own;
// its first act is to move itself to SCHED_IDLE, and the constructor waits
// (blocked, not polling: the creator may be the SCHED_FIFO thread of the
// same CPU) until it has. It allocates nothing, and Stop() (or the
// destructor) ends and joins it.

#include <sys/types.h>

#include <atomic>
#include <string>

#include <pthread.h>

namespace nmpc {

// The CPU's "I am spinning" hint (x86 PAUSE, AArch64 YIELD): it lets the
// sibling hyperthread run and saves power in a poll loop; elsewhere it only
// keeps the compiler from folding the loop.
inline void CpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__) || defined(__arm__)
  __asm__ __volatile__("yield" ::: "memory");
#else
  std::atomic_signal_fence(std::memory_order_seq_cst);
#endif
}

class CpuKeepAwake {
 public:
  // Starts a spinner on `cpu`; a negative `cpu` starts none. When SCHED_IDLE
  // is refused the spinner runs at SCHED_OTHER, nice 19, and warning() says
  // so; when the CPU cannot be used (no such CPU, or not in the process's
  // set), none runs and warning() says why.
  explicit CpuKeepAwake(int cpu);
  // Stop().
  ~CpuKeepAwake();
  CpuKeepAwake(const CpuKeepAwake&) = delete;
  CpuKeepAwake& operator=(const CpuKeepAwake&) = delete;

  // Tells the spinner to stop and joins it; nothing when none runs.
  void Stop();

  // A spinner was started and has not been stopped.
  bool running() const { return started_; }
  // The CPU asked for (negative: none).
  int cpu() const { return cpu_; }
  // Empty when the spinner runs at SCHED_IDLE on its CPU, or none was
  // asked for; otherwise what failed and what runs instead.
  const std::string& warning() const { return warning_; }
  // The spinner's kernel thread id while it runs; 0 when none runs.
  pid_t thread_id() const { return tid_.load(std::memory_order_acquire); }

 private:
  static void* Spin(void* self);

  static constexpr int kNotYet = -1;

  int cpu_;
  bool started_ = false;
  pthread_t thread_{};
  std::atomic<bool> stop_{false};
  std::atomic<pid_t> tid_{0};
  // The error of the spinner's move to SCHED_IDLE (0: none); kNotYet until
  // it has tried.
  std::atomic<int> idle_error_{kNotYet};
  std::string warning_;
};

}  // namespace nmpc
