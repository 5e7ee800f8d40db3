# expect: map_axis.yaml:7:6: 'map.x' = 'mass' is not an axis's name
base: ../balance.yaml
vary:
  - key: seed
    values: [1, 2]
map:
  x: mass
