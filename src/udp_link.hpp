#pragma once
// DeviceLink over UDP: the controller's side of a real board or
// rig-emulator, on CLOCK_MONOTONIC. Non-blocking socket, poll with the
// caller's deadline. A datagram counts only if it comes from the board's
// address, decodes, and is a board's message; everything else is dropped
// and counted (docs/protocol.md, "Bad packets"). When several frames wait,
// Receive hands over the newest and counts the older ones as skipped: the
// controller never works on a stale frame while a fresh one waits.

#include <array>
#include <atomic>
#include <cstdint>

#include "src/device_link.hpp"
#include "src/udp_socket.hpp"

namespace nmpc {

struct UdpLinkCounters {
  std::uint64_t datagrams = 0;
  std::uint64_t accepted = 0;
  std::uint64_t wrong_source = 0;
  std::uint64_t wrong_direction = 0;
  std::array<std::uint64_t, wire::kDecodeStatusCount> rejected{};  // by DecodeStatus
  std::uint64_t frames_skipped = 0;  // older frames behind a newer one in the socket
  std::uint64_t send_failures = 0;
  int wait_error = 0;  // errno when the socket could not be waited on (the link closed)
  std::uint64_t rejected_total() const;
};

class UdpDeviceLink final : public DeviceLink {
 public:
  // `interrupted` (optional): a signal that sets it ends a wait early, as a
  // timeout; otherwise interrupted waits go on. A socket that cannot be
  // waited on closes the link (counters().wait_error says why).
  UdpDeviceLink(Endpoint board, Endpoint local = {0, 0}, const std::atomic<bool>* interrupted = nullptr);

  double Now() override { return MonotonicSeconds(); }
  ReceiveResult Receive(wire::Message& out, double deadline_s) override;
  void Send(const wire::Message& message) override;
  void SendVersionProbe(std::uint32_t seq, std::uint32_t sample_period_us) override;
  std::uint8_t foreign_version() const override { return foreign_version_; }

  const UdpLinkCounters& counters() const { return counters_; }
  Endpoint local() const { return socket_.local(); }
  Endpoint board() const { return board_; }

 private:
  // Reads every waiting datagram; true when `out` got a message.
  bool Drain(wire::Message& out);

  UdpSocket socket_;
  Endpoint board_;
  const std::atomic<bool>* interrupted_;
  UdpLinkCounters counters_;
  std::uint8_t foreign_version_ = 0;
};

}  // namespace nmpc
