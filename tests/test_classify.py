"""Outcome labels on planted trajectories of every kind, each backed by its number."""

from __future__ import annotations

import math

import numpy as np
import pytest

from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.classify import (
    LABELS,
    ClassifyOptions,
    classify,
    classify_batch,
    label_code,
)
from beaconpursuit.simulation.initial import random_state
from beaconpursuit.simulation.simulate import simulate, simulate_batch
from beaconpursuit.simulation.trajectory import Trajectory
from beaconpursuit.theory.equilibria import identify_equilibrium, leftmost_equilibria
from beaconpursuit.theory.pure_shape import FIGURE5_K, figure5_params, manifold_state

FIG2_ALPHA = np.array([np.pi / 6] * 3 + [np.pi / 7] * 3 + [np.pi / 8] * 4)


def fig2_params() -> PursuitParams:
    return PursuitParams.from_common(10, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=FIG2_ALPHA)


@pytest.fixture(scope="module")
def fig2_batch():
    """Figure 2 parameters from 30 seeded random starts (radius 3), T = 200."""
    p = fig2_params()
    starts = np.stack([random_state(10, seed=s, radius=3.0) for s in range(30)])
    return simulate_batch(p, starts, 200.0, dt=0.01, save_every=50)


def test_settled_circle_names_its_equilibrium():
    p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    eq = leftmost_equilibria(p)[0]
    start = eq.place(p.beacon, phase=0.3)
    start[:, :2] *= 1.05  # off the orbit: it has to settle
    out = classify(simulate(p, start, 60.0, dt=0.01, save_every=20))
    assert out.label == "circling" and out.code == 0
    assert out.equilibrium.key == eq.key
    assert out.basin == eq.label
    # The numbers behind the label: a stationary shape, on the equilibrium, at its radius.
    opt = ClassifyOptions()
    assert out.shape_spread <= opt.tol and out.eq_distance <= opt.tol
    assert out.rho_b_spread < 1e-6
    assert out.final_radius == pytest.approx(eq.rho_b, rel=1e-6)
    assert 0.0 < out.settle_time < 45.0
    assert "settled at t" in out.reason
    assert math.isnan(out.period) and out.collision is None


def test_spiral_on_the_pure_shape_manifold():
    p = figure5_params()  # alpha_0 = 11pi/12, alpha = 7pi/12: no circling equilibrium on M_2
    start = manifold_state(3, FIGURE5_K, np.pi, 0.5)
    out = classify(simulate(p, start, 100.0, dt=0.01, save_every=20))
    assert out.label == "spiral_out"
    assert out.growth > ClassifyOptions().growth and out.monotonicity == 1.0
    assert out.pure_shape and out.pure_shape_spread < 1e-6
    assert out.manifold_k == FIGURE5_K and out.manifold_distance < 1e-9
    assert "pure shape kept" in out.reason


def _spiral(sign: float, wobble: float = 0.0) -> Trajectory:
    """A planted regular triangle whose size changes like exp(sign * 0.02 t)."""
    n, p = 3, figure5_params()
    t = np.linspace(0.0, 100.0, 201)
    rho1 = 3.0 * np.exp(sign * 0.02 * t) * (1.0 + wobble * np.sin(t))
    frames = [manifold_state(n, 1, 0.9, r, angle0=0.1 * ti) for r, ti in zip(rho1, t, strict=True)]
    states = np.stack(frames)
    if wobble:
        states[:, 0, :2] *= (1.0 + wobble * np.cos(1.7 * t))[:, None]
    return Trajectory(t, states, p, "success")


def test_spiral_in_and_a_spiral_that_does_not_keep_its_pure_shape():
    inward = classify(_spiral(-1.0))
    assert inward.label == "spiral_in"
    assert inward.growth < -ClassifyOptions().growth
    assert inward.pure_shape and inward.manifold_k == 1
    wobbly = classify(_spiral(+1.0, wobble=0.02))
    assert wobbly.label == "spiral_out"
    assert not wobbly.pure_shape and wobbly.pure_shape_spread > 1e-2
    assert "pure shape not kept" in wobbly.reason


def test_collision_carries_time_and_agents():
    p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 3)
    state = np.array([[1.0, 0.0, np.pi], [0.9, 0.0, 0.0], [-1.0, 0.5, 0.0]])
    traj = simulate(p, state, 2.0)
    assert traj.status == "collision"
    out = classify(traj)
    assert out.label == "collision"
    assert out.collision == traj.collision
    assert out.collision.time == pytest.approx(traj.t_final)
    assert "collision of agents" in out.reason


def test_known_persistent_non_settling_run_is_periodic(fig2_batch):
    # Figure 2 parameters, seed 26: bounded, never settles; rho_ib repeats every ~18.2.
    out = classify(fig2_batch.member(26))
    assert out.label == "periodic"
    assert out.period == pytest.approx(18.2, abs=0.3)
    assert out.periodicity > 0.95
    assert abs(out.growth) < ClassifyOptions().growth
    assert out.shape_spread > 1.0  # far from settled


def test_still_moving_and_failed_runs():
    p = fig2_params()
    short = simulate(p, random_state(10, seed=2, radius=3.0), 10.0, dt=0.01, save_every=10)
    out = classify(short)
    assert out.label == "not_settled"
    assert out.shape_spread > ClassifyOptions().tol
    t = np.linspace(0.0, 10.0, 11)
    failed = Trajectory(t, np.repeat(short.states[:1], 11, axis=0), p, "failed")
    assert classify(failed).label == "failed"


def test_batch_agrees_with_one_run_at_a_time(fig2_batch):
    batch = classify_batch(fig2_batch)
    counts = batch.counts()
    assert counts["circling"] >= 20 and counts["periodic"] >= 1 and counts["collision"] >= 1
    for b in range(fig2_batch.size):
        one = classify(fig2_batch.member(b))
        many = batch.member(b)
        assert (many.label, many.basin) == (one.label, one.basin)
        # The same bits: a run's numbers do not depend on the rest of its batch.
        names = ["shape_spread", "rho_b_spread", "final_radius", "growth", "monotonicity",
                 "eq_distance", "settle_time", "pure_shape_spread", "manifold_distance",
                 "period", "periodicity"]  # fmt: skip
        if one.label != "collision":
            names.append("min_distance")
        for name in names:
            np.testing.assert_array_equal(getattr(many, name), getattr(one, name), err_msg=name)


def test_grouped_identification_matches_identify_equilibrium(fig2_batch):
    batch = classify_batch(fig2_batch)
    p = fig2_params()
    seen = set()
    for b in np.flatnonzero(batch.code == label_code("circling")):
        match = identify_equilibrium(fig2_batch.states[-1, b], p, tol=1e-3)
        assert match.matched
        assert batch.equilibria[b].key == match.equilibrium.key
        assert batch.eq_distance[b] == pytest.approx(match.distance, rel=1e-9, abs=1e-15)
        seen.add(match.equilibrium.m)
    assert len(seen) >= 2  # several basins: the grouping really groups


def test_options_are_checked():
    with pytest.raises(InvalidParameterError, match=r"`window` must lie in \(0, 1\]"):
        ClassifyOptions(window=0.0)
    with pytest.raises(InvalidParameterError, match="`min_frames`"):
        ClassifyOptions(min_frames=2)
    with pytest.raises(InvalidParameterError, match="`label`"):
        label_code("spinning")
    assert LABELS[label_code("spiral_in")] == "spiral_in"
    with pytest.raises(InvalidParameterError, match="`trajectory`"):
        classify("not a run")


def test_compiled_window_numbers_match_the_shape_and_pure_shape_modules(fig2_batch):
    """The kernels' shape variables are shape_from_state's, their M_k distance is the theory's."""
    from beaconpursuit._types import wrap_angle
    from beaconpursuit.simulation._classify_signals import window_numbers
    from beaconpursuit.system.shape import shape_from_state
    from beaconpursuit.theory.pure_shape import manifold_distance, pure_shape_from_shape

    live = np.flatnonzero(fig2_batch.status == "success")[:8]
    tail = fig2_batch.states[-40:]
    beacon = np.zeros((fig2_batch.size, 2))
    win = window_numbers(tail, beacon, live)
    for j, b in enumerate(live):
        sh = shape_from_state(tail[:, b])
        d = sh - sh[-1]
        ang = np.abs(wrap_angle(d[..., [1, 2, 4]])).max()
        scale = sh[-1, :, 3].mean()
        spread = max(ang, np.abs(d[..., [0, 3]]).max() / scale)
        # abs: a settled member's spreads are differences of equal numbers, so two orders of
        # the same arithmetic give them to a few ulp of the shape variables (|z| ~ 10), not
        # relatively; the classifier compares them with tolerances of 1e-6 and more.
        assert win["shape_spread"][j] == pytest.approx(spread, rel=1e-9, abs=1e-12)
        z = pure_shape_from_shape(sh)[:, 2:].reshape(40, 10, 5)
        dz = z - z[-1]
        dz[..., :3] = wrap_angle(dz[..., :3])
        dz[..., 3:] /= np.abs(z[-1, :, 3:])
        assert win["pure_shape_spread"][j] == pytest.approx(np.abs(dz).max(), rel=1e-9, abs=1e-12)
        dist = [float(manifold_distance(sh[-1], k)) for k in range(1, 10)]
        assert win["manifold_k"][j] == 1 + int(np.argmin(dist))
        assert win["manifold_distance"][j] == pytest.approx(min(dist), rel=1e-12)
        logm = np.log(sh[..., 3].mean(axis=-1))
        thirds = [logm[idx].mean() for idx in np.array_split(np.arange(40), 3)]
        assert win["growth"][j] == pytest.approx(thirds[2] - thirds[0], rel=1e-9, abs=1e-13)
