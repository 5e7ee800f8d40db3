# expect: burst_unknown_key.yaml:6:64: unknown key 'link.downlink.burst.mean_burst'
plant:
  parameters: ../../../scenarios/params/rig.yaml
link:
  downlink:
    burst: {p_good_bad: 0.1, p_bad_good: 0.25, loss_in_bad: 1, mean_burst: 4}
