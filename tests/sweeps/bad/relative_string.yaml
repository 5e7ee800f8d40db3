# expect: relative_string.yaml:4:5: relative: 'plant.model' has no numeric value in the base scenario
base: ../balance.yaml
vary:
  - key: plant.model
    relative: true
    values: [1, 2]
