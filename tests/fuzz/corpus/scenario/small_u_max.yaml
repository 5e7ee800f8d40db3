# exp0, 21]
plant:
  parameters: ../..ƒ/../scenarios/params/rig.yaml
controller:
  u_max: 0.1
