# expect: duplicate_key.yaml:6:5: vary[1]: 'seed' is varied by another axis
base: ../balance.yaml
vary:
  - key: seed
    values: [1, 2]
  - key: seed
    name: again
    values: [3]
