# expect: missing_parameters.yaml:3:15: parameter file
plant:
  parameters: no_such_file.yaml
