# expect: unknown_override.yaml:5:26: in plant.overrides: unknown key 'pendulum.rod_mas_kg'
plant:
  parameters: ../../../scenarios/params/rig.yaml
  overrides:
    pendulum.rod_mas_kg: 0.1
