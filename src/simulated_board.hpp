#pragma once
// The board, its network and the plant in virtual time, behind DeviceLink:
// the testbench's transport. Bit-reproducible: every random choice comes
// from the seed, and the plant advances only between the board's events.
//
// Tick k at t_k = k Delta: BoardModel reads the encoders and BoardState
// builds SENSOR_FRAME k, and the link draws one uplink and one downlink
// delay (or loss) for this tick. The frame reaches the controller after the
// uplink delay. The controller's answer to frame k leaves a compute delay
// after the frame's delivery (the fixed model, or the wall time it really
// took) and reaches the board after the downlink delay drawn at tick k; an
// ARM sent while handling frame k travels with it. The board applies what
// arrives, in time order. Duplicated datagrams arrive twice at once, held
// back ones later by reorder_delay_s, and corrupted ones reach the board as
// bytes with one bit flipped (its decoder rejects them) or, on the uplink,
// count as lost frames (the controller's decoder would drop them). Messages sent before the first tick (the
// handshake) reach the board at once: the run's clock starts after it.
//
// A COMMAND sent again with the last message's seq is a copy
// (controller.command_copies): it leaves at the controller's clock, when the
// loop sends it, and draws its own delay or loss, stepping the downlink's
// burst chain as a packet (SimulatedLink::DownlinkCopy). The truth record of
// the frame it answers counts the command as arrived at its first copy's
// arrival, and as lost only when every copy was.
//
// Faults of the scenario (scenarios/faults/): a blackout loses every frame
// of its ticks and every message the controller sends within it; a
// compute_overrun replaces the compute delay of the frames of its ticks.
//
// The run ends at steps Delta (steps = the duration's whole samples):
// Receive returns kClosed then, and frames or commands still in flight are
// dropped.

#include <chrono>
#include <cstdint>
#include <vector>

#include "src/board_model.hpp"
#include "src/closed_loop.hpp"
#include "src/device_link.hpp"
#include "src/sim_link.hpp"

namespace nmpc {

// The board model's options for a testbench loop.
BoardModelOptions BoardModelOptionsFor(double sample_s, const LoopOptions& options);

class SimulatedBoard final : public DeviceLink {
 public:
  // `plant` at its initial state and `encoders` reset to it.
  SimulatedBoard(Plant& plant, const EncoderPair& encoders, double sample_s, const LoopOptions& options,
                 const ProgressFn& progress = {});

  double Now() override { return now_; }
  ReceiveResult Receive(wire::Message& out, double deadline_s) override;
  void Send(const wire::Message& message) override;

  // One record a tick, 0 .. steps-1.
  const std::vector<TruthRecord>& truth() const { return truth_; }
  const BoardState& board() const { return model_.board(); }

 private:
  struct InFlight {
    double arrival = 0.0;
    std::uint64_t order = 0;  // ties go in sending order
    wire::Message message;
    bool corrupt = false;     // arrives with bit `bit` flipped
    std::uint32_t bit = 0;
  };
  static std::vector<InFlight>::iterator Earliest(std::vector<InFlight>& q);
  // Tick k is due at the end of interval k-1, t_{k-1} + Delta: arrivals
  // before it come first.
  double TickBoundary() const;
  void Tick();
  void DeliverToBoard(const InFlight& datagram);
  // A copy of the last COMMAND sent (the same seq), leaving now.
  void SendCopy(const wire::Message& message);
  // blackout: whether run time t is in one (everything sent then is lost).
  bool InBlackout(double t) const;
  // The compute delay of the answer to the frame of tick time t_k: a
  // compute_overrun's while one covers t_k, else the fixed model or the
  // wall time since the frame's delivery.
  double ComputeDelay(double t_k) const;

  BoardModel model_;
  LoopOptions options_;
  ProgressFn progress_;
  double sample_s_;
  long steps_;
  SimulatedLink link_;

  long next_tick_ = 0;
  double now_ = 0.0;  // the controller's clock
  bool closed_ = false;
  std::uint64_t order_ = 0;
  std::vector<InFlight> to_board_, to_controller_;
  std::vector<double> uplink_, downlink_;  // the delays drawn at each tick (< 0: lost)
  std::vector<Impairment> downlink_impairments_;
  std::vector<TruthRecord> truth_;
  long delivered_ = -1;  // the last frame handed to the controller
  bool have_sent_ = false;
  std::uint32_t last_sent_seq_ = 0;  // the seq of the controller's last message
  std::chrono::steady_clock::time_point delivered_wall_;
};

}  // namespace nmpc
