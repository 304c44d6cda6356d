"""The numbers docs/ensembles.md quotes, each from a route that is not the sweep machinery's.

The quick start's basin fractions are recounted run by run: each run's start is rebuilt from
its seed, integrated alone with ``simulate`` and judged by its own final frames (a matched
Theorem 1 equilibrium that every beacon distance has reached), not by ``classify_batch``; the
Wilson intervals are the textbook formula with the normal quantile of ``statistics``.
"""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np
import pytest

from beaconpursuit.ensembles import ClassifyOptions, SweepSpec, run_seed
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.initial import random_state
from beaconpursuit.simulation.simulate import simulate
from beaconpursuit.system.shape import shape_from_state
from beaconpursuit.theory.equilibria import identify_equilibrium

# The quick start of docs/ensembles.md.
P = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
T_END, DT, RADIUS = 100.0, 0.05, 2.0


def quick_start_sweep() -> SweepSpec:
    return SweepSpec(P, axes=[("lam", [0.4, 0.6]), ("alpha0", [0.6, 0.8])], replicates=6,
                     seed=1, initial={"kind": "random", "radius": RADIUS}, t_span=(0.0, T_END),
                     dt=DT)  # fmt: skip


def wilson(count: int, total: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval, written out from its definition."""
    z = NormalDist().inv_cdf(0.5 + confidence / 2)
    phat = count / total
    centre = phat + z * z / (2 * total)
    half = z * math.sqrt(phat * (1 - phat) / total + z * z / (4 * total * total))
    return (centre - half) / (1 + z * z / total), (centre + half) / (1 + z * z / total)


def outcome(params: PursuitParams, seed: int) -> str:
    """One run, alone: 'collision', the equilibrium it settled on, or 'other'.

    Settled, as the doc defines it: over the last quarter of the run no shape variable moved
    by more than 1e-3 from its final value (wrapped angles in radians, distances divided by the
    orbit radius), and the final state is within 1e-3 of a Theorem 1 equilibrium.
    """
    start = random_state(params.n, radius=RADIUS, seed=seed, beacon=params.beacon)
    traj = simulate(params, start, T_END, dt=DT, save_every=5)
    if traj.status == "collision":
        return "collision"
    assert traj.status == "success", traj.status
    match = identify_equilibrium(traj.final_state, params, tol=1e-3)
    window = traj.times >= 0.75 * T_END
    shape = np.array([shape_from_state(s, params.beacon) for s in traj.states[window]])
    change = shape - shape[-1]  # (frames, n, 5): rho, kappa, theta, rho_b, kappa_b
    change[..., [1, 2, 4]] = np.angle(np.exp(1j * change[..., [1, 2, 4]]))
    change[..., [0, 3]] /= match.equilibrium.rho_b
    settled = match.matched and np.abs(change).max() <= 1e-3
    return match.equilibrium.label if settled else "other"


def test_the_starts_are_the_documented_recipe():
    # the doc's sweep draws run (point, replicate) from run_seed(seed, point, replicate) with
    # random_state's recipe: rebuild one start and compare it with the sweep's own
    spec = quick_start_sweep()
    q = spec.point_params(0)
    mine = random_state(3, radius=RADIUS, seed=run_seed(1, 0, 4), beacon=q.beacon)
    np.testing.assert_array_equal(spec.initial_state(0, 4, q), mine)


def test_quick_start_sweep_point_fractions():
    """`0.500000`, `0.166667`, `0.333333`: the point (lam, alpha0) = (0.4, 0.6), 6 starts."""
    spec = quick_start_sweep()
    point = spec.point_params(0)
    assert (point.lam, point.alpha0) == (0.4, 0.6)
    labels = [outcome(point, run_seed(1, 0, r)) for r in range(6)]
    circling = [x for x in labels if x.startswith("ccw")]
    assert set(circling) == {"ccw sigma=(+,+,+) m=1"}
    assert len(circling) / 6 == pytest.approx(0.500000, abs=5e-7)
    assert labels.count("collision") / 6 == pytest.approx(0.166667, abs=5e-7)
    assert labels.count("other") / 6 == pytest.approx(0.333333, abs=5e-7)


def test_quick_start_basins_and_their_wilson_intervals():
    """`0.92 [0.65, 0.99]` and `0.08 [0.01, 0.35]`: 12 starts, seed 2, one point."""
    labels = [outcome(P, run_seed(2, 0, r)) for r in range(12)]
    settled = labels.count("ccw sigma=(+,+,+) m=1")
    assert settled + labels.count("other") == 12
    assert round(settled / 12, 2) == 0.92 and round(1 - settled / 12, 2) == 0.08
    lo, hi = wilson(settled, 12)
    assert (round(lo, 2), round(hi, 2)) == (0.65, 0.99)
    lo, hi = wilson(12 - settled, 12)
    assert (round(lo, 2), round(hi, 2)) == (0.01, 0.35)


def test_the_classifier_defaults_the_doc_names():
    o = ClassifyOptions()
    assert (o.window, o.tol, o.growth) == (0.25, 1e-3, 0.05)
    assert (o.monotonicity, o.periodicity) == (0.8, 0.8)
    assert (o.pure_shape_tol, o.min_frames) == (1e-3, 12)


def test_the_sweep_defaults_the_doc_names():
    import inspect

    from beaconpursuit.ensembles import basins
    from beaconpursuit.simulation.simulate import simulate_batch

    spec = quick_start_sweep()
    assert spec.collision_distance == 1e-3 and spec.chunk_size == 500
    batch = inspect.signature(simulate_batch).parameters
    assert (batch["rtol"].default, batch["atol"].default) == (1e-9, 1e-12)
    assert inspect.signature(basins).parameters["confidence"].default == 0.95
