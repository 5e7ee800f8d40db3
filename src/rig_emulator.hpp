#pragma once
// rig-emulator's core: the board in software on the wall clock. The plant
// of a scenario runs in real time behind BoardModel (the encoders, the end
// switches, BoardState), ticking at absolute deadlines on CLOCK_MONOTONIC
// (a wait in ppoll, then a busy wait for the last spin_margin_s): a
// SENSOR_FRAME every tick to the board's peer. Both
// directions pass through the scenario's seeded link model (latency,
// jitter, loss, duplication, reordering, corrupted bytes) before they
// reach the socket or the board.
//
// The plant is held at the scenario's initial state until the board is
// first ARMED; the run (its t = 0, the scenario's events, the truth log)
// starts at that tick and lasts duration_s. The emulator then keeps ticking
// until the controller DISARMs (it ends at the first tick after that, in the
// truth log while the run lasts: the motor at 0 after a plausibility stop),
// a stop is asked for, or a grace time passes.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "plant/encoder.hpp"
#include "plant/plant.hpp"
#include "src/board_model.hpp"
#include "src/scenario.hpp"
#include "src/sim_link.hpp"
#include "src/udp_socket.hpp"

namespace nmpc {

struct RigEmulatorOptions {
  Endpoint bind{0x7F000001u, 0};
  double duration_s = 10.0;       // of the run, from the first ARMED tick
  double grace_s = 2.0;           // ticking on after the run for the controller to stop
  double idle_timeout_s = 30.0;   // no ARM this long after start: give up
  // The last stretch before each deadline is a busy wait on the clock, so
  // that a late wake-up from the sleep before it still meets the deadline;
  // it costs at most spin_margin_s / sample_s of a core. 0: sleep only.
  double spin_margin_s = 300e-6;
};

struct RigEmulatorReport {
  enum class End { kDisarmed, kGraceOver, kStopRequested, kNeverArmed } end = End::kNeverArmed;
  std::vector<TruthRecord> truth;  // one a tick of the run
  std::vector<double> tick_late_s;  // wake-up after each run tick's deadline, as truth
  std::vector<double> all_tick_late_s;  // the same for every tick since power-up
  BoardCounters board;
  std::uint64_t datagrams_in = 0, datagrams_out = 0;
  std::uint64_t dropped_in = 0, dropped_out = 0, duplicated = 0, corrupted = 0, held_back = 0;
};
const char* ToString(RigEmulatorReport::End end);

class RigEmulator {
 public:
  explicit RigEmulator(const Scenario& sc, const RigEmulatorOptions& options);
  ~RigEmulator();
  Endpoint local() const { return socket_.local(); }
  RigEmulatorReport Run(const std::atomic<bool>& stop);

 private:
  struct Pending {
    double due = 0.0;  // CLOCK_MONOTONIC
    std::uint64_t order = 0;
    // The datagram's bytes; one longer than any message is kept as its first
    // kMaxDatagramSize + 1 bytes, which the decoder rejects as it would the
    // whole.
    std::array<std::uint8_t, wire::kMaxDatagramSize + 1> bytes{};
    std::size_t size = 0;
    Endpoint peer;      // the source (to the board) or the destination (to the controller)
    double received = 0.0;  // to the board: when the socket had it
  };
  void ReadSocket(double now);
  // Through the uplink's model; false when the frame is lost or corrupted.
  bool SendToController(const wire::Message& m, Endpoint to, double now);
  void Deliver(const Pending& p);
  // A COMMAND the downlink's model dropped: its frame's command_lost.
  void MarkCommandLost(std::span<const std::uint8_t> bytes);
  void Tick(double deadline, double now);
  double RunTime(double t) const;
  std::uint64_t BoardMicros(double t) const;

  Scenario sc_;
  RigEmulatorOptions options_;
  std::unique_ptr<Plant> plant_;
  EncoderPair encoders_;
  std::unique_ptr<BoardModel> model_;
  SimulatedLink link_;
  UdpSocket socket_;
  double t0_ = 0.0;               // power-up
  long ticks_ = 0;                // since power-up
  long run_ticks_ = 0;            // of the run
  bool started_ = false;
  double run_t0_ = 0.0;           // the run's first tick, CLOCK_MONOTONIC
  std::uint32_t run_first_seq_ = 0;
  std::vector<double> frame_sent_;  // when each run frame left the link model (or -1)
  std::uint64_t order_ = 0;
  std::vector<Pending> to_board_, to_controller_;
  RigEmulatorReport report_;
  long steps_ = 0;
};

}  // namespace nmpc
