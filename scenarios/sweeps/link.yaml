# Balancing through a tip push (../tip_disturbance.yaml) over the link: its
# latency each way, its loss each way, and three seeds of the loss draws.
# A grid of 4 x 4 x 3 = 48 runs; the map shows the pass rate over latency
# and loss (the seeds pooled), with a panel for every pair of axes.
# Format: docs/sweep.md.
name: link
description: tip push while balancing over link latency and loss
base: ../tip_disturbance.yaml
design: grid
vary:
  - name: latency_s
    key: [link.uplink.latency_s, link.downlink.latency_s]
    values: [0, 0.002, 0.005, 0.01]
  - name: loss
    key: [link.uplink.loss_probability, link.downlink.loss_probability]
    values: [0, 0.02, 0.05, 0.1]
  - key: seed
    values: [1, 2, 3]
expect:
  min_pass_rate: 0.9
map:
  x: latency_s
  y: loss
  metric: pass
