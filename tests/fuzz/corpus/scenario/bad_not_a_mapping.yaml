# expect: not_a_mapping.yaml:2:1: 'document' must be a mapping of keys to values
- just
- a list
