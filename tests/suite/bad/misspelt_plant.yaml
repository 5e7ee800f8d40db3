duraton_s: 3
plnt:
  parameters: ../../../scenarios/params/rig.yaml
