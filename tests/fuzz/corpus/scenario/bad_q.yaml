# expect: bad_q.yaml:5:14: 'controller.q' entries must be finite numbers >= 0
plant:
  parameters: ../../../scenarios/params/rig.yaml
controller:
  q: [1, 10, -1, 0]
