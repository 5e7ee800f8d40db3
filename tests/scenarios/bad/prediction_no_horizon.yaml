# expect: prediction_no_horizon.yaml:6:35: missing required key 'expect.max_prediction_error_theta_rad.horizon'
plant:
  model: reference
  parameters: ../../../scenarios/params/rig.yaml
expect:
  max_prediction_error_theta_rad: {limit: 0.05}
