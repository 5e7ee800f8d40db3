# expect: prediction_horizon_zero.yaml:7:14: 'expect.max_prediction_error_p_m.horizon' = 0 is out of range [1, 1000]
plant:
  model: reference
  parameters: ../../../scenarios/params/rig.yaml
expect:
  max_prediction_error_p_m:
    horizon: 0
    limit: 0.01
