# expect: lhs_count.yaml:7:62: 'vary[0].distribution.count' is for a grid; here the sweep's samples and seed decide
base: ../balance.yaml
design: random
samples: 10
vary:
  - key: controller.r
    distribution: {type: uniform, low: 0.01, high: 1, count: 5}
