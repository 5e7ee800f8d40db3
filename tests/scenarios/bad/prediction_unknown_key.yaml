# expect: prediction_unknown_key.yaml:6:62: unknown key 'expect.rms_prediction_error_theta_rad.against'
plant:
  model: reference
  parameters: ../../../scenarios/params/rig.yaml
expect:
  rms_prediction_error_theta_rad: {horizon: 10, limit: 0.05, against: truth}
