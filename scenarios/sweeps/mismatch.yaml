# The swing-up (../swing_up.yaml) over the plant's pendulum mass (x0.7 to
# x1.3) and cart friction (viscous and Coulomb, x0.5 to x2, log-uniform),
# the controller on the nominal parameter file: 1000 runs of a Latin
# hypercube. Format: docs/sweep.md.
name: mismatch
description: swing-up over pendulum mass and cart friction, plant only
base: ../swing_up.yaml
design: latin_hypercube
samples: 1000
seed: 1
vary:
  - name: mass_factor
    key: [plant.overrides.pendulum.rod_mass_kg, plant.overrides.pendulum.tip_mass_kg]
    relative: true
    range: {from: 0.7, to: 1.3}
  - name: friction_factor
    key: [plant.overrides.cart.viscous_friction_Ns_per_m, plant.overrides.cart.coulomb_friction_N]
    relative: true
    distribution: {type: log_uniform, low: 0.5, high: 2}
expect:
  min_pass_rate: 0.95
map:
  x: mass_factor
  y: friction_factor
  metric: pass
