# Monte-Carlo check of the robust certificate (docs/robust.md): the paper's four drones under
# the controller, with unknown gusts and position errors inside the bound the certificate
# assumes. `fleetrhc montecarlo examples/robust_montecarlo.yaml --runs 100 --out DIR` starts
# each run from a random vector of I(r) (seeded) with its own disturbance seed.
name: robust_montecarlo (paper drones, bounded disturbances)
fleet:
  - model: unicycle
    name: drone
    count: 4
    v_min: 13.0             # m/s
    v_max: 16.0
    accel_max: 0.5          # m/s^2
    yaw_rate_max_deg_s: 30
grid:
  horizon: 7.0              # T = Delta
  steps: 35                 # sigma = 0.2 s
  sample_time: 7.0          # Delta
  integrator: rk4
safety:
  rho_min: 4.0
  r: 31.5                   # m: the smallest r certified for this bound (examples/paper_drones_robust.yaml)
  separation: continuous
  terminal_set:
    radius: 150.0
  disturbance:              # the bound the controller plans for (PlanningSpec): e = 1 m
    position_error: 0.25    # m
    gust: 0.1               # m/s
    model_error: 0.05       # m: arcs against the chords between grid points
cost:
  type: formation           # (55)
  radius: 100.0
simulation:
  duration: 140.0           # s, 20 steps
  vehicles:                 # replaced by random vectors of I(r) in each Monte-Carlo run
    - {name: drone_0, state: [100.0, 0.0, 14.0, 1.5707963]}
    - {name: drone_1, state: [0.0, 100.0, 14.0, 3.1415927]}
    - {name: drone_2, state: [-100.0, 0.0, 14.0, -1.5707963]}
    - {name: drone_3, state: [0.0, -100.0, 14.0, 0.0]}
  disturbances:             # inside the bound: uniform in the disks of the bound
    gust_max: 0.1           # m/s, each drone its own gust
    gust_period: 1.0        # s, redrawn every second
    position_noise_max: 0.25  # m, on every measured position
    seed: 1
  plant:
    substeps: 10            # RK4 at sigma / 10
