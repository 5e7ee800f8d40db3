# expect: bad_design.yaml:3:9: 'design' = 'sobol' is not one of: grid, latin_hypercube, random
base: ../balance.yaml
design: sobol
vary:
  - key: seed
    values: [1, 2]
