#include "src/wire_protocol.hpp"

#include <limits>
#include <type_traits>

namespace nmpc::wire {
namespace {

// The byte-at-a-time table of the reflected Castagnoli polynomial.
constexpr std::uint32_t kCrc32cPolynomial = 0x82F63B78u;
constexpr std::array<std::uint32_t, 256> MakeCrc32cTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int bit = 0; bit < 8; ++bit) c = (c & 1u) ? (c >> 1) ^ kCrc32cPolynomial : c >> 1;
    table[i] = c;
  }
  return table;
}
constexpr std::array<std::uint32_t, 256> kCrc32cTable = MakeCrc32cTable();

// Little-endian field access at fixed offsets of a span whose size the
// caller has checked.
void Put8(std::span<std::uint8_t> b, std::size_t at, std::uint8_t v) { b[at] = v; }
void Put16(std::span<std::uint8_t> b, std::size_t at, std::uint16_t v) {
  b[at] = static_cast<std::uint8_t>(v);
  b[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
void Put32(std::span<std::uint8_t> b, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void Put64(std::span<std::uint8_t> b, std::size_t at, std::uint64_t v) {
  for (std::size_t i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void PutI32(std::span<std::uint8_t> b, std::size_t at, std::int32_t v) {
  Put32(b, at, static_cast<std::uint32_t>(v));
}
std::uint16_t Get16(std::span<const std::uint8_t> b, std::size_t at) {
  return static_cast<std::uint16_t>(b[at] | (b[at + 1] << 8));
}
std::uint32_t Get32(std::span<const std::uint8_t> b, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(b[at + i]) << (8 * i);
  return v;
}
std::uint64_t Get64(std::span<const std::uint8_t> b, std::size_t at) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(b[at + i]) << (8 * i);
  return v;
}
// Two's complement, as the wire carries it (well defined since C++20).
std::int32_t GetI32(std::span<const std::uint8_t> b, std::size_t at) {
  return static_cast<std::int32_t>(Get32(b, at));
}

// Header offsets.
constexpr std::size_t kMagicAt = 0, kVersionAt = 4, kTypeAt = 5, kLengthAt = 6, kSeqAt = 8;
constexpr std::uint32_t kMaxPwmFullScale = static_cast<std::uint32_t>(std::numeric_limits<std::int32_t>::max());
constexpr std::int32_t kForbiddenPwm = std::numeric_limits<std::int32_t>::min();

// Payload layouts: offsets relative to the payload's first byte (datagram
// offset kHeaderSize). docs/protocol.md has the same tables.
void Write(const Hello& m, std::span<std::uint8_t> p) {
  Put32(p, 0, m.protocol_version);
  Put32(p, 4, m.sample_period_us);
}
void Write(const BoardInfo& m, std::span<std::uint8_t> p) {
  Put32(p, 0, m.firmware_id);
  Put32(p, 4, m.sample_period_us);
  Put32(p, 8, m.watchdog_us);
  Put32(p, 12, m.cart_counts_per_rev);
  Put32(p, 16, m.pendulum_counts_per_rev);
  Put32(p, 20, m.pwm_full_scale);
  Put32(p, 24, m.pwm_limit);
  Put32(p, 28, m.cart_travel_counts);
}
void Write(const Arm&, std::span<std::uint8_t>) {}
void Write(const Disarm&, std::span<std::uint8_t>) {}
void Write(const SensorFrame& m, std::span<std::uint8_t> p) {
  Put32(p, 0, m.applied_command_seq);
  Put64(p, 4, m.board_time_us);
  PutI32(p, 12, m.cart_count);
  PutI32(p, 16, m.pendulum_count);
  PutI32(p, 20, m.pwm_applied);
  Put32(p, 24, m.applied_sensor_seq);
  Put32(p, 28, m.status);
  Put32(p, 32, m.commands_ignored);
  Put32(p, 36, m.packets_rejected);
  Put32(p, 40, m.plan_index);
}
void Write(const Command& m, std::span<std::uint8_t> p) {
  Put32(p, 0, m.answers_sensor_seq);
  Put32(p, 4, m.plan_length);
  for (std::size_t i = 0; i < kMaxPlanInputs; ++i) PutI32(p, 8 + 4 * i, m.pwm[i]);
}

Payload Read(MessageType type, std::span<const std::uint8_t> p) {
  switch (type) {
    case MessageType::kHello:
      return Hello{Get32(p, 0), Get32(p, 4)};
    case MessageType::kBoardInfo:
      return BoardInfo{Get32(p, 0),  Get32(p, 4),  Get32(p, 8),  Get32(p, 12),
                       Get32(p, 16), Get32(p, 20), Get32(p, 24), Get32(p, 28)};
    case MessageType::kArm:
      return Arm{};
    case MessageType::kDisarm:
      return Disarm{};
    case MessageType::kSensorFrame:
      return SensorFrame{Get32(p, 0),  Get64(p, 4),  GetI32(p, 12), GetI32(p, 16), GetI32(p, 20),
                         Get32(p, 24), Get32(p, 28), Get32(p, 32),  Get32(p, 36), Get32(p, 40)};
    case MessageType::kCommand: {
      Command c;
      c.answers_sensor_seq = Get32(p, 0);
      c.plan_length = Get32(p, 4);
      for (std::size_t i = 0; i < kMaxPlanInputs; ++i) c.pwm[i] = GetI32(p, 8 + 4 * i);
      return c;
    }
  }
  return Arm{};  // unreachable: the caller has checked the type
}

bool Valid(const Hello& m) { return m.protocol_version == kVersion && m.sample_period_us > 0; }
bool Valid(const BoardInfo& m) {
  return m.sample_period_us > 0 && m.watchdog_us > 0 && m.cart_counts_per_rev > 0 &&
         m.pendulum_counts_per_rev > 0 && m.pwm_full_scale > 0 && m.pwm_full_scale <= kMaxPwmFullScale &&
         m.pwm_limit > 0 && m.pwm_limit <= m.pwm_full_scale;
}
bool Valid(const Arm&) { return true; }
bool Valid(const Disarm&) { return true; }
bool Valid(const SensorFrame& m) {
  const bool armed = (m.status & kStatusArmed) != 0, tripped = (m.status & kStatusTripped) != 0;
  return (m.status & ~kStatusDefinedBits) == 0 && !(armed && tripped) && m.pwm_applied != kForbiddenPwm &&
         m.plan_index <= kMaxPlanInputs && (m.applied_command_seq != 0 || m.plan_index == 0);
}
bool Valid(const Command& m) {
  if (m.plan_length < 1 || m.plan_length > kMaxPlanInputs) return false;
  for (std::size_t i = 0; i < kMaxPlanInputs; ++i) {
    if (i < m.plan_length ? m.pwm[i] == kForbiddenPwm : m.pwm[i] != 0) return false;
  }
  return true;
}

}  // namespace

MessageType TypeOf(const Payload& payload) {
  return std::visit(
      [](const auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, Hello>) return MessageType::kHello;
        else if constexpr (std::is_same_v<T, BoardInfo>) return MessageType::kBoardInfo;
        else if constexpr (std::is_same_v<T, Arm>) return MessageType::kArm;
        else if constexpr (std::is_same_v<T, Disarm>) return MessageType::kDisarm;
        else if constexpr (std::is_same_v<T, SensorFrame>) return MessageType::kSensorFrame;
        else return MessageType::kCommand;
      },
      payload);
}

std::size_t PayloadSize(MessageType type) {
  switch (type) {
    case MessageType::kHello: return kHelloPayloadSize;
    case MessageType::kBoardInfo: return kBoardInfoPayloadSize;
    case MessageType::kArm: return kArmPayloadSize;
    case MessageType::kDisarm: return kDisarmPayloadSize;
    case MessageType::kSensorFrame: return kSensorFramePayloadSize;
    case MessageType::kCommand: return kCommandPayloadSize;
  }
  return 0;
}

bool IsKnownType(std::uint8_t type) {
  switch (static_cast<MessageType>(type)) {
    case MessageType::kHello:
    case MessageType::kBoardInfo:
    case MessageType::kArm:
    case MessageType::kDisarm:
    case MessageType::kSensorFrame:
    case MessageType::kCommand:
      return true;
  }
  return false;
}

const char* TypeName(MessageType type) {
  switch (type) {
    case MessageType::kHello: return "HELLO";
    case MessageType::kBoardInfo: return "BOARD_INFO";
    case MessageType::kArm: return "ARM";
    case MessageType::kDisarm: return "DISARM";
    case MessageType::kSensorFrame: return "SENSOR_FRAME";
    case MessageType::kCommand: return "COMMAND";
  }
  return "unknown";
}

const char* StatusName(DecodeStatus status) {
  switch (status) {
    case DecodeStatus::kOk: return "ok";
    case DecodeStatus::kTooShort: return "too_short";
    case DecodeStatus::kBadMagic: return "bad_magic";
    case DecodeStatus::kBadVersion: return "bad_version";
    case DecodeStatus::kUnknownType: return "unknown_type";
    case DecodeStatus::kBadLength: return "bad_length";
    case DecodeStatus::kSizeMismatch: return "size_mismatch";
    case DecodeStatus::kBadCrc: return "bad_crc";
    case DecodeStatus::kBadField: return "bad_field";
  }
  return "unknown";
}

std::uint32_t Crc32c(std::span<const std::uint8_t> bytes) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (const std::uint8_t b : bytes) c = kCrc32cTable[(c ^ b) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

bool FieldsValid(const Payload& payload) {
  return std::visit([](const auto& m) { return Valid(m); }, payload);
}

std::size_t Encode(const Message& message, std::span<std::uint8_t> out) {
  const MessageType type = TypeOf(message.payload);
  const std::size_t payload_size = PayloadSize(type);
  const std::size_t size = kHeaderSize + payload_size + kTrailerSize;
  if (out.size() < size || !FieldsValid(message.payload)) return 0;
  const std::span<std::uint8_t> d = out.first(size);
  Put32(d, kMagicAt, kMagic);
  Put8(d, kVersionAt, kVersion);
  Put8(d, kTypeAt, static_cast<std::uint8_t>(type));
  Put16(d, kLengthAt, static_cast<std::uint16_t>(payload_size));
  Put32(d, kSeqAt, message.seq);
  std::visit([&](const auto& m) { Write(m, d.subspan(kHeaderSize, payload_size)); }, message.payload);
  Put32(d, kHeaderSize + payload_size, Crc32c(d.first(kHeaderSize + payload_size)));
  return size;
}

DecodeStatus Decode(std::span<const std::uint8_t> d, Message& out) {
  // Header rules first, each reading only bytes the size check has covered.
  if (d.size() < kMinDatagramSize) return DecodeStatus::kTooShort;
  if (Get32(d, kMagicAt) != kMagic) return DecodeStatus::kBadMagic;
  if (d[kVersionAt] != kVersion) return DecodeStatus::kBadVersion;
  if (!IsKnownType(d[kTypeAt])) return DecodeStatus::kUnknownType;
  const auto type = static_cast<MessageType>(d[kTypeAt]);
  const std::size_t payload_size = PayloadSize(type);
  if (Get16(d, kLengthAt) != payload_size) return DecodeStatus::kBadLength;
  if (d.size() != kHeaderSize + payload_size + kTrailerSize) return DecodeStatus::kSizeMismatch;
  // Integrity, then the fields' own rules.
  const std::size_t covered = kHeaderSize + payload_size;
  if (Get32(d, covered) != Crc32c(d.first(covered))) return DecodeStatus::kBadCrc;
  const Payload payload = Read(type, d.subspan(kHeaderSize, payload_size));
  if (!FieldsValid(payload)) return DecodeStatus::kBadField;
  out.seq = Get32(d, kSeqAt);
  out.payload = payload;
  return DecodeStatus::kOk;
}

std::size_t EncodeVersionProbe(std::uint32_t seq, std::uint32_t sample_period_us, std::span<std::uint8_t> out) {
  // Version 1's HELLO: the same header and payload layout as this version's.
  constexpr std::size_t kSize = kHeaderSize + kHelloPayloadSize + kTrailerSize;
  if (out.size() < kSize || sample_period_us == 0) return 0;
  const std::span<std::uint8_t> d = out.first(kSize);
  Put32(d, kMagicAt, kMagic);
  Put8(d, kVersionAt, kPreviousVersion);
  Put8(d, kTypeAt, static_cast<std::uint8_t>(MessageType::kHello));
  Put16(d, kLengthAt, static_cast<std::uint16_t>(kHelloPayloadSize));
  Put32(d, kSeqAt, seq);
  Write(Hello{kPreviousVersion, sample_period_us}, d.subspan(kHeaderSize, kHelloPayloadSize));
  Put32(d, kHeaderSize + kHelloPayloadSize, Crc32c(d.first(kHeaderSize + kHelloPayloadSize)));
  return kSize;
}

std::uint8_t ForeignBoardVersion(std::span<const std::uint8_t> d) {
  if (d.size() < kMinDatagramSize || Get32(d, kMagicAt) != kMagic || d[kVersionAt] == kVersion) return 0;
  if ((d[kTypeAt] & 0x80u) == 0) return 0;
  const std::size_t covered = d.size() - kTrailerSize;
  if (Get32(d, covered) != Crc32c(d.first(covered))) return 0;
  return d[kVersionAt];
}

}  // namespace nmpc::wire
