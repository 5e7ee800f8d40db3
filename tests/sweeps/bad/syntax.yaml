# expect: syntax.yaml:4:1: YAML syntax error: end of sequence flow not found
base: ../balance.yaml
vary: [
