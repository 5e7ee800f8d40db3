# expect: duplicate_key.yaml:5:1: duplicate key 'duration_s' (first given at line 4)
plant:
  parameters: ../../../scenarios/params/rig.yaml
duration_s: 3
duration_s: 4
