# Physical parameters of the reference rig (SI units; the unit is in each
# key's name). Format and derivation: docs/parameters.md, docs/model.md.
gravity_m_per_s2: 9.81

cart:
  mass_kg: 1.0
  viscous_friction_Ns_per_m: 0.6
  coulomb_friction_N: 0.2

pendulum:
  rod_length_m: 0.35
  rod_mass_kg: 0.12
  tip_mass_kg: 0.03
  viscous_friction_Nms_per_rad: 0.0015
  coulomb_friction_Nm: 0.0005

motor:
  resistance_ohm: 2.6
  inductance_H: 0.18e-3
  torque_constant_Nm_per_A: 0.06
  back_emf_constant_Vs_per_rad: 0.06
  rotor_inertia_kgm2: 1.5e-5

drive:
  supply_voltage_V: 22.5
  pulley_radius_m: 0.03
  belt_stiffness_N_per_m: 8000
  belt_damping_Ns_per_m: 15

encoders:
  cart_counts_per_rev: 4096
  pendulum_counts_per_rev: 4096

rail:
  end_stop_m: 0.8
  restitution: 0.3
