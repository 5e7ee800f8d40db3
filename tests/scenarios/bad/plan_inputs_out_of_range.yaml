# expect: plan_inputs_out_of_range.yaml:5:21: 'controller.plan_inputs_sent' = 17 is out of range [1, 16]
plant:
  parameters: ../../../scenarios/params/rig.yaml
controller:
  plan_inputs_sent: 17
