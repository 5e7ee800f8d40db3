# A short balancing run for the sweep tests: upright near the centre for
# 2 s on the Bullet plant; the sweeps tip it by initial_state.theta_rad.
name: balance
seed: 1
duration_s: 2
plant:
  model: bullet
  parameters: ../../scenarios/params/rig.yaml
timing:
  compute_delay: fixed
  compute_delay_s: 0.0005
expect:
  hold_upright_s: 1.0
  max_abs_p: 0.72
  max_abs_u: 0.5
