# expect: bad_plant.yaml:3:10: 'plant.model' = 'mujoco' is not one of: bullet, reference
plant:
  model: mujoco
  parameters: ../../../scenarios/params/rig.yaml
