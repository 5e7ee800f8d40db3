# expect: params_bad/neg_length.yaml:4:17: 'pendulum.rod_length_m' = -0.2 is out of range (0, inf]
plant:
  parameters: params_bad/neg_length.yaml
