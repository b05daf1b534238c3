#!/usr/bin/env python3
"""Crash-safety harness (issue 15): SIGKILLs fleetrhc's long commands at random moments and
reruns them, then checks what an operator relies on:

- every rerun completes (exit 0);
- its final outputs equal an uninterrupted run's (wall-clock fields aside);
- no store is ever corrupt (PRAGMA integrity_check after every kill) and no output file is
  ever half-written (every JSON present after a kill parses);
- two processes on one store at once both finish with the uninterrupted results;
- a write that fails (a file-size limit standing in for a full disk) exits non-zero with a
  clear message, the store intact and the earlier JSON untouched.

Usage: scripts/crash_safety.py [--cli build/apps/fleetrhc/fleetrhc] [--kills 5] [--seed 1]
       [--work DIR] [--markdown]
Takes about 10-20 minutes on two cores. Exit 1 when any check fails.
"""
import argparse
import csv
import io
import json
import os
import random
import re
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EX = os.path.join(ROOT, "examples")

# Fields that describe the run, not its result: wall-clock times, the store's bookkeeping and
# the process's resident memory.
VOLATILE = re.compile(r"(^|_)(time|wall|solve|elapsed|eta)(_|$)|_s$|^run$|from_store|saved_at|per_s|^resident")


def normalise(value):
    if isinstance(value, dict):
        return {k: normalise(v) for k, v in value.items() if not VOLATILE.search(k)}
    if isinstance(value, list):
        return [normalise(v) for v in value]
    return value


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return rows
    keep = [i for i, name in enumerate(rows[0]) if not VOLATILE.search(name)]
    return [[row[i] for i in keep if i < len(row)] for row in rows]


def outputs(directory, names):
    """The comparable content of each named output of a run directory."""
    found = {}
    for name in names:
        path = os.path.join(directory, name)
        if not os.path.exists(path):
            found[name] = None
        elif name.endswith(".json"):
            with open(path) as f:
                found[name] = normalise(json.load(f))
        elif name.endswith(".csv"):
            found[name] = read_csv(path)
    return found


def stores_intact(directory):
    """(ok, message): every SQLite store under `directory` passes integrity_check, and every
    JSON file there parses."""
    for base, _, files in os.walk(directory):
        for name in files:
            path = os.path.join(base, name)
            if name.endswith(".sqlite"):
                try:
                    con = sqlite3.connect(path, timeout=30)
                    result = con.execute("PRAGMA integrity_check").fetchone()[0]
                    con.close()
                except sqlite3.Error as e:
                    return False, f"{path}: {e}"
                if result != "ok":
                    return False, f"{path}: integrity_check: {result}"
            elif name.endswith(".json"):
                try:
                    with open(path) as f:
                        json.load(f)
                except (ValueError, OSError) as e:
                    return False, f"{path}: half-written JSON: {e}"
    return True, ""


class Case:
    def __init__(self, name, args, outputs_):
        self.name, self.args, self.outputs = name, args, outputs_

    def command(self, cli, directory):
        work = os.path.dirname(os.path.dirname(directory))  # WORK/CASE/RUN
        return [cli] + [a.replace("{out}", directory).replace("{work}", work) for a in self.args]


def cases():
    paper = os.path.join(EX, "paper_drones.yaml")
    return [
        Case("psi", ["psi", paper, "--r", "23,25", "--samples", "40", "--threads", "2",
                     "--no-verify", "--quiet", "--out", "{out}", "--json", "{out}/psi.json"],
             ["psi.json"]),
        Case("certify", ["certify", paper, "--r-min", "23", "--r-max", "28", "--resolution", "1",
                         "--samples", "16", "--threads", "2", "--no-verify", "--quiet",
                         "--out", "{out}", "--json", "{out}/certify.json"],
             ["certify.json"]),
        Case("sweep", ["sweep", "{work}/sweep.yaml", "--samples", "8", "--threads", "2",
                       "--no-verify", "--quiet", "--out", "{out}", "--json", "{out}/sweep.json"],
             ["sweep.json", "sweep.csv"]),
        Case("simulate", ["simulate", os.path.join(EX, "paper_join.yaml"), "--duration", "700",
                          "--no-figures", "--quiet", "--out", "{out}"],
             ["summary.json", "steps.csv"]),
        Case("montecarlo", ["montecarlo", os.path.join(EX, "robust_montecarlo.yaml"), "--runs",
                            "12", "--duration", "70", "--threads", "2", "--quiet", "--out",
                            "{out}"],
             ["montecarlo.json", "montecarlo.csv"]),
    ]


def run(cmd, **kw):
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", default=os.path.join(ROOT, "build/apps/fleetrhc/fleetrhc"))
    ap.add_argument("--kills", type=int, default=5, help="kills per command (default 5)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--work", default=None, help="working directory (default: a temporary one)")
    ap.add_argument("--markdown", action="store_true", help="print the table as Markdown")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    work = a.work or tempfile.mkdtemp(prefix="fleetrhc_crash_")
    os.makedirs(work, exist_ok=True)
    with open(os.path.join(work, "sweep.yaml"), "w") as f:
        f.write(f"config: {os.path.join(EX, 'paper_drones.yaml')}\n"
                "axes:\n  wind_speed: [0, 0.5]\n  wind_toward_deg: [0]\n"
                "certify: {r_min: 24, r_max: 28, resolution: 2}\n")
    rows, ok_all = [], True
    for case in cases():
        reference = os.path.join(work, case.name, "reference")
        os.makedirs(reference, exist_ok=True)
        start = time.monotonic()
        ref = run(case.command(a.cli, reference))
        duration = time.monotonic() - start
        if ref.returncode != 0:
            print(f"{case.name}: the uninterrupted run failed ({ref.returncode}): {ref.stderr}")
            return 1
        expected = outputs(reference, case.outputs)
        # Each kill in a fresh directory, at a uniform moment of the run, then the rerun to
        # completion: the rerun resumes from whatever the killed run left.
        kills, same, intact, notes = 0, True, True, []
        for k in range(a.kills):
            killed = os.path.join(work, case.name, f"killed{k}")
            os.makedirs(killed, exist_ok=True)
            p = subprocess.Popen(case.command(a.cli, killed), stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL)
            time.sleep(rng.uniform(0.05, 0.95) * duration)
            if p.poll() is None:
                p.send_signal(signal.SIGKILL)
                kills += 1
            p.wait()
            good, why = stores_intact(killed)
            if not good:
                intact = False
                notes.append(why)
            rerun = run(case.command(a.cli, killed))
            if rerun.returncode != 0:
                same = False
                notes.append(f"rerun exit {rerun.returncode}: {rerun.stderr.strip()[:200]}")
            elif outputs(killed, case.outputs) != expected:
                same = False
                notes.append(f"rerun {k} differs from the uninterrupted run")
            good, why = stores_intact(killed)
            if not good:
                intact = False
                notes.append(why)
        ok_all = ok_all and same and intact
        rows.append((case.name, kills, "yes" if same else "NO", "yes" if intact else "NO",
                     f"{duration:.1f}", "; ".join(notes)))

    # Two processes on one store at once: both finish, with the uninterrupted results.
    psi = cases()[0]
    shared = os.path.join(work, "psi", "shared")
    os.makedirs(shared, exist_ok=True)
    cmds = [[x.replace(f"{shared}/psi.json", f"{shared}/psi{k}.json") for x in psi.command(a.cli, shared)]
            for k in (1, 2)]
    procs = [subprocess.Popen(c, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) for c in cmds]
    errs = [p.communicate()[1] for p in procs]
    ref = outputs(os.path.join(work, "psi", "reference"), ["psi.json"])["psi.json"]
    both = all(p.returncode == 0 for p in procs) and all(
        outputs(shared, [f"psi{k}.json"])[f"psi{k}.json"] == ref for k in (1, 2))
    good, why = stores_intact(shared)
    ok_all = ok_all and both and good
    rows.append(("2 x psi, one store", 0, "yes" if both else "NO", "yes" if good else "NO", "-",
                 why or "; ".join(e.strip()[:120] for e in errs if e.strip())))

    # A full disk: psi on the finished store of its reference run, with its JSON and a store
    # that must grow, under a file-size limit of 64 kB.
    full = os.path.join(work, "psi", "full")
    shutil.copytree(os.path.join(work, "psi", "reference"), full)
    with open(os.path.join(full, "psi.json")) as f:
        before = f.read()
    cmd = psi.command(a.cli, full)
    cmd[cmd.index("23,25")] = "23,25,27,29"
    # bash counts ulimit -f in kB: room for the files as they are and a little more.
    largest = max(os.path.getsize(os.path.join(b, n)) for b, _, fs in os.walk(full) for n in fs)
    limit_kb = largest // 1024 + 32
    limited = run(["bash", "-c", f'ulimit -f {limit_kb}; exec "$@"', "bash"] + cmd)
    with open(os.path.join(full, "psi.json")) as f:
        after = f.read()
    good, why = stores_intact(full)
    message = limited.stderr.strip().splitlines()[-1] if limited.stderr.strip() else ""
    clear = limited.returncode != 0 and "fleetrhc: error" in message
    kept = normalise(json.loads(after))["results"][:2] == normalise(json.loads(before))["results"][:2]
    ok_all = ok_all and clear and good and kept
    rows.append(("psi, disk full", 0, "exit %d" % limited.returncode, "yes" if good else "NO", "-",
                 message[:160] + ("" if kept else "; the earlier JSON was damaged")))

    header = ("command", "kills", "rerun identical", "stores intact", "reference s", "notes")
    if a.markdown:
        print("| " + " | ".join(header) + " |")
        print("|" + "---|" * len(header))
        for r in rows:
            print("| " + " | ".join(str(x) for x in r) + " |")
    else:
        for r in [header] + rows:
            print("%-20s %6s %16s %14s %12s  %s" % r)
    print(f"kills in all: {sum(r[1] for r in rows)}; work directory: {work}")
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
