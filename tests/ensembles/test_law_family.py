"""Sweeps, basins and the classifier over the law family: setups, beacon_speed, lambda."""

from __future__ import annotations

import inspect
import json

import numpy as np
import pytest

from beaconpursuit.ensembles import (
    SETUP_AXES,
    ClassifyOptions,
    SweepSpec,
    classify_batch,
    run_sweep,
    setup_from_table,
    setup_to_table,
    with_beacon_speed,
)
from beaconpursuit.ensembles.setups import member_setup, start_beacon
from beaconpursuit.errors import InvalidParameterError, SweepStoreError
from beaconpursuit.files.sweep_file import _SETUP_SWEPT
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.simulate import simulate_batch
from beaconpursuit.simulation.trajectory import BatchResult
from beaconpursuit.system.beacons import Circle, ConstantVelocity, Custom, Fixed, Waypoints
from beaconpursuit.system.laws import LawSetup
from beaconpursuit.system.model import PursuitGraph
from beaconpursuit.theory.equilibria import leftmost_equilibria
from scenarios import SMALL_PARAMS

BASE = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
SHORT = {"t_span": (0.0, 40.0), "dt": 0.05, "initial": {"kind": "random", "radius": 2.0}}
CIRCLE = LawSetup(beacons=Circle(center=(0.0, 0.0), radius=1.0, omega=0.1))

# simulate_batch runs moving beacons once it takes the law family's keywords.
family = pytest.mark.skipif(
    "beacons" not in inspect.signature(simulate_batch).parameters,
    reason="simulate_batch does not take the law family's keywords yet",
)


def _lam_closed_interval() -> bool:
    try:
        BASE.replace(lam=0.0)
    except InvalidParameterError:
        return False
    return True


def _speed(motion, t):
    """|db/dt| by central differences (independent of the motion's own formulas)."""
    h = 1e-5
    d = (motion.position(np.asarray(t) + h) - motion.position(np.asarray(t) - h)) / (2 * h)
    return np.hypot(d[..., 0], d[..., 1])


def test_the_file_reader_knows_the_setup_axes():
    assert tuple(SETUP_AXES) == _SETUP_SWEPT


@pytest.mark.parametrize(
    "motion",
    [
        Circle(center=(1.0, 2.0), radius=2.0, omega=-0.3, phase=0.4),
        ConstantVelocity(start=(1.0, 0.0), velocity=(0.3, -0.4)),
        Waypoints(points=[(0.0, 0.0), (3.0, 0.0), (3.0, 2.0)], speed=0.5, loop=True),
    ],
)
def test_beacon_speed_sets_the_linear_speed_and_keeps_the_path(motion):
    setup = LawSetup(beacons=[motion, Fixed((5.0, 5.0))], beacon_of=[0, 0, 1, 1])
    moved = with_beacon_speed(setup, 0.25)
    fast, fixed = moved.beacons
    assert fixed is setup.beacons[1]
    t = np.linspace(0.3, 9.7, 17)
    np.testing.assert_allclose(_speed(fast, t), 0.25, rtol=1e-6)
    # the same path, run through at the new speed: position at t' = t |v_old| / |v_new|
    old = motion.velocity_bound()
    np.testing.assert_allclose(fast.position(t * old / 0.25), motion.position(t), atol=1e-12)
    if isinstance(motion, Circle):
        assert np.sign(fast.omega) == np.sign(motion.omega)
    still = with_beacon_speed(setup, 0.0).beacons[0]
    assert isinstance(still, Fixed)
    np.testing.assert_array_equal(still.at, motion.position(0.0))


def test_beacon_speed_refuses_what_it_cannot_set():
    import numba

    @numba.njit
    def path(t, a, b, c, d, e, f):
        return a * t, 0.0

    with pytest.raises(InvalidParameterError, match="custom path"):
        with_beacon_speed(LawSetup(beacons=Custom(path, (1.0,))), 0.5)
    with pytest.raises(InvalidParameterError, match="nonzero velocity"):
        with_beacon_speed(LawSetup(beacons=ConstantVelocity()), 0.5)
    with pytest.raises(InvalidParameterError, match=">= 0"):
        with_beacon_speed(CIRCLE, -0.1)
    with pytest.raises(InvalidParameterError, match="needs a moving beacon"):
        SweepSpec(BASE, axes=[("beacon_speed", [0.0, 0.1])], **SHORT)
    with pytest.raises(InvalidParameterError, match="needs a moving beacon"):
        SweepSpec(BASE, axes=[("beacon_speed", [0.1])], setup=LawSetup(beacons=Fixed()), **SHORT)
    with pytest.raises(InvalidParameterError, match=r"beacon_speed\[1\]"):
        SweepSpec(BASE, axes=[("beacon_speed", [0.0, -1.0])], setup=CIRCLE, **SHORT)
    with pytest.raises(InvalidParameterError, match="law"):
        SweepSpec(BASE.replace(beacon=(1.0, 0.0)), setup=CIRCLE, **SHORT)


def test_a_setup_round_trips_through_the_canonical_form_and_its_digest():
    setup = LawSetup(
        graph=PursuitGraph.cyclic(4, 3),
        beacons=[Circle(radius=2.0, omega=0.05), Waypoints([(0.0, 0.0), (1.0, 1.0)], 0.2)],
        beacon_of=[0, 0, 1, 1],
    )
    spec = SweepSpec(BASE, axes=[("beacon_speed", [0.0, 0.1])], setup=setup, **SHORT)
    data = spec.to_dict()
    assert data["law"]["graph"] == {"successor": [3, 0, 1, 2]}
    assert [b["motion"] for b in data["law"]["beacons"]] == ["circle", "waypoints"]
    again = SweepSpec.from_dict(json.loads(spec.to_json()))
    assert again.digest() == spec.digest() and again.to_dict() == data
    assert setup_to_table(again.setup) == setup_to_table(setup)
    # the digest holds the setup; the paper's system keeps the digest of a plain sweep
    plain = SweepSpec(BASE, **SHORT)
    assert SweepSpec(BASE, setup=LawSetup(), **SHORT).digest() == plain.digest()
    assert "law" not in plain.to_dict()
    assert SweepSpec(BASE, setup=CIRCLE, **SHORT).digest() != plain.digest()
    other = LawSetup(beacons=Circle(center=(0.0, 0.0), radius=1.0, omega=0.2))
    assert (
        SweepSpec(BASE, setup=other, **SHORT).digest()
        != SweepSpec(BASE, setup=CIRCLE, **SHORT).digest()
    )


def test_the_law_table_is_read_with_key_paths():
    setup = setup_from_table(
        {
            "graph": {"step": 2},
            "beacons": [{"motion": "constant_velocity", "start": [1.0, 0.0], "velocity": [0, 1]}],
        },
        5,
    )
    assert setup.graph == PursuitGraph.cyclic(5, 2)
    assert isinstance(setup.beacons[0], ConstantVelocity)
    assert setup_from_table({"name": "paper", "graph": "ring"}, 5) is None
    with pytest.raises(InvalidParameterError, match=r"law\.beacons\[0\]\.motion"):
        setup_from_table({"beacons": [{"motion": "orbit"}]})
    with pytest.raises(InvalidParameterError, match=r"law\.beacons\[0\]"):
        setup_from_table({"beacons": [{"motion": "circle", "radius": -1.0}]})
    with pytest.raises(InvalidParameterError, match=r"law\.name"):
        setup_from_table({"name": "no_such_module_here:LAW"})
    with pytest.raises(InvalidParameterError, match=r"law\.colour"):
        setup_from_table({"colour": "red"})


def test_starts_are_centred_on_the_beacon_at_t0():
    setup = LawSetup(beacons=Circle(center=(1.0, 1.0), radius=2.0, omega=0.5, phase=0.0))
    np.testing.assert_allclose(
        start_beacon(BASE, setup, 2.0), [1.0 + 2.0 * np.cos(1.0), 1.0 + 2.0 * np.sin(1.0)]
    )
    two = LawSetup(beacons=[Fixed((0.0, 0.0)), Fixed((4.0, 0.0))], beacon_of=[0, 1, 1, 1])
    np.testing.assert_allclose(start_beacon(BASE, two, 0.0), [3.0, 0.0])
    params, normal = member_setup(BASE, LawSetup(beacons=Fixed((2.0, -1.0))))
    assert normal is None and params.beacon.tolist() == [2.0, -1.0]


def _fixed_reference(at, replicates, seed):
    return run_sweep(SweepSpec(BASE.replace(beacon=at), replicates=replicates, seed=seed, **SHORT))


def test_beacon_speed_zero_gives_the_bits_of_the_fixed_beacon_sweep():
    # At speed 0 the circling beacon rests where it is at t = 0: the paper's system with the
    # beacon there, run on the paper's kernels, same seeds, same numbers.
    spec = SweepSpec(BASE, axes=[("beacon_speed", [0.0])], replicates=6, seed=5, setup=CIRCLE,
                     **SHORT)  # fmt: skip
    ds = run_sweep(spec).dataset
    ref = _fixed_reference((1.0, 0.0), 6, 5).dataset
    assert ds["outcome"].dims == ("beacon_speed", "replicate")
    np.testing.assert_array_equal(ds["beacon_speed"], [0.0])
    for name in ("outcome", "equilibrium", "final_radius", "settle_time", "min_distance", "seed"):
        np.testing.assert_array_equal(ds[name].isel(beacon_speed=0), ref[name])
    assert json.loads(ds.attrs["beacons"])[0]["motion"] == "circle"
    assert ds.attrs["law"] == "paper" and json.loads(ds.attrs["graph"]) == [1, 2, 3, 0]


def test_resuming_a_store_with_another_setup_is_refused(tmp_path):
    out = tmp_path / "s.zarr"
    first = LawSetup(beacons=Fixed((1.0, 0.0)))
    run_sweep(SweepSpec(BASE, replicates=2, seed=1, setup=first, **SHORT), out)
    second = LawSetup(beacons=Fixed((2.0, 0.0)))
    with pytest.raises(SweepStoreError, match="law"):
        run_sweep(SweepSpec(BASE, replicates=2, seed=1, setup=second, **SHORT), out, resume=True)
    again = run_sweep(SweepSpec(BASE, replicates=2, seed=1, setup=first, **SHORT), out,
                      resume=True)  # fmt: skip
    assert again.chunks_skipped == again.chunks_total


# -- the classifier in the beacon's frame ---------------------------------------------------------


def _batch(times, states, params) -> BatchResult:
    B = states.shape[1]
    return BatchResult(
        times, states, np.array(["success"] * B), np.full(B, times[-1]),
        np.full((B, 2), -1), np.full(B, np.nan), [params] * B,
    )  # fmt: skip


def _circling_about(beacon_xy, times, radius, rate, phases):
    """Agents turning rigidly at ``rate`` about a beacon path (T, 2), heading along the
    circle in the beacon's frame: (T, n, 3)."""
    a = rate * times[:, None] + np.asarray(phases)[None, :]
    x = beacon_xy[:, None, 0] + radius * np.cos(a)
    y = beacon_xy[:, None, 1] + radius * np.sin(a)
    return np.stack([x, y, a + np.pi / 2], axis=-1)


def test_circling_is_judged_relative_to_the_moving_beacon():
    times = np.linspace(0.0, 60.0, 601)
    setup = LawSetup(beacons=Circle(center=(0.0, 0.0), radius=3.0, omega=0.05))
    beacon = setup.beacons[0].position(times)
    phases = np.arange(4) * np.pi / 2
    states = _circling_about(beacon, times, 1.2, 0.8, phases)[:, None]
    batch = _batch(times, states, BASE)
    moving = classify_batch(batch, setup=setup)
    assert moving.labels.tolist() == ["circling"]
    assert moving.equilibria == (None,)  # the beacon moves: no closed-form name
    np.testing.assert_allclose(moving.final_radius, 1.2, rtol=1e-12)
    assert moving.settle_time[0] == times[0]
    assert np.isnan(moving.manifold_distance[0])
    # read against a beacon at rest, the same run does not circle
    assert classify_batch(batch).labels.tolist() != ["circling"]
    # a drift of the agents away from the moving beacon is not circling
    states = _circling_about(beacon + [[0.02, 0.0]] * times[:, None], times, 1.2, 0.8, phases)
    assert classify_batch(_batch(times, states[:, None], BASE), setup=setup).labels[0] != (
        "circling"
    )


def test_two_beacons_are_judged_per_beacon_group():
    times = np.linspace(0.0, 40.0, 401)
    setup = LawSetup(
        graph=[1, 2, 3, 0], beacons=[Fixed((0.0, 0.0)), Fixed((6.0, 0.0))], beacon_of=[0, 0, 1, 1]
    )
    a = _circling_about(np.zeros((times.size, 2)), times, 1.0, 1.0, [0.0, np.pi])
    b = _circling_about(np.tile([6.0, 0.0], (times.size, 1)), times, 0.5, 2.0, [0.3, 0.3 + np.pi])
    states = np.concatenate([a, b], axis=1)[:, None]
    out = classify_batch(_batch(times, states, BASE), setup=setup)
    assert out.labels.tolist() == ["circling"] and out.equilibria == (None,)
    np.testing.assert_allclose(out.final_radius, 0.75, rtol=1e-12)  # mean distance to own beacon


def test_a_single_cycle_graph_is_named_in_pursuit_order():
    # i -> i + 2 on 5 agents is one cycle: the paper's ring relabelled, its equilibria named
    p = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    graph = PursuitGraph.cyclic(5, 2)
    order = np.array(graph.ring_order())
    eq = leftmost_equilibria(p)[0]
    ring = eq.place(p.beacon)
    times = np.linspace(0.0, 20.0, 201)
    w = eq.direction * p.speed[0] / eq.rho_b  # the formation turns rigidly about the beacon
    c, s = np.cos(w * times), np.sin(w * times)
    frames = np.empty((times.size, 5, 3))
    frames[..., 0] = c[:, None] * ring[:, 0] - s[:, None] * ring[:, 1]
    frames[..., 1] = s[:, None] * ring[:, 0] + c[:, None] * ring[:, 1]
    frames[..., 2] = ring[:, 2] + w * times[:, None]
    states = np.empty_like(frames)
    states[:, order] = frames  # agent order[k] plays the ring's agent k
    out = classify_batch(_batch(times, states[:, None], p), setup=LawSetup(graph=graph))
    assert out.labels.tolist() == ["circling"]
    assert out.equilibria[0] is not None and out.equilibria[0].label == eq.label
    # a user law on the same graph is not named
    from beaconpursuit.system.laws import Law, folded_coefficients, paper_field

    mine = Law("mine", paper_field, 7, folded_coefficients)
    out = classify_batch(_batch(times, states[:, None], p), setup=LawSetup(mine, graph))
    assert out.labels.tolist() == ["circling"] and out.equilibria == (None,)


@pytest.mark.skipif(not _lam_closed_interval(), reason="lambda in [0, 1] not accepted yet")
def test_lam_axis_over_the_closed_interval_names_no_equilibrium_at_its_ends():
    spec = SweepSpec(BASE, axes=[("lam", [0.0, 0.5, 1.0])], replicates=4, seed=2, **SHORT)
    ds = run_sweep(spec).dataset
    np.testing.assert_array_equal(ds["lam"], [0.0, 0.5, 1.0])
    for lam in (0.0, 1.0):
        assert (ds["eq_direction"].sel(lam=lam) == 0).all()
    np.testing.assert_array_equal(ds["runs"], 4)


# -- basins against the beacon's speed (the engine's general kernels) -----------------------------


@family
def test_basin_fractions_against_the_beacon_speed():
    spec = SweepSpec(
        BASE,
        axes=[("beacon_speed", [0.0, 0.05, 0.2])],
        replicates=20,
        seed=3,
        setup=CIRCLE,
        classify=ClassifyOptions(),
        **SHORT,
    )
    run = run_sweep(spec)
    ds = run.dataset
    # (a) per speed, the basin fractions add up to 1
    np.testing.assert_allclose(ds["basin_fraction"].sum("basin"), 1.0)
    np.testing.assert_array_equal(ds["runs"], 20)
    # (b) at speed 0: the fixed-beacon sweep, same seeds, same numbers
    ref = _fixed_reference((1.0, 0.0), 20, 3).dataset
    for name in ("outcome", "equilibrium", "final_radius", "settle_time", "seed"):
        np.testing.assert_array_equal(ds[name].sel(beacon_speed=0.0), ref[name])
    # a moving beacon names no equilibrium
    assert (ds["eq_direction"].sel(beacon_speed=[0.05, 0.2]) == 0).all()
    # (c) the same seed, the same numbers
    again = run_sweep(spec).dataset
    for name in ("outcome", "final_radius", "settle_time", "shape_spread"):
        np.testing.assert_array_equal(again[name], ds[name])


SCENARIO = (
    'name = "few"\n'
    + SMALL_PARAMS
    + """{beacon}
[initial]
kind = "random"
seed = 3
radius = 2.0
[time]
t_end = 30.0
[integrator]
dt = 0.05
"""
)


class _WithLaw:
    """A scenario with a `setup` (the files wing's Scenario.setup, read from its [law])."""

    def __init__(self, scenario, setup):
        self._scenario, self.setup = scenario, setup

    def __getattr__(self, name):
        return getattr(self._scenario, name)


def test_basins_take_the_scenarios_law_and_record_it():
    from beaconpursuit.ensembles import basins
    from beaconpursuit.files.scenario import parse_scenario

    plain = parse_scenario(SCENARIO.format(beacon="beacon = [1.0, 0.0]"))
    moved = _WithLaw(parse_scenario(SCENARIO.format(beacon="")), LawSetup(beacons=Fixed((1, 0))))
    a, b = basins(moved, 8), basins(plain, 8)
    assert a.labels == b.labels and a.counts.tolist() == b.counts.tolist()
    np.testing.assert_array_equal(a.dataset["final_radius"], b.dataset["final_radius"])
    assert a.to_dict()["law"]["beacons"] == [{"motion": "fixed", "at": [1.0, 0.0]}]
    assert "law" not in b.to_dict() and b.setup is None
    # the keyword wins over the scenario's table
    c = basins(moved, 8, setup=LawSetup(beacons=Fixed((0.0, 1.0))))
    assert c.to_dict()["law"]["beacons"][0]["at"] == [0.0, 1.0]


def test_beacon_frame_numbers_match_numpy_for_a_moving_beacon_and_a_chain():
    """The compiled window, settle and period numbers of the beacon frame, against the same
    quantities written here with numpy from positions, headings and the beacon's path."""
    from beaconpursuit._types import wrap_angle
    from beaconpursuit.ensembles.beacon_frame import general_period, general_settle, general_window
    from beaconpursuit.simulation.initial import random_state

    n, L = 4, 60
    times = np.linspace(10.0, 40.0, L)
    runs = [simulate_batch(BASE, random_state(4, seed=s, radius=2.0)[None], 40.0, dt=0.05,
                           save_every=10) for s in range(3)]  # fmt: skip
    states = np.concatenate([r.states[-L:] for r in runs], axis=1)  # (L, 3, n, 3)
    motion = Circle(center=(0.5, -0.2), radius=1.5, omega=0.07, phase=0.3)
    succ = np.array([1, 2, 3, -1])  # a chain: agent 4 pursues nobody
    ab = np.repeat(motion.position(times)[:, None], n, axis=1)  # (L, n, 2)
    off = np.array([[0.0, 0.0], [0.1, 0.0], [0.0, -0.3]])
    members = np.arange(3)
    win = general_window(states, ab, off, succ, members)
    settle = general_settle(states, ab, off, members, 1e-2)
    period, corr = general_period(states, ab, off, members, float(times[1] - times[0]))
    for b in members:
        r, h = states[:, b, :, :2], states[:, b, :, 2]
        e = ab + off[b] - r
        rho_b = np.hypot(e[..., 0], e[..., 1])
        kappa_b = wrap_angle(np.arctan2(e[..., 1], e[..., 0]) - h)
        d = r[:, [1, 2, 3]] - r[:, :3]
        rho = np.concatenate([np.hypot(d[..., 0], d[..., 1]), np.ones((L, 1))], axis=1)
        kappa = np.concatenate([wrap_angle(np.arctan2(d[..., 1], d[..., 0]) - h[:, :3]),
                                np.zeros((L, 1))], axis=1)  # fmt: skip
        phi = np.concatenate([wrap_angle(h[:, 1:] - h[:, :3]), np.zeros((L, 1))], axis=1)
        ang = max(np.abs(wrap_angle(v - v[-1])).max() for v in (kappa, phi, kappa_b))
        lengths = max(np.abs(v - v[-1]).max() for v in (rho, rho_b)) / rho_b[-1].mean()
        assert win["shape_spread"][b] == pytest.approx(max(ang, lengths), rel=1e-9, abs=1e-12)
        assert win["final_radius"][b] == pytest.approx(rho_b[-1].mean(), rel=1e-12)
        spread = np.ptp(rho_b, axis=0).max() / rho_b.mean()
        assert win["rho_b_spread"][b] == pytest.approx(spread, rel=1e-9)
        logm = np.log(rho_b.mean(axis=1))
        thirds = [logm[i].mean() for i in np.array_split(np.arange(L), 3)]
        assert win["growth"][b] == pytest.approx(thirds[2] - thirds[0], rel=1e-9, abs=1e-13)
        # settled from the first frame after the last one off by more than tol
        off_by = np.abs(rho_b / rho_b[-1] - 1.0).max(axis=1) > 1e-2
        first = (np.flatnonzero(off_by)[-1] + 1) if off_by.any() else 0
        assert settle[b] == min(first, L - 1)
        x = rho_b - rho_b.mean(axis=0)
        r0 = (x * x).sum() / L
        lag = round(float(period[b] / (times[1] - times[0]))) if np.isfinite(period[b]) else None
        if lag is not None:  # the autocorrelation near that lag is the reported one
            at = [(x[: L - k] * x[k:]).sum() / (L - k) / r0 for k in (lag - 1, lag, lag + 1)]
            assert max(at) == pytest.approx(corr[b], abs=0.05)
    assert np.isnan(win["pure_shape_spread"]).all() and (win["manifold_k"] == -1).all()


def test_the_beacon_frame_reads_a_ring_at_rest_as_the_rings_kernels_do():
    """Two routes to the same numbers: on the ring with a fixed beacon the beacon-frame
    kernels give the ring kernels' distances to the beacon, growth and period."""
    from beaconpursuit.ensembles.beacon_frame import general_period, general_window
    from beaconpursuit.ensembles.signals import period_of, window_numbers
    from beaconpursuit.simulation.initial import random_state

    q = BASE.replace(beacon=(0.7, -0.4))
    starts = np.stack([random_state(4, beacon=q.beacon, seed=s, radius=2.0) for s in range(4)])
    tail = simulate_batch(q, starts, 40.0, dt=0.05, save_every=5).states[-80:]
    members = np.arange(4)
    beacon = np.tile(q.beacon, (4, 1))
    ring = window_numbers(tail, beacon, members)
    frame = general_window(tail, np.zeros((1, 4, 2)), beacon, np.array([1, 2, 3, 0]), members)
    for name in ("rho_b_spread", "final_radius", "growth", "monotonicity"):
        np.testing.assert_allclose(frame[name], ring[name], rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(frame["ordered"], ring["ordered"])
    np.testing.assert_allclose(
        general_period(tail, np.zeros((1, 4, 2)), beacon, members, 0.25),
        period_of(tail, beacon, members, 0.25),
        rtol=1e-12,
    )
