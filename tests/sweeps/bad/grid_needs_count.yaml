# expect: grid_needs_count.yaml:5:19: a grid needs 'vary[0].distribution.count': the number of draws
base: ../balance.yaml
vary:
  - key: controller.r
    distribution: {type: log_uniform, low: 0.01, high: 1}
