# Nine of the paper's drones (Sect. 5) as the controller flies them (RK4, separation between samples)
# with bounded unknown disturbances: the robust certificate (docs/robust.md).
#   fleetrhc psi examples/holding_9_robust.yaml --r 31.5 (the r examples/soak_day.yaml flies)
# certifies r with phi3 solved for rho_min + 2e over [0, Delta], r + 2e at Delta and S shrunk
# by e, from measured states r - 2 eta apart in S grown by eta (e = eta + g Delta + epsilon).
name: "holding_9_robust: the soak day's pattern, nine of the paper's drones, bounded disturbances"
fleet:
  - model: unicycle
    name: drone
    count: 9              # N_v: the soak day's pattern (examples/soak_day.yaml)
    v_min: 13.0           # m/s
    v_max: 16.0           # m/s
    accel_max: 0.5        # m/s^2, |a| <= 0.5
    yaw_rate_max_deg_s: 30  # |delta| <= 30 deg/s
grid:
  horizon: 7.0            # T = Delta, s
  steps: 35               # sigma = 0.2 s
  sample_time: 7.0        # Delta, s
  integrator: rk4
safety:
  rho_min: 4.0            # m
  r: 31.5                 # m, at Delta: certified for 4 drones under this bound; checked for 9 (docs/results.md)
  separation: continuous
  terminal_set:
    center: [0.0, 0.0]
    radius: 150.0         # rho, m
  disturbance:
    position_error: 0.25  # m, eta: each measured position within 0.25 m of the truth
    gust: 0.1             # m/s, g: an unknown gust of at most 0.1 m/s on each drone
    # m, epsilon: the arc a turning drone flies between grid points is within
    # v_max sigma^2 delta_max / 8 = 0.042 m of the chord the separation measures
    model_error: 0.05
