cart:
  mass_kg: 1
pendulum:
  rod_length_m: -0.2
