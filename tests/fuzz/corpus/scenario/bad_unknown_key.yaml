# expect: unknown_key.yaml:4:1: unknown key 'duraton_s'
plant:
  parameters: ../../../scenarios/params/rig.yaml
duraton_s: 3
