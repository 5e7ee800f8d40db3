#pragma once
// What each kind of scenario event does, in one place: Dispatch hands an
// event to the one effect its kind has. Those who carry the effects out
// implement the ones they own; the others do nothing.

#include "plant/bullet_plant.hpp"
#include "src/scenario.hpp"

namespace nmpc {

class EventEffects {
 public:
  virtual ~EventEffects() = default;
  // tip_impulse, cart_push: a force window in the plant's own time (SI
  // units, the Bullet plant's convention), held by the plant; it can be
  // handed over any time before it starts.
  virtual void Disturb(const Disturbance&) {}
  // sensor_noise, encoder_glitch, encoder_stuck, set_point: act when the closed loop
  // reaches them, at the first sample at or after t_s.
  virtual void SetSensorNoise(bool /*on*/, double /*p_counts*/, double /*theta_counts*/) {}
  virtual void GlitchEncoder(bool /*cart_axis*/, int /*counts*/) {}
  virtual void MoveSetPoint(double /*p_m*/) {}
  // encoder_stuck: the axis's count held at its reading now until run time
  // until_s.
  virtual void StickEncoder(bool /*cart_axis*/, double /*until_s*/) {}
  // blackout, measurement_nan and compute_overrun act over a window
  // (ScenarioEvent::Covers) where their owners look them up: the simulated
  // board's link and compute model, and ControllerLoop.
};

void Dispatch(const ScenarioEvent& e, EventEffects& effects);

}  // namespace nmpc
