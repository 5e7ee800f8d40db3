# expect: base_missing.yaml:2:7: base scenario '/nonexistent/nothing.yaml' not found
base: /nonexistent/nothing.yaml
vary:
  - key: seed
    values: [1, 2]
