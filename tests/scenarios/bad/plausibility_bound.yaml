# expect: plausibility_bound.yaml:5:22: 'plausibility.max_speed_m_per_s' = 0 is out of range (0, inf]
plant:
  parameters: ../../../scenarios/params/rig.yaml
plausibility:
  max_speed_m_per_s: 0
