# Balancing through a link that loses 30 % of the sensor frames and 30 % of
# the commands, independently and seeded: only half the samples get an
# answer in time. Each command carries the next 8 inputs of its plan
# (controller.plan_inputs_sent, the default), which the board applies while
# answers are missing (docs/protocol.md, "The plan buffer"); the frames
# report which input is in force, and the controller's estimator and delay
# compensation use it. Each command goes out twice, 2 ms apart
# (controller.command_copies, the default), so an answer is lost with
# 9 % instead of 30 %. The watchdog is the default, one period past the
# plan's end (225 ms = (8 + 1) Delta); the controller re-arms a tripped
# board on the first frame that reports it. A 1.0 N tip push at 1 s makes
# the loss matter. Over seeds 1-12, 12 pass (11 with one copy;
# docs/controller.md, "Lost commands").
name: independent_loss
description: balancing with 30 % independent loss each way and a 1.0 N tip push, 8-input plans
seed: 21
plant:
  model: bullet
  parameters: params/rig.yaml
duration_s: 6
initial_state:
  theta_rad: 0.0
controller:
  delay_compensation_s: 0.005   # the mean loop delay: 2 + 1 ms each way plus 1 ms compute
  plan_inputs_sent: 8
timing:
  compute_delay: fixed
  compute_delay_s: 0.001
link:
  uplink: {latency_s: 0.002, jitter: exponential, jitter_s: 0.001, loss_probability: 0.3}
  downlink: {latency_s: 0.002, jitter: exponential, jitter_s: 0.001, loss_probability: 0.3}
  rearm_after_frames: 1
events:
  - {type: tip_impulse, t_s: 1.0, force_N: 1.0, duration_s: 0.05, direction_deg: 0}
expect:
  hold_upright_s: 3.0
  max_abs_u: 0.5
  max_abs_p: 0.72
  max_position_violation: 0.02
