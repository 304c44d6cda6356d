"""The law family through the public simulate(): lambda in [0, 1], pursuit graphs, moving and
several beacons, a law of one's own.

Each variant is checked against an independent computation: the plain-numpy reference of
tests/reference.py (with a successor map), or scipy's DOP853 at rtol 1e-12 on the numpy field
written below from the vector form of the law (`u_CB_i`, `u_Beacon_i`), with the beacons'
paths written from their formulas (not from the package's motions).
"""

from __future__ import annotations

import dataclasses
import inspect
import json

import numba as nb
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import reference as ref
from beaconpursuit.errors import CoincidentAgentsError, InvalidParameterError
from beaconpursuit.params import PursuitParams, PursuitParamsBatch
from beaconpursuit.simulation import integrate
from beaconpursuit.simulation.events import radius_band
from beaconpursuit.simulation.initial import ring_state
from beaconpursuit.simulation.simulate import simulate, simulate_batch
from beaconpursuit.system.beacons import Circle, ConstantVelocity, Fixed
from beaconpursuit.system.laws import Law, folded_coefficients, paper_field
from beaconpursuit.system.model import PursuitGraph
from beaconpursuit.system.shape import shape_from_state

GENERAL_KERNELS = "resolved" in inspect.signature(integrate.rk4_batch).parameters
needs_general = pytest.mark.skipif(
    not GENERAL_KERNELS,
    reason="the general compiled kernels (rk4_batch/dopri5_batch resolved=) are not on this "
    "branch yet",
)


def with_lam(p: PursuitParams, lam: float) -> PursuitParams:
    """``p`` with lambda = ``lam``. PursuitParams takes lambda in [0, 1] once the theory
    change lands; until then a valid set gets the value set on it directly."""
    try:
        return dataclasses.replace(p, lam=lam)
    except InvalidParameterError:
        q = dataclasses.replace(p)
        object.__setattr__(q, "lam", float(lam))
        return q


def params(n: int, lam: float = 0.5, seed: int = 0) -> PursuitParams:
    """Heterogeneous gains, offsets and speeds: every coefficient of the law matters."""
    rng = np.random.default_rng(seed)
    return PursuitParams(
        n=n,
        lam=lam,
        mu=rng.uniform(0.6, 1.4, n),
        mu_b=rng.uniform(0.6, 1.4, n),
        alpha=rng.uniform(0.1, 0.6, n),
        alpha_b=rng.uniform(0.5, 1.0, n),
        speed=rng.uniform(0.8, 1.2, n),
    )


def start(n: int, seed: int = 1, radius: float = 2.0) -> np.ndarray:
    """A ring start, perturbed (no agent on a beacon or on another)."""
    rng = np.random.default_rng(seed)
    return ring_state(n, radius) + rng.normal(0.0, 0.1, (n, 3))


# -- an independent field: plain numpy, from the vector form of the law ----------------------
def rot(v: np.ndarray, a: np.ndarray | float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def numpy_field(p: PursuitParams, successor, beacon_of, where):
    """fun(t, y) of `Explicit_MODEL` closed by `u_i_top_level` on the successor map, every
    agent tracking its own beacon ``where(t)[beacon_of[i]]``; an agent with successor -1
    steers by the beacon term alone (weight 1)."""
    succ = np.asarray(successor)
    of = np.asarray(beacon_of)
    has = succ >= 0
    tgt = np.where(has, succ, 0)
    nu = np.asarray(p.speed, dtype=float)

    def fun(t, y):
        s = y.reshape(-1, 3)
        r, h = s[:, :2], s[:, 2]
        x = np.stack([np.cos(h), np.sin(h)], axis=-1)
        yv = np.stack([-x[:, 1], x[:, 0]], axis=-1)
        r_ij = r - r[tgt]  # r_{i,s(i)}
        dist = np.linalg.norm(r_ij, axis=-1)
        w = r_ij / dist[:, None]
        rdot = nu[:, None] * x - nu[tgt, None] * x[tgt]
        u_cb = -p.mu * np.sum(rot(yv, p.alpha) * w, -1) - np.sum(w * rot(rdot, np.pi / 2), -1) / (
            nu * dist
        )
        rb = r - np.asarray(where(t), dtype=float)[of]  # r_{i,b(i)}
        wb = rb / np.linalg.norm(rb, axis=-1)[:, None]
        u_b = -p.mu_b * np.sum(rot(yv, p.alpha_b) * wb, -1)
        u = np.where(has, (1.0 - p.lam) * u_cb + p.lam * u_b, u_b)
        return np.column_stack([nu[:, None] * x, nu * u]).ravel()

    return fun


def dop853(fun, y0, times):
    sol = solve_ivp(
        fun, (times[0], times[-1]), y0.ravel(), method="DOP853", t_eval=times, rtol=1e-12,
        atol=1e-12,
    )  # fmt: skip
    assert sol.success
    return sol.y.T.reshape(times.size, -1, 3)


def circle_at(center, radius, omega, phase):
    return lambda t: np.array(
        [
            [
                center[0] + radius * np.cos(omega * t + phase),
                center[1] + radius * np.sin(omega * t + phase),
            ]
        ]
    )


# -- lambda = 0 and 1 ------------------------------------------------------------------------
@pytest.mark.parametrize("lam", [0.0, 1.0])
def test_lambda_at_the_ends_against_the_reference(lam):
    # lambda = 0: cyclic CB pursuit alone (the reference's beacon term has weight 0);
    # lambda = 1: beacon tracking alone.
    p = with_lam(params(5), lam)
    y0 = start(5)
    traj = simulate(p, y0, 0.5, dt=0.01)
    assert traj.status == "success"
    expected = ref.rk4(y0[None], p, 0.01, 50)[:, 0]
    np.testing.assert_allclose(traj.states, expected, rtol=0, atol=1e-11)


def test_lambda_zero_does_not_see_the_beacon():
    p = with_lam(params(4), 0.0)
    moved = with_lam(dataclasses.replace(params(4), beacon=(7.0, -3.0)), 0.0)
    y0 = start(4)
    a = simulate(p, y0, 1.0, dt=0.01)
    b = simulate(moved, y0, 1.0, dt=0.01)
    # the same to rounding: the kernel shares one division between 1/rho and 1/rho_b
    np.testing.assert_allclose(a.states, b.states, rtol=0, atol=1e-13)


# -- pursuit graphs ------------------------------------------------------------------------------
def test_successor_i_plus_2_against_the_reference_field_with_dop853():
    p = params(5)
    y0 = start(5)
    graph = PursuitGraph.cyclic(5, 2)
    times = np.linspace(0.0, 3.0, 31)
    traj = simulate(p, y0, 3.0, dt=0.1, method="DOP853", rtol=1e-12, atol=1e-12, graph=graph)
    bp = ref.BatchParams.of(p, 1)
    expected = dop853(
        lambda t, y: ref.field(y.reshape(1, 5, 3), bp, graph.successor).ravel(), y0, times
    )
    assert traj.status == "success"
    np.testing.assert_allclose(traj.times, times, rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.states, expected, rtol=0, atol=1e-8)
    # and the graph is what the pursuit distances follow
    rho = traj.shape_variables()[..., 0]
    d = traj.states[:, [2, 3, 4, 0, 1], :2] - traj.states[..., :2]
    np.testing.assert_allclose(rho, np.hypot(d[..., 0], d[..., 1]), rtol=1e-15)


@needs_general
def test_successor_i_plus_2_rk4_against_the_reference_rk4():
    p = params(5)
    y0 = start(5)
    graph = PursuitGraph.cyclic(5, 2)
    traj = simulate(p, y0, 0.5, dt=0.01, graph=graph)
    expected = ref.rk4(y0[None], p, 0.01, 50, successor=graph.successor)[:, 0]
    np.testing.assert_allclose(traj.states, expected, rtol=0, atol=1e-11)


def test_the_head_of_a_chain_steers_by_the_beacon_alone():
    p = params(4)
    y0 = start(4)
    graph = PursuitGraph.chain(4)  # agent 4 (index 3) is the head
    traj = simulate(p, y0, 3.0, dt=0.1, method="DOP853", rtol=1e-12, atol=1e-12, graph=graph)
    # the head alone, in numpy: u = u_B, as with lambda = 1
    nu, mu_b, a_b = p.speed[3], p.mu_b[3], p.alpha_b[3]

    def head(t, y):
        x = np.array([np.cos(y[2]), np.sin(y[2])])
        yv = np.array([-x[1], x[0]])
        w = y[:2] / np.linalg.norm(y[:2])  # r_{i,b} / |r_{i,b}| with the beacon at 0
        return np.array([*(nu * x), -nu * mu_b * rot(yv, a_b) @ w])

    expected = dop853(head, y0[3], traj.times)[:, 0]
    np.testing.assert_allclose(traj.states[:, 3], expected, rtol=0, atol=1e-8)
    # the others do not steer it: move them and its path stays the same
    other = y0.copy()
    other[:3, :2] += 0.3
    again = simulate(p, other, 3.0, dt=0.1, method="DOP853", rtol=1e-12, atol=1e-12, graph=graph)
    np.testing.assert_allclose(again.states[:, 3], traj.states[:, 3], rtol=0, atol=1e-9)
    shape = traj.shape_variables()
    assert np.isnan(shape[:, 3, :2]).all() and np.isnan(shape[:, 0, 2]).all()


# -- moving and several beacons ------------------------------------------------------------------
MOVING = {
    "circle": (Circle(center=(0.5, -0.2), radius=0.8, omega=0.4, phase=0.3),
               circle_at((0.5, -0.2), 0.8, 0.4, 0.3)),
    "constant_velocity": (ConstantVelocity(start=(0.2, 0.1), velocity=(0.15, -0.1)),
                          lambda t: np.array([[0.2 + 0.15 * t, 0.1 - 0.1 * t]])),
}  # fmt: skip


@pytest.mark.parametrize("kind", sorted(MOVING))
@pytest.mark.parametrize("method", ["DOP853", pytest.param("dopri5", marks=needs_general)])
def test_a_moving_beacon_against_dop853_on_the_numpy_field(kind, method):
    motion, where = MOVING[kind]
    p = params(4)
    y0 = start(4)
    t0, t1 = 0.5, 4.5  # a start after 0: the beacon is where it is at t0
    times = np.linspace(t0, t1, 41)
    traj = simulate(p, y0, (t0, t1), dt=0.1, method=method, rtol=1e-12, atol=1e-12,
                    beacons=motion)  # fmt: skip
    expected = dop853(numpy_field(p, PursuitGraph.cyclic(4).successor, [0] * 4, where), y0, times)
    assert traj.status == "success"
    np.testing.assert_allclose(traj.states, expected, rtol=0, atol=1e-8)
    # the recorded path is the motion's, and rho_b is taken to the beacon where it is
    np.testing.assert_array_equal(traj.beacon_path[:, 0], motion.position(traj.times))
    b = np.stack([where(t)[0] for t in traj.times])
    rho_b = np.hypot(*(traj.states[..., :2] - b[:, None]).transpose(2, 0, 1))
    np.testing.assert_allclose(traj.shape_variables()[..., 3], rho_b, rtol=1e-14)
    np.testing.assert_allclose(traj.beacon_distances(), rho_b, rtol=1e-14)
    assert traj.settings["beacons"] == [motion.to_dict()]
    # on the ring, frame by frame, they are the paper's shape variables about b(t)
    for k in (0, 17, 40):
        at = motion.position(traj.times[k])
        expected = shape_from_state(traj.states[k], at)
        np.testing.assert_array_equal(traj.shape_variables()[k], expected)
    # some frames only: the same numbers
    pick = np.array([0, 17, 40])
    np.testing.assert_array_equal(traj.shape_variables(pick), traj.shape_variables()[pick])


TWO = {
    "successor": [1, 2, 0, 4, 5, 0],  # two triangles; agent 6 pursues agent 1: the one link
    "beacon_of": [0, 0, 0, 1, 1, 1],
}


@pytest.mark.parametrize("method", ["DOP853", pytest.param("dopri5", marks=needs_general)])
def test_two_beacons_joined_by_one_link_against_dop853(method):
    p = params(6)
    shift = np.array([[-3.0, 0.0, 0.0]] * 3 + [[3.0, 0.0, 0.0]] * 3)
    y0 = np.concatenate([ring_state(3, 1.0), ring_state(3, 1.0)]) + shift
    y0[:, :2] += np.random.default_rng(4).normal(0.0, 0.05, (6, 2))
    beacons = [Fixed((-3.0, 0.0)), Circle(center=(3.0, 0.0), radius=0.5, omega=0.3)]

    def where(t):
        return np.array([[-3.0, 0.0], [3.0 + 0.5 * np.cos(0.3 * t), 0.5 * np.sin(0.3 * t)]])

    times = np.linspace(0.0, 4.0, 41)
    setup = {"graph": TWO["successor"], "beacons": beacons, "beacon_of": TWO["beacon_of"]}
    traj = simulate(p, y0, 4.0, dt=0.1, method=method, rtol=1e-12, atol=1e-12, **setup)
    expected = dop853(numpy_field(p, TWO["successor"], TWO["beacon_of"], where), y0, times)
    assert traj.status == "success", traj.message
    np.testing.assert_allclose(traj.states, expected, rtol=0, atol=1e-8)
    assert traj.beacon_path.shape == (41, 2, 2)
    np.testing.assert_array_equal(traj.beacon_of, TWO["beacon_of"])
    own = np.stack([where(t) for t in traj.times])[:, TWO["beacon_of"]]
    rho_b = np.hypot(*(traj.states[..., :2] - own).transpose(2, 0, 1))
    np.testing.assert_allclose(traj.shape_variables()[..., 3], rho_b, rtol=1e-14)
    assert traj.settings["graph"] == TWO["successor"]
    assert traj.settings["beacon_of"] == TWO["beacon_of"]
    assert traj.settings["law"] == "paper"
    ds = traj.to_xarray()
    np.testing.assert_array_equal(ds["beacon_x"].values, traj.beacon_path[..., 0])
    np.testing.assert_array_equal(ds["successor"].values, TWO["successor"])
    np.testing.assert_array_equal(ds["rho_b"].values, traj.shape_variables()[..., 3])


def test_a_variant_run_writes_to_netcdf(tmp_path):
    xr = pytest.importorskip("xarray")
    p = params(4)
    motion, _ = MOVING["circle"]
    traj = simulate(p, start(4), 1.0, dt=0.1, method="DOP853", beacons=motion, graph=[2, 3, 0, 1])
    traj.to_xarray().to_netcdf(tmp_path / "run.nc", engine="h5netcdf")
    with xr.open_dataset(tmp_path / "run.nc", engine="h5netcdf") as back:
        np.testing.assert_array_equal(back["beacon_y"].values, traj.beacon_path[..., 1])
        np.testing.assert_array_equal(back["kappa"].values, traj.shape_variables()[..., 1])
        settings = json.loads(back.attrs["settings"])
    assert settings["beacons"] == [motion.to_dict()] and settings["graph"] == [2, 3, 0, 1]


def test_an_event_follows_the_moving_beacon():
    # radius_band measures each agent's distance to its beacon where it is at t
    motion, where = MOVING["constant_velocity"]
    p = params(4)
    y0 = start(4, radius=3.0)
    traj = simulate(p, y0, 6.0, dt=0.1, method="DOP853", rtol=1e-10, beacons=motion,
                    events=[radius_band(0.0, 2.5, direction=0)])  # fmt: skip
    assert traj.t_events[0].size >= 1
    for t, y in zip(traj.t_events[0], traj.y_events[0], strict=True):
        rho = np.hypot(*(y[:, :2] - where(t)[0]).T)
        assert abs(rho.max() - 2.5) < 1e-8


# -- a law of one's own ------------------------------------------------------------------------
COPY = Law(
    name="copy",
    field=nb.njit(nogil=True, error_model="numpy", inline="always")(paper_field.py_func),
    n_coef=7,
    fold=folded_coefficients,
)


def test_a_user_law_equal_to_the_papers_gives_the_same_bits():
    p = params(4)
    y0 = start(4)
    mine = simulate(p, y0, 1.0, dt=0.01, law=COPY)
    paper = simulate(p, y0, 1.0, dt=0.01)
    np.testing.assert_array_equal(mine.states, paper.states)
    assert mine.settings["law"] == "copy" and "law" not in paper.settings
    assert mine.settings["graph"] == [1, 2, 3, 0] and mine.setup.law is COPY
    # the turning radii come from the run's law: here the paper's, by its other code
    np.testing.assert_allclose(mine.orbit_radii(), paper.orbit_radii(), rtol=1e-12)
    adaptive = simulate(p, y0, 1.0, dt=0.1, method="dopri5", law=COPY)
    np.testing.assert_array_equal(
        adaptive.states, simulate(p, y0, 1.0, dt=0.1, method="dopri5").states
    )
    y0s = np.stack([y0, start(4, seed=2), start(4, seed=3)])
    batch = simulate_batch(p, y0s, 1.0, dt=0.01, law=COPY)
    same = simulate_batch(p, y0s, 1.0, dt=0.01)
    np.testing.assert_array_equal(batch.states, same.states)
    assert batch.setup is not None and batch.setup.law is COPY and same.setup is None
    assert batch.settings["law"] == "copy" and "law" not in same.settings
    np.testing.assert_array_equal(batch.member(1).states, same.member(1).states)
    assert batch.member(1).setup is batch.setup


def test_a_user_law_through_dop853_matches_the_papers():
    p = params(4)
    y0 = start(4)
    mine = simulate(p, y0, 2.0, dt=0.1, method="DOP853", rtol=1e-12, law=COPY)
    paper = simulate(p, y0, 2.0, dt=0.1, method="DOP853", rtol=1e-12)
    np.testing.assert_allclose(mine.states, paper.states, rtol=0, atol=1e-10)


# -- the default stays the default -----------------------------------------------------------
def test_the_default_setup_spelled_out_is_the_default():
    p = params(4)
    y0 = start(4)
    plain = simulate(p, y0, 1.0, dt=0.01)
    ring = simulate(p, y0, 1.0, dt=0.01, graph=PursuitGraph.cyclic(4), beacon_of=[0] * 4)
    np.testing.assert_array_equal(plain.states, ring.states)
    assert ring.setup is None and plain.setup is None
    assert dict(ring.settings) == dict(plain.settings)
    np.testing.assert_array_equal(plain.beacon_path, np.zeros((plain.times.size, 1, 2)))
    np.testing.assert_array_equal(plain.beacon_of, np.zeros(4))
    # a fixed beacon given as a motion runs the paper's kernels too
    q = dataclasses.replace(p, beacon=(0.5, 0.25))
    fixed = simulate(p, y0, 1.0, dt=0.01, beacons=Fixed((0.5, 0.25)))
    np.testing.assert_array_equal(fixed.states, simulate(q, y0, 1.0, dt=0.01).states)


# -- general compiled kernels: routing, slices, batches -----------------------------------------
@needs_general
def test_a_sliced_long_run_passes_each_slice_its_time(monkeypatch):
    motion, _ = MOVING["circle"]
    p = params(4)
    y0 = start(4)
    whole = simulate(p, y0, (1.0, 5.0), dt=0.01, beacons=motion)
    monkeypatch.setattr("beaconpursuit.simulation.simulate.SLICE_WORK", 100 * 20)
    sliced = simulate(p, y0, (1.0, 5.0), dt=0.01, beacons=motion)
    np.testing.assert_array_equal(sliced.times, whole.times)
    np.testing.assert_allclose(sliced.states, whole.states, rtol=0, atol=1e-12)


@needs_general
def test_a_batch_runs_one_setup_for_every_member():
    motion, _ = MOVING["circle"]
    p = params(4)
    y0s = np.stack([start(4, seed=s) for s in (1, 2, 3)])
    res = simulate_batch(p, y0s, 2.0, dt=0.01, beacons=motion, graph=PursuitGraph.cyclic(4, 3))
    for b in range(3):
        one = simulate(p, y0s[b], 2.0, dt=0.01, beacons=motion, graph=PursuitGraph.cyclic(4, 3))
        np.testing.assert_array_equal(res.member(b).states, one.states)
    np.testing.assert_array_equal(res.beacon_path(), motion.position(res.times)[:, None])


@needs_general
def test_dopri5_at_t_eval_with_a_moving_beacon():
    motion, where = MOVING["circle"]
    p = params(4)
    y0 = start(4)
    times = np.array([0.3, 1.7, 2.2, 3.9])
    traj = simulate(p, y0, 4.0, method="dopri5", rtol=1e-12, t_eval=times, beacons=motion)
    expected = dop853(numpy_field(p, [1, 2, 3, 0], [0] * 4, where), y0, np.r_[0.0, times])[1:]
    np.testing.assert_array_equal(traj.times, times)
    np.testing.assert_allclose(traj.states, expected, rtol=0, atol=1e-8)


# -- bad inputs ------------------------------------------------------------------------------
def test_bad_setups_raise_in_one_line():
    p = params(4)
    y0 = start(4)
    with pytest.raises(InvalidParameterError, match="`beacon_of` must list n = 4 agents, got 3"):
        simulate(p, y0, 1.0, beacon_of=[0, 0, 0])
    q = dataclasses.replace(p, beacon=(1.0, 0.0))
    with pytest.raises(InvalidParameterError, match=r"either in `params\.beacon` or in `beacons`"):
        simulate(q, y0, 1.0, beacons=Circle(radius=1.0, omega=0.1))
    with pytest.raises(InvalidParameterError, match="`graph` must map n = 4 agents, got 5"):
        simulate(p, y0, 1.0, graph=PursuitGraph.cyclic(5, 2))
    with pytest.raises(InvalidParameterError, match="`graph` must map n = 4 agents, got 3"):
        simulate(p, y0, 1.0, graph=[1, 2, 0])  # the ring of another n is refused too
    with pytest.raises(InvalidParameterError, match="`law` must be a Law"):
        simulate(p, y0, 1.0, law=paper_field)
    with pytest.raises(InvalidParameterError, match="give `beacon_of`"):
        simulate(p, y0, 1.0, beacons=[Fixed((1.0, 1.0)), Fixed((2.0, 2.0))])
    with pytest.raises(InvalidParameterError, match="`beacon_of` must list n = 4 agents"):
        simulate_batch(p, y0[None], 1.0, beacon_of=[0, 0])


def test_an_agent_on_its_own_beacon_at_t0_is_refused():
    p = params(4)
    y0 = start(4)
    motion = ConstantVelocity(start=(0.0, 0.0), velocity=(1.0, 0.0))
    on = y0.copy()
    on[2, :2] = motion.position(0.5)  # where the beacon is at t0 = 0.5
    with pytest.raises(CoincidentAgentsError, match="agent 3 sits on its beacon"):
        simulate(p, on, (0.5, 1.0), method="DOP853", beacons=motion)
    # at (0, 0), where params.beacon would be, but the beacon is elsewhere at t0: allowed
    off = y0.copy()
    off[1, :2] = 0.0
    traj = simulate(p, off, (0.5, 1.0), method="DOP853", beacons=motion)
    assert traj.status in ("success", "collision")
    # an agent on the other group's beacon is fine; on its own it is not
    two = [Fixed((-3.0, 0.0)), Fixed((3.0, 0.0))]
    y = start(4)
    y[0, :2] = (3.0, 0.0)
    kw = {"beacons": two, "beacon_of": [0, 0, 1, 1], "method": "DOP853"}
    assert simulate(p, y, 0.1, **kw).status == "success"
    with pytest.raises(CoincidentAgentsError, match="agent 1 sits on its beacon"):
        simulate(p, y, 0.1, **{**kw, "beacon_of": [1, 0, 1, 1]})
    with pytest.raises(CoincidentAgentsError, match=r"`initials\[0\]`: agent 1 sits on its"):
        simulate_batch(p, y[None], 0.1, **{**kw, "beacon_of": [1, 0, 1, 1], "method": "rk4"})


def test_the_scipy_guard_watches_the_graphs_pairs_and_each_agents_beacon():
    p = params(4)
    # agents 1 and 3 (indices 0, 2) start close: a pair of i -> i + 2, not of the ring
    y0 = np.array([[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [1.02, 0.0, 0.0], [0.0, -2.0, 0.0]])
    graph = PursuitGraph.cyclic(4, 2)
    traj = simulate(p, y0, 1.0, method="DOP853", collision_distance=0.05, graph=graph)
    assert traj.status == "collision" and traj.collision.agents == (0, 2)
    ring = simulate(p, y0, 0.01, method="DOP853", collision_distance=0.05)
    assert ring.status == "success"
    # an agent that comes near its beacon where the beacon is then stops the run
    motion = ConstantVelocity(start=(0.3, 2.0), velocity=(-1.0, 0.0))  # at agent 2, head on
    near = simulate(p, y0, 1.0, method="DOP853", collision_distance=0.05, beacons=motion)
    assert near.status == "collision" and near.collision.agents == (1, -1)
    gap = np.hypot(*(near.final_state[1, :2] - motion.position(near.t_final)))
    assert abs(gap - 0.05) < 1e-6


def test_a_batch_with_members_on_different_beacons_needs_the_ring():
    batch = PursuitParamsBatch.from_params(
        [params(4), dataclasses.replace(params(4), beacon=(1.0, 0.0))]
    )
    y0s = np.stack([start(4), start(4, seed=2)])
    with pytest.raises(InvalidParameterError, match=r"members' `params\.beacon` differ"):
        simulate_batch(batch, y0s, 0.1, graph=PursuitGraph.cyclic(4, 3))


def test_the_papers_system_builds_no_successor_map(monkeypatch):
    """The default setup runs the paper's code without resolving a graph: at n = 10^6 the map
    alone would cost more than the start check (benchmarks/suite.py's ring row)."""
    import beaconpursuit.system.laws as laws_module

    def refuse(*args, **kwargs):
        raise AssertionError("the default setup resolved its graph")

    monkeypatch.setattr(laws_module.LawSetup, "resolve", refuse)
    p = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.3)
    traj = simulate(p, ring_state(5, 1.0), 1.0, dt=0.1)
    assert traj.status == "success" and traj.setup is None
    with pytest.raises(AssertionError, match="resolved its graph"):  # a variant still does
        simulate(p, ring_state(5, 1.0), 1.0, dt=0.1, graph=PursuitGraph.cyclic(5, 2))
