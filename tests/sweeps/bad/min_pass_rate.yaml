# expect: min_pass_rate.yaml:7:18: 'expect.min_pass_rate' = 1.5 is out of range [0, 1]
base: ../balance.yaml
vary:
  - key: seed
    values: [1, 2]
expect:
  min_pass_rate: 1.5
