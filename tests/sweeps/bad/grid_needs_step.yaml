# expect: grid_needs_step.yaml:5:12: a grid needs 'vary[0].range.step'
base: ../balance.yaml
vary:
  - key: controller.r
    range: {from: 0.1, to: 0.3}
