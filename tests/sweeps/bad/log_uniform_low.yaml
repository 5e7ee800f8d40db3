# expect: log_uniform_low.yaml:5:54: 'vary[0].distribution.low' = 0 is out of range (0, inf]
base: ../balance.yaml
vary:
  - key: controller.r
    distribution: {type: log_uniform, count: 3, low: 0, high: 2}
