# The paper's Fig. 5 on the CVODE reference plant (eq. (17) integrated at
# rtol 1e-10): from hanging at rest at the centre of the rail, swing up and
# hold. Format: scenarios/README.md.
name: reference_swing_up
description: swing-up from hanging at rest on the reference plant
plant:
  model: reference
  parameters: params/rig.yaml
duration_s: 10
initial_state:
  p_m: 0.0
  theta_rad: 3.141592653589793
timing:
  compute_delay: fixed
  compute_delay_s: 0.0005
expect:
  upright_within_s: 7.0
  hold_upright_s: 3.0
  upright_tolerance_rad: 0.05
  max_abs_u: 0.5
  max_abs_p: 0.72
  max_position_violation: 0.02
  max_deadline_misses: 0
