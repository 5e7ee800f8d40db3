# expect: event_after_end.yaml:6:28: 'events[0].t_s' = 20 is out of range [0, 5]
plant:
  parameters: ../../../scenarios/params/rig.yaml
duration_s: 5
events:
  - {type: set_point, t_s: 20, p_m: 0.1}
