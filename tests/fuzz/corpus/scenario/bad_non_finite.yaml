# expect: non_finite.yaml:5:20: 'timing.compute_delay_s' must be finite, got '.inf'
plant:
  parameters: ../../../scenarios/params/rig.yaml
timing:
  compute_delay_s: .inf
