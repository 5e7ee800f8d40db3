// The codec against the spec (docs/protocol.md): a reference encoder built
// here from the spec's byte tables, a bitwise CRC-32C, every single-bit flip,
// truncation, wrong length, version, magic and field of every message type,
// the previous version's probe and its recognition, and a counting operator
// new (decoding allocates nothing).

#include "src/wire_protocol.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "tests/src/allocation_counter.hpp"

namespace nmpc::wire {
namespace {

using Bytes = std::vector<std::uint8_t>;

// CRC-32C one bit at a time, straight from the definition (reflected
// polynomial 0x82F63B78): independent of the library's table.
std::uint32_t BitwiseCrc32c(const std::uint8_t* data, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= data[i];
    for (int bit = 0; bit < 8; ++bit) c = (c >> 1) ^ (0x82F63B78u & (0u - (c & 1u)));
  }
  return ~c;
}

// The spec's tables as data: each field's datagram offset, size and value.
struct Field {
  std::size_t offset;
  std::size_t size;
  std::uint64_t value;
};

void Store(Bytes& b, const Field& f) {
  if (b.size() < f.offset + f.size) b.resize(f.offset + f.size);
  for (std::size_t i = 0; i < f.size; ++i) b[f.offset + i] = static_cast<std::uint8_t>(f.value >> (8 * i));
}

std::uint64_t U(std::int32_t v) { return static_cast<std::uint32_t>(v); }

// The datagram the spec's byte tables give for `m`, with the trailer
// computed by the bitwise CRC.
Bytes ReferenceDatagram(const Message& m) {
  std::uint8_t type = 0;
  std::vector<Field> payload;
  if (const auto* h = std::get_if<Hello>(&m.payload)) {
    type = 0x01;
    payload = {{12, 4, h->protocol_version}, {16, 4, h->sample_period_us}};
  } else if (const auto* i = std::get_if<BoardInfo>(&m.payload)) {
    type = 0x81;
    payload = {{12, 4, i->firmware_id},         {16, 4, i->sample_period_us},
               {20, 4, i->watchdog_us},         {24, 4, i->cart_counts_per_rev},
               {28, 4, i->pendulum_counts_per_rev}, {32, 4, i->pwm_full_scale},
               {36, 4, i->pwm_limit},           {40, 4, i->cart_travel_counts}};
  } else if (std::holds_alternative<Arm>(m.payload)) {
    type = 0x02;
  } else if (std::holds_alternative<Disarm>(m.payload)) {
    type = 0x03;
  } else if (const auto* f = std::get_if<SensorFrame>(&m.payload)) {
    type = 0x82;
    payload = {{12, 4, f->applied_command_seq}, {16, 8, f->board_time_us},   {24, 4, U(f->cart_count)},
               {28, 4, U(f->pendulum_count)},   {32, 4, U(f->pwm_applied)},  {36, 4, f->applied_sensor_seq},
               {40, 4, f->status},              {44, 4, f->commands_ignored}, {48, 4, f->packets_rejected},
               {52, 4, f->plan_index}};
  } else if (const auto* c = std::get_if<Command>(&m.payload)) {
    type = 0x04;
    payload = {{12, 4, c->answers_sensor_seq}, {16, 4, c->plan_length}};
    for (std::size_t e = 0; e < 16; ++e) payload.push_back({20 + 4 * e, 4, U(c->pwm[e])});
  }
  std::size_t payload_size = 0;
  for (const Field& f : payload) payload_size += f.size;
  Bytes b;
  Store(b, {0, 1, 'N'});
  Store(b, {1, 1, 'M'});
  Store(b, {2, 1, 'P'});
  Store(b, {3, 1, 'C'});
  Store(b, {4, 1, 2});
  Store(b, {5, 1, type});
  Store(b, {6, 2, payload_size});
  Store(b, {8, 4, m.seq});
  for (const Field& f : payload) Store(b, f);
  EXPECT_EQ(b.size(), 12 + payload_size) << "the spec's table leaves a gap";
  Store(b, {b.size(), 4, BitwiseCrc32c(b.data(), b.size())});
  return b;
}

// A plan of `length` inputs, each distinct, the rest 0.
Command Plan(std::uint32_t answers, std::uint32_t length, std::int32_t first) {
  Command c;
  c.answers_sensor_seq = answers;
  c.plan_length = length;
  for (std::uint32_t i = 0; i < length; ++i) c.pwm[i] = first + 37 * static_cast<std::int32_t>(i);
  return c;
}

// One message of each type, every field non-zero and distinct.
std::vector<Message> Examples() {
  return {
      {7, Hello{2, 25000}},
      {7, BoardInfo{0xF1F2F3F4u, 25000, 100000, 4096, 8192, 10000, 8000, 123456}},
      {8, Arm{}},
      {0xFFFFFFF0u, Disarm{}},
      {41, SensorFrame{9, 0x0102030405060708ull, -123456, 98765, -7999, 40,
                       kStatusArmed | kStatusLeftEndSwitch | kStatusFault, 3, 0xFFFFFFFFu, 5}},
      {9, Plan(40, 16, -7999)},
  };
}

// A valid message of every type with random fields.
std::vector<Message> RandomMessages(std::mt19937_64& rng) {
  auto u32 = [&] { return static_cast<std::uint32_t>(rng()); };
  auto pos = [&] { return u32() | 1u; };
  auto i32 = [&] {
    const std::int32_t v = static_cast<std::int32_t>(u32());
    return v == std::numeric_limits<std::int32_t>::min() ? 0 : v;
  };
  const std::uint32_t full = (u32() & 0x7FFFFFFFu) | 1u;
  const std::uint32_t limit = 1 + u32() % full;
  std::uint32_t status = u32() & kStatusDefinedBits;
  if ((status & kStatusArmed) && (status & kStatusTripped)) status &= ~kStatusTripped;
  Command random_plan;
  random_plan.answers_sensor_seq = u32();
  random_plan.plan_length = 1 + u32() % 16;
  for (std::uint32_t i = 0; i < random_plan.plan_length; ++i) random_plan.pwm[i] = i32();
  return {
      {u32(), Hello{2, pos()}},
      {u32(), BoardInfo{u32(), pos(), pos(), pos(), pos(), full, limit, u32()}},
      {u32(), Arm{}},
      {u32(), Disarm{}},
      {u32(), SensorFrame{pos(), rng(), i32(), i32(), i32(), u32(), status, u32(), u32(),
                          static_cast<std::uint32_t>(rng() % 17)}},
      {u32(), random_plan},
  };
}

Bytes Encoded(const Message& m) {
  DatagramBuffer buf{};
  const std::size_t n = Encode(m, buf);
  EXPECT_GT(n, 0u);
  return Bytes(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
}

// Rewrites the trailer so that only the deliberate fault remains.
void Reseal(Bytes& b) {
  const std::uint32_t crc = BitwiseCrc32c(b.data(), b.size() - 4);
  for (std::size_t i = 0; i < 4; ++i) b[b.size() - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
}

DecodeStatus DecodeStatusOf(const Bytes& b) {
  Message m;
  return Decode(b, m);
}

std::string Name(const Message& m) { return TypeName(TypeOf(m.payload)); }

TEST(Crc32c, MatchesTheCheckValue) {
  const char* check = "123456789";
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(check), 9);
  EXPECT_EQ(Crc32c(bytes), 0xE3069283u);
  EXPECT_EQ(BitwiseCrc32c(bytes.data(), bytes.size()), 0xE3069283u);
  EXPECT_EQ(Crc32c({}), 0u);
}

TEST(Crc32c, TableMatchesBitwiseOnRandomData) {
  std::mt19937_64 rng(15);
  for (int trial = 0; trial < 2000; ++trial) {
    Bytes b(static_cast<std::size_t>(rng() % 300));
    for (auto& x : b) x = static_cast<std::uint8_t>(rng());
    ASSERT_EQ(Crc32c(b), BitwiseCrc32c(b.data(), b.size())) << "length " << b.size();
  }
}

TEST(WireProtocol, EncodesTheSpecsByteTables) {
  std::mt19937_64 rng(21);
  std::vector<Message> all = Examples();
  for (int trial = 0; trial < 200; ++trial) {
    for (const Message& m : RandomMessages(rng)) all.push_back(m);
  }
  for (const Message& m : all) {
    const Bytes ref = ReferenceDatagram(m);
    EXPECT_EQ(Encoded(m), ref) << Name(m);
    EXPECT_EQ(ref.size(), DatagramSize(TypeOf(m.payload))) << Name(m);
  }
}

TEST(WireProtocol, DatagramSizesAreTheSpecs) {
  EXPECT_EQ(DatagramSize(MessageType::kHello), 24u);
  EXPECT_EQ(DatagramSize(MessageType::kBoardInfo), 48u);
  EXPECT_EQ(DatagramSize(MessageType::kArm), 16u);
  EXPECT_EQ(DatagramSize(MessageType::kDisarm), 16u);
  EXPECT_EQ(DatagramSize(MessageType::kSensorFrame), 60u);
  EXPECT_EQ(DatagramSize(MessageType::kCommand), 88u);
  EXPECT_EQ(kMaxDatagramSize, 88u);
}

TEST(WireProtocol, RoundTripsEveryMessageType) {
  std::mt19937_64 rng(1);
  std::vector<Message> all = Examples();
  for (int trial = 0; trial < 500; ++trial) {
    for (const Message& m : RandomMessages(rng)) all.push_back(m);
  }
  // Extremes of every signed field.
  const std::int32_t lo = std::numeric_limits<std::int32_t>::min() + 1;
  const std::int32_t hi = std::numeric_limits<std::int32_t>::max();
  all.push_back({0, SensorFrame{0, 0, lo, hi, lo, 0, 0, 0, 0, 0}});
  all.push_back({0xFFFFFFFFu, SensorFrame{0xFFFFFFFFu, ~0ull, hi, lo, hi, ~0u, kStatusTripped, ~0u, ~0u, 16}});
  all.push_back({0, SingleCommand(0, lo)});
  all.push_back({0, SingleCommand(0, hi)});
  Command extremes = Plan(0xFFFFFFFFu, 16, 0);
  for (std::size_t i = 0; i < 16; ++i) extremes.pwm[i] = i % 2 == 0 ? lo : hi;
  all.push_back({1, extremes});
  for (const Message& m : all) {
    const Bytes b = Encoded(m);
    Message back;
    ASSERT_EQ(Decode(b, back), DecodeStatus::kOk) << Name(m);
    EXPECT_EQ(back, m) << Name(m);
  }
}

TEST(WireProtocol, RejectsEverySingleBitFlip) {
  std::mt19937_64 rng(2);
  std::vector<Message> all = Examples();
  for (int trial = 0; trial < 20; ++trial) {
    for (const Message& m : RandomMessages(rng)) all.push_back(m);
  }
  for (const Message& m : all) {
    const Bytes good = Encoded(m);
    for (std::size_t bit = 0; bit < 8 * good.size(); ++bit) {
      Bytes b = good;
      b[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
      const Message sentinel{12345, SingleCommand(1, 2)};
      Message out = sentinel;
      const DecodeStatus s = Decode(b, out);
      ASSERT_NE(s, DecodeStatus::kOk) << Name(m) << " bit " << bit;
      EXPECT_EQ(out, sentinel) << "a rejected datagram wrote the output";
      // The first rule broken is the one named.
      const std::size_t byte = bit / 8;
      if (byte < 4) EXPECT_EQ(s, DecodeStatus::kBadMagic) << bit;
      else if (byte == 4) EXPECT_EQ(s, DecodeStatus::kBadVersion) << bit;
      else if (byte == 5) EXPECT_TRUE(s == DecodeStatus::kUnknownType || s == DecodeStatus::kBadLength ||
                                      s == DecodeStatus::kBadCrc) << bit << " " << StatusName(s);
      else if (byte < 8) EXPECT_EQ(s, DecodeStatus::kBadLength) << bit;
      else EXPECT_EQ(s, DecodeStatus::kBadCrc) << bit;
    }
  }
}

TEST(WireProtocol, RejectsEveryTruncationAndExtension) {
  for (const Message& m : Examples()) {
    const Bytes good = Encoded(m);
    for (std::size_t n = 0; n < good.size(); ++n) {
      const Bytes b(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n));
      EXPECT_EQ(DecodeStatusOf(b), n < kMinDatagramSize ? DecodeStatus::kTooShort : DecodeStatus::kSizeMismatch)
          << Name(m) << " cut to " << n;
    }
    for (std::size_t extra = 1; extra <= 8; ++extra) {
      Bytes b = good;
      b.resize(good.size() + extra, 0);
      EXPECT_EQ(DecodeStatusOf(b), DecodeStatus::kSizeMismatch) << Name(m) << " + " << extra;
    }
    // Two messages in one datagram are not one message.
    Bytes two = good;
    two.insert(two.end(), good.begin(), good.end());
    EXPECT_EQ(DecodeStatusOf(two), DecodeStatus::kSizeMismatch) << Name(m);
  }
}

TEST(WireProtocol, RejectsEveryWrongLengthField) {
  for (const Message& m : Examples()) {
    const Bytes good = Encoded(m);
    const std::size_t right = good.size() - kHeaderSize - kTrailerSize;
    for (std::uint32_t len = 0; len <= 0xFFFF; ++len) {
      if (len == right) continue;
      Bytes b = good;
      b[6] = static_cast<std::uint8_t>(len);
      b[7] = static_cast<std::uint8_t>(len >> 8);
      Reseal(b);
      ASSERT_EQ(DecodeStatusOf(b), DecodeStatus::kBadLength) << Name(m) << " length " << len;
    }
    // A datagram sized to a wrong length field is still refused by that field.
    Bytes longer = good;
    longer.insert(longer.end() - 4, 4, 0);
    longer[6] = static_cast<std::uint8_t>(right + 4);
    Reseal(longer);
    EXPECT_EQ(DecodeStatusOf(longer), DecodeStatus::kBadLength) << Name(m);
  }
}

TEST(WireProtocol, RejectsEveryOtherVersionMagicAndType) {
  for (const Message& m : Examples()) {
    const Bytes good = Encoded(m);
    for (int v = 0; v < 256; ++v) {
      if (v == kVersion) continue;
      Bytes b = good;
      b[4] = static_cast<std::uint8_t>(v);
      Reseal(b);
      EXPECT_EQ(DecodeStatusOf(b), DecodeStatus::kBadVersion) << Name(m) << " version " << v;
    }
    for (const std::uint32_t magic : {0u, 0x4E4D5043u, 0x43504D4Fu, 0xC3504D4Eu, 0xFFFFFFFFu}) {
      Bytes b = good;
      for (std::size_t i = 0; i < 4; ++i) b[i] = static_cast<std::uint8_t>(magic >> (8 * i));
      Reseal(b);
      EXPECT_EQ(DecodeStatusOf(b), DecodeStatus::kBadMagic) << Name(m) << std::hex << " magic " << magic;
    }
    for (int t = 0; t < 256; ++t) {
      Bytes b = good;
      b[5] = static_cast<std::uint8_t>(t);
      Reseal(b);
      const DecodeStatus s = DecodeStatusOf(b);
      if (!IsKnownType(static_cast<std::uint8_t>(t))) {
        EXPECT_EQ(s, DecodeStatus::kUnknownType) << t;
      } else if (PayloadSize(static_cast<MessageType>(t)) != good.size() - 16) {
        EXPECT_EQ(s, DecodeStatus::kBadLength) << t;
      } else {
        // ARM and DISARM have the same sizes: the bytes decode as the
        // other type.
        EXPECT_TRUE(s == DecodeStatus::kOk || s == DecodeStatus::kBadField) << t << " " << StatusName(s);
      }
    }
  }
  int known = 0;
  for (int t = 0; t < 256; ++t) known += IsKnownType(static_cast<std::uint8_t>(t)) ? 1 : 0;
  EXPECT_EQ(known, 6);
}

// A field that breaks its rule, written at the spec's offset under a valid CRC.
struct BadField {
  Message base;
  Field field;
  const char* what;
};

TEST(WireProtocol, RejectsFieldsThatBreakTheirRules) {
  const BoardInfo info{1, 25000, 100000, 4096, 4096, 10000, 8000, 0};
  const std::uint64_t kMinI32 = 0x80000000u;
  const std::vector<BadField> cases = {
      {{1, Hello{2, 25000}}, {12, 4, 1}, "HELLO version other than the header's"},
      {{1, Hello{2, 25000}}, {12, 4, 0}, "HELLO version 0"},
      {{1, Hello{2, 25000}}, {16, 4, 0}, "HELLO period 0"},
      {{1, info}, {16, 4, 0}, "BOARD_INFO period 0"},
      {{1, info}, {20, 4, 0}, "BOARD_INFO watchdog 0"},
      {{1, info}, {24, 4, 0}, "BOARD_INFO cart counts 0"},
      {{1, info}, {28, 4, 0}, "BOARD_INFO pendulum counts 0"},
      {{1, info}, {32, 4, 0}, "BOARD_INFO full scale 0"},
      {{1, info}, {32, 4, kMinI32}, "BOARD_INFO full scale 2^31"},
      {{1, info}, {32, 4, 7999}, "BOARD_INFO full scale below the limit"},
      {{1, info}, {36, 4, 0}, "BOARD_INFO limit 0"},
      {{1, info}, {36, 4, 10001}, "BOARD_INFO limit above full scale"},
      {{1, SensorFrame{}}, {32, 4, kMinI32}, "SENSOR_FRAME PWM INT32_MIN"},
      {{1, SensorFrame{}}, {40, 4, kStatusArmed | kStatusTripped}, "SENSOR_FRAME armed and tripped"},
      {{1, SensorFrame{}}, {40, 4, 1u << 5}, "SENSOR_FRAME undefined status bit 5"},
      {{1, SensorFrame{}}, {40, 4, 1u << 31}, "SENSOR_FRAME undefined status bit 31"},
      {{1, SensorFrame{}}, {52, 4, 1}, "SENSOR_FRAME plan index without a command in force"},
      {{1, SensorFrame{7, 0, 0, 0, 0, 6, 0, 0, 0, 0}}, {52, 4, 17}, "SENSOR_FRAME plan index above 16"},
      {{1, Command{}}, {20, 4, kMinI32}, "COMMAND PWM INT32_MIN"},
      {{1, Plan(3, 4, 10)}, {32, 4, kMinI32}, "COMMAND plan entry 3 INT32_MIN"},
      {{1, Command{}}, {16, 4, 0}, "COMMAND plan length 0"},
      {{1, Command{}}, {16, 4, 17}, "COMMAND plan length 17"},
      {{1, Plan(3, 4, 10)}, {36, 4, 1}, "COMMAND entry 4 of a plan of 4 not 0"},
      {{1, Plan(3, 15, 10)}, {80, 4, 5}, "COMMAND entry 15 of a plan of 15 not 0"},
  };
  for (const BadField& c : cases) {
    Bytes b = Encoded(c.base);
    Store(b, c.field);
    Reseal(b);
    Message out;
    EXPECT_EQ(Decode(b, out), DecodeStatus::kBadField) << c.what;
  }
  // Encode refuses such messages and writes nothing.
  DatagramBuffer buf{};
  buf.fill(0xAB);
  const DatagramBuffer untouched = buf;
  EXPECT_EQ(Encode({1, Hello{1, 25000}}, buf), 0u);
  EXPECT_EQ(Encode({1, Hello{2, 0}}, buf), 0u);
  EXPECT_EQ(Encode({1, BoardInfo{1, 25000, 100000, 4096, 4096, 10000, 10001, 0}}, buf), 0u);
  EXPECT_EQ(Encode({1, SensorFrame{0, 0, 0, 0, 0, 0, kStatusArmed | kStatusTripped, 0, 0, 0}}, buf), 0u);
  EXPECT_EQ(Encode({1, SensorFrame{0, 0, 0, 0, 0, 0, 1u << 5, 0, 0, 0}}, buf), 0u);
  EXPECT_EQ(Encode({1, SensorFrame{0, 0, 0, 0, 0, 0, 0, 0, 0, 1}}, buf), 0u);
  EXPECT_EQ(Encode({1, SingleCommand(0, std::numeric_limits<std::int32_t>::min())}, buf), 0u);
  Command unused_entry = Plan(0, 2, 1);
  unused_entry.pwm[2] = 1;
  EXPECT_EQ(Encode({1, unused_entry}, buf), 0u);
  Command too_long = Plan(0, 16, 1);
  too_long.plan_length = 17;
  EXPECT_EQ(Encode({1, too_long}, buf), 0u);
  EXPECT_EQ(buf, untouched);
}

TEST(WireProtocol, EncodeRefusesAShortBufferAndWritesNothing) {
  for (const Message& m : Examples()) {
    const std::size_t size = DatagramSize(TypeOf(m.payload));
    std::array<std::uint8_t, kMaxDatagramSize + 8> buf{};
    buf.fill(0xCD);
    EXPECT_EQ(Encode(m, std::span<std::uint8_t>(buf.data(), size - 1)), 0u) << Name(m);
    for (const std::uint8_t x : buf) ASSERT_EQ(x, 0xCD) << Name(m);
    EXPECT_EQ(Encode(m, std::span<std::uint8_t>(buf.data(), size)), size) << Name(m);
    for (std::size_t i = size; i < buf.size(); ++i) ASSERT_EQ(buf[i], 0xCD) << Name(m) << " wrote past the datagram";
  }
}

TEST(WireProtocol, DecodeAndEncodeAllocateNothing) {
  // The counter works: a vector allocates.
  const long probe = nmpc::testing::AllocationCount();
  { std::vector<int> v(8); }
  ASSERT_GT(nmpc::testing::AllocationCount() - probe, 0);

  std::vector<Bytes> inputs;
  for (const Message& m : Examples()) {
    const Bytes good = Encoded(m);
    inputs.push_back(good);
    for (std::size_t bit = 0; bit < 8 * good.size(); ++bit) {
      Bytes b = good;
      b[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
      inputs.push_back(b);
    }
    inputs.emplace_back(good.begin(), good.end() - 1);
  }
  const std::vector<Message> messages = Examples();
  Message out;
  DatagramBuffer buf{};
  long ok = 0;
  const long before = nmpc::testing::AllocationCount();
  for (const Bytes& b : inputs) ok += Decode(b, out) == DecodeStatus::kOk ? 1 : 0;
  for (const Message& m : messages) ok += Encode(m, buf) > 0 ? 1 : 0;
  const long allocations = nmpc::testing::AllocationCount() - before;
  EXPECT_EQ(allocations, 0) << "heap allocations inside Decode or Encode";
  EXPECT_EQ(ok, 2 * static_cast<long>(messages.size()));
}

// The spec's worked examples (docs/protocol.md), byte for byte.
TEST(WireProtocol, EncodesTheSpecsWorkedExamples) {
  const auto hex = [](const Bytes& b) {
    std::string s;
    const char* digits = "0123456789ABCDEF";
    for (const std::uint8_t x : b) s += {digits[x >> 4], digits[x & 15], ' '};
    return s;
  };
  Command plan = Plan(40, 3, -3000);
  plan.pwm = {-3000, -2900, -2800};
  EXPECT_EQ(hex(Encoded({2, Arm{}})), "4E 4D 50 43 02 02 00 00 02 00 00 00 0B 0F B1 FD ");
  EXPECT_EQ(hex(Encoded({1, Hello{2, 25000}})),
            "4E 4D 50 43 02 01 08 00 01 00 00 00 02 00 00 00 A8 61 00 00 4A A6 2F 12 ");
  const std::string command = hex(Encoded({4, plan}));
  EXPECT_EQ(command.substr(0, 72), "4E 4D 50 43 02 04 48 00 04 00 00 00 28 00 00 00 03 00 00 00 48 F4 FF FF ");
  EXPECT_EQ(command.substr(72, 36), "AC F4 FF FF 10 F5 FF FF 00 00 00 00 ");
  EXPECT_EQ(command.substr(command.size() - 12), "C3 68 F9 93 ");
  EXPECT_EQ(hex(Encoded({42, SensorFrame{4, 1050000, -1190, 2040, -2800, 39, kStatusArmed, 0, 0, 2}})),
            "4E 4D 50 43 02 82 2C 00 2A 00 00 00 04 00 00 00 90 05 10 00 00 00 00 00 "
            "5A FB FF FF F8 07 00 00 10 F5 FF FF 27 00 00 00 01 00 00 00 00 00 00 00 "
            "00 00 00 00 02 00 00 00 A4 84 94 DD ");
  DatagramBuffer buf{};
  const std::size_t n = EncodeVersionProbe(2, 25000, buf);
  EXPECT_EQ(hex(Bytes(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n))),
            "4E 4D 50 43 01 01 08 00 02 00 00 00 01 00 00 00 A8 61 00 00 80 3D 01 89 ");
}

// The probe is version 1's HELLO; a version-1 board's answer is recognised
// by its version byte and CRC, anything else not.
TEST(WireProtocol, TheVersionProbeAndAForeignBoardsAnswer) {
  DatagramBuffer buf{};
  EXPECT_EQ(EncodeVersionProbe(9, 0, buf), 0u);
  EXPECT_EQ(EncodeVersionProbe(9, 25000, std::span<std::uint8_t>(buf.data(), 23)), 0u);
  const std::size_t n = EncodeVersionProbe(9, 25000, buf);
  ASSERT_EQ(n, 24u);
  Bytes probe(buf.begin(), buf.begin() + 24);
  // This version drops it as bad_version; it is a controller's message, so
  // not a foreign board's.
  EXPECT_EQ(DecodeStatusOf(probe), DecodeStatus::kBadVersion);
  EXPECT_EQ(ForeignBoardVersion(probe), 0u);
  // Read as version 2 (the layouts are the same), it is HELLO version 1.
  Bytes as_v2 = probe;
  as_v2[4] = 2;
  as_v2[12] = 2;
  Reseal(as_v2);
  Message m;
  ASSERT_EQ(Decode(as_v2, m), DecodeStatus::kOk);
  EXPECT_EQ(m.seq, 9u);
  EXPECT_EQ(std::get<Hello>(m.payload).sample_period_us, 25000u);
  // A version-1 BOARD_INFO from the spec's version-1 tables (L = 32).
  const Bytes info_v2 = Encoded({9, BoardInfo{1, 25000, 100000, 4096, 4096, 10000, 8000, 0}});
  Bytes info_v1 = info_v2;
  info_v1[4] = 1;
  Reseal(info_v1);
  EXPECT_EQ(DecodeStatusOf(info_v1), DecodeStatus::kBadVersion);
  EXPECT_EQ(ForeignBoardVersion(info_v1), 1u);
  EXPECT_EQ(ForeignBoardVersion(info_v2), 0u) << "this version is not foreign";
  // A version-1 SENSOR_FRAME (L = 40) too; not with a broken CRC, magic or
  // too few bytes.
  Bytes frame_v1 = Encoded({3, SensorFrame{}});
  frame_v1.erase(frame_v1.end() - 8, frame_v1.end() - 4);
  frame_v1[4] = 1;
  frame_v1[6] = 40;
  Reseal(frame_v1);
  EXPECT_EQ(ForeignBoardVersion(frame_v1), 1u);
  Bytes broken = info_v1;
  broken[20] ^= 1;
  EXPECT_EQ(ForeignBoardVersion(broken), 0u);
  Bytes magic = info_v1;
  magic[0] = 'X';
  Reseal(magic);
  EXPECT_EQ(ForeignBoardVersion(magic), 0u);
  EXPECT_EQ(ForeignBoardVersion(Bytes(info_v1.begin(), info_v1.begin() + 15)), 0u);
  Bytes v7 = info_v1;
  v7[4] = 7;
  Reseal(v7);
  EXPECT_EQ(ForeignBoardVersion(v7), 7u);
}

TEST(WireProtocol, SeedCorpusDecodes) {
  // The fuzzer's seeds (tests/fuzz/corpus/wire_decode, written by
  // tests/fuzz/write_wire_corpus.cpp) are valid datagrams of this version.
  const std::filesystem::path dir = "tests/fuzz/corpus/wire_decode";
  ASSERT_TRUE(std::filesystem::is_directory(dir)) << dir;
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const Bytes b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    Message m;
    EXPECT_EQ(Decode(b, m), DecodeStatus::kOk) << entry.path();
    ++files;
  }
  EXPECT_GE(files, 6);
}

}  // namespace
}  // namespace nmpc::wire
