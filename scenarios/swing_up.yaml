# The paper's Fig. 5 on the Bullet plant: from hanging at rest at the centre
# of the rail, swing up and hold. Motor electrics, belt compliance, Coulomb
# friction and encoder quantisation are all on. Format: scenarios/README.md.
# Under loss (--set link.*.loss_probability) a trip means the link was out
# longer than the plan and the watchdog (their defaults: 8 inputs, 225 ms):
# the controller re-arms on the first frame that reports it, and swings up
# again from wherever the pendulum is (docs/controller.md, "Lost commands").
name: swing_up
description: swing-up from hanging at rest on the high-fidelity plant
seed: 1
plant:
  model: bullet
  parameters: params/rig.yaml
duration_s: 10
initial_state:
  p_m: 0.0
  theta_rad: 3.141592653589793
timing:
  compute_delay: fixed
  compute_delay_s: 0.0005
  physics_rate_hz: 5000
link:
  rearm_after_frames: 1
expect:
  upright_within_s: 7.0
  hold_upright_s: 3.0
  upright_tolerance_rad: 0.05
  max_abs_u: 0.5
  max_abs_p: 0.72
  max_position_violation: 0.02
  max_deadline_misses: 0
