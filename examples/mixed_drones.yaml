# A mixed fleet for the certificate (docs/results.md, session 14): two fast drones that turn
# slowly and two slow ones that turn fast. The worst cases are two fast drones and a slow one
# converging, each at its own v_max.
#   fleetrhc certify examples/mixed_drones.yaml --resolution 0.5
name: mixed_drones (certificate check beyond the paper's fleet)
fleet:
  - model: unicycle
    name: fast
    count: 2
    v_min: 15.0           # m/s
    v_max: 20.0
    accel_max: 1.0        # m/s^2
    yaw_rate_max_deg_s: 35
  - model: unicycle
    name: slow
    count: 2
    v_min: 8.0
    v_max: 12.0
    accel_max: 0.5
    yaw_rate_max_deg_s: 40
grid:
  horizon: 6.0            # T = Delta, s
  steps: 30               # sigma = 0.2 s
  sample_time: 6.0        # Delta, s
safety:
  rho_min: 5.0            # m
  r: 30.0                 # m, at Delta: certified (docs/results.md); 29.5 m is not
  separation: grid
  terminal_set:
    center: [0.0, 0.0]
    radius: 180.0         # rho, m
