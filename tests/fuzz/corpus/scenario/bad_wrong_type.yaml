# expect: wrong_type.yaml:4:13: 'duration_s' must be a number, got 'ten'
plant:
  parameters: ../../../scenarios/params/rig.yaml
duration_s: ten
