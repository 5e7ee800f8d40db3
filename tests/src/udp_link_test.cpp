// UdpDeviceLink over loopback, alone and under ControllerLoop: a board
// made of a socket and the codec sends what the link model's impairments
// make of a stream of frames (duplicates, an old frame after a newer one,
// a flipped bit) and what another port sends; the checks are the commands
// that come back on the wire and the link's and loop's counters.

#include "src/udp_link.hpp"

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "plant/lumped_constants.hpp"
#include "src/controller_loop.hpp"

namespace nmpc {
namespace {

constexpr Endpoint kAnyLoopback{0x7F000001u, 0};

void SendRaw(UdpSocket& from, const wire::Message& m, Endpoint to, int flip_bit = -1) {
  wire::DatagramBuffer b{};
  const std::size_t n = wire::Encode(m, b);
  if (flip_bit >= 0) {
    const auto bit = static_cast<std::size_t>(flip_bit) % (8 * n);
    b[bit / 8] = static_cast<std::uint8_t>(b[bit / 8] ^ (1u << (bit % 8)));
  }
  ASSERT_TRUE(from.SendTo({b.data(), n}, to));
}

wire::Message Frame(std::uint32_t seq) {
  wire::SensorFrame f;
  f.board_time_us = static_cast<std::uint64_t>(seq) * 25000;
  f.status = wire::kStatusArmed;
  f.pendulum_count = 40;
  return {seq, f};
}

// Every message the socket gets until `seconds` have passed, decoded.
std::vector<wire::Message> Collect(UdpSocket& s, double seconds) {
  std::vector<wire::Message> got;
  const double end = MonotonicSeconds() + seconds;
  while (s.WaitReadable(end) == UdpSocket::Wait::kReadable) {
    wire::DatagramBuffer b{};
    Endpoint from;
    while (const auto n = s.ReceiveFrom(b, from)) {
      wire::Message m;
      if (wire::Decode({b.data(), *n}, m) == wire::DecodeStatus::kOk) got.push_back(m);
    }
  }
  return got;
}

TEST(UdpDeviceLink, RejectsAndCountsEveryCorruptedDatagram) {
  UdpSocket board(kAnyLoopback);
  UdpDeviceLink link(board.local());
  // Each of the frame's bits flipped in turn (in batches that the socket's
  // buffer holds), then the frame itself.
  wire::DatagramBuffer b{};
  const std::size_t bits = 8 * wire::Encode(Frame(7), b);
  wire::Message m;
  for (std::size_t bit = 0; bit < bits; ++bit) {
    SendRaw(board, Frame(7), link.local(), static_cast<int>(bit));
    if (bit % 32 == 31) {
      ASSERT_EQ(link.Receive(m, MonotonicSeconds() + 0.02), ReceiveResult::kTimeout);
    }
  }
  SendRaw(board, Frame(8), link.local());
  ASSERT_EQ(link.Receive(m, MonotonicSeconds() + 1.0), ReceiveResult::kMessage);
  EXPECT_EQ(m.seq, 8u);
  EXPECT_EQ(link.Receive(m, MonotonicSeconds() + 0.05), ReceiveResult::kTimeout);
  EXPECT_EQ(link.counters().datagrams, bits + 1);
  EXPECT_EQ(link.counters().accepted, 1u);
  std::uint64_t rejected = 0;
  for (const std::uint64_t r : link.counters().rejected) rejected += r;
  EXPECT_EQ(rejected, bits);
}

TEST(UdpDeviceLink, IgnoresAFrameFromAnotherSourcePort) {
  UdpSocket board(kAnyLoopback), other(kAnyLoopback);
  ASSERT_NE(board.local().port, other.local().port);
  UdpDeviceLink link(board.local());
  SendRaw(other, Frame(100), link.local());  // well formed, newer, from the wrong port
  wire::Message m;
  EXPECT_EQ(link.Receive(m, MonotonicSeconds() + 0.1), ReceiveResult::kTimeout);
  EXPECT_EQ(link.counters().wrong_source, 1u);
  EXPECT_EQ(link.counters().accepted, 0u);
  SendRaw(board, Frame(3), link.local());
  ASSERT_EQ(link.Receive(m, MonotonicSeconds() + 1.0), ReceiveResult::kMessage);
  EXPECT_EQ(m.seq, 3u);
}

// ControllerLoop on a UdpDeviceLink, against a board socket that answers
// the handshake and then sends a scripted stream one datagram at a time,
// each given 100 ms to be answered.
struct LoopOverUdp {
  LoopOverUdp()
      : board(kAnyLoopback),
        controller(DeriveLumpedConstants(PhysicalParameters{}), NmpcConfig{}),
        link(board.local()) {
    options.decoders = {QuadratureEncoder(4096, 0.03), QuadratureEncoder(4096)};
    options.decoders.pendulum.Reset(0.0);
    options.silence_timeout_s = 1.5;  // longer than the script's quiet stretches
  }
  // Runs the loop in a thread: handshake, ARM, then frames until silent.
  void Start() {
    thread = std::thread([this] {
      ControllerLoop loop(controller, link, options);
      loop.Connect();
      loop.Arm();
      end = loop.Run(sink);
      counters = loop.counters();
    });
    // HELLO -> BOARD_INFO, then wait for the ARM.
    const wire::BoardInfo info{1, 25000, 100000, 4096, 4096, 10000, 10000, 0};
    bool armed = false;
    const double until = MonotonicSeconds() + 5.0;
    while (!armed && MonotonicSeconds() < until) {
      board.WaitReadable(until);
      wire::DatagramBuffer b{};
      Endpoint from;
      while (const auto n = board.ReceiveFrom(b, from)) {
        wire::Message m;
        if (wire::Decode({b.data(), *n}, m) != wire::DecodeStatus::kOk) continue;
        controller_at = from;
        if (std::holds_alternative<wire::Hello>(m.payload)) SendRaw(board, {m.seq, info}, from);
        armed = armed || std::holds_alternative<wire::Arm>(m.payload);
      }
    }
    ASSERT_TRUE(armed);
  }
  // Sends one datagram (from `from`, else the board) and returns the
  // commands answering it within 100 ms, in the order they came.
  std::vector<wire::Command> Step(const wire::Message& m, int flip_bit = -1, UdpSocket* from = nullptr) {
    SendRaw(from != nullptr ? *from : board, m, controller_at, flip_bit);
    std::vector<wire::Command> got;
    for (const wire::Message& r : Collect(board, 0.1)) {
      if (const auto* c = std::get_if<wire::Command>(&r.payload)) got.push_back(*c);
    }
    return got;
  }
  void Join() { thread.join(); }

  UdpSocket board;
  NmpcController controller;
  UdpDeviceLink link;
  ControllerLoopOptions options;
  VectorFrameSink sink;
  Endpoint controller_at;
  std::thread thread;
  LoopEnd end = LoopEnd::kDuration;
  ControllerLoopCounters counters;
};

std::vector<std::uint32_t> Answers(const std::vector<wire::Command>& commands) {
  std::vector<std::uint32_t> v;
  for (const wire::Command& c : commands) v.push_back(c.answers_sensor_seq);
  return v;
}

TEST(ControllerLoopOverUdp, DuplicatedOldCorruptedAndForeignFramesAreNeverAnswered) {
  LoopOverUdp f;
  f.Start();
  UdpSocket other(kAnyLoopback);
  using V = std::vector<std::uint32_t>;
  // Each answer twice: the COMMAND and its copy 2 ms later (the default
  // controller.command_copies), the same datagram.
  EXPECT_EQ(Answers(f.Step(Frame(1))), (V{1, 1}));
  EXPECT_EQ(Answers(f.Step(Frame(2))), (V{2, 2}));
  EXPECT_EQ(Answers(f.Step(Frame(2))), V{});  // a duplicate
  EXPECT_EQ(Answers(f.Step(Frame(1))), V{});  // reordered: older than the newest handled
  EXPECT_EQ(Answers(f.Step(Frame(3), 70)), V{});  // one bit flipped
  EXPECT_EQ(Answers(f.Step(Frame(3), -1, &other)), V{});  // well formed, from another port
  EXPECT_EQ(Answers(f.Step(Frame(5))), (V{5, 5}));  // 3 and 4 count as lost
  f.Join();
  EXPECT_EQ(f.end, LoopEnd::kBoardSilent);
  ASSERT_EQ(f.sink.records.size(), 3u);
  EXPECT_EQ(f.sink.records[0].seq, 1u);
  EXPECT_EQ(f.sink.records[1].seq, 2u);
  EXPECT_EQ(f.sink.records[2].seq, 5u);
  EXPECT_EQ(f.sink.records[2].frames_missed, 2u);
  EXPECT_EQ(f.counters.frames, 3u);
  EXPECT_EQ(f.counters.stale_frames, 2u);
  EXPECT_EQ(f.counters.commands, 3u);
  EXPECT_EQ(f.link.counters().wrong_source, 1u);
  std::uint64_t rejected = 0;
  for (const std::uint64_t r : f.link.counters().rejected) rejected += r;
  EXPECT_EQ(rejected, 1u);
}

// A board of protocol version 1 (its BOARD_INFO built here from version 1's
// byte table: version byte 1, L = 32, the CRC-32C over the rest) answers
// only version-1 HELLOs: the controller's probe. The handshake refuses it,
// naming both versions, and never arms.
TEST(ControllerLoopOverUdp, RefusesABoardOfVersionOneNamingBothVersions) {
  UdpSocket board(kAnyLoopback);
  UdpDeviceLink link(board.local());
  NmpcController controller(DeriveLumpedConstants(PhysicalParameters{}), NmpcConfig{});
  ControllerLoopOptions o;
  o.hello_timeout_s = 0.05;
  ControllerLoop loop(controller, link, o);
  std::atomic<bool> done{false};
  int v2_hellos = 0, probes = 0, arms = 0;
  std::thread v1_board([&] {
    while (!done.load()) {
      if (board.WaitReadable(MonotonicSeconds() + 0.01) != UdpSocket::Wait::kReadable) continue;
      std::array<std::uint8_t, 256> b{};
      Endpoint from;
      while (const auto n = board.ReceiveFrom(b, from)) {
        if (*n < 16) continue;
        std::uint32_t seq = 0;
        for (std::size_t i = 0; i < 4; ++i) seq |= static_cast<std::uint32_t>(b[8 + i]) << (8 * i);
        if (b[4] == 2 && b[5] == 0x02) ++arms;
        if (b[4] == 2 && b[5] == 0x01) ++v2_hellos;
        if (b[4] != 1 || b[5] != 0x01) continue;  // version 1 drops the rest as bad_version
        ++probes;
        std::array<std::uint8_t, 48> info{0x4E, 0x4D, 0x50, 0x43, 1, 0x81, 32, 0};
        for (std::size_t i = 0; i < 4; ++i) info[8 + i] = static_cast<std::uint8_t>(seq >> (8 * i));
        const std::uint32_t fields[8] = {1, 25000, 100000, 4096, 4096, 10000, 10000, 0};
        for (std::size_t f = 0; f < 8; ++f)
          for (std::size_t i = 0; i < 4; ++i) info[12 + 4 * f + i] = static_cast<std::uint8_t>(fields[f] >> (8 * i));
        const std::uint32_t crc = wire::Crc32c({info.data(), 44});
        for (std::size_t i = 0; i < 4; ++i) info[44 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
        board.SendTo({info.data(), info.size()}, from);
      }
    }
  });
  std::string what;
  try {
    loop.Connect();
  } catch (const HandshakeError& e) {
    what = e.what();
  }
  done = true;
  v1_board.join();
  EXPECT_NE(what.find("the board speaks protocol version 1, this controller version 2"), std::string::npos) << what;
  EXPECT_EQ(v2_hellos, 2);
  EXPECT_EQ(probes, 1);
  EXPECT_EQ(arms, 0);
  EXPECT_EQ(link.foreign_version(), 1u);
  EXPECT_EQ(link.counters().rejected[static_cast<size_t>(wire::DecodeStatus::kBadVersion)], 1u);
}

}  // namespace
}  // namespace nmpc
