#!/usr/bin/env python3
"""Solve time per RHC step against fleet size, log-log, from `rhc_benchmark --json`.

Usage: scripts/plot_scaling.py BENCH.json OUT.png
Per solver: the median (markers, with the 95th percentile as a bar) and the least-squares fit
median ~ c N^k on the log-log axes, whose exponent k is printed and shown in the legend.
"""
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    rows = json.load(open(sys.argv[1]))["results"]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for solver in dict.fromkeys(r["solver"] for r in rows):
        pts = sorted((r["vehicles"], r["median_solve_s"], r["p95_solve_s"])
                     for r in rows if r["solver"] == solver)
        n = [p[0] for p in pts]
        med = [1e3 * p[1] for p in pts]
        p95 = [1e3 * p[2] for p in pts]
        lx = [math.log(v) for v in n]
        ly = [math.log(v) for v in med]
        mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
        k = (sum((a - mx) * (b - my) for a, b in zip(lx, ly)) /
             max(1e-300, sum((a - mx) ** 2 for a in lx)))
        c = math.exp(my - k * mx)
        line = ax.plot(n, med, "o", label=f"{solver}: median, fit N^{k:.2f}")[0]
        ax.vlines(n, med, p95, color=line.get_color(), alpha=0.4)
        ax.plot([n[0], n[-1]], [c * n[0] ** k, c * n[-1] ** k], "-", color=line.get_color())
        print(f"{solver}: median solve time ~ {c:.3g} ms * N^{k:.3f} over N = {n}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(sorted({r["vehicles"] for r in rows}))
    ax.get_xaxis().set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax.get_xaxis().set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("drones N")
    ax.set_ylabel("solve time per step, ms (median; bar to p95)")
    ax.set_title("OCP 2.1 per RHC step (rhc_benchmark, T = Δ = 7 s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
