# Swing-up grid run 0 (scripts/swing_grid.py): bullet plant,
# mass x0.7, friction x0.5, torque constant x0.85.
name: corner_00
description: swing-up from near hanging, judged by its expectations
seed: 1
plant:
  model: bullet
  parameters: ../params/rig.yaml
  overrides:
    pendulum.rod_mass_kg: 0.084
    pendulum.tip_mass_kg: 0.021
    cart.viscous_friction_Ns_per_m: 0.3
    cart.coulomb_friction_N: 0.1
    pendulum.viscous_friction_Nms_per_rad: 0.00075
    pendulum.coulomb_friction_Nm: 0.00025
    motor.torque_constant_Nm_per_A: 0.051
    motor.back_emf_constant_Vs_per_rad: 0.051
duration_s: 10
initial_state:
  p_m: -0.0156
  theta_rad: 3.0918
  v_m_per_s: -0.0106
  omega_rad_per_s: -0.0905
timing:
  compute_delay: fixed
  compute_delay_s: 0.00181
sensors:
  noise: true
  p_noise_counts: 1.0
  theta_noise_counts: 1.0
expect:
  upright_within_s: 7.0
  hold_upright_s: 3.0
  upright_tolerance_rad: 0.05
  max_abs_u: 0.5
  max_abs_p: 0.72
  max_position_violation: 0.02
  max_deadline_misses: 0
