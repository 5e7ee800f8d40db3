// UdpSocket's wait: readable, timeout, a signal during the wait (retried
// for the time that remains unless the caller's flag says stop), and a
// descriptor that cannot be waited on (an error, never "readable").

#include "src/udp_socket.hpp"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <thread>

namespace nmpc {
namespace {

constexpr Endpoint kAnyLoopback{0x7F000001u, 0};

std::atomic<bool> g_flag{false};
std::atomic<bool> g_set_flag_in_handler{false};
extern "C" void OnUsr1(int) {
  if (g_set_flag_in_handler.load()) g_flag.store(true);
}

// SIGUSR1 to the calling thread after `delay_s`, with a handler installed
// without SA_RESTART (so that ppoll returns EINTR).
std::thread SignalMeAfter(double delay_s) {
  struct sigaction sa {};
  sa.sa_handler = OnUsr1;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGUSR1, &sa, nullptr);
  const pthread_t me = pthread_self();
  return std::thread([me, delay_s] {
    std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
    pthread_kill(me, SIGUSR1);
  });
}

TEST(UdpSocket, ReadableWhenADatagramWaitsElseTimeout) {
  UdpSocket a(kAnyLoopback), b(kAnyLoopback);
  const double t0 = MonotonicSeconds();
  EXPECT_EQ(b.WaitReadable(t0 + 0.05), UdpSocket::Wait::kTimeout);
  EXPECT_GE(MonotonicSeconds() - t0, 0.05);
  const std::uint8_t byte = 7;
  ASSERT_TRUE(a.SendTo({&byte, 1}, b.local()));
  EXPECT_EQ(b.WaitReadable(MonotonicSeconds() + 1.0), UdpSocket::Wait::kReadable);
}

TEST(UdpSocket, ASignalWithoutTheFlagIsRetriedForTheRemainingTime) {
  UdpSocket s(kAnyLoopback);
  g_flag = false;
  g_set_flag_in_handler = false;
  std::thread t = SignalMeAfter(0.05);
  const double t0 = MonotonicSeconds();
  EXPECT_EQ(s.WaitReadable(t0 + 0.3, &g_flag), UdpSocket::Wait::kTimeout);
  const double waited = MonotonicSeconds() - t0;
  t.join();
  EXPECT_GE(waited, 0.3);
  EXPECT_LT(waited, 0.3 + 0.2);  // not a fresh full wait after the signal
}

TEST(UdpSocket, ASignalThatSetsTheFlagEndsTheWait) {
  UdpSocket s(kAnyLoopback);
  g_flag = false;
  g_set_flag_in_handler = true;
  std::thread t = SignalMeAfter(0.05);
  const double t0 = MonotonicSeconds();
  EXPECT_EQ(s.WaitReadable(t0 + 5.0, &g_flag), UdpSocket::Wait::kInterrupted);
  EXPECT_LT(MonotonicSeconds() - t0, 2.0);
  t.join();
  g_set_flag_in_handler = false;
}

TEST(UdpSocket, ADescriptorThatIsNotOpenIsAnErrorNotReadable) {
  UdpSocket s(kAnyLoopback);
  ASSERT_EQ(::close(s.fd()), 0);  // the destructor's close then fails harmlessly
  const double t0 = MonotonicSeconds();
  EXPECT_EQ(s.WaitReadable(t0 + 1.0), UdpSocket::Wait::kError);
  EXPECT_EQ(s.error(), EBADF);
  EXPECT_LT(MonotonicSeconds() - t0, 0.5);  // at once, not at the deadline
}

}  // namespace
}  // namespace nmpc
