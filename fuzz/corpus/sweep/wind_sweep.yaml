# The paper's drones (Sect. 5) in a uniform wind: the certified r for each speed and direction
# (docs/results.md, "Wind, sweeps and MPI"):
#   fleetrhc sweep examples/wind_sweep.yaml --samples 5000 --edge-starts 64 --early-stop --out DIR
# A calm has no direction: wind_speed 0 is certified once for all four.
config: base.yaml
axes:
  wind_speed: [0, 0.5, 1, 2, 4, 6, 8]
  wind_toward_deg: [0, 90, 180, 270]
certify:
  r_min: 24
  r_max: 28
  resolution: 0.5
