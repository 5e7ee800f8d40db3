// docs/protocol.md's worked examples against the real codec and board
// rules: every datagram the document prints is parsed from the document
// itself, must decode and re-encode to the same bytes (its CRC included),
// and the SENSOR_FRAMEs 40-42 must be exactly what BoardState sends when
// it is driven through the schedule the captions describe. An edit of the
// example that breaks a rule of the protocol fails here.

#include <gtest/gtest.h>

#include <cctype>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "src/board_state.hpp"
#include "src/wire_protocol.hpp"

namespace nmpc {
namespace {

// One worked example: its caption (the text lines before its bytes, joined
// by spaces) and its bytes.
struct Example {
  std::string caption;
  std::vector<std::uint8_t> bytes;
};

// A line of the form "  4E 4D ...": two spaces, then bytes in hex.
bool ParseHexLine(const std::string& line, std::vector<std::uint8_t>* out) {
  if (line.rfind("  ", 0) != 0) return false;
  std::istringstream in(line);
  std::string token;
  std::vector<std::uint8_t> bytes;
  while (in >> token) {
    if (token.size() != 2 || !std::isxdigit(static_cast<unsigned char>(token[0])) ||
        !std::isxdigit(static_cast<unsigned char>(token[1])))
      return false;
    bytes.push_back(static_cast<std::uint8_t>(std::stoul(token, nullptr, 16)));
  }
  if (bytes.empty()) return false;
  out->insert(out->end(), bytes.begin(), bytes.end());
  return true;
}

// The code block under "### Worked examples".
std::vector<Example> WorkedExamples() {
  std::ifstream file("docs/protocol.md");
  EXPECT_TRUE(file) << "docs/protocol.md not found (the test runs in the source directory)";
  std::string line;
  bool in_section = false, in_block = false;
  std::vector<Example> examples;
  Example current;
  while (std::getline(file, line)) {
    if (!in_section) {
      in_section = line == "### Worked examples";
      continue;
    }
    if (line.rfind("```", 0) == 0) {
      if (in_block) break;
      in_block = true;
      continue;
    }
    if (!in_block) continue;
    std::vector<std::uint8_t> bytes;
    if (ParseHexLine(line, &bytes)) {
      current.bytes.insert(current.bytes.end(), bytes.begin(), bytes.end());
      continue;
    }
    if (!current.bytes.empty()) {
      examples.push_back(current);
      current = Example{};
    }
    current.caption += (current.caption.empty() ? "" : " ") + line;
  }
  if (!current.bytes.empty()) examples.push_back(current);
  return examples;
}

// The example whose caption starts with `prefix`; fails the test when
// there is not exactly one.
Example Find(const std::vector<Example>& examples, const std::string& prefix) {
  const Example* found = nullptr;
  int n = 0;
  for (const Example& e : examples) {
    if (e.caption.rfind(prefix, 0) == 0) {
      found = &e;
      ++n;
    }
  }
  EXPECT_EQ(n, 1) << "examples whose caption starts with '" << prefix << "'";
  return found != nullptr ? *found : Example{};
}

std::vector<std::uint8_t> Encoded(const wire::Message& m) {
  wire::DatagramBuffer buffer{};
  const std::size_t n = wire::Encode(m, buffer);
  return {buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n)};
}

TEST(ProtocolDoc, EveryWorkedExampleDecodesAndReencodesToItsBytes) {
  const std::vector<Example> examples = WorkedExamples();
  ASSERT_GE(examples.size(), 7u);
  for (const Example& e : examples) {
    SCOPED_TRACE(e.caption);
    if (e.caption.rfind("The handshake's probe", 0) == 0) {
      // A version-1 HELLO: this version's decoder refuses it by its version
      // byte, and the probe's encoder writes exactly these bytes.
      wire::Message m;
      EXPECT_EQ(wire::Decode(e.bytes, m), wire::DecodeStatus::kBadVersion);
      wire::DatagramBuffer buffer{};
      const std::size_t n = wire::EncodeVersionProbe(2, 25000, buffer);
      EXPECT_EQ(std::vector<std::uint8_t>(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(n)), e.bytes);
      continue;
    }
    wire::Message m;
    ASSERT_EQ(wire::Decode(e.bytes, m), wire::DecodeStatus::kOk);
    EXPECT_EQ(Encoded(m), e.bytes);
  }
}

// The captions' schedule, run through the board's state machine: HELLO 1
// and ARM 2 open the session, COMMAND 3 answers frame 39 with PWM 500, the
// document's COMMAND 4 answers frame 40 and arrives before tick 41, the
// answer to frame 41 is lost. Frames 40, 41 and 42 are then the board's.
TEST(ProtocolDoc, TheFramesAreWhatTheBoardSendsForTheSchedule) {
  const std::vector<Example> examples = WorkedExamples();
  const Example hello = Find(examples, "HELLO, seq 1");
  const Example arm = Find(examples, "ARM, seq 2");
  const Example command4 = Find(examples, "COMMAND, seq 4");
  const Example frame40 = Find(examples, "SENSOR_FRAME k = 40");
  const Example frame41 = Find(examples, "SENSOR_FRAME k = 41");
  const Example frame42 = Find(examples, "SENSOR_FRAME k = 42");

  constexpr std::uint64_t kPeriodUs = 25000;
  BoardState board(wire::BoardInfo{0x10, kPeriodUs, 100000, 4096, 4096, 32767, 32767, 0});
  const Endpoint controller{0x0A000001u, 5000};
  ASSERT_EQ(board.OnDatagram(hello.bytes, controller, 0), Disposition::kInfoRequested);
  const BoardInputs at_rest;
  for (std::uint64_t k = 0; k < 39; ++k) board.Tick(k * kPeriodUs, at_rest);
  ASSERT_EQ(board.OnDatagram(arm.bytes, controller, 970000), Disposition::kArmed);
  board.Tick(39 * kPeriodUs, at_rest);
  ASSERT_EQ(board.OnMessage(wire::Message{3, wire::SingleCommand(39, 500)}, controller, 980000),
            Disposition::kApplied);

  auto inputs = [](std::int32_t cart, std::int32_t pendulum) {
    BoardInputs in;
    in.cart_count = cart;
    in.pendulum_count = pendulum;
    return in;
  };
  EXPECT_EQ(Encoded(board.Tick(40 * kPeriodUs, inputs(-1200, 2048))), frame40.bytes);
  ASSERT_EQ(board.OnDatagram(command4.bytes, controller, 1005000), Disposition::kApplied);
  EXPECT_EQ(Encoded(board.Tick(41 * kPeriodUs, inputs(-1195, 2044))), frame41.bytes);
  // No answer to frame 41: at tick 42 the plan of COMMAND 4 moves to entry 2.
  EXPECT_EQ(Encoded(board.Tick(42 * kPeriodUs, inputs(-1190, 2040))), frame42.bytes);
}

}  // namespace
}  // namespace nmpc
