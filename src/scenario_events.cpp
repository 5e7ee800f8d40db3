#include "src/scenario_events.hpp"

#include <numbers>

namespace nmpc {

void Dispatch(const ScenarioEvent& e, EventEffects& effects) {
  switch (e.kind) {
    case ScenarioEvent::Kind::kTipImpulse:
    case ScenarioEvent::Kind::kCartPush: {
      Disturbance d;
      d.where = e.kind == ScenarioEvent::Kind::kTipImpulse ? Disturbance::Where::kTip : Disturbance::Where::kCart;
      d.start_s = e.t_s;
      d.duration_s = e.duration_s;
      d.force_N = e.force_N;
      d.angle_rad = e.direction_deg * std::numbers::pi / 180.0;
      d.sign = e.sign;
      effects.Disturb(d);
      return;
    }
    case ScenarioEvent::Kind::kSensorNoise:
      effects.SetSensorNoise(e.enabled, e.p_noise_counts, e.theta_noise_counts);
      return;
    case ScenarioEvent::Kind::kEncoderGlitch:
      effects.GlitchEncoder(e.axis_cart, e.counts);
      return;
    case ScenarioEvent::Kind::kSetPoint:
      effects.MoveSetPoint(e.p_m);
      return;
    case ScenarioEvent::Kind::kEncoderStuck:
      effects.StickEncoder(e.axis_cart, e.t_s + e.duration_s);
      return;
    case ScenarioEvent::Kind::kBlackout:
    case ScenarioEvent::Kind::kMeasurementNan:
    case ScenarioEvent::Kind::kComputeOverrun:
      return;
  }
}

}  // namespace nmpc
