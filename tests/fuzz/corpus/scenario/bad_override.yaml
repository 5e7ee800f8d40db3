# expect: bad_override.yaml:5:27: in plant.overrides: 'pendulum.rod_mass_kg' = -0.1 is out of range (0, inf]
plant:
  parameters: ../../../scenarios/params/rig.yaml
  overrides:
    pendulum.rod_mass_kg: -0.1
