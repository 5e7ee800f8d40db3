# A short balance from upright at the centre on the reference plant: passes.
# For the suite's tests (tests/src/suite_cli_test.cpp, tests/suite/).
name: balance
plant:
  model: reference
  parameters: ../../../scenarios/params/rig.yaml
duration_s: 1
initial_state:
  p_m: 0.0
  theta_rad: 0.05
expect:
  max_abs_u: 0.5
  max_abs_p: 0.3
