# The paper's drones (Sect. 5) in a uniform wind: certify r for each speed and direction
# (`fleetrhc sweep examples/wind_sweep.yaml --samples 300 --out DIR`; docs/results.md).
config: paper_drones.yaml
axes:
  wind_speed: [0, 1, 2, 4]
  wind_toward_deg: [0, 90, 180, 270]
certify:
  r_min: 22
  r_max: 30
  resolution: 2
