"""The general kernels (``simulation/engine/general.py``): any pursuit graph, moving and
several beacons, any law, through ``rk4_batch`` / ``dopri5_batch`` with ``resolved``.

Checked against the paper's fast kernels (same bits on the paper's configuration), against
an independent plain-numpy field written here (the vector form of `u_i_top_level` with a
target s(i) and a beacon b(i) at time t) integrated by a plain-numpy lifted RK4 and by
scipy's DOP853 at rtol 1e-12, and against themselves (threads, a custom path equal to a
circle, a user law equal to the paper's).
"""

from __future__ import annotations

import dataclasses
import math

import numba as nb
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.initial import ring_state
from beaconpursuit.simulation.integrate import (
    COLLISION_STATUS,
    GENERAL_KERNEL,
    STEP_TOO_LARGE_STATUS,
    SUCCESS_STATUS,
    choose_kernel,
    dopri5_batch,
    rk4_batch,
)
from beaconpursuit.system.beacons import Circle, ConstantVelocity, Custom, Fixed, Waypoints
from beaconpursuit.system.dynamics import kernel_coefficients
from beaconpursuit.system.laws import Law, LawSetup, folded_coefficients, paper_field
from beaconpursuit.system.model import PursuitGraph

DT = 0.01


def _params(n: int, lam: float = 0.5, **kw) -> PursuitParams:
    alpha = kw.pop("alpha", np.linspace(0.4, 0.6, n))
    p = PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=0.7, alpha=alpha, **kw)
    if lam != 0.5:  # lambda on the closed interval's ends, which PursuitParams may refuse
        object.__setattr__(p, "lam", float(lam))
    return p


def _start(n: int, radius: float = 3.0, seed: int = 0) -> np.ndarray:
    """A ring start with its headings and radii perturbed (not an equilibrium)."""
    rng = np.random.default_rng(seed)
    y = ring_state(n, radius)
    y[:, :2] *= 1.0 + 0.1 * rng.uniform(-1, 1, (n, 1))
    y[:, 2] += 0.3 * rng.uniform(-1, 1, n)
    return y


def _general(setup: LawSetup, p: PursuitParams):
    """``setup`` resolved for p, forced onto the general kernels."""
    return dataclasses.replace(setup.resolve(p), fixed_beacon=None)


def _table(r, p: PursuitParams, B: int = 1) -> np.ndarray:
    return np.ascontiguousarray(np.broadcast_to(r.coefficients(p), (B, p.n, 9)))


# -- an independent numpy field -----------------------------------------------------------------
def _rot(v: np.ndarray, a) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def _rates(r, x, beacon, p, succ):
    """(dr/dt, dh/dt) of `Explicit_MODEL` + `u_i_top_level` with target s(i) (-1: beacon
    only) and beacon positions beacon (n, 2), from positions r and heading vectors x."""
    n = r.shape[0]
    nu = np.asarray(p.speed, dtype=float)
    y = np.stack([-x[:, 1], x[:, 0]], axis=-1)
    has = succ >= 0
    j = np.where(has, succ, np.arange(n))
    r_ij = np.where(has[:, None], r - r[j], 1.0)  # no target: a term that u ignores
    dist = np.linalg.norm(r_ij, axis=-1)
    w = r_ij / dist[:, None]
    r_dot = nu[:, None] * x - nu[j][:, None] * x[j]
    dot = lambda a, b: np.sum(a * b, axis=-1)  # noqa: E731
    u_cb = -p.mu * dot(_rot(y, p.alpha), w) - dot(w, _rot(r_dot, np.pi / 2)) / (nu * dist)
    e = r - beacon
    w_b = e / np.linalg.norm(e, axis=-1, keepdims=True)
    u_b = -p.mu_b * dot(_rot(y, p.alpha_b), w_b)
    u = np.where(has, (1.0 - p.lam) * u_cb + p.lam * u_b, u_b)
    return nu[:, None] * x, nu * u


def _numpy_rk4(y0, p, succ, beacon_at, t0, n_steps):
    """The engine's lifted RK4 in plain numpy: the heading vectors turn within a step."""
    y = y0.copy()
    frames = [y.copy()]
    for k in range(n_steps):
        t = t0 + k * DT
        x1 = np.stack([np.cos(y[:, 2]), np.sin(y[:, 2])], axis=-1)

        def turn(xv, s, x1=x1):
            return np.stack([x1[:, 0] - xv[:, 1] * s, x1[:, 1] + xv[:, 0] * s], axis=-1)

        v1, w1 = _rates(y[:, :2], x1, beacon_at(t), p, succ)
        x2 = turn(x1, 0.5 * DT * w1)
        v2, w2 = _rates(y[:, :2] + 0.5 * DT * v1, x2, beacon_at(t + 0.5 * DT), p, succ)
        x3 = turn(x2, 0.5 * DT * w2)
        v3, w3 = _rates(y[:, :2] + 0.5 * DT * v2, x3, beacon_at(t + 0.5 * DT), p, succ)
        x4 = turn(x3, DT * w3)
        v4, w4 = _rates(y[:, :2] + DT * v3, x4, beacon_at(t + DT), p, succ)
        y = y.copy()
        y[:, :2] += DT / 6.0 * (v1 + 2 * v2 + 2 * v3 + v4)
        y[:, 2] += DT / 6.0 * (w1 + 2 * w2 + 2 * w3 + w4)
        frames.append(y)
    return np.stack(frames)


def _dop853(y0, p, succ, beacon_at, t0, times):
    n = y0.shape[0]

    def fun(t, z):
        s = z.reshape(n, 3)
        x = np.stack([np.cos(s[:, 2]), np.sin(s[:, 2])], axis=-1)
        v, w = _rates(s[:, :2], x, beacon_at(t), p, succ)
        return np.concatenate([v, w[:, None]], axis=-1).reshape(-1)

    sol = solve_ivp(fun, (t0, times[-1]), y0.reshape(-1), method="DOP853", t_eval=times,
                    rtol=1e-12, atol=1e-12)  # fmt: skip
    assert sol.status == 0
    return sol.y.T.reshape(-1, n, 3)


# -- (a) the paper's configuration: the fast kernels' bits --------------------------------------
def test_general_rk4_and_dopri5_give_the_fast_kernels_bits_on_the_paper_ring():
    n, B = 6, 3
    p = _params(n)
    y0 = np.stack([_start(n, seed=s) for s in range(B)])
    coef = np.stack([kernel_coefficients(p)] * B)
    beacon = np.zeros((B, 2))
    r = _general(LawSetup(), p)
    assert r.successor.tolist() == [1, 2, 3, 4, 5, 0]
    for kernel in ("lanes", "member"):
        fast = rk4_batch(y0, coef, beacon, dt=DT, n_steps=300, save_every=7, kernel=kernel)
        gen = rk4_batch(y0, _table(r, p, B), None, dt=DT, n_steps=300, save_every=7, resolved=r)
        assert gen.kernel == GENERAL_KERNEL
        assert np.array_equal(fast.states, gen.states)  # the same arithmetic: bits
        for f in ("status", "stop_step", "agents", "distance", "stop_time", "failure"):
            assert np.array_equal(getattr(fast, f), getattr(gen, f)), f
    fast = dopri5_batch(y0, coef, beacon, dt=DT, n_steps=300, rtol=1e-9, atol=1e-12)
    gen = dopri5_batch(y0, _table(r, p, B), None, dt=DT, n_steps=300, resolved=r)
    assert np.array_equal(fast.states, gen.states)
    assert np.array_equal(fast.stats["nfev"], gen.stats["nfev"])
    assert np.array_equal(fast.distance, gen.distance)


def test_resolved_with_the_fixed_beacon_runs_the_fast_kernels():
    n = 5
    p = _params(n)
    y0 = _start(n)[None]
    r = LawSetup().resolve(p)
    assert r.fixed_beacon is not None
    out = rk4_batch(y0, kernel_coefficients(p)[None], p.beacon[None], dt=DT, n_steps=20,
                    kernel="member", resolved=r)  # fmt: skip
    assert out.kernel == "member"
    # a Fixed motion of the setup's own (params.beacon left at 0) is the beacon of the run
    q = LawSetup(beacons=Fixed((0.5, -0.25))).resolve(p)
    moved = rk4_batch(y0, kernel_coefficients(p)[None], np.zeros((1, 2)), dt=DT, n_steps=20,
                      kernel="member", resolved=q)  # fmt: skip
    ref = rk4_batch(y0, kernel_coefficients(p)[None], np.array([[0.5, -0.25]]), dt=DT,
                    n_steps=20, kernel="member")  # fmt: skip
    assert np.array_equal(moved.states, ref.states)


# -- (b) the graph i + 2 and lambda = 0 against the numpy lifted RK4 ----------------------------
@pytest.mark.parametrize("lam", [0.0, 0.5, 1.0])
def test_successor_i_plus_2_and_lambda_ends_match_the_numpy_rk4(lam):
    n = 5
    p = _params(n, lam=lam)
    graph = PursuitGraph.cyclic(n, 2)
    r = LawSetup(graph=graph).resolve(p)
    assert r.fixed_beacon is None  # not the ring i + 1: the general kernels
    y0 = _start(n, seed=3)
    steps = 300
    out = rk4_batch(y0[None], _table(r, p), None, dt=DT, n_steps=steps, resolved=r)
    assert out.status[0] == SUCCESS_STATUS
    ref = _numpy_rk4(y0, p, r.successor, lambda t: np.zeros((n, 2)), 0.0, steps)
    assert np.abs(out.states[:, 0] - ref).max() < 1e-11


def test_a_chain_with_a_moving_beacon_matches_the_numpy_rk4_from_t0():
    n, t0 = 4, 2.5
    p = _params(n)
    circle = Circle(center=(0.5, 0.0), radius=1.5, omega=0.4, phase=0.3)
    r = LawSetup(graph=PursuitGraph.chain(n), beacons=circle).resolve(p)
    y0 = _start(n, seed=4)

    def at(t):
        a = 0.4 * t + 0.3
        return np.broadcast_to([0.5 + 1.5 * math.cos(a), 1.5 * math.sin(a)], (n, 2))

    out = rk4_batch(y0[None], _table(r, p), None, dt=DT, n_steps=250, resolved=r, t0=t0)
    ref = _numpy_rk4(y0, p, r.successor, at, t0, 250)
    assert np.abs(out.states[:, 0] - ref).max() < 1e-11


def test_waypoints_in_a_loop_match_the_numpy_rk4():
    """The compiled waypoint table (bisection, wrap-around of a loop) against numpy's
    interpolation of the motion's own ``position``."""
    n = 4
    p = _params(n)
    path = Waypoints(points=((2.0, 0.0), (0.0, 2.0), (-2.0, 0.0)), speed=3.0, loop=True)
    r = LawSetup(graph=PursuitGraph.cyclic(n, 3), beacons=path).resolve(p)
    y0 = _start(n, seed=9)

    def at(t):
        return np.broadcast_to(path.position(t), (n, 2))

    out = rk4_batch(y0[None], _table(r, p), None, dt=DT, n_steps=300, resolved=r, t0=0.7)
    ref = _numpy_rk4(y0, p, r.successor, at, 0.7, 300)
    assert np.abs(out.states[:, 0] - ref).max() < 1e-11


# -- (c) moving and several beacons against DOP853 ----------------------------------------------
def _two_beacons():
    b0 = Circle(center=(-4.0, 0.0), radius=1.0, omega=0.3, phase=0.1)
    b1 = ConstantVelocity(start=(4.0, 0.5), velocity=(0.05, -0.1))

    def at(t):
        a = 0.3 * t + 0.1
        pos = np.array([[-4.0 + math.cos(a), math.sin(a)], [4.0 + 0.05 * t, 0.5 - 0.1 * t]])
        return pos[[0, 0, 0, 1, 1, 1]]

    # two groups of three on their beacons, agent 3 (first of the second group) also
    # pursuing agent 0: one pursuit link between the groups
    graph = PursuitGraph([1, 2, 0, 0, 5, 3])
    setup = LawSetup(graph=graph, beacons=(b0, b1), beacon_of=(0, 0, 0, 1, 1, 1))
    shift = np.array([[-4.0, 0.0, 0.0]] * 3 + [[4.0, 0.5, 0.0]] * 3)
    y0 = np.concatenate([ring_state(3, 2.0), ring_state(3, 2.0)]) + shift
    y0[:, 2] += np.array([0.2, -0.1, 0.3, 0.0, 0.25, -0.2])
    return setup, at, y0


def _circle_only():
    c = Circle(center=(1.0, -0.5), radius=2.0, omega=0.25, phase=-0.4)

    def at(t):
        a = 0.25 * t - 0.4
        return np.broadcast_to([1.0 + 2.0 * math.cos(a), -0.5 + 2.0 * math.sin(a)], (5, 2))

    return LawSetup(beacons=c), at, _start(5, radius=3.0, seed=5)


def _drift_only():
    c = ConstantVelocity(start=(0.5, 0.5), velocity=(0.1, -0.05))

    def at(t):
        return np.broadcast_to([0.5 + 0.1 * t, 0.5 - 0.05 * t], (5, 2))

    return LawSetup(beacons=c), at, _start(5, radius=3.0, seed=6)


@pytest.mark.parametrize("case", [_circle_only, _drift_only, _two_beacons])
def test_dopri5_with_moving_and_several_beacons_matches_dop853(case):
    setup, at, y0 = case()
    n = y0.shape[0]
    p = _params(n, alpha=0.5)
    r = setup.resolve(p)
    assert r.fixed_beacon is None
    t0, steps = 1.5, 400
    out = dopri5_batch(y0[None], _table(r, p), None, dt=DT, n_steps=steps, save_every=20,
                       rtol=1e-12, atol=1e-12, resolved=r, t0=t0)  # fmt: skip
    assert out.status[0] == SUCCESS_STATUS
    times = t0 + out.steps * DT
    ref = _dop853(y0, p, r.successor, at, t0, times)
    assert np.abs(out.states[:, 0] - ref).max() < 1e-8
    # and RK4 at dt = 0.01 to its own order
    rk = rk4_batch(y0[None], _table(r, p), None, dt=DT, n_steps=steps, save_every=20,
                   resolved=r, t0=t0)  # fmt: skip
    assert np.abs(rk.states[:, 0] - ref).max() < 1e-6


# -- (d) the guard follows the graph and the moving beacon --------------------------------------
def _head_on(n: int, i: int, j: int, gap: float = 0.05) -> np.ndarray:
    """Agents i and j head-on a gap apart at the origin, the others far on a ring."""
    y = ring_state(n, 20.0)
    y[i] = (-gap / 2, 0.0, 0.0)
    y[j] = (gap / 2, 0.0, math.pi)
    return y


def test_a_graph_pair_that_closes_collides_with_its_agents():
    n = 4
    p = _params(n, beacon=(0.0, 30.0))
    graph = PursuitGraph([2, 3, 0, 1])  # i -> i + 2: (0, 2) and (1, 3) are the pairs
    r = LawSetup(graph=graph).resolve(p)
    y0 = _head_on(n, 0, 2)
    for run in (rk4_batch, dopri5_batch):
        out = run(y0[None], _table(r, p), None, dt=0.001, n_steps=100, resolved=r)
        assert out.status[0] == COLLISION_STATUS
        assert out.agents[0].tolist() == [0, 2]
        assert out.distance[0] < 1e-3 * 1.01
    # agents 0 and 1 are not a pair of this graph: "pursuit" lets them pass, "all" stops them
    y0 = _head_on(n, 0, 1)
    out = rk4_batch(y0[None], _table(r, p), None, dt=0.001, n_steps=100, resolved=r)
    assert out.status[0] == SUCCESS_STATUS
    for run in (rk4_batch, dopri5_batch):
        out = run(y0[None], _table(r, p), None, dt=0.001, n_steps=100, resolved=r,
                  collision_pairs="all")  # fmt: skip
        assert out.status[0] == COLLISION_STATUS
        assert out.agents[0].tolist() == [0, 1]


def test_an_agent_that_meets_its_moving_beacon_collides_with_it():
    n = 3
    p = _params(n)
    y0 = ring_state(n, 10.0)
    y0[1] = (0.0, 0.0, 0.0)
    # the beacon comes at agent 1 from 0.3 ahead, closing at 1 + 2: within 0.05 at t ~ 0.083
    beacon = ConstantVelocity(start=(0.3, 0.0), velocity=(-2.0, 0.0))
    r = LawSetup(beacons=beacon).resolve(p)
    for run in (rk4_batch, dopri5_batch):
        out = run(y0[None], _table(r, p), None, dt=0.001, n_steps=200, resolved=r,
                  collision_distance=0.05)  # fmt: skip
        assert out.status[0] == COLLISION_STATUS
        assert out.agents[0].tolist() == [1, -1]
        assert 0.075 < out.stop_time[0] < 0.09
        # RK4: the closest approach along the step that crossed; Dormand-Prince: the
        # distance where the crossing was located, just outside
        assert (
            (0.04 < out.distance[0] < 0.05)
            if run is rk4_batch
            else (0.05 <= out.distance[0] < 0.05 + 1e-9)
        )
    # a beacon at rest there is not met in that time
    still = LawSetup(beacons=ConstantVelocity(start=(0.3, 0.0))).resolve(p)
    out = rk4_batch(y0[None], _table(still, p), None, dt=0.001, n_steps=100, resolved=still,
                    collision_distance=0.05)  # fmt: skip
    assert out.status[0] == SUCCESS_STATUS


def test_a_step_too_large_stops_with_a_stable_step_estimate():
    n = 4
    p = PursuitParams.from_common(n, lam=0.5, mu=50.0, alpha0=0.7, alpha=0.5)
    r = LawSetup(graph=PursuitGraph.chain(n)).resolve(p)
    out = rk4_batch(_start(n)[None], _table(r, p), None, dt=0.5, n_steps=10, resolved=r)
    assert out.status[0] == STEP_TOO_LARGE_STATUS
    assert 0.0 < out.stable_dt[0] < 0.5
    # an ensemble of them, members innermost: the same stop and estimate for each
    ys = np.stack([_start(n, seed=s) for s in range(16)])
    many = rk4_batch(ys, _table(r, p, 16), None, dt=0.5, n_steps=10, resolved=r, threads=1)
    assert np.array_equal(many.states[:, 0], out.states[:, 0])
    assert (many.status == STEP_TOO_LARGE_STATUS).all()
    assert many.stable_dt[0] == out.stable_dt[0]


# -- (e) a custom path equal to a circle --------------------------------------------------------
@nb.njit
def _circle_path(t, cx, cy, radius, omega, phase, p5):  # pragma: no cover - compiled
    a = omega * t + phase
    return cx + radius * math.cos(a), cy + radius * math.sin(a)


def test_a_custom_path_equal_to_a_circle_gives_the_circles_bits():
    n = 5
    p = _params(n)
    y0 = _start(n, seed=8)
    args = (1.0, -0.5, 2.0, 0.25, -0.4)
    circle = LawSetup(beacons=Circle(center=args[:2], radius=2.0, omega=0.25, phase=-0.4))
    custom = LawSetup(beacons=Custom(_circle_path, args))
    rc, ru = circle.resolve(p), custom.resolve(p)
    assert ru.encoded.path is _circle_path
    for run in (rk4_batch, dopri5_batch):
        a = run(y0[None], _table(rc, p), None, dt=DT, n_steps=100, resolved=rc, t0=0.5)
        b = run(y0[None], _table(ru, p), None, dt=DT, n_steps=100, resolved=ru, t0=0.5)
        assert np.abs(a.states - b.states).max() <= 1e-15 * np.abs(a.states).max()


# -- (f) threads --------------------------------------------------------------------------------
def test_one_or_two_threads_give_the_same_bits():
    setup, _, y0 = _two_beacons()
    n, B = y0.shape[0], 7
    p = _params(n)
    r = setup.resolve(p)
    ys = np.stack([y0 + 0.05 * s for s in range(B)])
    for run in (rk4_batch, dopri5_batch):
        one = run(ys, _table(r, p, B), None, dt=DT, n_steps=150, resolved=r, threads=1)
        two = run(ys, _table(r, p, B), None, dt=DT, n_steps=150, resolved=r, threads=2)
        assert np.array_equal(one.states, two.states)
        assert np.array_equal(one.distance, two.distance)


@pytest.mark.parametrize("pairs", ["pursuit", "all"])
def test_members_innermost_give_each_members_own_bits(pairs):
    """An ensemble runs members innermost (lanes of 8); each member alone runs on its own:
    the same bits, stops included (collisions at different steps, lanes that idle)."""
    n, B = 4, 19
    p = _params(n, beacon=(0.0, 30.0))
    r = LawSetup(graph=PursuitGraph([2, 3, 0, 1])).resolve(p)
    ys = np.stack([_head_on(n, 0, 2 if b % 3 else 1, gap=0.05 + 0.02 * b) for b in range(B)])
    assert choose_kernel("rk4", B, n, 1) == "lanes" and choose_kernel("rk4", 1, n, 1) == "member"
    kw = {"dt": 0.001, "n_steps": 120, "save_every": 7, "resolved": r, "threads": 1,
          "collision_pairs": pairs}  # fmt: skip
    whole = rk4_batch(ys, _table(r, p, B), None, **kw)
    hit = whole.status == COLLISION_STATUS
    assert hit.any() and not hit.all()
    for b in range(B):
        one = rk4_batch(ys[b : b + 1], _table(r, p), None, **kw)
        assert np.array_equal(one.states[:, 0], whole.states[:, b])
        for f in ("status", "stop_step", "agents", "distance"):
            assert np.array_equal(getattr(one, f)[0], getattr(whole, f)[b]), f


# -- (g) a user law equal to the paper's --------------------------------------------------------
def test_a_user_law_equal_to_the_paper_law_gives_the_same_bits():
    copy = nb.njit(cache=False, nogil=True, error_model="numpy", inline="always")(
        paper_field.py_func
    )
    law = Law(name="copy", field=copy, n_coef=7, fold=folded_coefficients)
    setup, _, y0 = _two_beacons()
    p = _params(y0.shape[0])
    r_paper = setup.resolve(p)
    r_user = dataclasses.replace(setup, law=law).resolve(p)
    a = rk4_batch(y0[None], _table(r_paper, p), None, dt=DT, n_steps=120, resolved=r_paper)
    b = rk4_batch(y0[None], _table(r_user, p), None, dt=DT, n_steps=120, resolved=r_user,
                  law=law)  # fmt: skip
    assert np.array_equal(a.states, b.states)
    # and the law is used: one that steers twice as hard gives other states
    fold2 = lambda c: folded_coefficients(c) * np.array([1, 2, 2, 2, 2, 2, 1.0])  # noqa: E731
    hard = Law(name="hard", field=copy, n_coef=7, fold=fold2)
    c = rk4_batch(y0[None], _table(r_user, p), None, dt=DT, n_steps=120, resolved=r_user,
                  law=hard)  # fmt: skip
    assert not np.allclose(a.states[-1], c.states[-1])


def test_resolved_for_another_n_is_refused():
    from beaconpursuit.errors import ShapeError

    p = _params(5)
    r = LawSetup(graph=PursuitGraph.chain(5)).resolve(p)
    with pytest.raises(ShapeError, match="n = 5"):
        rk4_batch(_start(4)[None], np.zeros((1, 4, 9)), None, dt=DT, n_steps=1, resolved=r)
