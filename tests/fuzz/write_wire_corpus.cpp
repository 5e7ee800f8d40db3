// Writes the wire decoder's seed corpus: one valid datagram of each message
// type, plus frames and commands (plans among them) at the edges of their
// fields.
//
//   write_wire_corpus DIR

#include <cstdio>
#include <fstream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "src/wire_protocol.hpp"

int main(int argc, char** argv) {
  using namespace nmpc::wire;
  if (argc != 2) {
    std::fprintf(stderr, "usage: write_wire_corpus DIR\n");
    return 2;
  }
  const std::int32_t lo = std::numeric_limits<std::int32_t>::min() + 1;
  const std::int32_t hi = std::numeric_limits<std::int32_t>::max();
  Command plan = SingleCommand(40, -3000);
  plan.plan_length = 8;
  for (std::size_t i = 1; i < 8; ++i) plan.pwm[i] = -3000 + 100 * static_cast<std::int32_t>(i);
  Command full = SingleCommand(0xFFFFFFFFu, hi);
  full.plan_length = static_cast<std::uint32_t>(kMaxPlanInputs);
  for (std::size_t i = 0; i < kMaxPlanInputs; ++i) full.pwm[i] = i % 2 == 0 ? lo : hi;
  const std::vector<std::pair<std::string, Message>> seeds = {
      {"hello", {1, Hello{kVersion, 25000}}},
      {"board_info", {1, BoardInfo{0x00010000u, 25000, 100000, 4096, 4096, 10000, 10000, 60000}}},
      {"arm", {2, Arm{}}},
      {"disarm", {3, Disarm{}}},
      {"sensor_frame", {40, SensorFrame{3, 1000000, -1200, 2048, 500, 39, kStatusArmed, 0, 0, 0}}},
      {"sensor_frame_plan", {42, SensorFrame{4, 1050000, -1190, 2040, -2800, 40, kStatusArmed, 0, 0, 2}}},
      {"sensor_frame_edges", {0xFFFFFFFFu, SensorFrame{0xFFFFFFFFu, ~0ull, lo, hi, lo, 0xFFFFFFFFu,
                                                       kStatusTripped | kStatusLeftEndSwitch |
                                                           kStatusRightEndSwitch | kStatusFault,
                                                       0xFFFFFFFFu, 0xFFFFFFFFu,
                                                       static_cast<std::uint32_t>(kMaxPlanInputs)}}},
      {"command", {4, SingleCommand(40, -3000)}},
      {"command_edges", {0xFFFFFFFFu, SingleCommand(0xFFFFFFFFu, hi)}},
      {"command_plan", {5, plan}},
      {"command_plan_edges", {0xFFFFFFFEu, full}},
  };
  for (const auto& [name, message] : seeds) {
    DatagramBuffer buf{};
    const std::size_t n = Encode(message, buf);
    const std::string path = std::string(argv[1]) + "/" + name + ".bin";
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(n));
    if (n == 0 || !out) {
      std::fprintf(stderr, "%s: could not write the datagram\n", path.c_str());
      return 1;
    }
  }
  return 0;
}
