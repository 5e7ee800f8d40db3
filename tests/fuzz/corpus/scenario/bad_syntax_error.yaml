# expect: syntax_error.yaml:3:11: YAML syntax error: end of map flow not found
plant: {parameters: x
duration_s: 3
