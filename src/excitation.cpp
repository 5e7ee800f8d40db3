#include "src/excitation.hpp"

#include <cmath>
#include <cstdint>
#include <numbers>

namespace nmpc {
namespace {

constexpr int kPrbsBits = 511;  // the period of a 9-bit maximum-length sequence

// Bit i (0-based) of the 9-bit maximum-length sequence x^9 + x^5 + 1 from
// the all-ones state: +1 or -1.
double PrbsBit(long i) {
  std::uint32_t state = 0x1FF;
  int bit = 1;
  for (long k = 0; k <= i; ++k) {
    bit = static_cast<int>(state & 1u);
    const std::uint32_t feedback = ((state >> 0) ^ (state >> 4)) & 1u;
    state = (state >> 1) | (feedback << 8);
  }
  return bit != 0 ? 1.0 : -1.0;
}

}  // namespace

bool IsOpenLoop(const ExcitationConfig& c) { return c.signal != ExcitationSignal::kNone; }

double ExcitationSignalValue(const ExcitationConfig& c, double t) {
  const double tau = t - c.start_s;
  if (tau < 0.0) return 0.0;
  switch (c.signal) {
    case ExcitationSignal::kNone:
      return 0.0;
    case ExcitationSignal::kChirp: {
      if (tau >= c.sweep_s) return 0.0;
      const double rate = (c.f_end_hz - c.f_start_hz) / c.sweep_s;  // Hz/s
      const double phase = 2.0 * std::numbers::pi * (c.f_start_hz * tau + 0.5 * rate * tau * tau);
      return c.amplitude * std::sin(phase);
    }
    case ExcitationSignal::kPrbs: {
      const long bit = static_cast<long>(std::floor(tau / c.bit_s + 1e-9));
      if (bit >= kPrbsBits) return 0.0;
      return c.amplitude * PrbsBit(bit);
    }
  }
  return 0.0;
}

double ExcitationCommand(const ExcitationConfig& c, double t, double p_measured) {
  return ExcitationSignalValue(c, t) - c.position_gain_per_m * p_measured;
}

}  // namespace nmpc
