# expect: overrun_below_sample.yaml:6:71: 'events[0].compute_delay_s' = 0.02 is out of range (0.025, 10]
plant:
  parameters: ../../../scenarios/params/rig.yaml
duration_s: 5
events:
  - {type: compute_overrun, t_s: 1, duration_s: 0.5, compute_delay_s: 0.02}
