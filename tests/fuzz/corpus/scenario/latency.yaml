# The paper's Fig. 6 experiment through a network between the board and the
# controller: 3 ms each way plus up to 2 ms of uniform jitter, and a 1 ms
# modelled compute delay, so that commands arrive 7-11 ms after each sample.
# The controller plans from the state predicted 9 ms ahead (the mean delay).
name: latency
description: balancing and a tip push through a link with 3 ms latency and 2 ms jitter each way
seed: 7
plant:
  model: bullet
  parameters: params/rig.yaml
duration_s: 6
initial_state:
  theta_rad: 0.0
controller:
  delay_compensation_s: 0.009
timing:
  compute_delay: fixed
  compute_delay_s: 0.001
link:
  uplink: {latency_s: 0.003, jitter: uniform, jitter_s: 0.002}
  downlink: {latency_s: 0.003, jitter: uniform, jitter_s: 0.002}
  watchdog_timeout_s: 0.1
events:
  - {type: tip_impulse, t_s: 1.0, force_N: 1.2, duration_s: 0.05, direction_deg: 180}
expect:
  hold_upright_s: 3.0
  max_abs_u: 0.5
  max_abs_p: 0.72
  max_position_violation: 0.02
  max_deadline_misses: 0
