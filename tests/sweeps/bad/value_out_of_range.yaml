# expect: value_out_of_range.yaml:4:5: run 1: --set controller.u_max=1.5: 'controller.u_max' = 1.5 is out of range (0, 1]
base: ../balance.yaml
vary:
  - key: controller.u_max
    values: [0.5, 1.5]
