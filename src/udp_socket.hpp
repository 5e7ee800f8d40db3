#pragma once
// A non-blocking IPv4 UDP socket, and the clock the real-time programs keep
// (CLOCK_MONOTONIC). One datagram a call; waiting is by poll with a
// deadline, so that no receive ever blocks past it.

#include <atomic>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "src/board_state.hpp"  // Endpoint

namespace nmpc {

// CLOCK_MONOTONIC in seconds.
double MonotonicSeconds();

// "udp://HOST:PORT" (HOST an IPv4 address or "localhost"). Throws
// std::invalid_argument naming what is wrong.
Endpoint ParseUdpDevice(const std::string& device);
std::string ToString(const Endpoint& e);

class UdpSocket {
 public:
  // Bound to `local` (port 0: any free port). Throws std::runtime_error
  // with the system's reason when the socket cannot be made or bound.
  explicit UdpSocket(Endpoint local);
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  // Sends one datagram; false when the system refused it (the reason in errno).
  bool SendTo(std::span<const std::uint8_t> bytes, Endpoint to);
  // One waiting datagram into `buffer`: its size (a longer one is cut to the
  // buffer, and reported at its true size), or nothing when none waits.
  std::optional<std::size_t> ReceiveFrom(std::span<std::uint8_t> buffer, Endpoint& from);
  enum class Wait { kReadable, kTimeout, kInterrupted, kError };
  // Waits until a datagram waits or CLOCK_MONOTONIC reaches `deadline_s`.
  // A signal ends the wait (kInterrupted) only when it has set
  // `*interrupted`; otherwise the wait goes on for the time that remains.
  // kError: the system cannot wait on the socket (ppoll failed, or the
  // descriptor is not open); error() says why, and waiting again fails again.
  Wait WaitReadable(double deadline_s, const std::atomic<bool>* interrupted = nullptr);
  // The errno of the last kError.
  int error() const { return error_; }

  Endpoint local() const { return local_; }
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
  int error_ = 0;
  Endpoint local_;
};

}  // namespace nmpc
