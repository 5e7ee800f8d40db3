# The paper's Fig. 6: balancing upright, a large push at the pendulum tip
# drives the cart to its soft limit; the NMPC recovers within the limits.
name: tip_disturbance
description: large tip impulse while balancing; recovery within the limits
plant:
  model: bullet
  parameters: params/rig.yaml
duration_s: 6
initial_state:
  theta_rad: 0.0
timing:
  compute_delay: fixed
  compute_delay_s: 0.0005
events:
  - type: tip_impulse
    t_s: 1.0
    force_N: 1.4
    duration_s: 0.05
    direction_deg: 180     # towards -x
expect:
  hold_upright_s: 3.0
  max_abs_u: 0.5
  max_abs_p: 0.72
  max_position_violation: 0.02
  max_deadline_misses: 0
