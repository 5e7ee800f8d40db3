#pragma once
// What every plant offers the closed loop: it advances in time under a PWM
// command held constant (zero-order hold) and exposes its true mechanical
// state. Measurements go through the encoders (encoder.hpp), not through here.

#include <string_view>

#include "plant/cartpole_ode.hpp"

namespace nmpc {

class Plant {
 public:
  virtual ~Plant() = default;
  virtual std::string_view name() const = 0;
  // Puts the plant at rest-or-moving state x0 (finite: a contract) at time 0.
  virtual void Reset(const State& x0) = 0;
  // Advances by dt seconds with the PWM command u held constant; nothing
  // happens when dt <= 0. dt and u must be finite (a contract).
  virtual void Advance(double dt, double u) = 0;
  virtual State state() const = 0;
  virtual double time() const = 0;
  // What the cart's encoder shaft sees, as a cart position: the cart itself
  // on a rigid drive, the motor shaft times the pulley radius on a belt.
  virtual double cart_encoder_position() const { return state()[kP]; }
  // Impacts on the rail's end stops since Reset (a plant without end stops: 0).
  virtual long end_stop_impacts() const { return 0; }
};

}  // namespace nmpc
