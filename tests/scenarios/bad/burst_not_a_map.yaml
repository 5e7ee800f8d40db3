# expect: burst_not_a_map.yaml:6:12: 'link.downlink.burst' must be a mapping of keys to values
plant:
  parameters: ../../../scenarios/params/rig.yaml
link:
  downlink:
    burst: 0.2
