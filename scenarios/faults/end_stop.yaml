# A hard push on the cart while balancing (100 N for 0.1 s) drives it into
# the right end stop at 5.6 m/s, the motor's no-load speed at u_max. The
# impact (restitution 0.3) kicks the pendulum to 53 rad/s; the commands stay
# within u_max, the run reports the hit, and the plausibility check, whose
# pendulum bound (65.7 rad/s) allows for such a kick, does not stop the
# motor: the controller swings the pendulum up again and balances.
name: end_stop
description: balancing, then a push that sends the cart into the end stop at speed
seed: 6
plant:
  model: bullet
  parameters: ../params/rig.yaml
duration_s: 8
initial_state:
  theta_rad: 0.0
timing:
  compute_delay: fixed
  compute_delay_s: 0.0005
events:
  - {type: cart_push, t_s: 1.0, force_N: 100, duration_s: 0.1, towards: +x}
expect:
  min_end_stop_hits: 1
  hold_upright_s: 3.0
  max_abs_u: 0.5
  max_abs_p: 0.8
  stop_reason: none
