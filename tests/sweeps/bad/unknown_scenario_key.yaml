# expect: unknown_scenario_key.yaml:4:5: run 0: --set controller.horizn=10: unknown key 'controller.horizn'
base: ../balance.yaml
vary:
  - key: controller.horizn
    values: [10, 20]
