# expect: lhs_needs_samples.yaml:2:1: missing required key 'samples' (latin_hypercube takes that many runs)
base: ../balance.yaml
design: latin_hypercube
vary:
  - key: controller.r
    range: {from: 0.1, to: 0.3}
