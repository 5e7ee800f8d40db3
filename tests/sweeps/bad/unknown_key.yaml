# expect: unknown_key.yaml:3:1: unknown key 'desing'
base: ../balance.yaml
desing: grid
vary:
  - key: seed
    values: [1, 2]
