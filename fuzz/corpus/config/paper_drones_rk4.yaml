# The paper's Sect. 5 fleet as the controller of examples/paper_join.yaml predicts it: RK4 steps
# and the separation measured between samples (certifies r = 26 m: docs/results.md).
name: paper_drones_rk4 (Gonzalez & Polak 2010, Sect. 5, RK4, continuous separation)
fleet:
  - model: unicycle
    name: drone
    count: 4              # N_v
    v_min: 13.0           # m/s
    v_max: 16.0           # m/s
    accel_max: 0.5        # m/s^2, |a| <= 0.5
    yaw_rate_max_deg_s: 30  # |delta| <= 30 deg/s
grid:
  horizon: 7.0            # T = Delta for phi3 / psi, s
  steps: 35               # N; sigma = 0.2 s
  sample_time: 7.0        # Delta, s; N_Delta = 35
  integrator: rk4
safety:
  rho_min: 4.0            # m
  r: 26.0
  separation: continuous
  terminal_set:           # S (50): |p| <= rho and v in [v_min, v_max]
    center: [0.0, 0.0]
    radius: 150.0         # rho, m
