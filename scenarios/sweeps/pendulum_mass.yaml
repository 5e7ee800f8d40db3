# The swing-up (../swing_up.yaml) over the pendulum's mass, x0.7 to x1.3 in
# the plant only (the controller keeps the parameter file's nominal model),
# and the link's latency each way (no delay compensation). 7 x 4 = 28 runs.
# Format: docs/sweep.md.
name: pendulum_mass
description: swing-up over the pendulum mass and the link latency
base: ../swing_up.yaml
design: grid
vary:
  - name: mass_factor
    key: [plant.overrides.pendulum.rod_mass_kg, plant.overrides.pendulum.tip_mass_kg]
    relative: true
    range: {from: 0.7, to: 1.3, step: 0.1}
  - name: latency_s
    key: [link.uplink.latency_s, link.downlink.latency_s]
    values: [0, 0.001, 0.002, 0.004]
expect:
  min_pass_rate: 0.9
map:
  x: mass_factor
  y: latency_s
  metric: pass
