#include "src/sim_link.hpp"

namespace nmpc {

double SimulatedLink::Draw(const LinkDirection& d) {
  // Always draw the same number of variates, so that changing one
  // probability does not reshuffle every other random choice of the run.
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double lost = unit(rng_);
  const double j = unit(rng_);
  double jitter = 0.0;
  switch (d.jitter) {
    case LinkDirection::Jitter::kNone: break;
    case LinkDirection::Jitter::kUniform: jitter = d.jitter_s * j; break;
    case LinkDirection::Jitter::kExponential: jitter = -d.jitter_s * std::log1p(-j); break;
  }
  if (lost < d.loss_probability) return -1.0;
  return d.latency_s + jitter;
}

Impairment SimulatedLink::DrawImpairment(const LinkDirection& d) {
  // Four variates always, as above.
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double dup = unit(impairment_rng_), hold = unit(impairment_rng_), corrupt = unit(impairment_rng_);
  const auto bit = static_cast<std::uint32_t>(impairment_rng_());
  Impairment i;
  i.duplicate = dup < d.duplicate_probability;
  i.extra_delay_s = hold < d.reorder_probability ? d.reorder_delay_s : 0.0;
  i.corrupt = corrupt < d.corrupt_probability;
  i.bit = bit;
  return i;
}

}  // namespace nmpc
