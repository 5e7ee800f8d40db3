# Balancing through a link that loses commands in bursts: a Gilbert-Elliott
# channel on the downlink (link.downlink.burst) that enters its bad state
# with probability 1/16 a packet and leaves it with 1/4, losing every
# packet there: bursts of 4 lost packets on average, 20 % of them lost
# (0.0625 / (0.0625 + 0.25)). The chain steps once a packet, and each
# command goes out twice (controller.command_copies, the default), so a
# burst is 2 lost samples on average; p_good_bad: 0.03125, p_bad_good:
# 0.125 make it 4. Each command carries the next 8 inputs of its plan,
# which the board applies through a burst (docs/protocol.md, "The plan
# buffer"); the watchdog is the default, one period past the plan's end
# (225 ms = (8 + 1) Delta), and the controller re-arms a tripped board on
# the first frame that reports it. A 1.0 N tip push at 1 s makes the loss
# matter. Seed 1 passes; over seeds 1-12, 12 pass as shipped and with
# bursts of 4 samples, 11 with one copy (docs/controller.md, "Lost
# commands").
name: burst_loss
description: balancing with bursts of 4 lost commands (mean), 20 % of them, and a 1.0 N tip push, 8-input plans
seed: 1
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
  uplink: {latency_s: 0.002, jitter: exponential, jitter_s: 0.001}
  downlink:
    latency_s: 0.002
    jitter: exponential
    jitter_s: 0.001
    burst: {p_good_bad: 0.0625, p_bad_good: 0.25, loss_in_bad: 1.0}
  rearm_after_frames: 1
events:
  - {type: tip_impulse, t_s: 1.0, force_N: 1.0, duration_s: 0.05, direction_deg: 0}
expect:
  hold_upright_s: 3.0
  max_abs_u: 0.5
  max_abs_p: 0.72
  max_position_violation: 0.02
