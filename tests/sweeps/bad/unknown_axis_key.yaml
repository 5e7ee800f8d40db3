# expect: unknown_axis_key.yaml:5:5: unknown key 'vary[0].step'
base: ../balance.yaml
vary:
  - key: seed
    step: 1
    values: [1, 2]
