# The balancing base over its start angle and the weight on u: the larger
# angles fall. A grid of 4 x 3 = 12 runs.
name: tilt
base: balance.yaml
vary:
  - key: initial_state.theta_rad
    values: [0.0, 0.2, 0.5, 1.5]
  - name: r
    key: controller.r
    relative: true
    range: {from: 0.5, to: 1.5, step: 0.5}
expect:
  min_pass_rate: 0.5
