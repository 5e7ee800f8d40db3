# expect: prediction_horizon_not_integer.yaml:6:39: 'expect.rms_prediction_error_p_m.horizon' must be an integer
plant:
  model: reference
  parameters: ../../../scenarios/params/rig.yaml
expect:
  rms_prediction_error_p_m: {horizon: 2.5, limit: 0.01}
