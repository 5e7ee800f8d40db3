# The identification experiment (docs/identify.md): the pendulum hanging,
# the NMPC out of the loop, a chirp on the motor from 0.4 to 3 Hz through
# the pendulum's swing (about 1 Hz) and a weak pull of the cart towards the
# centre that keeps it within the rail. On the rig:
#   nmpc-controller --device udp://BOARD:PORT --parameters YOUR_RIG.yaml \
#       --config scenarios/excitation.yaml --duration 30
# then `testbench identify RUN_DIR --parameters YOUR_RIG.yaml --free ...`.
name: excitation
description: open-loop chirp with the pendulum hanging, for testbench identify
plant:
  model: bullet
  parameters: params/rig.yaml
duration_s: 30
initial_state:
  theta_rad: 3.141592653589793
excitation:
  signal: chirp
  amplitude: 0.12
  start_s: 0.5
  f_start_hz: 0.4
  f_end_hz: 3.0
  sweep_s: 25
  position_gain_per_m: 0.3
expect:
  max_abs_u: 0.5
  max_abs_p: 0.6
