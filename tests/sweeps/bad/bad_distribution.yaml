# expect: bad_distribution.yaml:5:26: 'vary[0].distribution.type' = 'gamma' is not one of: uniform, normal, log_uniform
base: ../balance.yaml
vary:
  - key: controller.r
    distribution: {type: gamma, low: 1, high: 2, count: 3}
