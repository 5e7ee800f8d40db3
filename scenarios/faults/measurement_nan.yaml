# The controller's measurement turned non-finite on its input path (after
# decoding) while balancing, with the paper's finite-difference estimate
# (19), which has no state without a measurement: NaN in both for 2
# samples, which the controller answers with its shifted plan (2
# fallbacks) and keeps balancing; later +inf in the cart's position for
# 0.5 s, which the controller rides for 0.1 s (plausibility.max_non_finite_s:
# 4 more fallbacks) before it stops the motor. Every command stays finite
# and within u_max. measurement_nan_ekf.yaml is the same with the default
# estimator.
name: measurement_nan
description: NaN and +inf measurements on the controller's input path (finite differences)
seed: 5
plant:
  model: bullet
  parameters: ../params/rig.yaml
duration_s: 5
initial_state:
  theta_rad: 0.02
controller:
  estimator: finite_difference
timing:
  compute_delay: fixed
  compute_delay_s: 0.0005
events:
  - {type: measurement_nan, t_s: 1.5, duration_s: 0.05, value: nan, measurement: both}
  - {type: measurement_nan, t_s: 3.0, duration_s: 0.5, value: +inf, measurement: cart}
expect:
  min_fallbacks: 6
  max_fallbacks: 6
  stop_reason: non_finite_measurement
  stop_within_s: 3.1
  stop_zero_within_s: 0.025
  max_abs_u: 0.5
  max_abs_p: 0.72
