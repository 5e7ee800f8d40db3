# expect: impulse_on_reference.yaml:6:5: events[0]: a tip_impulse needs plant.model: bullet
plant:
  model: reference
  parameters: ../../../scenarios/params/rig.yaml
events:
  - {type: tip_impulse, t_s: 1, force_N: 1, duration_s: 0.05}
