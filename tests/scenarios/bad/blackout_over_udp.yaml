# expect: blackout_over_udp.yaml:7:5: events[0]: a blackout needs link.transport: virtual
plant:
  parameters: ../../../scenarios/params/rig.yaml
link:
  transport: udp
events:
  - {type: blackout, t_s: 1, duration_s: 0.5}
