# expect: out_of_range.yaml:5:10: 'controller.u_max' = 1.5 is out of range (0, 1]
plant:
  parameters: ../../../scenarios/params/rig.yaml
controller:
  u_max: 1.5
