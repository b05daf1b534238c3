"""fleetrhc from Python: phi3 (42) and the independent rollout checker of Gonzalez & Polak
(2010), on the same configs and with the same results as the `fleetrhc` command-line tool.

    import fleetrhc as fr
    cfg = fr.load_config("examples/paper_drones.yaml")   # fr.InputError on bad input
    z = fr.load_zeta("examples/paper_zeta.json")         # numpy (N_v, n)
    res = fr.phi3(cfg, z, r=23.0)                        # .phi3 .min_distance .status .controls
    roll = fr.rollout(cfg, z, res.controls)              # .positions .min_distance .feasible
    ps = fr.psi(cfg, r=[23.0], samples=200, seed=1, threads=2)  # [.r .psi .certified .worst_zeta]

Every result also has .json, the document `fleetrhc phi3 --json` / `rollout --json` writes.
"""
import json as _json

import numpy as _np

from . import _fleetrhc
from ._fleetrhc import Config, InputError

__all__ = ["Config", "InputError", "Result", "load_config", "load_zeta", "phi3", "psi",
           "rollout"]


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
    doc = _json.loads(_fleetrhc.phi3(config, _np.ascontiguousarray(zeta, dtype=float), r,
                                     backend, -1 if starts is None else int(starts)))
    return Result(doc, arrays=("controls",))


def rollout(config, zeta, controls, r=None, tolerance=1e-6):
    """The independent checker: simulates the controls (N_v, N, m), or a phi3 Result, from
    zeta and checks every constraint on [0, Delta]: positions (N_v, N+1, d), min_distance,
    feasible, violations."""
    doc = _json.loads(_fleetrhc.rollout(config, _np.ascontiguousarray(zeta, dtype=float),
                                        _controls_of(controls), r, float(tolerance)))
    return Result(doc, arrays=("positions", "states"))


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
