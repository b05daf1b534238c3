"""The Python package against the CLI: the same inputs give the same documents."""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import pytest

import fleetrhc as fr

SOURCE = os.environ.get("FLEETRHC_SOURCE_DIR",
                        os.path.join(os.path.dirname(__file__), "..", ".."))
CLI = os.environ.get("FLEETRHC_CLI", os.path.join(SOURCE, "build", "apps", "fleetrhc", "fleetrhc"))
CONFIG = os.path.join(SOURCE, "examples", "paper_drones.yaml")
ZETA = os.path.join(SOURCE, "examples", "paper_zeta.json")
CONTROLS = os.path.join(SOURCE, "examples", "paper_controls.json")


def cli_json(*args):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out.json")
        subprocess.run([CLI, *args, "--json", out], check=True, stdout=subprocess.DEVNULL)
        with open(out, encoding="utf-8") as f:
            return json.load(f)


def without_times(doc):
    """The document without its wall-clock times (time_s, *_time_s), at every depth."""
    if isinstance(doc, dict):
        return {k: without_times(v) for k, v in doc.items()
                if k != "time_s" and not k.endswith("_time_s")}
    if isinstance(doc, list):
        return [without_times(v) for v in doc]
    return doc


def test_load_config_and_zeta():
    cfg = fr.load_config(CONFIG)
    assert cfg.num_vehicles == 4 and cfg.steps == 35 and cfg.sample_steps == 35
    assert cfg.r == 23.0 and cfg.rho_min == 4.0
    z = fr.load_zeta(ZETA)
    assert z.shape == (4, 4) and z.dtype == np.float64
    with open(ZETA, encoding="utf-8") as f:
        assert np.array_equal(z, np.asarray(json.load(f)["states"]))


def test_phi3_equals_the_cli():
    cfg, z = fr.load_config(CONFIG), fr.load_zeta(ZETA)
    res = fr.phi3(cfg, z, r=23.0)
    cli = cli_json("phi3", CONFIG, "--zeta", ZETA, "--r", "23")
    assert without_times(res.json) == without_times(cli)
    assert res.controls.shape == (4, cfg.steps, 2)
    # The array is the solver's own buffer handed to numpy (not rebuilt from the JSON), and
    # holds exactly the document's numbers.
    assert not res.controls.flags.owndata and res.controls.base is not None
    assert np.array_equal(res.controls, np.asarray(cli["controls"]))
    assert res.status in ("optimal", "local")
    assert res.min_distance == pytest.approx(np.sqrt(res.phi3), rel=1e-12)
    # The other backend, as the CLI's --backend ipopt --starts 1.
    ip = fr.phi3(cfg, z, r=23.0, backend="ipopt", starts=1)
    cli_ip = cli_json("phi3", CONFIG, "--zeta", ZETA, "--r", "23", "--backend", "ipopt",
                      "--starts", "1")
    assert ip.phi3 == cli_ip["phi3"] and ip.status == cli_ip["status"]


def test_rollout_equals_the_cli_and_checks_the_phi3_solution():
    cfg, z = fr.load_config(CONFIG), fr.load_zeta(ZETA)
    with open(CONTROLS, encoding="utf-8") as f:
        u = np.asarray(json.load(f)["controls"])
    roll = fr.rollout(cfg, z, u)
    cli = cli_json("rollout", CONFIG, "--zeta", ZETA, "--controls", CONTROLS)
    assert roll.json == cli
    assert roll.positions.shape == (4, cfg.steps + 1, 2)
    assert np.array_equal(roll.positions, np.asarray(cli["positions"]))
    assert np.array_equal(roll.states, np.asarray(cli["states"]))
    # A non-contiguous view in is the same as its contiguous copy.
    wide = np.zeros((4, cfg.steps, 4))
    wide[:, :, ::2] = u
    assert fr.rollout(cfg, z, wide[:, :, ::2]).json == cli
    # The rollout's first positions are zeta's.
    assert np.array_equal(roll.positions[:, 0, :], z[:, :2])
    # phi3's solution, re-checked by the independent checker: feasible, the same distance.
    res = fr.phi3(cfg, z)
    check = fr.rollout(cfg, z, res)
    assert check.feasible and check.violations == []
    assert check.min_distance == pytest.approx(res.min_distance, abs=1e-9)


def test_bad_input_raises_input_error_with_the_cli_message():
    with pytest.raises(fr.InputError, match="no_such.yaml"):
        fr.load_config("no_such.yaml")
    cfg, z = fr.load_config(CONFIG), fr.load_zeta(ZETA)
    with pytest.raises(fr.InputError, match=r"safety.r.*rho_min"):
        fr.phi3(cfg, z, r=1.0)
    with pytest.raises(fr.InputError, match=r"shape \(4, n\)"):
        fr.phi3(cfg, z[:3])
    with pytest.raises(fr.InputError, match="backend"):
        fr.phi3(cfg, z, backend="newton")
    with pytest.raises(fr.InputError, match=r"shape \(4, 35, m\)"):
        fr.rollout(cfg, z, np.zeros((4, 34, 2)))
    bad = z.copy()
    bad[0, 2] = 30.0  # a speed above v_max: not in S
    with pytest.raises(fr.InputError, match="vehicle 0"):
        fr.phi3(cfg, bad)
    with tempfile.NamedTemporaryFile("w", suffix=".json") as f:
        f.write("{not json")
        f.flush()
        with pytest.raises(fr.InputError, match=f.name):
            fr.load_zeta(f.name)


SMALL = """name: small psi
fleet:
  - model: unicycle
    count: 3
    v_min: 13.0
    v_max: 16.0
    accel_max: 0.5
    yaw_rate_max_deg_s: 30
grid:
  horizon: 7.0
  steps: 35
  sample_time: 7.0
safety:
  rho_min: 4.0
  r: 23.0
  separation: grid
  terminal_set:
    center: [0.0, 0.0]
    radius: 150.0
"""


def without_run_details(result):
    """A psi result without what describes the run: wall times and store reuse."""
    out = without_times(result)
    out.pop("reused", None)
    return out


def test_psi_equals_the_cli_whatever_the_threads(tmp_path):
    config = tmp_path / "small.yaml"
    config.write_text(SMALL)
    cfg = fr.load_config(config)
    seen = []
    one = fr.psi(cfg, r=[23.0, 25.0], samples=8, seed=3, threads=1, progress=seen.append)
    two = fr.psi(cfg, r=[23.0, 25.0], samples=8, seed=3, threads=2)
    cli = cli_json("psi", str(config), "--r", "23,25", "--samples", "8", "--seed", "3",
                   "--threads", "2", "--no-db", "--quiet")["results"]
    assert [r.r for r in one] == [23.0, 25.0]
    for a, b, c in zip(one, two, cli):
        assert without_run_details(a.json) == without_run_details(c)
        assert without_run_details(b.json) == without_run_details(c)
        assert a.worst_zeta.shape == (3, 4)
        assert a.psi_distance == pytest.approx(np.sqrt(a.psi), rel=1e-12)
        # The worst case is a configuration of I(r) whose phi3 is the reported value.
        check = fr.phi3(cfg, a.worst_zeta, r=a.r)
        assert check.phi3 >= a.psi - 1e-6
    assert seen and {"r", "done", "budget", "best", "stage"} <= set(seen[-1])
    assert seen[-1]["r"] == 25.0
    with pytest.raises(fr.InputError, match="samples"):
        fr.psi(cfg, r=23.0, samples=0)
    with pytest.raises(fr.InputError, match="I\\(r\\) is empty|nearly empty"):
        fr.psi(cfg, r=300.0, samples=4)


JOIN = os.path.join(SOURCE, "examples", "paper_join.yaml")
TIMING = ("median_solve_s", "p95_solve_s", "max_solve_s", "median_step_s", "wall_time_s",
          "resident_memory")


def test_simulate_equals_the_cli(tmp_path):
    seen = []
    run = fr.simulate(JOIN, duration=21.0, progress=seen.append)
    assert [p["step"] for p in seen] == [0, 1, 2] and seen[-1]["steps"] == 3
    subprocess.run([CLI, "simulate", JOIN, "--duration", "21", "--no-figures", "--quiet",
                    "--out", str(tmp_path / "run")], check=True, stdout=subprocess.DEVNULL)
    with open(tmp_path / "run" / "summary.json", encoding="utf-8") as f:
        cli = json.load(f)
    strip = lambda d: {k: v for k, v in d.items() if k not in TIMING}
    assert strip(run.summary) == strip(cli)
    assert run.summary["complete"] and run.summary["violations"] == 0
    n = run.summary["steps"]
    assert n == 3 and run.steps["time_s"].tolist() == [0.0, 7.0, 14.0]
    assert run.states.shape == (n, 4, 4)
    assert len(run.steps["source"]) == n and run.steps["solve_s"].dtype == np.float64
    assert run.steps["fallback"].dtype == np.bool_ and run.steps["step"].tolist() == [0, 1, 2]
    assert not run.states.flags.owndata  # the run's buffer, not a copy
    # The first true states are the scenario's initial states (no noise on the truth).
    assert np.array_equal(run.states[0], fr.Controller(JOIN).initial_states)
    with pytest.raises(fr.InputError, match="duration"):
        fr.simulate(JOIN, duration=-1.0)

    class Stop(Exception):
        pass

    def stop_at_second(p):
        if p["step"] == 1:
            raise Stop()

    with pytest.raises(Stop):  # the callback's exception ends the run and is raised here
        fr.simulate(JOIN, duration=70.0, progress=stop_at_second)


def test_controller_steps_like_the_simulation_and_is_deterministic():
    a, b = fr.Controller(JOIN), fr.Controller(JOIN)
    z = a.initial_states
    cfg = a.config
    assert z.shape == (cfg.num_vehicles, 4) and a.members == [0, 1, 2]
    sa, sb = a.step(0.0, z), b.step(0.0, z)
    assert sa.controls.shape == (cfg.num_vehicles, cfg.sample_steps, 2)
    assert np.array_equal(sa.controls, sb.controls)
    assert sa.source == "solve" and sa.feasible and not sa.fallback
    assert sa.predicted_min_distance >= cfg.rho_min
    assert sa.commanded == [0, 1, 2]
    # A hold flies the safest plan.
    h = a.step(7.0, z, hold=True)
    assert h.source == "phi3"
    with pytest.raises(fr.InputError, match="commanded"):
        a.step(0.0, z, commanded=[0, 9])
    with pytest.raises(fr.InputError, match=r"shape \(4, n\)"):
        a.step(0.0, z[:2])


def test_the_fig2_example_writes_its_figure(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "fig2.png"
    run = subprocess.run([sys.executable, os.path.join(SOURCE, "examples", "python", "fig2.py"),
                          str(out)], check=True, capture_output=True, text=True,
                         env={**os.environ})
    assert out.stat().st_size > 10000
    with open(out, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    res = fr.phi3(fr.load_config(CONFIG), fr.load_zeta(ZETA), r=23.0)
    assert f"phi3 = {res.phi3:.6f} m^2" in run.stdout
