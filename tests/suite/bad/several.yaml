plant:
  parameters: ../../../scenarios/params/rig.yaml
controler:
  horizon: 60
duration_s: -1
timing:
  compute_delay: fixd
  physics_rate_hz: ten
expect:
  max_abs_u: 0.5
  max_abs_p: -2
