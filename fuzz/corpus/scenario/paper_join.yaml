# The paper's RHC example (Sect. 5, Figs. 3-6): three drones circling at r_hat = 100 m and a
# fourth joining them, cost (55), Delta = 7 s, the models and bounds of Sect. 5.
# r = 26 m is certified for this fleet as the controller predicts it (RK4, separation between
# samples): psi(26) = 5.56 m >= rho_min (`fleetrhc psi examples/paper_drones_rk4.yaml --r 26`,
# docs/results.md).
name: paper_join (Gonzalez & Polak 2010, Sect. 5, Figs. 3-6)
fleet:
  - model: unicycle
    name: drone
    count: 4
    v_min: 13.0             # m/s
    v_max: 16.0
    accel_max: 0.5          # m/s^2
    yaw_rate_max_deg_s: 30
grid:
  horizon: 7.0              # T = Delta, as for psi
  steps: 35                 # sigma = 0.2 s
  sample_time: 7.0          # Delta, N_Delta = 35
  integrator: rk4           # predictions that match the plant (Euler (37) is metres off)
safety:
  rho_min: 4.0
  r: 26.0
  separation: continuous
  terminal_set:
    radius: 150.0           # rho
cost:
  type: formation           # (55)
  radius: 100.0             # r_hat
simulation:
  duration: 140.0           # s, 20 steps
  vehicles:                 # state: px, py (m), v (m/s), theta (rad)
    - name: drone_0
      state: [0.0, 100.0, 14.0, 3.14159265]
    - name: drone_1
      state: [-86.6025404, -50.0, 14.0, -1.04719755]
    - name: drone_2
      state: [86.6025404, -50.0, 14.0, 1.04719755]
    - name: drone_3         # the joiner: outside S, flying straight in
      state: [-190.0, 10.0, 15.0, 0.0]
      member: false
      path:
        - {at: 0.0, input: [0.0, 0.0]}
  plant:
    substeps: 10            # RK4 at sigma / 10 = 0.02 s
  controller:
    # Between samples a turning drone flies an arc, not the chord the continuous separation
    # measures: at most v sigma^2 delta_max / 8 = 0.042 m each, 0.084 m for a pair.
    separation_margin: 0.1  # m
    # Condition the solve so the plans track (55) closely: the formation settles on the
    # circle (unscaled, the joiner weaves 70-97 m from the centre; docs/results.md).
    scale_variables: true
  output:
    snapshots: [0, 7, 14, 21]
    animation: gif
