# expect: no_base.yaml:2:1: missing required key 'base' (the base scenario file)
vary:
  - key: seed
    values: [1, 2]
