#pragma once
// The simulated network between device and controller, in virtual time: each
// packet is delayed by a fixed latency plus a random jitter, or lost, all
// drawn from one seeded generator so that a run is reproducible. Burst loss
// is a Gilbert-Elliott channel: a two-state Markov chain stepped once a
// packet, losing packets with loss_probability in its good state and
// loss_in_bad in its bad one.

#include <cstdint>
#include <cmath>
#include <random>

namespace nmpc {

// The Gilbert-Elliott channel of one direction. Its mean burst in the bad
// state lasts 1 / p_bad_good packets, and the chain spends
// p_good_bad / (p_good_bad + p_bad_good) of the packets there.
struct BurstLoss {
  bool enabled = false;
  double p_good_bad = 0.0;   // good -> bad, per packet
  double p_bad_good = 1.0;   // bad -> good, per packet
  double loss_in_bad = 1.0;  // loss probability in the bad state
  bool operator==(const BurstLoss&) const = default;
};

struct LinkDirection {
  enum class Jitter { kNone, kUniform, kExponential };
  double latency_s = 0.0;      // fixed part
  Jitter jitter = Jitter::kNone;
  double jitter_s = 0.0;       // uniform: width of [0, jitter_s]; exponential: mean
  double loss_probability = 0.0;
  // Beyond latency, jitter and loss (drawn from a stream of their own, so
  // that turning them on leaves every other draw of the run as it was):
  double duplicate_probability = 0.0;  // the datagram arrives twice
  double reorder_probability = 0.0;    // the datagram is held back by reorder_delay_s
  double reorder_delay_s = 0.03;
  double corrupt_probability = 0.0;    // one bit of the datagram flips (the receiver's CRC check drops it)
  // With burst.enabled, loss_probability is the good state's; the chain's
  // draws come from a stream of their own too.
  BurstLoss burst{};
};

// The rarer impairments of one datagram.
struct Impairment {
  bool duplicate = false;
  double extra_delay_s = 0.0;  // reorder_delay_s when held back, else 0
  bool corrupt = false;
  std::uint32_t bit = 0;       // the bit to flip: index modulo the datagram's bits
};

struct LinkConfig {
  LinkDirection uplink;    // device -> controller (sensor frames)
  LinkDirection downlink;  // controller -> device (commands)
};

class SimulatedLink {
 public:
  // Each direction's times finite and >= 0, its probabilities in [0, 1] (a
  // contract).
  SimulatedLink(const LinkConfig& config, std::uint64_t seed);
  // Delay of one packet, or a negative value when it is lost.
  double Uplink() { return Draw(config_.uplink, uplink_bad_); }
  double Downlink() { return Draw(config_.downlink, downlink_bad_); }
  Impairment UplinkImpairment() { return DrawImpairment(config_.uplink, impairment_rng_); }
  Impairment DownlinkImpairment() { return DrawImpairment(config_.downlink, impairment_rng_); }
  // A repeated COMMAND on the downlink (a copy): delay or loss, then its
  // impairments, drawn from a stream of their own, so that a run with
  // copies draws every other packet's variates as one without them. It
  // steps the downlink's burst chain as any packet does.
  double DownlinkCopy() { return Draw(config_.downlink, downlink_bad_, copy_rng_, copy_rng_); }
  Impairment DownlinkCopyImpairment() { return DrawImpairment(config_.downlink, copy_rng_); }

 private:
  double Draw(const LinkDirection& d, bool& bad) { return Draw(d, bad, rng_, burst_rng_); }
  static double Draw(const LinkDirection& d, bool& bad, std::mt19937_64& rng, std::mt19937_64& burst_rng);
  static Impairment DrawImpairment(const LinkDirection& d, std::mt19937_64& rng);
  LinkConfig config_;
  std::mt19937_64 rng_;
  std::mt19937_64 impairment_rng_;
  std::mt19937_64 burst_rng_;
  std::mt19937_64 copy_rng_;
  bool uplink_bad_ = false, downlink_bad_ = false;  // the chains start good
};

}  // namespace nmpc
