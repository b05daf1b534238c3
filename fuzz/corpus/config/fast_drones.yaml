# A second fleet for the certificate (docs/results.md): three faster, stiffer drones in a larger
# disk with a larger minimum separation and a shorter sampling time than the paper's example.
name: fast_drones (certificate check beyond the paper's fleet)
fleet:
  - model: unicycle
    name: fast drone
    count: 3              # N_v
    v_min: 18.0           # m/s
    v_max: 24.0           # m/s
    accel_max: 1.0        # m/s^2, |a| <= 1
    yaw_rate_max_deg_s: 45  # |delta| <= 45 deg/s
grid:
  horizon: 6.0            # T = Delta for phi3 / psi, s
  steps: 30               # N; sigma = 0.2 s
  sample_time: 6.0        # Delta, s; N_Delta = 30
safety:
  rho_min: 6.0            # m
  r: 30.0                 # m, separation at Delta
  separation: grid
  terminal_set:           # S: |p| <= rho and v in [v_min, v_max]
    center: [0.0, 0.0]
    radius: 200.0         # rho, m
