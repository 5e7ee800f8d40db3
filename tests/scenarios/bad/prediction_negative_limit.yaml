# expect: prediction_negative_limit.yaml:6:56: 'expect.max_prediction_error_theta_rad.limit' = -0.05 is out of range [0, inf]
plant:
  model: reference
  parameters: ../../../scenarios/params/rig.yaml
expect:
  max_prediction_error_theta_rad: {horizon: 10, limit: -0.05}
