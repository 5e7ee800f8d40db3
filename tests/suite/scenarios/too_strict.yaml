# A short balance from 0.1 m off the centre, expected never to leave
# 0.1 mm of it: fails (max_abs_p), and passes the other expectation.
name: too_strict
plant:
  model: reference
  parameters: ../../../scenarios/params/rig.yaml
duration_s: 1
initial_state:
  p_m: 0.1
  theta_rad: 0.0
expect:
  max_abs_u: 0.5
  max_abs_p: 0.0001
