#include "src/udp_link.hpp"

namespace nmpc {

std::uint64_t UdpLinkCounters::rejected_total() const {
  std::uint64_t n = wrong_source + wrong_direction;
  for (const std::uint64_t r : rejected) n += r;
  return n;
}

UdpDeviceLink::UdpDeviceLink(Endpoint board, Endpoint local, const std::atomic<bool>* interrupted)
    : socket_(local), board_(board), interrupted_(interrupted) {}

bool UdpDeviceLink::Drain(wire::Message& out) {
  bool have = false;
  wire::DatagramBuffer buffer{};
  Endpoint from;
  while (const auto n = socket_.ReceiveFrom(buffer, from)) {
    ++counters_.datagrams;
    if (!(from == board_)) {
      ++counters_.wrong_source;
      continue;
    }
    wire::Message m;
    // A datagram longer than the buffer was cut: its true size fails the
    // size check.
    const wire::DecodeStatus status =
        *n > buffer.size() ? wire::DecodeStatus::kSizeMismatch : wire::Decode({buffer.data(), *n}, m);
    if (status != wire::DecodeStatus::kOk) {
      ++counters_.rejected[static_cast<size_t>(status)];
      if (status == wire::DecodeStatus::kBadVersion) {
        if (const std::uint8_t v = wire::ForeignBoardVersion({buffer.data(), *n}); v != 0) foreign_version_ = v;
      }
      continue;
    }
    if ((static_cast<std::uint8_t>(wire::TypeOf(m.payload)) & 0x80u) == 0) {
      ++counters_.wrong_direction;
      continue;
    }
    ++counters_.accepted;
    if (std::holds_alternative<wire::BoardInfo>(m.payload)) {
      out = m;
      return true;  // the handshake's answer: at once
    }
    if (have) {
      const bool newer = m.seq > out.seq;
      ++counters_.frames_skipped;
      if (!newer) continue;
    }
    out = m;
    have = true;
  }
  return have;
}

ReceiveResult UdpDeviceLink::Receive(wire::Message& out, double deadline_s) {
  for (;;) {
    if (Drain(out)) return ReceiveResult::kMessage;
    switch (socket_.WaitReadable(deadline_s, interrupted_)) {
      case UdpSocket::Wait::kReadable: break;
      case UdpSocket::Wait::kTimeout: return ReceiveResult::kTimeout;
      case UdpSocket::Wait::kInterrupted: return ReceiveResult::kTimeout;
      case UdpSocket::Wait::kError:
        counters_.wait_error = socket_.error();
        return ReceiveResult::kClosed;
    }
  }
}

void UdpDeviceLink::Send(const wire::Message& message) {
  wire::DatagramBuffer buffer{};
  const std::size_t n = wire::Encode(message, buffer);
  if (n == 0 || !socket_.SendTo({buffer.data(), n}, board_)) ++counters_.send_failures;
}

void UdpDeviceLink::SendVersionProbe(std::uint32_t seq, std::uint32_t sample_period_us) {
  wire::DatagramBuffer buffer{};
  const std::size_t n = wire::EncodeVersionProbe(seq, sample_period_us, buffer);
  if (n == 0 || !socket_.SendTo({buffer.data(), n}, board_)) ++counters_.send_failures;
}

}  // namespace nmpc
