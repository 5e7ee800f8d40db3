# A link blackout while balancing: 100 % loss both ways for 0.5 s. The last
# command stays on the motor until the board's watchdog zeroes it 0.1 s
# later; the board then stays TRIPPED through the blackout and after it,
# until the controller re-arms it (link.rearm_after_frames: 2, two frames
# reporting the trip); the controller then catches the pendulum, which has
# been falling freely since the trip, and balances it again.
name: blackout
description: balancing through a 0.5 s link blackout, re-armed after two tripped frames
seed: 3
plant:
  model: bullet
  parameters: ../params/rig.yaml
duration_s: 7
initial_state:
  theta_rad: 0.02
timing:
  compute_delay: fixed
  compute_delay_s: 0.0005
link:
  watchdog_timeout_s: 0.1
  rearm_after_frames: 2
events:
  - {type: blackout, t_s: 2.0, duration_s: 0.5}
expect:
  watchdog_zero_within_s: 0.1
  min_watchdog_samples: 18
  max_watchdog_samples: 18
  stop_reason: none
  hold_upright_s: 3.0
  max_abs_u: 0.5
  max_abs_p: 0.72
