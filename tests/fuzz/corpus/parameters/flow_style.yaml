gravity_m_per_s2: 9.81
cart: {mass_kg: 1.2}
