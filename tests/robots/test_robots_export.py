"""Robotarium export: the controller file runs with numpy alone, and agrees with the library."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import beaconpursuit
from beaconpursuit import InfeasibleDesignError, InvalidParameterError, PursuitParams
from beaconpursuit.files.scenario import load_scenario
from beaconpursuit.robots import (
    ROBOTARIUM,
    BeaconController,
    export_robotarium,
    robotarium_design,
)
from optional import require_module

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("robotarium")
    paths = export_robotarium(4, out, duration=60.0, seed=2)
    return out, paths


@pytest.fixture(scope="module")
def numpy_only(tmp_path_factory):
    """A folder holding numpy and nothing else, for an interpreter started with -I -S."""
    site = tmp_path_factory.mktemp("numpy_only")
    root = Path(np.__file__).resolve().parent
    os.symlink(root, site / "numpy")
    libs = root.parent / "numpy.libs"
    if libs.is_dir():
        os.symlink(libs, site / "numpy.libs")
    return site


def _isolated(code: str, cwd: Path, site: Path, *args: str) -> subprocess.CompletedProcess:
    """Run code in a fresh interpreter that can import the standard library, numpy, and cwd."""
    prelude = textwrap.dedent(
        f"""
        import sys
        sys.path[:] = [p for p in sys.path if 'site-packages' not in p and p != '']
        sys.path[:0] = [{str(cwd)!r}, {str(site)!r}]
        for name in ('scipy', 'beaconpursuit', 'matplotlib'):
            try:
                __import__(name)
            except ImportError:
                pass
            else:
                raise SystemExit('isolation failed: ' + name + ' is importable')
        """
    )
    return subprocess.run(
        [sys.executable, "-I", "-S", "-c", prelude + textwrap.dedent(code), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
        env={"PATH": os.environ.get("PATH", "")},
    )


def test_export_writes_the_script_the_controller_and_the_provenance(exported):
    out, paths = exported
    assert [p.name for p in paths] == ["main.py", "beacon_controller.py", "design.json"]
    meta = json.loads(paths[2].read_text())
    assert meta["beaconpursuit"] == beaconpursuit.__version__
    assert meta["design"]["radius"] == 0.5 and meta["iterations"] == 1819
    assert meta["controller"]["max_wheel_speed"] == 12.5 and meta["seed"] == 2
    for p in paths[:2]:  # Python 3.10 grammar, and nothing imported beyond numpy (and rps)
        tree = ast.parse(p.read_text(), feature_version=(3, 10))
        roots = {
            (n.module or "" if isinstance(n, ast.ImportFrom) else a.name).split(".")[0]
            for n in ast.walk(tree)
            if isinstance(n, ast.Import | ast.ImportFrom)
            for a in n.names
        }
        assert roots <= {"numpy", "math", "sys", "rps", "beacon_controller"}, roots
    with pytest.raises(InvalidParameterError, match="exists already"):
        export_robotarium(4, out)
    assert export_robotarium(4, out, overwrite=True, duration=60.0, seed=2) == paths


def test_exported_controller_runs_with_only_numpy(exported, numpy_only):
    out, _ = exported
    res = _isolated(
        """
        import beacon_controller as bc
        error, ctl = bc.check()
        print(error, ctl.steps)
        """,
        out,
        numpy_only,
    )
    assert res.returncode == 0, res.stderr
    error, steps = res.stdout.split()
    assert float(error) < 0.02 and int(steps) == 1819
    # The isolation is real: beaconpursuit cannot be imported there ...
    res = _isolated("import beaconpursuit", out, numpy_only)
    assert res.returncode != 0 and "No module named 'beaconpursuit'" in res.stderr
    # ... and its guard fails when more than numpy is on the path.
    res = _isolated("pass", out, Path(np.__file__).resolve().parents[1])
    assert res.returncode != 0 and "isolation failed: scipy" in res.stderr


_FAKE_RPS = '''
import numpy as np

class Robotarium:
    """The 2026 API, numpy only; clips each wheel, integrates like the real one (Euler)."""
    def __init__(self, number_of_robots=-1, show_figure=True, initial_conditions=None,
                 sim_in_real_time=True, skip_initialization=False):
        self.poses = np.array(initial_conditions, dtype=float)
        self.v = np.zeros((2, number_of_robots))
        self.actuator = 0
        self.n = number_of_robots
    def get_poses(self):
        return self.poses
    def set_velocities(self, ids, dxu):
        r, L, W = 0.016, 0.11, 12.5
        left, right = (dxu[0] - dxu[1] * L / 2) / r, (dxu[0] + dxu[1] * L / 2) / r
        self.actuator += int((np.abs(left) > W + 1e-9).any() or (np.abs(right) > W + 1e-9).any())
        left, right = np.clip(left, -W, W), np.clip(right, -W, W)
        self.v[0, ids], self.v[1, ids] = r * (left + right) / 2, r * (right - left) / L
    def step(self):
        p = self.poses
        p[0] += 0.033 * np.cos(p[2]) * self.v[0]
        p[1] += 0.033 * np.sin(p[2]) * self.v[0]
        p[2] = np.arctan2(np.sin(p[2] + 0.033 * self.v[1]), np.cos(p[2] + 0.033 * self.v[1]))
    def debug(self):
        rho = np.hypot(self.poses[0], self.poses[1])
        print("debug", self.actuator, float(np.abs(rho / 0.5 - 1).max()))
'''


def test_exported_script_runs_against_the_2026_api(exported, numpy_only, tmp_path):
    out, _ = exported
    work = tmp_path / "upload"
    work.mkdir()
    for name in ("main.py", "beacon_controller.py"):
        (work / name).write_text((out / name).read_text())
    (work / "rps").mkdir()
    (work / "rps" / "__init__.py").write_text("")
    (work / "rps" / "robotarium.py").write_text(_FAKE_RPS)
    res = _isolated(
        "import runpy; runpy.run_path('main.py', run_name='__main__')",
        work,
        numpy_only,
        "1819",
        "--headless",
    )
    assert res.returncode == 0, res.stderr
    lines = res.stdout.strip().splitlines()
    assert lines[0].startswith("beacon pursuit: 1819 steps")
    tag, actuator, error = lines[-1].split()
    assert tag == "debug" and actuator == "0" and float(error) < 0.05  # 60 s, Euler steps


def test_exported_script_runs_on_the_pypi_simulator(exported):
    require_module(
        "rps.robotarium", "robotarium-python-simulator (PyPI 0.0.0, needs cvxopt) is not installed"
    )
    out, _ = exported
    env = {**os.environ, "MPLBACKEND": "Agg"}
    res = subprocess.run(
        [sys.executable, "main.py", "1819", "--headless"],
        cwd=out, capture_output=True, text=True, timeout=120, env=env,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert "No errors in your simulation!" in res.stdout, res.stdout


def test_exported_controller_equals_the_library_controller(exported):
    """The file for the testbed and robots.BeaconController give the same commands."""
    out, _ = exported
    ns: dict = {}
    exec(compile((out / "beacon_controller.py").read_text(), "beacon_controller", "exec"), ns)
    params = dict(ns["PARAMETERS"])
    mine = ns["BeaconPursuitController"](**params)
    p = PursuitParams(
        n=params["n"], lam=params["lam"], mu=params["mu"], mu_b=params["mu_b"],
        alpha=params["alpha"], alpha_b=params["alpha_b"], speed=params["speed"],
        beacon=params["beacon"],
    )  # fmt: skip
    lib = BeaconController(p, ROBOTARIUM.time_step, ROBOTARIUM.limits)
    mem = lib.start()
    poses = np.array(ns["INITIAL_POSES"])
    prev = None
    for _ in range(400):
        a = mine.step(poses)
        cmd, mem = lib.step_poses(mem, poses.T, previous_poses=prev)
        np.testing.assert_allclose(a, cmd.dxu, rtol=1e-12, atol=1e-14)
        prev = poses.T.copy()
        poses = ns["unicycle_step"](poses, a, 0.033)
    np.testing.assert_array_equal(mine.saturated_steps, mem.stats.saturated_steps)


def test_export_sources():
    s = load_scenario(EXAMPLES / "robotarium.toml")
    d = robotarium_design(s)
    assert d.params.lam == s.params.lam and d.radius == 0.5
    p = PursuitParams.from_common(3, lam=0.5, mu=2.0, alpha0=1.2, alpha=0.3)
    assert robotarium_design(p).params.alpha0 == pytest.approx(1.2, rel=1e-14)
    assert robotarium_design(robotarium_design(3)).m == robotarium_design(3).m
    with pytest.raises(InfeasibleDesignError, match="no stable circling equilibrium"):
        robotarium_design(load_scenario(EXAMPLES / "spiral.toml"))
    with pytest.raises(InvalidParameterError, match="must satisfy A1-A4"):
        robotarium_design(load_scenario(EXAMPLES / "circling.toml"))
    with pytest.raises(InvalidParameterError, match="`source` must be"):
        robotarium_design("five")
    with pytest.raises(InvalidParameterError, match="`duration` must be finite and > 0"):
        export_robotarium(3, "unused", duration=0)
