"""fleetrhc from Python: phi3 (42) and the independent rollout checker of Gonzalez & Polak
(2010), on the same configs and with the same results as the `fleetrhc` command-line tool.

    import fleetrhc as fr
    cfg = fr.load_config("examples/paper_drones.yaml")   # fr.InputError on bad input
    z = fr.load_zeta("examples/paper_zeta.json")         # numpy (N_v, n)
    res = fr.phi3(cfg, z, r=23.0)                        # .phi3 .min_distance .status .controls
    roll = fr.rollout(cfg, z, res.controls)              # .positions .min_distance .feasible
    ps = fr.psi(cfg, r=[23.0], samples=200, seed=1, threads=2)  # [.r .psi .certified .worst_zeta]
    run = fr.simulate("examples/paper_join.yaml", duration=21.0)  # .summary .steps .states
    ctl = fr.Controller("examples/paper_join.yaml")      # Algorithm 2.1, one step at a time
    step = ctl.step(0.0, ctl.initial_states)             # .controls (N_v, N_Delta, m) .source

Every result also has .json, the document `fleetrhc phi3 --json` / `rollout --json` writes.
"""
import json as _json

import numpy as _np

from . import _fleetrhc
from ._fleetrhc import Config, InputError

__all__ = ["Config", "Controller", "InputError", "Result", "Run", "Step", "load_config",
           "load_zeta", "phi3", "psi", "rollout", "simulate"]


class Result:
    """A result document: each top-level field as an attribute (arrays as numpy arrays)."""

    def __init__(self, doc, arrays=()):
        self.json = doc
        for key, value in doc.items():
            setattr(self, key, _np.asarray(value, dtype=float) if key in arrays else value)

    def __repr__(self):
        fields = ", ".join(f"{k}={v!r}" for k, v in self.json.items()
                           if not isinstance(v, (list, dict)))
        return f"Result({fields})"


def load_config(path):
    """Reads and validates a config (YAML), as `fleetrhc validate` does."""
    return _fleetrhc.load_config(str(path))


def load_zeta(path):
    """The initial states of a ZETA.json file ({"r": .., "states": [[...], ...]}) as a numpy
    array (N_v, n). The file's r is not applied: pass r= to phi3 or rollout."""
    try:
        with open(path, encoding="utf-8") as f:
            doc = _json.load(f)
    except (OSError, ValueError) as e:
        raise InputError(f"{path}: {e}") from None
    states = doc.get("states") if isinstance(doc, dict) else None
    if not isinstance(states, list) or not states or len({len(s) for s in states}) != 1:
        raise InputError(f"{path}: states: expected a list of equally long state rows")
    return _np.asarray(states, dtype=float)


def _controls_of(controls):
    if isinstance(controls, Result):
        controls = controls.controls
    return _np.ascontiguousarray(controls, dtype=float)


def phi3(config, zeta, r=None, backend="polak-he", starts=None):
    """phi3(r, zeta) (42): the best minimum squared separation (m^2) the fleet can keep over
    [0, Delta] from zeta, with its controls (N_v, N, m), status ('optimal' when a proven upper
    bound meets the value, 'local', 'infeasible', 'failed'), upper_bound and gap."""
    text, controls = _fleetrhc.phi3(config, _np.ascontiguousarray(zeta, dtype=float), r,
                                    backend, -1 if starts is None else int(starts))
    res = Result(_json.loads(text), arrays=() if controls is not None else ("controls",))
    if controls is not None:
        res.controls = controls
    return res


def rollout(config, zeta, controls, r=None, tolerance=1e-6):
    """The independent checker: simulates the controls (N_v, N, m), or a phi3 Result, from
    zeta and checks every constraint on [0, Delta]: positions (N_v, N+1, d), min_distance,
    feasible, violations."""
    text, positions, states = _fleetrhc.rollout(config, _np.ascontiguousarray(zeta, dtype=float),
                                                _controls_of(controls), r, float(tolerance))
    res = Result(_json.loads(text))
    res.positions, res.states = positions, states
    return res


def psi(config, r=None, samples=5000, seed=1, threads=0, verify=True, progress=None):
    """psi(r) (43) for each r (a number or a list; default the config's r): the worst case of
    phi3 over I(r), by the search of `fleetrhc psi` with the same options (`--no-db`), and its
    re-verification. A list of results, one per r: .r, .psi (m^2), .psi_distance (m),
    .certified, .verdict, .worst_zeta (N_v, n), .worst_controls (N_v, N, m), ... `progress`
    (optional) is called with a dict (r, done, budget, best, elapsed_s, stage) as the search
    goes; Ctrl-C stops it (KeyboardInterrupt). The same seed gives the same result whatever
    `threads` (0: all cores)."""
    radii = [config.r] if r is None else ([float(r)] if _np.isscalar(r) else [float(x) for x in r])
    docs = _json.loads(_fleetrhc.psi(config, radii, int(samples), int(seed), int(threads),
                                     bool(verify), progress))
    results = []
    for doc in docs:
        res = Result(doc, arrays=("worst_controls",))
        zeta = doc.get("worst_zeta")
        res.worst_zeta = (_np.asarray(zeta["states"], dtype=float)
                          if isinstance(zeta, dict) and "states" in zeta else None)
        results.append(res)
    return results


class Run:
    """A closed-loop run: .summary (the dict of summary.json), .steps (a dict of numpy
    columns, one entry per controller step, as in steps.csv), .states (steps, N_v, n): the
    true states at each step."""

    def __init__(self, summary, steps, states):
        self.summary = summary
        self.steps = steps
        self.states = states

    def __repr__(self):
        s = self.summary
        return (f"Run({s['scenario']!r}: {s['steps']} steps, min separation "
                f"{s['min_separation']} m, {s['violations']} violations)")


def simulate(path, duration=None, progress=None):
    """Algorithm 2.1 in closed loop on a scenario file, as `fleetrhc simulate PATH
    --no-figures [--duration D]`: a Run. `progress` (optional) is called after every step with
    a dict (step, steps, time_s, source, fallback, min_member_distance_m); an exception it
    raises, or Ctrl-C, stops the run after the current step and is raised here."""
    summary, steps, states = _fleetrhc.simulate(str(path),
                                                None if duration is None else float(duration),
                                                progress)
    return Run(_json.loads(summary), steps, states)


class Step:
    """One controller step: .controls (N_v, N_Delta, m): each vehicle's inputs until the next
    sampling time (the plan's first N_Delta steps; obstacles: their given inputs), .source
    ('solve' | 'phi3' | 'previous_plan' | 'emergency'), .status (of the primary solve),
    .fallback, .cause, .feasible, .solve_s, .predicted_min_distance, ..."""

    def __init__(self, d):
        self.__dict__.update(d)

    def __repr__(self):
        return (f"Step(t={self.t}, source={self.source!r}, status={self.status!r}, "
                f"solve_s={self.solve_s:.4f}, predicted_min_distance={self.predicted_min_distance:.4f})")


class Controller:
    """The receding-horizon controller of Algorithm 2.1 for a scenario's fleet, problem and
    controller options: every Delta, step(t, measured_states) plans for the commanded vehicles
    (default: the scenario's members at t = 0) around the others, warm-started from the
    previous plan, with the fallback chain when a solve fails."""

    def __init__(self, path):
        self._c = _fleetrhc.Controller(str(path))

    @property
    def members(self):
        return self._c.members

    @property
    def config(self):
        return self._c.config

    @property
    def initial_states(self):
        """The scenario's initial states (N_v, n)."""
        return _np.asarray(self._c.initial_states)

    def step(self, t, measured_states, commanded=None, obstacle_controls=None, hold=False):
        obstacles = None if obstacle_controls is None else _controls_of(obstacle_controls)
        return Step(self._c.step(float(t), _np.ascontiguousarray(measured_states, dtype=float),
                                 commanded, obstacles, bool(hold)))
