#pragma once
// The one seam between the controller and a board: the controller receives
// the board's decoded messages and sends its own. Two transports implement
// it: the simulated board in virtual time (simulated_board.hpp: the plant,
// the encoders, BoardState and the simulated network, bit-reproducible) and
// UDP (udp_link.hpp: a real board or rig-emulator, on the wall clock).
// ControllerLoop (controller_loop.hpp) is the only user on the controller's
// side.

#include "src/wire_protocol.hpp"

namespace nmpc {

enum class ReceiveResult {
  kMessage,  // `out` holds a BOARD_INFO or a SENSOR_FRAME from the board
  kTimeout,  // the link's clock reached the deadline first
  kClosed,   // the link has ended (the simulated run is over) or failed
};

class DeviceLink {
 public:
  virtual ~DeviceLink() = default;
  // The link's clock in seconds: virtual time, or CLOCK_MONOTONIC.
  virtual double Now() = 0;
  // Waits for the next valid message from the board until the clock reaches
  // `deadline_s`. Datagrams that do not decode, come from another address or
  // are not a board's message are dropped and counted by the link.
  virtual ReceiveResult Receive(wire::Message& out, double deadline_s) = 0;
  // Sends one controller message: HELLO, ARM, DISARM or COMMAND.
  virtual void Send(const wire::Message& message) = 0;
  // The handshake's probe (wire::EncodeVersionProbe): a HELLO of the
  // previous protocol version. A link to a board that can only speak this
  // version may leave it out.
  virtual void SendVersionProbe(std::uint32_t /*seq*/, std::uint32_t /*sample_period_us*/) {}
  // The protocol version of the last datagram from the board that was
  // well formed but of another version (wire::ForeignBoardVersion); 0: none.
  virtual std::uint8_t foreign_version() const { return 0; }
};

}  // namespace nmpc
