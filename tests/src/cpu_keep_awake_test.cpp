// CpuKeepAwake against the kernel's own account of the thread
// (/proc/self/task/TID): its policy, its CPU, its signal mask, that it runs
// and that it is gone after Stop().

#include "src/cpu_keep_awake.hpp"

#include <sched.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/src/allocation_counter.hpp"

namespace nmpc {
namespace {

using namespace std::chrono_literals;

constexpr int kLinuxSchedIdle = 5;  // SCHED_IDLE in <linux/sched.h>, as /proc reports it

std::string TaskPath(pid_t tid) { return "/proc/self/task/" + std::to_string(tid); }

// /proc/self/task/TID/stat's fields from the third (state) on, so that
// field n of proc(5) is fields[n - 3]; empty when the task is gone.
std::vector<std::string> StatFields(pid_t tid) {
  std::ifstream in(TaskPath(tid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> fields;
  const size_t close = text.rfind(')');
  if (close == std::string::npos) return fields;
  std::istringstream rest(text.substr(close + 1));
  for (std::string f; rest >> f;) fields.push_back(f);
  return fields;
}

// One "Key:\tvalue" line of /proc/self/task/TID/status.
std::string StatusLine(pid_t tid, const std::string& key) {
  std::ifstream in(TaskPath(tid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(key + ":", 0) == 0) {
      const size_t v = line.find_first_not_of(" \t", key.size() + 1);
      return v == std::string::npos ? "" : line.substr(v);
    }
  }
  return "";
}

std::vector<int> AllowedCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  EXPECT_EQ(sched_getaffinity(0, sizeof set, &set), 0);
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  }
  return cpus;
}

TEST(CpuKeepAwake, RunsAtSchedIdleOnTheRequestedCpuAndStops) {
  for (const int cpu : AllowedCpus()) {
    SCOPED_TRACE("cpu " + std::to_string(cpu));
    CpuKeepAwake k(cpu);
    EXPECT_EQ(k.warning(), "");
    ASSERT_TRUE(k.running());
    const pid_t tid = k.thread_id();
    ASSERT_NE(tid, 0);
    EXPECT_NE(tid, gettid());
    const std::vector<std::string> f = StatFields(tid);
    ASSERT_GE(f.size(), 39u);
    EXPECT_EQ(f[0], "R");                                     // (3) state: running or runnable, never asleep
    EXPECT_EQ(f[39 - 3], std::to_string(cpu));                // (39) processor: the CPU it last ran on
    EXPECT_EQ(f[41 - 3], std::to_string(kLinuxSchedIdle));    // (41) policy
    EXPECT_EQ(StatusLine(tid, "Cpus_allowed_list"), std::to_string(cpu));
    k.Stop();
    EXPECT_FALSE(k.running());
    EXPECT_EQ(k.thread_id(), 0);
    // Joined: the kernel lets the task go right after the join returns.
    const auto until = std::chrono::steady_clock::now() + 5s;
    while (std::filesystem::exists(TaskPath(tid)) && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(1ms);
    }
    EXPECT_FALSE(std::filesystem::exists(TaskPath(tid)));
  }
}

TEST(CpuKeepAwake, BlocksEverySignalAndLeavesTheCallersMaskAlone) {
  sigset_t before, after;
  pthread_sigmask(SIG_SETMASK, nullptr, &before);
  CpuKeepAwake k(AllowedCpus().back());
  pthread_sigmask(SIG_SETMASK, nullptr, &after);
  for (const int s : {SIGINT, SIGTERM, SIGUSR1}) EXPECT_EQ(sigismember(&before, s), sigismember(&after, s));
  const pid_t tid = k.thread_id();
  ASSERT_NE(tid, 0);
  const unsigned long long blocked = std::stoull(StatusLine(tid, "SigBlk"), nullptr, 16);
  for (const int s : {SIGINT, SIGTERM, SIGHUP, SIGUSR1}) {
    EXPECT_NE(blocked & (1ull << (s - 1)), 0u) << "signal " << s;
  }
}

TEST(CpuKeepAwake, AllocatesNothingWhileItSpins) {
  CpuKeepAwake k(AllowedCpus().back());
  ASSERT_NE(k.thread_id(), 0);
  const long before = testing::AllocationCount();
  std::this_thread::sleep_for(100ms);
  k.Stop();
  EXPECT_EQ(testing::AllocationCount(), before);
}

TEST(CpuKeepAwake, ANegativeCpuStartsNothing) {
  CpuKeepAwake k(-1);
  EXPECT_FALSE(k.running());
  EXPECT_EQ(k.warning(), "");
  EXPECT_EQ(k.thread_id(), 0);
  k.Stop();  // nothing to stop
}

TEST(CpuKeepAwake, ACpuItCannotUseStartsNothingAndSaysWhy) {
  // One past the highest CPU the kernel has, and one past what cpu_set_t holds.
  const long configured = sysconf(_SC_NPROCESSORS_CONF);
  ASSERT_GT(configured, 0);
  ASSERT_LT(configured, CPU_SETSIZE);
  for (const int cpu : {static_cast<int>(configured), CPU_SETSIZE}) {
    SCOPED_TRACE("cpu " + std::to_string(cpu));
    CpuKeepAwake k(cpu);
    EXPECT_FALSE(k.running());
    EXPECT_NE(k.warning().find("CPU " + std::to_string(cpu)), std::string::npos) << k.warning();
    EXPECT_NE(k.warning().find("may halt"), std::string::npos) << k.warning();
  }
}

}  // namespace
}  // namespace nmpc
