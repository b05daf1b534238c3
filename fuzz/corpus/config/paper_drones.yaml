# The paper's Sect. 5 example: four drones (46)-(48) in a holding pattern confined to a disk.
name: paper_drones (Gonzalez & Polak 2010, Sect. 5)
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
safety:
  rho_min: 4.0            # m
  r: 23.0                 # m, separation at Delta (Table 1: 23, 25, 27)
  separation: grid        # the paper's (41): grid points only, to compare with Table 1
  terminal_set:           # S (50): |p| <= rho and v in [v_min, v_max]
    center: [0.0, 0.0]
    radius: 150.0         # rho, m
