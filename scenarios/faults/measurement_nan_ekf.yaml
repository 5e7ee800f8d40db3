# measurement_nan.yaml with the default estimator, the EKF: it treats a
# non-finite measurement as a missing one and predicts over it, so the
# NMPC plans from its prediction and no sample falls back (0 fallbacks):
# the 2 NaN samples pass with the pendulum balanced; the +inf in the cart's
# position is ridden for 0.1 s (plausibility.max_non_finite_s) before the
# loop stops the motor, as with the finite differences. Every command stays
# finite and within u_max.
name: measurement_nan_ekf
description: NaN and +inf measurements on the controller's input path (EKF)
seed: 5
plant:
  model: bullet
  parameters: ../params/rig.yaml
duration_s: 5
initial_state:
  theta_rad: 0.02
timing:
  compute_delay: fixed
  compute_delay_s: 0.0005
events:
  - {type: measurement_nan, t_s: 1.5, duration_s: 0.05, value: nan, measurement: both}
  - {type: measurement_nan, t_s: 3.0, duration_s: 0.5, value: +inf, measurement: cart}
expect:
  max_fallbacks: 0
  stop_reason: non_finite_measurement
  stop_within_s: 3.1
  stop_zero_within_s: 0.025
  max_abs_u: 0.5
  max_abs_p: 0.72
