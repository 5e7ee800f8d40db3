# expect: plan_inputs_beyond_horizon.yaml:5:3: plan_inputs_sent 8 outside [1, 6] (at most 16 and the horizon)
plant:
  parameters: ../../../scenarios/params/rig.yaml
controller:
  horizon: 6
  plan_inputs_sent: 8
