# expect: prediction_not_mapping.yaml:6:35: 'expect.max_prediction_error_theta_rad' must be a mapping of keys to values
plant:
  model: reference
  parameters: ../../../scenarios/params/rig.yaml
expect:
  max_prediction_error_theta_rad: 0.05
