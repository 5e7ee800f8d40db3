name: burst_loss
description: balancing with bursts of 4 lost commands (mean), 20 % of them, and a 1.0 N tip push, 8-input plans
seed: 1
duration_s: 6
plant:
  model: bullet
  parameters: params/rig.yaml
controller:
  horizon: 60
  sample_s: 0.025000000000000001
  euler_substeps: 10
  q: [1, 10, 0.0001, 0.0001]
  r: 0.10000000000000001
  u_max: 0.5
  p_max: 0.69999999999999996
  position_bound: stopping_point
  braking_fraction: 0.80000000000000004
  slack_l1: 100000
  slack_l2: 1000
  delay_compensation_s: 0.0050000000000000001
  plan_inputs_sent: 8
  warm_start: feedback
  feedback_angle_rad: 0.59999999999999998
  max_sqp_iterations: 4
  kkt_tolerance: 9.9999999999999995e-07
  max_qp_iterations: 400
  step_deadline_s: 0
  theta_cost: periodic
  terminal_cost: none
  q_energy: 20
  lqr_guess: true
  estimator: ekf
  ekf_position_std_m: 5.0000000000000002e-05
  ekf_angle_std_rad: 0.0015
  ekf_velocity_noise: 0.5
  ekf_angular_velocity_noise: 2
  ekf_bias_noise: 0.02
  ekf_bias_max: 0.14999999999999999
  profile: default
timing:
  compute_delay: fixed
  compute_delay_s: 0.001
  physics_rate_hz: 5000
link:
  uplink:
    latency_s: 0.002
    jitter: exponential
    jitter_s: 0.001
    loss_probability: 0
    duplicate_probability: 0
    reorder_probability: 0
    reorder_delay_s: 0.029999999999999999
    corrupt_probability: 0
  downlink:
    latency_s: 0.002
    jitter: exponential
    jitter_s: 0.001
    loss_probability: 0
    duplicate_probability: 0
    reorder_probability: 0
    reorder_delay_s: 0.029999999999999999
    corrupt_probability: 0
    burst: {p_good_bad: 0.0625, p_bad_good: 0.25, loss_in_bad: 1}
  watchdog_timeout_s: 0.22500000000000001
  pwm_full_scale: 1000000
  transport: virtual
  keep_cpus_awake: false
  rearm_after_frames: 1
plausibility:
  enabled: true
  max_abs_p_m: 0.85000000000000009
  max_speed_m_per_s: 11.25
  max_angular_speed_rad_per_s: 65.730610683845086
  max_non_finite_s: 0.10000000000000001
sensors:
  noise: false
  p_noise_counts: 0
  theta_noise_counts: 0
initial_state:
  p_m: 0
  theta_rad: 0
  v_m_per_s: 0
  omega_rad_per_s: 0
events:
  - type: tip_impulse
    t_s: 1
    force_N: 1
    duration_s: 0.050000000000000003
    direction_deg: 0
expect:
  hold_upright_s: 3
  upright_tolerance_rad: 0.050000000000000003
  max_abs_u: 0.5
  max_abs_p: 0.71999999999999997
  max_position_violation: 0.02
