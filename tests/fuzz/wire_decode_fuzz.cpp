// libFuzzer target for the wire decoder and the board behind it
// (scripts/fuzz.sh builds and runs it with ASan and UBSan).
//
// For any bytes: Decode neither crashes nor reads outside them (the
// sanitizers' part); a datagram it accepts re-encodes to exactly the same
// bytes; and a board that receives the bytes, from its peer or from another
// address, keeps its rules: a non-zero PWM only while ARMED, never above the
// limit, and every datagram accounted for by exactly one counter or an
// accepted message. Over the ticks after it the plan buffer keeps its own:
// every frame valid, the PWM one of the applied plan's entries (0 once it
// has run out) or the earlier command's, and 0 after the watchdog time.

#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "src/board_state.hpp"
#include "src/wire_protocol.hpp"

namespace {

using namespace nmpc;

const wire::BoardInfo kInfo{1, 25000, 100000, 4096, 4096, 10000, 8000, 0};
const Endpoint kPeer{0x7F000001u, 5000};
const Endpoint kStranger{0x7F000002u, 5000};

void Check(bool ok) {
  if (!ok) std::abort();
}

void FeedBoard(std::span<const std::uint8_t> bytes, Endpoint from, const wire::Message* decoded) {
  BoardState board(kInfo);
  board.OnMessage({1, wire::Hello{wire::kVersion, 25000}}, kPeer, 0);
  board.OnMessage({2, wire::Arm{}}, kPeer, 0);
  board.OnMessage({3, wire::SingleCommand(0, -100)}, kPeer, 10);
  const BoardCounters before = board.counters();
  const Disposition d = board.OnDatagram(bytes, from, 20);
  const BoardCounters& after = board.counters();
  const bool accepted = d == Disposition::kArmed || d == Disposition::kApplied || d == Disposition::kDisarmed ||
                        d == Disposition::kInfoRequested;
  const std::uint64_t counted =
      (after.ignored() - before.ignored()) + (after.rejected_total() - before.rejected_total());
  Check(counted == (accepted ? 0u : 1u));
  if (from == kStranger) Check(d != Disposition::kApplied && d != Disposition::kArmed);
  const wire::Command* plan = d == Disposition::kApplied ? std::get_if<wire::Command>(&decoded->payload) : nullptr;
  for (std::uint64_t k = 1; k <= 8; ++k) {
    const wire::Message frame = board.Tick(25000 * k, {});
    const auto& f = std::get<wire::SensorFrame>(frame.payload);
    Check(frame.seq == k - 1 && wire::FieldsValid(frame.payload));
    const std::int64_t pwm = f.pwm_applied;
    Check(pwm >= -std::int64_t{kInfo.pwm_limit} && pwm <= std::int64_t{kInfo.pwm_limit});
    if (board.mode() != BoardMode::kArmed) Check(pwm == 0 && f.applied_command_seq == 0 && f.plan_index == 0);
    if (25000 * k >= 20 + kInfo.watchdog_us) Check(pwm == 0);
    if (plan != nullptr && f.applied_command_seq == decoded->seq) {
      Check(f.plan_index <= plan->plan_length);
      Check(pwm == (f.plan_index < plan->plan_length ? plan->pwm[f.plan_index] : 0));
    } else if (board.mode() == BoardMode::kArmed) {
      // The command of seq 3 (one input, answering frame 0), or none after a re-ARM.
      if (f.applied_command_seq == 0) Check(pwm == 0 && f.plan_index == 0);
      else Check(f.applied_command_seq == 3 && pwm == (f.plan_index == 0 ? -100 : 0));
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  wire::Message message;
  if (wire::Decode(bytes, message) == wire::DecodeStatus::kOk) {
    wire::DatagramBuffer buf{};
    const std::size_t n = wire::Encode(message, buf);
    Check(n == size && std::memcmp(buf.data(), data, size) == 0);
  }
  FeedBoard(bytes, kPeer, &message);
  FeedBoard(bytes, kStranger, &message);
  return 0;
}
