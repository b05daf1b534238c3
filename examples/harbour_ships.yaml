# A third fleet for the certificate (docs/results.md, session 14): three slow ships in a large
# harbour, with a long sampling time and a coarse grid. At 10 deg/s they could not come back
# into S within Delta from its edge (phi3 = 0 at every r): 20 deg/s turns them 200 degrees.
#   fleetrhc certify examples/harbour_ships.yaml --r-max 50 --resolution 0.5
name: harbour_ships (certificate check beyond the paper's fleet)
fleet:
  - model: unicycle
    name: ship
    count: 3              # N_v
    v_min: 3.0            # m/s
    v_max: 6.0            # m/s
    accel_max: 0.2        # m/s^2
    yaw_rate_max_deg_s: 20
grid:
  horizon: 10.0           # T = Delta, s
  steps: 20               # sigma = 0.5 s
  sample_time: 10.0       # Delta, s
safety:
  rho_min: 10.0           # m
  r: 33.0                 # m, at Delta: certified (docs/results.md); 32.5 m is not
  separation: grid
  terminal_set:
    center: [0.0, 0.0]
    radius: 300.0         # rho, m
