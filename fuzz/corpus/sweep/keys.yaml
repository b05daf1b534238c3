config: base.yaml
axes:
  safety.rho_min: [3, 4]
  grid.steps: [35]
certify: {r_min: 20, r_max: 30, resolution: 0.25}
