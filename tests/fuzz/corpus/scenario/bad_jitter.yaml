# expect: bad_jitter.yaml:6:13: 'link.uplink.jitter' = 'gaussian' is not one of: none, uniform, exponential
plant:
  parameters: ../../../scenarios/params/rig.yaml
link:
  uplink:
    jitter: gaussian
