#include "src/udp_socket.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include <fmt/format.h>

namespace nmpc {
namespace {

sockaddr_in ToSockaddr(Endpoint e) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(e.ipv4);
  a.sin_port = htons(e.port);
  return a;
}

}  // namespace

double MonotonicSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

Endpoint ParseUdpDevice(const std::string& device) {
  const std::string scheme = "udp://";
  if (device.rfind(scheme, 0) != 0) {
    throw std::invalid_argument(fmt::format("'{}': expected udp://HOST:PORT", device));
  }
  const std::string rest = device.substr(scheme.size());
  const size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == rest.size()) {
    throw std::invalid_argument(fmt::format("'{}': expected udp://HOST:PORT", device));
  }
  std::string host = rest.substr(0, colon);
  const std::string port_text = rest.substr(colon + 1);
  if (host == "localhost") host = "127.0.0.1";
  in_addr addr{};
  if (inet_pton(AF_INET, host.c_str(), &addr) != 1) {
    throw std::invalid_argument(fmt::format("'{}': '{}' is not an IPv4 address", device, host));
  }
  char* end = nullptr;
  const long port = std::strtol(port_text.c_str(), &end, 10);
  if (*end != '\0' || port < 1 || port > 65535) {
    throw std::invalid_argument(fmt::format("'{}': the port must be 1..65535", device));
  }
  return Endpoint{ntohl(addr.s_addr), static_cast<std::uint16_t>(port)};
}

std::string ToString(const Endpoint& e) {
  return fmt::format("{}.{}.{}.{}:{}", e.ipv4 >> 24, (e.ipv4 >> 16) & 0xFF, (e.ipv4 >> 8) & 0xFF, e.ipv4 & 0xFF,
                     e.port);
}

UdpSocket::UdpSocket(Endpoint local) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error(fmt::format("cannot make a UDP socket: {}", std::strerror(errno)));
  const sockaddr_in a = ToSockaddr(local);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int err = errno;
    ::close(fd_);
    throw std::runtime_error(fmt::format("cannot bind UDP {}: {}", ToString(local), std::strerror(err)));
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  local_ = Endpoint{ntohl(bound.sin_addr.s_addr), ntohs(bound.sin_port)};
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpSocket::SendTo(std::span<const std::uint8_t> bytes, Endpoint to) {
  const sockaddr_in a = ToSockaddr(to);
  return ::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&a), sizeof a) ==
         static_cast<ssize_t>(bytes.size());
}

std::optional<std::size_t> UdpSocket::ReceiveFrom(std::span<std::uint8_t> buffer, Endpoint& from) {
  for (;;) {
    sockaddr_in a{};
    socklen_t len = sizeof a;
    const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), MSG_TRUNC, reinterpret_cast<sockaddr*>(&a), &len);
    if (n >= 0) {
      from = Endpoint{ntohl(a.sin_addr.s_addr), ntohs(a.sin_port)};
      return static_cast<std::size_t>(n);
    }
    // EAGAIN: none waits. ECONNREFUSED and the like report an earlier
    // send's ICMP error; skip them and look again.
    if (errno == EAGAIN || errno == EWOULDBLOCK) return std::nullopt;
    if (errno != EINTR && errno != ECONNREFUSED && errno != EHOSTUNREACH && errno != ENETUNREACH) {
      return std::nullopt;
    }
  }
}

UdpSocket::Wait UdpSocket::WaitReadable(double deadline_s, const std::atomic<bool>* interrupted) {
  for (;;) {
    const double remaining = deadline_s - MonotonicSeconds();
    if (remaining <= 0.0) return Wait::kTimeout;
    timespec ts{};
    const double capped = std::min(remaining, 1e6);
    const double whole = std::floor(capped);
    ts.tv_sec = static_cast<time_t>(whole);
    ts.tv_nsec = static_cast<long>((capped - whole) * 1e9);
    pollfd p{fd_, POLLIN, 0};
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r == 0) return Wait::kTimeout;
    if (r > 0) {
      // POLLERR is an earlier send's ICMP error, which the next receive
      // takes and skips; POLLNVAL is a descriptor that is not open.
      if ((p.revents & POLLNVAL) != 0) {
        error_ = EBADF;
        return Wait::kError;
      }
      return Wait::kReadable;
    }
    if (errno != EINTR) {
      error_ = errno;
      return Wait::kError;
    }
    if (interrupted != nullptr && interrupted->load(std::memory_order_relaxed)) return Wait::kInterrupted;
  }
}

}  // namespace nmpc
