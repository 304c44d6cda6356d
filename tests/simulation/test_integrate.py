"""The compiled integrators against the independent plain-numpy reference (tests/reference.py)."""

from __future__ import annotations

import numpy as np
import pytest

import reference as ref
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.initial import random_state, ring_state
from beaconpursuit.simulation.integrate import (
    COLLISION_PAIRS,
    COLLISION_STATUS,
    FAILED_STATUS,
    METHODS,
    SUCCESS_STATUS,
    rk4_batch,
    saved_steps,
)
from beaconpursuit.simulation.simulate import simulate, simulate_batch
from beaconpursuit.simulation.trajectory import STATUS_NAMES
from beaconpursuit.system.dynamics import field_batch, kernel_coefficients
from sampling import hetero_params


def smooth_params() -> PursuitParams:
    return PursuitParams(
        n=4,
        lam=0.4,
        mu=[1.0, 1.2, 0.8, 1.1],
        mu_b=1.0,
        alpha=[0.5, 0.4, 0.6, 0.45],
        alpha_b=0.7,
        speed=[1.0, 1.1, 0.9, 1.0],
    )


def test_field_matches_reference_heterogeneous():
    n, B = 7, 5
    plist = [hetero_params(n, seed=s, beacon=(0.1 * s, -0.2)) for s in range(B)]
    states = np.stack([random_state(n, seed=10 + s, beacon=plist[s].beacon) for s in range(B)])
    coef = np.stack([kernel_coefficients(p) for p in plist])
    beacon = np.stack([p.beacon for p in plist])
    out = np.empty_like(states)
    field_batch(states, coef, beacon, out)
    expected = ref.field(states, ref.BatchParams.of(plist, B))
    np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


def test_rk4_matches_reference_heterogeneous():
    n, B, dt, n_steps, every = 5, 3, 0.01, 250, 7
    plist = [hetero_params(n, seed=20 + s) for s in range(B)]
    y0 = np.stack(
        [ring_state(n, 2.0 + s, jitter=0.05, seed=s, beacon=(0.3, -0.2)) for s in range(B)]
    )
    raw = rk4_batch(
        y0,
        np.stack([kernel_coefficients(p) for p in plist]),
        np.stack([p.beacon for p in plist]),
        dt=dt,
        n_steps=n_steps,
        save_every=every,
    )
    expected = ref.rk4(y0, plist, dt, n_steps, every)
    assert raw.steps.tolist() == ref.saved_steps(n_steps, every)
    assert (raw.status == SUCCESS_STATUS).all()
    assert raw.states.shape == expected.shape == (len(raw.steps), B, n, 3)
    np.testing.assert_allclose(raw.states, expected, rtol=0, atol=1e-11)


def test_rk4_convergence_order_is_four():
    p = smooth_params()
    y0 = ring_state(4, 2.0, jitter=0.1, seed=3)
    T = 4.0
    exact = simulate(p, y0, T, method="dop853", dt=0.04, rtol=1e-13, atol=1e-13).final_state
    dts = np.array([0.2, 0.1, 0.05, 0.025])
    errors = [np.abs(simulate(p, y0, T, dt=h).final_state - exact).max() for h in dts]
    slope = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert 3.7 <= slope <= 4.3, (slope, errors)


def test_rk4_and_dop853_agree_on_a_smooth_ten_agent_run():
    alpha = np.array([np.pi / 6] * 3 + [np.pi / 7] * 3 + [np.pi / 8] * 4)
    p = PursuitParams.from_common(10, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=alpha)
    y0 = ring_state(10, 1.5, jitter=0.05, seed=11)
    a = simulate(p, y0, 10.0, dt=0.005, save_every=20)
    b = simulate(p, y0, 10.0, dt=0.005, save_every=20, method="dop853", rtol=1e-12, atol=1e-12)
    assert a.success and b.success
    np.testing.assert_array_equal(a.times, b.times)
    np.testing.assert_allclose(a.states, b.states, rtol=0, atol=1e-8)


def test_batched_runs_equal_the_runs_one_by_one():
    n, B = 6, 5
    plist = [hetero_params(n, seed=40 + s, beacon=(0.0, 0.0)) for s in range(B)]
    y0 = np.stack([random_state(n, seed=s, radius=3.0) for s in range(B)])
    batch = simulate_batch(plist, y0, 3.0, dt=0.01, save_every=3)
    for b in range(B):
        one = simulate(plist[b], y0[b], 3.0, dt=0.01, save_every=3)
        member = batch.member(b)
        assert member.status == one.status
        np.testing.assert_array_equal(member.times, one.times)
        np.testing.assert_array_equal(member.states, one.states)


def test_decimation_equals_saving_everything_and_slicing():
    p = hetero_params(5, seed=3, beacon=(0.0, 0.0))
    y0 = random_state(5, seed=8, radius=3.0)
    full = simulate(p, y0, 2.0, dt=0.01)
    for every in (1, 7, 10, 200, 500):
        dec = simulate(p, y0, 2.0, dt=0.01, save_every=every)
        steps = saved_steps(200, every)
        np.testing.assert_array_equal(dec.states, full.states[steps])
        np.testing.assert_array_equal(dec.times, full.times[steps])


def test_saved_steps_always_keep_first_and_last():
    assert saved_steps(10, 1).tolist() == list(range(11))
    assert saved_steps(10, 4).tolist() == [0, 4, 8, 10]
    assert saved_steps(3, 10).tolist() == [0, 3]


def test_status_codes_map_to_names():
    assert STATUS_NAMES[SUCCESS_STATUS] == "success"
    assert STATUS_NAMES[COLLISION_STATUS] == "collision"
    assert STATUS_NAMES[FAILED_STATUS] == "failed"
    assert set(METHODS) == {"rk4", "dopri5", "dop853", "rk45", "rk23", "lsoda", "radau", "bdf"}


def test_collision_pairs_registry():
    assert COLLISION_PAIRS["pursuit"](2).tolist() == [[0, 1]]
    assert COLLISION_PAIRS["pursuit"](4).tolist() == [[0, 1], [0, 3], [1, 2], [2, 3]]
    assert len(COLLISION_PAIRS["all"](5)) == 10


def _head_on(gap: float, n: int = 2) -> np.ndarray:
    y0 = np.array([[-gap / 2, 0.0, 0.0], [gap / 2, 0.0, np.pi]])
    if n > 2:
        extra = ring_state(n - 2, 4.0, beacon=(0.0, 10.0))
        y0 = np.concatenate([y0, extra])
    return y0


def test_guard_stops_only_the_colliding_member_and_keeps_its_last_good_state():
    p = PursuitParams(n=2, lam=0.1, mu=1.0, mu_b=1.0, alpha=0.0, alpha_b=np.pi / 2, beacon=(0, 10))
    y0 = np.stack([_head_on(0.205), _head_on(3.0) + np.array([0.0, 3.0, 0.0])])
    y0[1, :, 2] = [np.pi / 2, -np.pi / 2]  # parallel, opposite: they never meet
    coef = np.stack([kernel_coefficients(p)] * 2)
    raw = rk4_batch(y0, coef, np.stack([p.beacon] * 2), dt=0.01, n_steps=50, save_every=4)
    assert raw.status.tolist() == [COLLISION_STATUS, SUCCESS_STATUS]
    assert raw.agents[0].tolist() == [0, 1]
    assert raw.distance[0] < 1e-3
    assert raw.stop_step[0] == 10  # the agents pass each other between t = 0.10 and 0.11
    assert np.isfinite(raw.states).all()
    after = raw.steps >= raw.stop_step[0]
    np.testing.assert_array_equal(
        raw.states[after, 0], raw.states[after, 0][:1].repeat(after.sum(), 0)
    )
    assert raw.stop_step[1] == 50


def test_guard_sees_agents_passing_through_each_other_within_one_step():
    # At the step ends the gap is 0.005 and then -0.015: only the swept segment sees the meeting.
    p = PursuitParams(n=2, lam=0.1, mu=1.0, mu_b=1e-3, alpha=0.0, alpha_b=0.0, beacon=(0, 50))
    y0 = _head_on(0.025)
    coef = kernel_coefficients(p)[None]
    raw = rk4_batch(y0[None], coef, p.beacon[None], dt=0.01, n_steps=5, collision_distance=1e-3)
    assert raw.status[0] == COLLISION_STATUS
    assert raw.stop_step[0] == 1


def test_collision_pairs_all_checks_non_neighbours():
    # Agents 0 and 2 (not a pursuit pair when n = 4) meet head on.
    p = PursuitParams.from_common(4, lam=0.1, mu=1e-3, alpha0=0.0, alpha=0.0, beacon=(0, 50))
    y0 = np.array([[-0.1, 0.0, 0.0], [5.0, 5.0, 0.0], [0.1, 0.0, np.pi], [-5.0, 5.0, 0.0]])
    pursuit = simulate(p, y0, 0.3, dt=0.01)
    every = simulate(p, y0, 0.3, dt=0.01, collision_pairs="all")
    assert pursuit.success
    assert every.status == "collision"
    assert every.collision.agents == (0, 2)


def test_non_finite_field_gives_failed_status_and_finite_output():
    p = hetero_params(3, seed=1)
    coef = kernel_coefficients(p)[None].copy()
    y0 = random_state(3, seed=2, beacon=p.beacon)[None]
    # agents 0 and 1 coincide and no distance is too small: the field is 0/0
    y0[0, 1, :2] = y0[0, 0, :2]
    raw = rk4_batch(
        y0, coef, p.beacon[None], dt=0.01, n_steps=20, save_every=5, collision_distance=0.0
    )
    assert raw.status[0] == FAILED_STATUS
    assert raw.stop_step[0] == 0
    assert np.isfinite(raw.states).all()
    assert np.isfinite(raw.distance).all()
    np.testing.assert_array_equal(raw.states[-1, 0], y0[0])


def test_dop853_detects_the_head_on_collision():
    p = PursuitParams(n=2, lam=0.1, mu=1.0, mu_b=1.0, alpha=0.0, alpha_b=np.pi / 2, beacon=(0, 10))
    for method in ("dop853", "rk45"):
        tr = simulate(p, _head_on(0.2), 1.0, method=method)
        assert tr.status == "collision"
        assert tr.collision.agents == (0, 1)
        assert tr.collision.time == pytest.approx(0.0995, abs=1e-6)
        assert tr.collision.distance == pytest.approx(1e-3, rel=1e-6)
        assert tr.t_final == tr.collision.time
        assert np.isfinite(tr.states).all()
