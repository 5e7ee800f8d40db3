# The modelled compute delay above the sample period: 40 ms (> 25 ms) for
# 0.5 s, every command late (20 deadline misses) but within the watchdog's
# 0.1 s, so the board runs on the last plan's entries until the next arrives;
# then 150 ms (> the watchdog) for 0.25 s, so the board trips and zeroes
# the motor per spec until the controller re-arms it
# (link.rearm_after_frames: 1).
name: compute_overrun
description: compute delay of 40 ms, then 150 ms, while balancing
seed: 7
plant:
  model: bullet
  parameters: ../params/rig.yaml
duration_s: 8
initial_state:
  theta_rad: 0.02
timing:
  compute_delay: fixed
  compute_delay_s: 0.0005
link:
  watchdog_timeout_s: 0.1
  rearm_after_frames: 1
events:
  - {type: compute_overrun, t_s: 1.0, duration_s: 0.5, compute_delay_s: 0.04}
  - {type: compute_overrun, t_s: 3.0, duration_s: 0.25, compute_delay_s: 0.15}
expect:
  min_deadline_misses: 30
  max_deadline_misses: 30
  watchdog_zero_within_s: 0.1
  min_watchdog_samples: 1
  stop_reason: none
  max_abs_u: 0.5
  max_abs_p: 0.72
