# expect: burst_missing_key.yaml:6:12: missing required key 'link.downlink.burst.loss_in_bad'
plant:
  parameters: ../../../scenarios/params/rig.yaml
link:
  downlink:
    burst: {p_good_bad: 0.1, p_bad_good: 0.25}
