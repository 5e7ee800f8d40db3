#include "controller/step_clock.hpp"

#include <algorithm>
#include <chrono>

namespace nmpc {

double SteadyStepClock::Now() noexcept {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void ModelledStepClock::Charge(StepWork work) noexcept {
  switch (work) {
    case StepWork::kLinearisation: now_ += costs_.linearisation_s; return;
    case StepWork::kRiccatiStep: now_ += costs_.riccati_step_s; return;
    case StepWork::kQpStart: now_ += costs_.qp_start_s; return;
    case StepWork::kActiveSetChange: now_ += costs_.active_set_change_s; return;
    case StepWork::kRollout: now_ += costs_.rollout_s; return;
  }
}

StepDeadline::StepDeadline(StepClock* clock, double budget_s) noexcept
    : clock_(clock), end_s_(clock != nullptr ? clock->Now() + budget_s : 0.0) {}

bool StepDeadline::Reached() noexcept {
  if (clock_ == nullptr) return false;
  if (clock_->Now() < end_s_) return false;
  hit_ = true;
  return true;
}

bool StepDeadline::NextIterationFits() noexcept {
  if (clock_ == nullptr) return true;
  if (clock_->Now() + longest_iteration_s_ < end_s_) return true;
  stopped_ = true;
  return false;
}

void StepDeadline::EndIteration(double start_s) noexcept {
  if (clock_ != nullptr) longest_iteration_s_ = std::max(longest_iteration_s_, clock_->Now() - start_s);
}

}  // namespace nmpc
