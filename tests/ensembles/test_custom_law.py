"""examples/custom_law.py: a saturated turn rate as a user law, in runs, sweeps and basins."""

from __future__ import annotations

import importlib.util
import inspect
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from beaconpursuit.ensembles import SweepSpec, run_sweep
from beaconpursuit.ensembles.setups import law_reference, setup_from_table, setup_to_table
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.simulate import simulate, simulate_batch
from beaconpursuit.system.laws import PAPER_LAW, LawSetup, paper_field

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "custom_law.py"

family = pytest.mark.skipif(
    "law" not in inspect.signature(simulate).parameters
    or "law" not in inspect.signature(simulate_batch).parameters,
    reason="simulate does not take the law family's keywords yet",
)


def _example():
    if "custom_law" not in sys.modules:
        spec = importlib.util.spec_from_file_location("custom_law", EXAMPLE)
        module = importlib.util.module_from_spec(spec)
        sys.modules["custom_law"] = module
        spec.loader.exec_module(module)
    return sys.modules["custom_law"]


EX = _example()
HUGE = EX.saturated_law(1e300, name="saturated-huge")  # a module-level name: sweeps record it
P = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)


def _inputs(seed, size=2000):
    rng = np.random.default_rng(seed)
    xy = rng.normal(size=(size, 6)) * 3.0
    h = rng.uniform(-np.pi, np.pi, size=(size, 2))
    coef = rng.normal(size=(size, 7))
    coef[:, 0] = rng.uniform(0.5, 2.0, size)  # p0: the agent's speed
    return [
        (a[0], a[1], np.sin(g[0]), np.cos(g[0]), a[2], a[3], np.sin(g[1]), np.cos(g[1]),
         a[4], a[5], *c)
        for a, g, c in zip(xy, h, coef, strict=True)
    ]  # fmt: skip


def test_the_saturated_field_clips_the_turn_rate_and_nothing_else():
    law = EX.saturated_law(0.3)
    for args in _inputs(1):
        vx, vy, turn = paper_field(*args)
        sx, sy, sturn = law.field(*args)
        limit = args[10] * 0.3  # nu_i u_max
        assert (sx, sy) == (vx, vy)
        assert sturn == np.clip(turn, -limit, limit)
    assert law.name == "saturated" and law.n_coef == 7


def test_at_a_huge_u_max_the_field_has_the_bits_of_the_papers():
    for args in _inputs(2):
        assert HUGE.field(*args) == paper_field(*args)


def test_a_user_law_is_recorded_by_its_module_level_name():
    assert law_reference(EX.SATURATED) == "custom_law:SATURATED"
    assert law_reference(HUGE) == f"{__name__}:HUGE"
    table = setup_to_table(LawSetup(law=EX.SATURATED))
    assert table == {"name": "custom_law:SATURATED", "graph": "ring"}
    assert setup_from_table(table).law is EX.SATURATED
    assert law_reference(PAPER_LAW) == "paper"


@family
def test_at_a_huge_u_max_runs_have_the_bits_of_the_papers_law():
    y0 = np.array([[2.0, 0.0, 0.3], [0.0, 1.5, 2.0], [-1.8, 0.2, -2.5], [0.3, -2.2, 0.1]])
    mine = simulate(P, y0, 10.0, dt=0.05, law=HUGE)
    paper = simulate(P, y0, 10.0, dt=0.05)
    np.testing.assert_array_equal(mine.states, paper.states)
    starts = np.stack([y0, y0[::-1].copy()])
    a = simulate_batch(P, starts, 10.0, dt=0.05, law=HUGE)
    b = simulate_batch(P, starts, 10.0, dt=0.05)
    np.testing.assert_array_equal(a.states, b.states)
    short = {"t_span": (0.0, 20.0), "dt": 0.05, "initial": {"kind": "random", "radius": 2.0}}
    ds = run_sweep(SweepSpec(P, replicates=3, seed=1, setup=LawSetup(law=HUGE), **short)).dataset
    ref = run_sweep(SweepSpec(P, replicates=3, seed=1, **short)).dataset
    np.testing.assert_array_equal(ds["final_radius"], ref["final_radius"])
    assert ds.attrs["law"] == f"{__name__}:HUGE" and ds.attrs["law_name"] == "saturated-huge"


@family
def test_the_example_runs():
    done = subprocess.run(
        [sys.executable, str(EXAMPLE)], capture_output=True, text=True, timeout=600, cwd=ROOT
    )
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert [line.split(":")[0] for line in lines] == [
        "simulate",
        "simulate_batch",
        "sweep",
        "basins",
    ]
