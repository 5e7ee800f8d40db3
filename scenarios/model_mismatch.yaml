# Model-mismatch validation before the rig: the plant's pendulum is 20 %
# heavier and all friction is doubled; the controller keeps the nominal
# model of params/rig.yaml. Balancing with a tip push, then a set-point move.
name: model_mismatch
description: pendulum mass +20 % and friction x2 in the plant only
plant:
  model: bullet
  parameters: params/rig.yaml
  overrides:
    pendulum.rod_mass_kg: 0.144
    pendulum.tip_mass_kg: 0.036
    pendulum.viscous_friction_Nms_per_rad: 0.003
    pendulum.coulomb_friction_Nm: 0.001
    cart.viscous_friction_Ns_per_m: 1.2
    cart.coulomb_friction_N: 0.4
duration_s: 10
initial_state:
  theta_rad: 0.0
timing:
  compute_delay: fixed
  compute_delay_s: 0.001
events:
  - {type: tip_impulse, t_s: 1.0, force_N: 1.0, duration_s: 0.05, direction_deg: 180}
  - {type: set_point, t_s: 4.0, p_m: 0.3}
expect:
  hold_upright_s: 3.0
  max_abs_u: 0.5
  max_abs_p: 0.72
  max_position_violation: 0.02
  # The controller's model 10 samples (0.25 s) ahead under the applied
  # inputs, against the measured p: 0.0105 m RMS here, 0.0047 m with the
  # plant's nominal parameters (docs/prediction.md). The limit fails a
  # mismatch half again as large.
  rms_prediction_error_p_m: {horizon: 10, limit: 0.015}
