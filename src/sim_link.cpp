#include "src/sim_link.hpp"

#include <cmath>

#include "plant/contract.hpp"

namespace nmpc {
namespace {
const LinkDirection& Checked(const LinkDirection& d, const char* which) {
  auto time = [](double s) { return std::isfinite(s) && s >= 0.0; };
  auto probability = [](double p) { return p >= 0.0 && p <= 1.0; };
  NMPC_DEMAND(time(d.latency_s) && time(d.jitter_s) && time(d.reorder_delay_s),
              "SimulatedLink: the {}'s latency {} s, jitter {} s and reorder delay {} s must be finite and >= 0", which,
              d.latency_s, d.jitter_s, d.reorder_delay_s);
  NMPC_DEMAND(probability(d.loss_probability) && probability(d.duplicate_probability) &&
                  probability(d.reorder_probability) && probability(d.corrupt_probability),
              "SimulatedLink: the {}'s loss {}, duplicate {}, reorder {} and corrupt {} probabilities must be in [0, 1]",
              which, d.loss_probability, d.duplicate_probability, d.reorder_probability, d.corrupt_probability);
  const BurstLoss& b = d.burst;
  NMPC_DEMAND(!b.enabled || (probability(b.p_good_bad) && probability(b.p_bad_good) && b.p_bad_good > 0.0 &&
                             probability(b.loss_in_bad)),
              "SimulatedLink: the {}'s burst probabilities good->bad {}, bad->good {} (> 0) and loss in bad {} must "
              "be in [0, 1]",
              which, b.p_good_bad, b.p_bad_good, b.loss_in_bad);
  return d;
}
const LinkConfig& Checked(const LinkConfig& c) {
  Checked(c.uplink, "uplink");
  Checked(c.downlink, "downlink");
  return c;
}
}  // namespace

SimulatedLink::SimulatedLink(const LinkConfig& config, std::uint64_t seed)
    : config_(Checked(config)),
      rng_(seed),
      impairment_rng_(seed ^ 0xC2B2AE3D27D4EB4FULL),
      burst_rng_(seed ^ 0x9E3779B97F4A7C15ULL),
      copy_rng_(seed ^ 0xD6E8FEB86659FD93ULL) {}

double SimulatedLink::Draw(const LinkDirection& d, bool& bad, std::mt19937_64& rng, std::mt19937_64& burst_rng) {
  // Always draw the same number of variates, so that changing one
  // probability does not reshuffle every other random choice of the run.
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double lost = unit(rng);
  const double j = unit(rng);
  double jitter = 0.0;
  switch (d.jitter) {
    case LinkDirection::Jitter::kNone: break;
    case LinkDirection::Jitter::kUniform: jitter = d.jitter_s * j; break;
    case LinkDirection::Jitter::kExponential: jitter = -d.jitter_s * std::log1p(-j); break;
  }
  if (d.burst.enabled) {
    // The chain steps, then the packet is lost with its state's probability.
    const double step = unit(burst_rng), burst_lost = unit(burst_rng);
    bad = bad ? !(step < d.burst.p_bad_good) : step < d.burst.p_good_bad;
    if (bad) return burst_lost < d.burst.loss_in_bad ? -1.0 : d.latency_s + jitter;
  }
  if (lost < d.loss_probability) return -1.0;
  return d.latency_s + jitter;
}

Impairment SimulatedLink::DrawImpairment(const LinkDirection& d, std::mt19937_64& rng) {
  // Four variates always, as above.
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double dup = unit(rng), hold = unit(rng), corrupt = unit(rng);
  const auto bit = static_cast<std::uint32_t>(rng());
  Impairment i;
  i.duplicate = dup < d.duplicate_probability;
  i.extra_delay_s = hold < d.reorder_probability ? d.reorder_delay_s : 0.0;
  i.corrupt = corrupt < d.corrupt_probability;
  i.bit = bit;
  return i;
}

}  // namespace nmpc
