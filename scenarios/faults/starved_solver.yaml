# A swing-up with the solver starved: one SQP iteration of at most one
# active-set change a sample, from a little off hanging (at exactly pi the
# zero plan is a fixed point of the starved solver). Every QP stops at its
# first active-set change (qp_failed) and the controller answers nearly every
# sample with its shifted plan: the counts report it, the commands stay
# within u_max, the cart within its limits, and the plausibility check never
# stops the motor. (It does not swing up: that takes more than one
# active-set change a sample.)
name: starved_solver
description: swing-up with max_sqp_iterations 1 and max_qp_iterations 1
seed: 1
plant:
  model: bullet
  parameters: ../params/rig.yaml
duration_s: 10
initial_state:
  theta_rad: 3.1
controller:
  max_sqp_iterations: 1
  max_qp_iterations: 1
timing:
  compute_delay: fixed
  compute_delay_s: 0.0005
expect:
  min_fallbacks: 390
  max_abs_u: 0.5
  max_abs_p: 0.72
  max_position_violation: 0
  stop_reason: none
