# The cart's encoder sticks for 0.5 s while balancing (its count frozen; the
# speed it implies is zero, which is plausible, and the true count comes back
# with a jump of however far the cart moved), then jumps by 8000 counts
# (0.37 m in one sample: 14.7 m/s, beyond the cart's no-load speed of
# 11.25 m/s). The controller's plausibility check stops the motor at that
# frame: a zero command, then DISARM, for good.
name: stuck_then_jump
description: a stuck cart encoder, then a jump of 8000 counts; the controller stops the motor
seed: 4
plant:
  model: bullet
  parameters: ../params/rig.yaml
duration_s: 4
initial_state:
  theta_rad: 0.02
timing:
  compute_delay: fixed
  compute_delay_s: 0.0005
events:
  - {type: encoder_stuck, t_s: 1.0, axis: cart, duration_s: 0.5}
  - {type: encoder_glitch, t_s: 2.5, axis: cart, counts: 8000}
expect:
  stop_reason: cart_speed
  stop_within_s: 2.5
  stop_zero_within_s: 0.025
  max_abs_u: 0.5
  max_abs_p: 0.72
