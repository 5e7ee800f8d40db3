# expect: two_kinds.yaml:4:5: vary[0]: give exactly one of values, range, distribution
base: ../balance.yaml
vary:
  - key: seed
    values: [1, 2]
    range: {from: 1, to: 3, step: 1}
