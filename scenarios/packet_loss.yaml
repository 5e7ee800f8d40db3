# Balancing through a lossy link: 5 % of the sensor frames and 5 % of the
# commands are lost, seeded; the mean loop delay (5 ms) is compensated, without
# which the balance turns oscillatory. A lost frame skips a control step (the next
# estimate differences over 2 Delta); each command goes out twice
# (controller.command_copies), and after a lost one (both copies) the board
# goes on with the last one's plan (docs/protocol.md, "The plan buffer");
# four lost in a row trip the board's watchdog (0.1 s), and the controller re-arms
# it on the first frame that reports the trip. A tip push at 1 s makes the loss
# matter.
name: packet_loss
description: balancing with 5 % packet loss each way and a tip push
seed: 11
plant:
  model: bullet
  parameters: params/rig.yaml
duration_s: 6
initial_state:
  theta_rad: 0.0
controller:
  delay_compensation_s: 0.005   # the mean loop delay: 2 + 1 ms each way plus 1 ms compute
timing:
  compute_delay: fixed
  compute_delay_s: 0.001
link:
  uplink: {latency_s: 0.002, jitter: exponential, jitter_s: 0.001, loss_probability: 0.05}
  downlink: {latency_s: 0.002, jitter: exponential, jitter_s: 0.001, loss_probability: 0.05}
  watchdog_timeout_s: 0.1
  rearm_after_frames: 1
events:
  - {type: tip_impulse, t_s: 1.0, force_N: 1.0, duration_s: 0.05, direction_deg: 0}
expect:
  hold_upright_s: 3.0
  max_abs_u: 0.5
  max_abs_p: 0.72
  max_position_violation: 0.02
