# expect: burst_never_ends.yaml:8:19: 'link.uplink.burst.p_bad_good' = 0 is out of range (0, 1]
plant:
  parameters: ../../../scenarios/params/rig.yaml
link:
  uplink:
    burst:
      p_good_bad: 0.1
      p_bad_good: 0
      loss_in_bad: 1
