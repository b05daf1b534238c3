"""Fig. 2 of Gonzalez & Polak (2010) from Python: two drones 23 m apart, head-on at v_max,
and the two others crossing; the controls that keep them farthest apart over [0, Delta]
(phi3, the paper's (42)), re-checked by the independent rollout, drawn with matplotlib.

    PYTHONPATH=build/python python3 examples/python/fig2.py [OUT.png]
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import fleetrhc as fr  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
out = sys.argv[1] if len(sys.argv) > 1 else "fig2.png"

cfg = fr.load_config(os.path.join(HERE, "..", "paper_drones.yaml"))
z = fr.load_zeta(os.path.join(HERE, "..", "paper_zeta.json"))
res = fr.phi3(cfg, z, r=23.0)
roll = fr.rollout(cfg, z, res)  # the independent checker on phi3's controls
assert roll.feasible, roll.violations

fig, ax = plt.subplots(figsize=(6.5, 6.5))
for i, name in enumerate(cfg.vehicle_names):
    p = roll.positions[i, : cfg.sample_steps + 1]
    line, = ax.plot(p[:, 0], p[:, 1], "-", lw=1.5, label=name)
    ax.plot(p[:, 0], p[:, 1], ".", ms=3, color=line.get_color())
    heading = z[i, 3]
    ax.arrow(p[0, 0], p[0, 1], 6 * np.cos(heading), 6 * np.sin(heading), width=0.6,
             color=line.get_color(), length_includes_head=True)
i, j = roll.binding_pair
k = roll.binding_step
ax.plot(*zip(roll.positions[i, k], roll.positions[j, k]), "k--", lw=1,
        label=f"closest: {roll.min_distance:.2f} m at step {k}")
ax.set_aspect("equal")
ax.grid(alpha=0.3)
ax.set_xlabel("x [m]")
ax.set_ylabel("y [m]")
ax.set_title(f"phi3(23 m) = {res.phi3:.3f} m$^2$ ({res.status}): min distance "
             f"{res.min_distance:.2f} m > rho_min = {cfg.rho_min:g} m", fontsize=10)
ax.legend(loc="upper right", fontsize=8)
fig.tight_layout()
fig.savefig(out, dpi=120)
print(f"{out}: phi3 = {res.phi3:.6f} m^2, min distance {res.min_distance:.4f} m ({res.status})")
