#pragma once
// A fake StepClock for the deadline's tests: its time is the number of
// units of one kind of work charged to it, so that a deadline of b falls
// exactly after the b-th such unit of the step; optionally only the units
// after the first `after_linearisations` linearisations count, so that the
// iterations before take no time and the deadline falls in a later one.
// It also notes the count at each linearisation (the start of each SQP
// iteration's work), in a fixed array so that it allocates nothing.

#include <array>

#include "controller/step_clock.hpp"

namespace nmpc::testing {

class CountingClock final : public StepClock {
 public:
  explicit CountingClock(StepWork counted, int after_linearisations = 0)
      : counted_(counted), after_linearisations_(after_linearisations) {}
  double Now() noexcept override { return count_; }
  void Charge(StepWork work) noexcept override {
    if (work == StepWork::kLinearisation && linearisations_ < static_cast<int>(at_linearisation_.size()))
      at_linearisation_[static_cast<size_t>(linearisations_++)] = count_;
    if (work == counted_ && linearisations_ >= after_linearisations_) count_ += 1.0;
  }
  // The count when the i-th linearisation was charged (0-based), since construction or Forget().
  double at_linearisation(int i) const { return at_linearisation_[static_cast<size_t>(i)]; }
  int linearisations() const { return linearisations_; }
  void Forget() { linearisations_ = 0; }

 private:
  StepWork counted_;
  int after_linearisations_;
  double count_ = 0.0;
  std::array<double, 64> at_linearisation_{};
  int linearisations_ = 0;
};

}  // namespace nmpc::testing
