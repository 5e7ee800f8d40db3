#pragma once
// The wire protocol between the controller and the board, version 2
// (docs/protocol.md is the specification; this file is its C++ form).
//
// One message a UDP datagram, little-endian, fixed-size layouts, integers
// only. Every datagram is a 12-byte header, a payload whose size the message
// type fixes, and a CRC-32C trailer over everything before it:
//
//   magic u32 | version u8 | type u8 | payload_length u16 | seq u32 | payload | crc32c u32
//
// Encode writes into the caller's buffer and Decode reads from the caller's
// bytes: neither allocates, throws, nor touches a byte outside the span it
// is given. Decode names the first rule a datagram breaks.
//
// Depends on the standard library only, so that a board emulator, the
// controller program and a fuzzer can all link it.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <variant>

namespace nmpc::wire {

// ASCII "NMPC" in the datagram's first four bytes (4E 4D 50 43).
inline constexpr std::uint32_t kMagic = 0x43504D4Eu;
inline constexpr std::uint8_t kVersion = 2;
// The version before this one: the handshake sends one HELLO of it as a
// probe, so that a board that speaks only it answers and can be refused by
// name (EncodeVersionProbe, ForeignBoardVersion).
inline constexpr std::uint8_t kPreviousVersion = 1;
// The most inputs a COMMAND's plan carries; the layout always has room for
// this many (the unused entries are 0).
inline constexpr std::size_t kMaxPlanInputs = 16;
inline constexpr std::size_t kHeaderSize = 12;
inline constexpr std::size_t kTrailerSize = 4;

enum class MessageType : std::uint8_t {
  // controller -> board (bit 7 clear)
  kHello = 0x01,
  kArm = 0x02,
  kDisarm = 0x03,
  kCommand = 0x04,
  // board -> controller (bit 7 set)
  kBoardInfo = 0x81,
  kSensorFrame = 0x82,
};

// Status bits of a SENSOR_FRAME. The other bits are zero in version 2.
inline constexpr std::uint32_t kStatusArmed = 1u << 0;
inline constexpr std::uint32_t kStatusTripped = 1u << 1;
inline constexpr std::uint32_t kStatusLeftEndSwitch = 1u << 2;
inline constexpr std::uint32_t kStatusRightEndSwitch = 1u << 3;
inline constexpr std::uint32_t kStatusFault = 1u << 4;
inline constexpr std::uint32_t kStatusDefinedBits = 0x1Fu;

// HELLO (controller -> board): asks for BOARD_INFO.
struct Hello {
  std::uint32_t protocol_version = kVersion;  // equal to the header's version
  std::uint32_t sample_period_us = 0;         // the period the controller expects, > 0
  bool operator==(const Hello&) const = default;
};

// BOARD_INFO (board -> controller): the reply to a HELLO; its header seq
// echoes the HELLO's.
struct BoardInfo {
  std::uint32_t firmware_id = 0;              // opaque to the protocol
  std::uint32_t sample_period_us = 0;         // > 0
  std::uint32_t watchdog_us = 0;              // > 0
  std::uint32_t cart_counts_per_rev = 0;      // > 0, quadrature counts per revolution of the encoder
  std::uint32_t pendulum_counts_per_rev = 0;  // > 0
  std::uint32_t pwm_full_scale = 0;           // the COMMAND value for 100 % duty, 1 .. 2^31-1
  std::uint32_t pwm_limit = 0;                // the largest |PWM| the board applies, 1 .. full scale
  std::uint32_t cart_travel_counts = 0;       // cart counts between the end switches, 0 = unknown
  bool operator==(const BoardInfo&) const = default;
};

// ARM and DISARM (controller -> board): no payload.
struct Arm {
  bool operator==(const Arm&) const = default;
};
struct Disarm {
  bool operator==(const Disarm&) const = default;
};

// SENSOR_FRAME (board -> controller), every tick k; its header seq is k.
struct SensorFrame {
  std::uint32_t applied_command_seq = 0;  // header seq of the COMMAND whose PWM is in force, 0 = none
  std::uint64_t board_time_us = 0;        // the tick's time on the board's clock
  std::int32_t cart_count = 0;
  std::int32_t pendulum_count = 0;
  std::int32_t pwm_applied = 0;           // what the motor gets, in units of pwm_full_scale
  std::uint32_t applied_sensor_seq = 0;   // the frame that COMMAND answered, 0 = none
  std::uint32_t status = 0;               // kStatus* bits
  std::uint32_t commands_ignored = 0;     // saturating count since power-up
  std::uint32_t packets_rejected = 0;     // saturating count since power-up
  // The entry of that COMMAND's plan in force, 0 .. plan_length - 1, or
  // plan_length once the plan has run out (PWM 0); 0 when none is in force.
  std::uint32_t plan_index = 0;
  bool operator==(const SensorFrame&) const = default;
};

// COMMAND (controller -> board): the answer to one SENSOR_FRAME, with the
// next inputs of the plan it came from. pwm[0] applies when it arrives;
// pwm[i] (i >= 2) at tick answers_sensor_seq + i when no newer COMMAND has
// arrived by then (docs/protocol.md, "The plan buffer").
struct Command {
  std::uint32_t answers_sensor_seq = 0;  // the SENSOR_FRAME's seq
  // Signed, in units of pwm_full_scale; never INT32_MIN; 0 from
  // plan_length on.
  std::array<std::int32_t, kMaxPlanInputs> pwm{};
  std::uint32_t plan_length = 1;  // K, 1 .. kMaxPlanInputs
  bool operator==(const Command&) const = default;
};

// A COMMAND of one input (a plan of length 1).
inline Command SingleCommand(std::uint32_t answers_sensor_seq, std::int32_t pwm) {
  Command c;
  c.answers_sensor_seq = answers_sensor_seq;
  c.pwm[0] = pwm;
  return c;
}

using Payload = std::variant<Hello, BoardInfo, Arm, Disarm, SensorFrame, Command>;

struct Message {
  std::uint32_t seq = 0;
  Payload payload;
  bool operator==(const Message&) const = default;
};

// Payload sizes, fixed by the type.
inline constexpr std::size_t kHelloPayloadSize = 8;
inline constexpr std::size_t kBoardInfoPayloadSize = 32;
inline constexpr std::size_t kArmPayloadSize = 0;
inline constexpr std::size_t kDisarmPayloadSize = 0;
inline constexpr std::size_t kSensorFramePayloadSize = 44;
inline constexpr std::size_t kCommandPayloadSize = 8 + 4 * kMaxPlanInputs;  // 72
inline constexpr std::size_t kMaxPayloadSize = kCommandPayloadSize;
inline constexpr std::size_t kMinDatagramSize = kHeaderSize + kTrailerSize;
inline constexpr std::size_t kMaxDatagramSize = kHeaderSize + kMaxPayloadSize + kTrailerSize;
using DatagramBuffer = std::array<std::uint8_t, kMaxDatagramSize>;

MessageType TypeOf(const Payload& payload);
// The payload size of a type; 0 for ARM and DISARM.
std::size_t PayloadSize(MessageType type);
// Whether the value names a message type of this version.
bool IsKnownType(std::uint8_t type);
// The whole datagram's size for a message of this type.
inline std::size_t DatagramSize(MessageType type) {
  return kHeaderSize + PayloadSize(type) + kTrailerSize;
}
const char* TypeName(MessageType type);

// Why Decode rejected a datagram, in the order it checks.
enum class DecodeStatus : std::uint8_t {
  kOk = 0,
  kTooShort,      // fewer bytes than a header and a trailer
  kBadMagic,      // bytes 0-3 are not "NMPC"
  kBadVersion,    // byte 4 is not kVersion
  kUnknownType,   // byte 5 names no message type
  kBadLength,     // the payload_length field is not the type's payload size
  kSizeMismatch,  // the datagram is not header + payload_length + trailer bytes long
  kBadCrc,        // the trailer is not the CRC-32C of the bytes before it
  kBadField,      // a field breaks its rule (see the structs above)
};
inline constexpr std::size_t kDecodeStatusCount = 9;
const char* StatusName(DecodeStatus status);

// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78, initial value and
// final xor 0xFFFFFFFF). Crc32c("123456789") == 0xE3069283.
std::uint32_t Crc32c(std::span<const std::uint8_t> bytes);

// Whether every field of the payload keeps its rule: what Encode requires
// and Decode checks after the CRC.
bool FieldsValid(const Payload& payload);

// Writes the datagram for `message` at the start of `out` and returns its
// size, or 0 (writing nothing) when `out` is too small or a field breaks its
// rule. A buffer of kMaxDatagramSize bytes holds any message.
std::size_t Encode(const Message& message, std::span<std::uint8_t> out);

// Reads one datagram. On kOk, `out` holds the message; otherwise `out` is
// left as it was.
DecodeStatus Decode(std::span<const std::uint8_t> datagram, Message& out);

// The handshake's probe: a HELLO of kPreviousVersion (its header with
// version byte 1, and protocol_version 1), which a board of that version
// answers with its BOARD_INFO. Returns its size (24), or 0 when `out` is too
// small or the period is 0.
std::size_t EncodeVersionProbe(std::uint32_t seq, std::uint32_t sample_period_us, std::span<std::uint8_t> out);

// The version byte of a board's datagram of another protocol version, as
// far as this version can check one without knowing its layout: at least a
// header and a trailer, the magic, a version other than kVersion, bit 7 of
// the type set (a board's message), and the last four bytes the CRC-32C of
// the others. 0 for anything else.
std::uint8_t ForeignBoardVersion(std::span<const std::uint8_t> datagram);

}  // namespace nmpc::wire
