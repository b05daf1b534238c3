#!/usr/bin/env python3
"""An independent attack on a certified separation r: three (or more) vehicles converging.

It shares nothing with the psi search but the `fleetrhc phi3` command: its own
parametrisation (a general triangle with sides >= r, or with --vehicles 4 a general
quadrilateral with every pair >= r; each vehicle aimed at the centroid and turned by its own
twist, its own speed), random global sampling, then a pattern search from
the best few. Every move is taken only when a wider multi-start (48 structured starts plus
the random ones) confirms it: a screening phi3 that under-solves would otherwise draw the
walk into holes that are not worst cases. The final configuration is re-solved with 128
structured and with 256 random starts; the least of those is the attack's value.

Usage:
  scripts/attack_triangles.py CONFIG R [--samples 600] [--seed 1] [--cli build/apps/fleetrhc/fleetrhc]
      [--out ATTACK.json] [--jobs 2] [--refine 3] [--separation grid|continuous] [--vehicles 3]
      [--members I,J,K]
K = --vehicles vehicles form the polygon: the first K, or those --members names (indices in the
fleet's order, entries expanded by their count), each with its own entry's speed range; any
others are put far out, on S's edge. Every vehicle must be a unicycle ([x, y, v, heading]). Under a disturbance bound (safety.disturbance) the
states are measurements, and their pairs may be 2 eta closer than r (docs/robust.md): the
triangle's sides are then at least r - 2 eta. ATTACK.json is a ZETA.json for `fleetrhc phi3`,
`rollout` and `challenge`.
"""
import argparse
import json
import math
import os
import random
import subprocess
import sys
import tempfile
from multiprocessing import Pool

import yaml

ARGS = None
SETUP = {}


def parse():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("config")
    p.add_argument("r", type=float)
    p.add_argument("--samples", type=int, default=600)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--cli", default="build/apps/fleetrhc/fleetrhc")
    p.add_argument("--out", default=None)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--refine", type=int, default=3, help="pattern searches from the best samples")
    p.add_argument("--separation", default=None, help="grid | continuous (default: the config's)")
    p.add_argument("--vehicles", type=int, default=3, help="vehicles converging (3 or 4)")
    p.add_argument("--members", default=None,
                   help="comma-separated indices of the converging vehicles (default: the first K)")
    return p.parse_args()


def setup(args):
    cfg = yaml.safe_load(open(args.config))
    entries = cfg["fleet"]
    vehicles = [e for e in entries for _ in range(int(e.get("count", 1)))]
    count = len(vehicles)
    if args.vehicles not in (3, 4):
        sys.exit(f"--vehicles: found {args.vehicles}, expected 3 or 4")
    if count < args.vehicles:
        sys.exit(f"{args.config}: fleet has {count} vehicles; the attack needs {args.vehicles}")
    for i, e in enumerate(vehicles):
        if e.get("model") != "unicycle":
            sys.exit(f"{args.config}: vehicle {i} is a {e.get('model')!r}; the attack needs unicycles")
    members = list(range(args.vehicles))
    if args.members is not None:
        try:
            members = [int(m) for m in args.members.split(",")]
        except ValueError:
            sys.exit(f"--members: found {args.members!r}, expected comma-separated vehicle indices")
        if (len(members) != args.vehicles or len(set(members)) != len(members)
                or any(m < 0 or m >= count for m in members)):
            sys.exit(f"--members: found {args.members!r}, expected {args.vehicles} distinct "
                     f"indices in 0..{count - 1}")
    ts = cfg["safety"]["terminal_set"]
    centre = [float(c) for c in ts.get("center", [0.0, 0.0])]
    radius = float(ts["radius"])
    grid = cfg["grid"]
    sigma = float(grid["horizon"]) / int(grid["steps"])
    vlo = [float(vehicles[m]["v_min"]) for m in members]
    vhi = [float(vehicles[m]["v_max"]) for m in members]
    rest = [i for i in range(count) if i not in members]
    others = {}
    for k, i in enumerate(rest):  # far out, evenly on the far side of S, at their lowest speed
        a = math.pi + (k + 1) * 2 * math.pi / (4 * (len(rest) + 1))
        others[i] = [centre[0] + 0.95 * radius * math.cos(a),
                     centre[1] + 0.95 * radius * math.sin(a), float(vehicles[i]["v_min"]),
                     a + math.pi / 2]
    eta = float(cfg["safety"].get("disturbance", {}).get("position_error", 0.0))
    return dict(vlo=vlo, vhi=vhi, centre=centre, others=others, members=members, count=count,
                side=args.r - 2 * eta,
                extra=2 * max(vhi) * sigma / 2)  # up to half a step of head-on closure


# x = [d01, d02, a2, d03, a3, ..., twist_0 .. twist_K-1, speed_0 .. speed_K-1]: vertex i >= 1 at
# distance d0i from vertex 0, at angle a_i from the direction of vertex 1 (a_1 = 0). For K = 3
# that is [d01, d02, angle, t0, t1, t2, s0, s1, s2].
def vertices(x):
    k = ARGS.vehicles
    p = [(0.0, 0.0), (x[0], 0.0)]
    for i in range(2, k):
        d, a = x[2 * i - 3], x[2 * i - 2]
        p.append((d * math.cos(a), d * math.sin(a)))
    return p


def states(x):
    k = ARGS.vehicles
    p = vertices(x)
    if any(math.dist(p[i], p[j]) < SETUP["side"] for i in range(k) for j in range(i + 1, k)):
        return None
    cx = sum(q[0] for q in p) / k
    cy = sum(q[1] for q in p) / k
    twists, speeds = x[2 * k - 3:3 * k - 3], x[3 * k - 3:]
    out = dict(SETUP["others"])
    for m, (px, py), t, s, lo, hi in zip(SETUP["members"], p, twists, speeds, SETUP["vlo"],
                                         SETUP["vhi"]):
        h = math.atan2(cy - py, cx - px) + t
        out[m] = [px - cx + SETUP["centre"][0], py - cy + SETUP["centre"][1], min(hi, max(lo, s)),
                  h]
    return [out[i] for i in range(SETUP["count"])]


def phi3(x, extra_args=()):
    st = states(x)
    if st is None:
        return math.inf
    fd, z = tempfile.mkstemp(suffix=".json")
    os.close(fd)
    o = z + ".out"
    try:
        json.dump({"r": ARGS.r, "states": st}, open(z, "w"))
        subprocess.run([ARGS.cli, "phi3", ARGS.config, "--zeta", z, "--r", str(ARGS.r),
                        "--no-bound", "--json", o, *extra_args,
                        *(["--separation", ARGS.separation] if ARGS.separation else [])],
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
        d = json.load(open(o))
        return d["phi3"] if d["status"] in ("optimal", "local") else math.inf
    except (OSError, ValueError, KeyError):
        return math.inf
    finally:
        for f in (z, o):
            if os.path.exists(f):
                os.remove(f)


def confirmed(x):
    return phi3(x, ("--starts", "48"))


def init(args, s):
    global ARGS, SETUP
    ARGS, SETUP = args, s


def sample(rng):
    r, extra = SETUP["side"], SETUP["extra"]
    vlo, vhi = SETUP["vlo"], SETUP["vhi"]
    speed = lambda i: vhi[i] if rng.random() < 0.5 else rng.uniform(vlo[i], vhi[i])
    side = lambda: r + (rng.uniform(0, extra) if rng.random() < 0.7 else 0.0)
    k = ARGS.vehicles
    motion = lambda: [rng.uniform(-0.3, 0.3) for _ in range(k)] + [speed(i) for i in range(k)]
    if k == 3:
        return [side(), side(), rng.uniform(math.pi / 3 - 0.3, math.pi / 3 + 0.3)] + motion()
    # A parallelogram 0-1-2-3 (sides near r, angle 60..95 deg at vertex 0) and squeezed or
    # stretched from it: vertex 2 moved off 1 + 3 by up to a tenth of r.
    a, b, alpha = side(), side(), rng.uniform(math.radians(60), math.radians(95))
    p3 = (b * math.cos(alpha), b * math.sin(alpha))
    jitter = 0.1 * r if rng.random() < 0.5 else 0.0
    p2 = (a + p3[0] + rng.uniform(-jitter, jitter), p3[1] + rng.uniform(-jitter, jitter))
    return [a, math.hypot(*p2), math.atan2(p2[1], p2[0]), b, alpha] + motion()


def refine(pool, x, v):
    vlo, vhi, k = SETUP["vlo"], SETUP["vhi"], ARGS.vehicles
    shape = [0.5] + [0.5, 0.03] * (k - 2)  # distances and angles alternate after d01
    step = shape + [0.04] * k + [(hi - lo) / 6 for lo, hi in zip(vlo, vhi)]
    twist = range(2 * k - 3, 3 * k - 3)
    for _ in range(60):
        probes = []
        for c in range(len(x)):
            for sign in (1, -1):
                y = list(x)
                y[c] += sign * step[c]
                if c < 2 * k - 3 and (c == 0 or c % 2 == 1):  # a distance from vertex 0
                    y[c] = max(SETUP["side"], y[c])
                if c >= 3 * k - 3:
                    i = c - (3 * k - 3)
                    y[c] = min(vhi[i], max(vlo[i], y[c]))
                if y != x:
                    probes.append(y)
        values = pool.map(phi3, probes)
        best = [i for i in sorted(range(len(probes)), key=lambda i: values[i])[:2] if values[i] < v]
        checked = pool.map(confirmed, [probes[i] for i in best])
        moves = [(c, probes[i]) for c, i in zip(checked, best) if c < v]
        if moves:
            v, x = min(moves)
        else:
            step = [s / 2 for s in step]
            if max(step[c] for c in twist) < 0.002:
                break
    return v, x


def main():
    args = parse()
    s = setup(args)
    init(args, s)
    rng = random.Random(args.seed)
    xs = [sample(rng) for _ in range(args.samples)]
    with Pool(args.jobs, initializer=init, initargs=(args, s)) as pool:
        values = pool.map(phi3, xs)
        ranked = sorted(zip(values, xs), key=lambda t: t[0])[:2 * args.refine]
        checked = pool.map(confirmed, [x for _, x in ranked])
        ranked = sorted(zip(checked, [x for _, x in ranked]), key=lambda t: t[0])[:args.refine]
        print(f"sampled {args.samples}: best confirmed "
              f"{[round(math.sqrt(v), 4) for v, _ in ranked]} m", flush=True)
        best = None
        for v, x in ranked:
            v, x = refine(pool, x, v)
            print(f"refined: {math.sqrt(v):.4f} m at {[round(c, 4) for c in x]}", flush=True)
            if best is None or v < best[0]:
                best = (v, x)
        final = pool.starmap(phi3, [(best[1], ("--starts", "128")),
                                    (best[1], ("--random-starts", "256"))])
    value = max(final)  # phi3 is a max: the better of the two wide multi-starts
    zeta = {"r": args.r, "states": states(best[1])}
    out = args.out or f"attack_r{args.r:g}.json"
    json.dump(zeta, open(out, "w"))
    print(f"attack at r = {args.r:g} m: phi3 = {value:.6f} m^2 ({math.sqrt(value):.4f} m; "
          f"128 structured starts {final[0]:.6f}, 256 random {final[1]:.6f}); zeta in {out}")


if __name__ == "__main__":
    main()
