"""Initial conditions: seeded random draws, rings, validation, the kind registry."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from beaconpursuit.errors import CoincidentAgentsError, InvalidParameterError, ShapeError
from beaconpursuit.simulation.engine import coincide
from beaconpursuit.simulation.initial import (
    INITIAL_KINDS,
    InitialCondition,
    as_initial,
    as_initials,
    initial_from_spec,
    random_state,
    ring_state,
)
from beaconpursuit.system.shape import shape_from_state
from reference import random_state_quadratic

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_random_state_is_reproducible_and_seed_dependent():
    a = random_state(8, seed=42)
    np.testing.assert_array_equal(a, random_state(8, seed=42))
    assert not np.array_equal(a, random_state(8, seed=43))
    np.testing.assert_array_equal(a, random_state(8, rng=np.random.default_rng(42)))


def test_random_state_lies_in_the_disc_with_uniform_headings():
    beacon = (2.0, -1.0)
    s = random_state(50, seed=0, radius=4.0, beacon=beacon, min_separation=0.05)
    assert s.shape == (50, 3)
    assert (np.hypot(s[:, 0] - beacon[0], s[:, 1] - beacon[1]) <= 4.0).all()
    assert (s[:, 2] >= -np.pi).all()
    assert (s[:, 2] < np.pi).all()


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 12))
def test_random_state_respects_min_separation(seed, n):
    s = random_state(n, seed=seed, radius=3.0, min_separation=0.3)
    r = s[:, :2]
    d = np.hypot(*(r[:, None] - r[None]).transpose(2, 0, 1))
    assert d[np.triu_indices(n, 1)].min() >= 0.3
    assert np.hypot(r[:, 0], r[:, 1]).min() >= 0.3


def _both(n, **kwargs):
    """(new, reference) states and the next draw of each generator; a failure as its message."""
    out = []
    for fn, error in ((random_state, InvalidParameterError), (random_state_quadratic, ValueError)):
        gen = np.random.default_rng(kwargs["seed"])
        args = {k: v for k, v in kwargs.items() if k != "seed"}
        try:
            state = fn(n, rng=gen, **args)
        except error as exc:
            state = str(exc).split(" in a disc")[0]
        out.append((state, gen.random()))
    return out


@pytest.mark.parametrize(
    ("radius", "sep"),
    [(5.0, 0.1), (3.0, 0.3), (1.0, 0.25), (0.5, 0.0), (2.0, 1e-9), (10.0, 2.0), (0.3, 0.12)],
)
def test_random_state_matches_the_quadratic_reference_bit_for_bit(radius, sep):
    # Same draws in the same order, same accepted points, same generator state afterwards,
    # and the same agent where a crowded disc gives up.
    for seed in range(12):
        for n in (2, 3, 9, 40, 150):
            (new, next_new), (ref, next_ref) = _both(
                n, seed=seed, radius=radius, min_separation=sep, max_tries=60
            )
            if isinstance(ref, str):
                assert new == ref, (seed, n)
            else:
                assert isinstance(new, np.ndarray), (seed, n, new)
                np.testing.assert_array_equal(new, ref)
            assert next_new == next_ref


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**63 - 1),
    n=st.integers(2, 400),
    radius=st.floats(0.05, 50.0),
    crowding=st.floats(0.0, 1.2),
    beacon=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
)
def test_random_state_matches_the_reference_for_any_disc(seed, n, radius, crowding, beacon):
    # crowding 1 puts n discs of diameter `sep` on half the disc's area: near jamming.
    sep = crowding * radius * np.sqrt(0.5 / n)
    (new, next_new), (ref, next_ref) = _both(
        n, seed=seed, radius=radius, min_separation=sep, beacon=beacon, max_tries=100
    )
    if isinstance(ref, str):
        assert new == ref
    else:
        np.testing.assert_array_equal(new, ref)
    assert next_new == next_ref


def test_random_state_is_the_reference_on_the_shipped_examples():
    from beaconpursuit.files.scenario import load_scenario

    checked = 0
    for path in sorted(EXAMPLES.glob("*.toml")):
        try:
            scenario = load_scenario(path)
        except Exception:  # sweep and robustness files are not single-run scenarios
            continue
        ic = scenario.initial
        if ic.kind != "random":
            continue
        ref = random_state_quadratic(ic.n, seed=ic.seed, **ic.arguments)
        np.testing.assert_array_equal(ic.state, ref)
        checked += 1
    assert checked >= 1


def test_random_state_is_the_reference_on_the_shipped_sweep_seeds():
    import tomllib

    from beaconpursuit.ensembles import run_seed

    sweep = tomllib.loads((EXAMPLES / "sweep.toml").read_text())
    initial = dict(sweep["initial"])
    assert initial.pop("kind") == "random"
    n = sweep["params"]["n"]
    for point in range(4):
        for replicate in range(3):
            seed = run_seed(sweep["seed"], point, replicate)
            np.testing.assert_array_equal(
                random_state(n, seed=seed, **initial),
                random_state_quadratic(n, seed=seed, **initial),
            )


def test_random_state_is_not_quadratic():
    # The reference takes about a second here; the grid a few hundredths.
    n = 20_000
    t0 = time.perf_counter()
    s = random_state(n, seed=3, radius=0.5 * np.sqrt(n))
    elapsed = time.perf_counter() - t0
    assert s.shape == (n, 3)
    assert elapsed < 1.0


def test_random_state_bad_arguments():
    with pytest.raises(InvalidParameterError, match="not both"):
        random_state(3, seed=1, rng=np.random.default_rng(1))
    with pytest.raises(InvalidParameterError, match="`radius`"):
        random_state(3, radius=0.0)
    with pytest.raises(InvalidParameterError, match="`min_separation`"):
        random_state(3, min_separation=-1.0)
    with pytest.raises(InvalidParameterError, match="`n`"):
        random_state(1)
    with pytest.raises(InvalidParameterError, match="`seed`"):
        random_state(3, seed=1.5)
    with pytest.raises(InvalidParameterError, match="could not place agent"):
        random_state(30, seed=0, radius=0.5, min_separation=0.5, max_tries=50)


@pytest.mark.parametrize(
    ("call", "needle"),
    [
        (lambda: random_state(3, seed=1, radius="5"), "`radius` must be a real number, got '5'"),
        (lambda: random_state(3, seed=1, min_separation="0"), "`min_separation` must be a real"),
        (lambda: random_state("3", seed=1), "`n` must be an integer >= 2, got '3'"),
        (lambda: random_state(3, seed=1.0), "`seed` must be an integer or None, got 1.0"),
        (lambda: ring_state(3, 1.0, beacon=("0", "0")), "`beacon` must be a finite point"),
        (lambda: ring_state(3, 1.0, jitter="0.1"), "`jitter` must be a real number"),
        (lambda: ring_state(3, 1.0, phase="0"), "`phase` must be a real number, got '0'"),
        (lambda: ring_state(3, 1.0, jitter=-1.0), "`jitter` must be finite and >= 0, got -1.0"),
        (lambda: as_initials(np.ones((2, 2, 3)), 2, beacon=[["5", "5"]] * 2), "`beacon` must be"),
        (lambda: initial_from_spec("disc", 3), "`kind` must be one of ['explicit', 'random', "),
    ],
)
def test_strings_that_spell_numbers_are_refused(call, needle):
    with pytest.raises(InvalidParameterError) as info:
        call()
    assert needle in str(info.value)


@pytest.mark.parametrize("direction", [1, -1])
def test_ring_state_is_tangent_to_a_circle_about_the_beacon(direction):
    beacon = (1.0, 2.0)
    s = ring_state(6, 2.5, beacon=beacon, phase=0.3, direction=direction)
    shape = shape_from_state(s, beacon)
    np.testing.assert_allclose(shape[:, 3], 2.5)  # rho_b
    np.testing.assert_allclose(shape[:, 4], direction * np.pi / 2)  # kappa_b
    np.testing.assert_allclose(shape[:, 0], 2 * 2.5 * np.sin(np.pi / 6))  # rho: equal chords
    assert np.all(s[:, 2] >= -np.pi)
    assert np.all(s[:, 2] < np.pi)


def test_ring_state_heading_offset_and_jitter():
    base = ring_state(4, 1.0)
    turned = ring_state(4, 1.0, heading_offset=0.2)
    np.testing.assert_allclose(np.cos(turned[:, 2] - base[:, 2]), np.cos(0.2))
    a = ring_state(4, 1.0, jitter=0.01, seed=3)
    np.testing.assert_array_equal(a, ring_state(4, 1.0, jitter=0.01, seed=3))
    assert 0 < np.abs(a - base).max() < 0.1
    with pytest.raises(InvalidParameterError, match="`direction`"):
        ring_state(4, 1.0, direction=0)
    with pytest.raises(InvalidParameterError, match="`jitter`"):
        ring_state(4, 1.0, jitter=-0.1)


def test_as_initial_validates():
    good = ring_state(3, 1.0)
    out = as_initial(good, 3)
    np.testing.assert_array_equal(out, good)
    assert out is not good
    with pytest.raises(ShapeError, match=r"\(3, 3\)"):
        as_initial(good[:, :2], 3)
    with pytest.raises(ShapeError, match=r"\(4, 3\)"):
        as_initial(good, 4)
    bad = good.copy()
    bad[1, 2] = np.inf
    with pytest.raises(ShapeError, match="finite"):
        as_initial(bad, 3)
    bad = good.copy()
    bad[2, :2] = bad[0, :2]
    with pytest.raises(CoincidentAgentsError, match="agents 1 and 3"):
        as_initial(bad, 3)
    with pytest.raises(CoincidentAgentsError, match="agent 2 sits on the beacon"):
        as_initial(good, 3, beacon=good[1, :2])
    with pytest.raises(ShapeError):
        as_initial("three agents", 3)


def test_as_initial_finds_the_first_coincident_pair_without_comparing_every_pair():
    # 2e5 agents: comparing every pair needs 2e10 index pairs (hundreds of GB).
    n = 200_000
    state = np.random.default_rng(4).random((n, 3))
    np.testing.assert_array_equal(as_initial(state, n), state)
    state[[150_000, 7, 90_000], :2] = state[199_999, :2]
    state[[5, 160_000], :2] = (-0.0, 2.0), (0.0, 2.0)  # -0.0 == 0.0, as numpy compares
    with pytest.raises(CoincidentAgentsError, match="agents 6 and 160001 coincide"):
        as_initial(state, n)
    state[5, 1] = 3.0
    with pytest.raises(CoincidentAgentsError, match="agents 8 and 90001 coincide"):
        as_initial(state, n)


def _first_error_member_by_member(states, beacons):
    """What checking the members one at a time with as_initial raises first, as the batch
    names it: (type, message with `initial` -> `initials[b]`), or None."""
    for b, (s, beacon) in enumerate(zip(states, beacons, strict=True)):
        try:
            as_initial(s, s.shape[0], beacon=beacon)
        except (ShapeError, CoincidentAgentsError) as err:
            return type(err), str(err).replace("`initial`", f"`initials[{b}]`", 1)
    return None


def test_as_initials_raises_what_the_member_by_member_checks_raise():
    rng = np.random.default_rng(21)
    B, n = 12, 6
    good = np.stack([ring_state(n, 2.0 + b, phase=0.1 * b) for b in range(B)])
    beacons = rng.uniform(-0.5, 0.5, (B, 2))
    good[..., :2] += beacons[:, None]
    assert as_initials(good, n, beacon=beacons) is good  # float64 already: not copied
    for trial in range(80):
        states = good.copy()
        for _ in range(rng.integers(1, 4)):
            b, i, j = rng.integers(B), rng.integers(n), rng.integers(n)
            kind = rng.integers(4)
            if kind == 0:
                states[b, i, rng.integers(3)] = rng.choice([np.nan, np.inf, -np.inf])
            elif kind == 1 and i != j:
                states[b, j, :2] = states[b, i, :2]
            elif kind == 2:
                states[b, i, :2] = beacons[b]
            else:  # -0.0 and 0.0 are one position
                states[b, i, :2] = (0.0, 1.0)
                states[b, j, :2] = (-0.0, 1.0)
        expected = _first_error_member_by_member(states, beacons)
        if expected is None:
            as_initials(states, n, beacon=beacons)
            continue
        with pytest.raises(expected[0]) as info:
            as_initials(states, n, beacon=beacons)
        assert str(info.value) == expected[1], trial


def test_as_initials_shapes_and_beacons():
    good = np.stack([ring_state(3, 1.0), ring_state(3, 2.0)])
    for bad in (good[:, :2], good[..., :2], good[0], np.zeros((0, 3, 3))):
        with pytest.raises(ShapeError, match=r"`initials` must have shape \(B, 3, 3\)"):
            as_initials(bad, 3)
    with pytest.raises(ShapeError, match="`initials` must be an array"):
        as_initials("two members", 3)
    with pytest.raises(InvalidParameterError, match="`beacon` must be a finite point"):
        as_initials(good, 3, beacon=np.zeros((3, 2)))
    with pytest.raises(CoincidentAgentsError, match=r"`initials\[1\]`: agent 3 sits on"):
        as_initials(good, 3, beacon=[[9.0, 9.0], good[1, 2, :2]])


def test_as_initials_checks_alone_the_members_the_scan_is_unsure_of(monkeypatch):
    """A member that the compiled scan leaves unsure is checked exactly: it passes, or names
    its agents as the member-by-member check does."""
    good = np.stack([ring_state(5, 1.0 + b) for b in range(4)])
    calls = []

    def unsure(s, beacon, threads=None):
        calls.append(s.shape)
        return np.full(s.shape[0], coincide.UNSURE, np.int8)

    monkeypatch.setattr(coincide, "flag_members", unsure)
    assert as_initials(good, 5) is good
    assert calls == [good.shape]
    bad = good.copy()
    bad[2, 4, :2] = bad[2, 1, :2]
    with pytest.raises(CoincidentAgentsError, match=r"`initials\[2\]`: agents 2 and 5"):
        as_initials(bad, 5)
    beacons = np.zeros((4, 2))
    beacons[1] = good[1, 3, :2]
    with pytest.raises(CoincidentAgentsError, match=r"`initials\[1\]`: agent 4 sits on"):
        as_initials(good, 5, beacon=beacons)


def _code(state, beacon=None):
    """The code that an independent numpy check gives a member (n, 3)."""
    if not np.isfinite(state).all():
        return coincide.NOT_FINITE
    r = state[:, :2] + 0.0  # -0.0 and 0.0: one position
    if np.unique(r, axis=0).shape[0] < len(r):
        return coincide.COINCIDENT
    if beacon is not None and np.all(r == beacon, axis=-1).any():
        return coincide.ON_BEACON
    return coincide.FINE


def _lattice(k, scale=1.0):
    i, j = np.meshgrid(np.arange(k, dtype=float), np.arange(k, dtype=float))
    return np.stack([scale * i.ravel(), scale * j.ravel(), np.zeros(i.size)], axis=-1)


@pytest.mark.parametrize("threads", [1, 2])
def test_the_compiled_scan_agrees_with_numpy_on_hard_positions(threads):
    """Rings (x, y beside -x, -y and y, x), lattices (few bits set, x + y = x' + y'), -0.0,
    in one table and in buckets (from coincide.LARGE_N agents), with planted twins."""
    rng = np.random.default_rng(5)
    big = coincide.LARGE_N + 1000
    states = [
        ring_state(10_000, 1000.0),
        _lattice(100),
        _lattice(100, -0.5),
        ring_state(big, 1e4),
        _lattice(300),  # 90,000 agents: buckets
        rng.random((big, 3)),
    ]
    for state in states:
        n = len(state)
        cases = [state]
        twin = state.copy()
        i, j = rng.choice(n, 2, replace=False)
        twin[j, :2] = twin[i, :2]
        cases.append(twin)
        zero = state.copy()
        zero[i, :2], zero[j, :2] = (0.0, 7.5), (-0.0, 7.5)
        cases.append(zero)
        swapped = state.copy()
        swapped[j, :2] = swapped[i, 1::-1]  # (y, x) of agent i: no twin unless x == y
        cases.append(swapped)
        nan = twin.copy()
        nan[rng.integers(n), rng.integers(3)] = np.nan
        cases.append(nan)
        for case in cases:
            got = coincide.flag_members(case[None], np.zeros((0, 2)), threads)
            assert got.tolist() == [_code(case)]
        beacon = state[rng.integers(n), :2]
        got = coincide.flag_members(state[None], beacon[None], threads)
        assert got.tolist() == [_code(state, beacon)] == [coincide.ON_BEACON]


@pytest.mark.parametrize("threads", [1, 2])
def test_the_compiled_scan_codes_every_member_of_a_batch(threads):
    rng = np.random.default_rng(8)
    B, n = 3000, 50  # 150,000 agents: shared among the threads
    states = rng.uniform(-5.0, 5.0, (B, n, 3))
    beacons = rng.uniform(-5.0, 5.0, (B, 2))
    for _ in range(60):
        b, i, j = rng.integers(B), rng.integers(n), rng.integers(n)
        kind = rng.integers(3)
        if kind == 0:
            states[b, i, rng.integers(3)] = np.inf
        elif kind == 1 and i != j:
            states[b, j, :2] = states[b, i, :2]
        else:
            states[b, i, :2] = beacons[b]
    want = [_code(s, c) for s, c in zip(states, beacons, strict=True)]
    assert coincide.flag_members(states, beacons, threads).tolist() == want
    assert len(set(want)) == 4


def test_a_bucket_that_overflows_leaves_the_member_to_the_exact_check():
    """Agents that share one position share a hash: their bucket overflows, the scan is
    unsure, and the exact check names the first pair (i the smallest agent with a twin)."""
    n = coincide.LARGE_N
    state = np.random.default_rng(2).random((n, 3))
    state[n // 2 :, :2] = state[n - 1, :2]
    state[[3, n - 10], :2] = (5.0, 5.0)
    assert coincide.flag_members(state[None], np.zeros((0, 2)), 2).tolist() == [coincide.UNSURE]
    with pytest.raises(CoincidentAgentsError, match=f"agents 4 and {n - 9} coincide"):
        as_initial(state, n)


@pytest.mark.parametrize("n", [1024, 1025, 5000])
def test_as_initial_names_the_same_agents_below_and_above_the_compiled_scan(n):
    """One state of up to 1024 agents is checked in numpy alone, a larger one by the compiled
    scan: the messages are the same."""
    rng = np.random.default_rng(n)
    state = rng.random((n, 3))
    state[[n - 1, 10, n - 2], :2] = state[n - 3, :2]  # first pair: 11 and n - 2
    with pytest.raises(CoincidentAgentsError, match=f"`initial`: agents 11 and {n - 2} coincide"):
        as_initial(state, n)
    state[[10, n - 1, n - 2], :2] = rng.random((3, 2)) + 2.0
    with pytest.raises(CoincidentAgentsError, match=f"`initial`: agent {n - 7} sits on the"):
        as_initial(state, n, beacon=state[n - 8, :2])
    state[n // 2, 2] = np.nan  # before the agent on the beacon
    with pytest.raises(ShapeError, match="`initial` must be finite"):
        as_initial(state, n, beacon=state[n - 8, :2])
    with pytest.raises(ShapeError, match="`initial` must be finite"):  # the state first
        as_initial(state, n, beacon="here")
    state[n // 2, 2] = 0.0
    with pytest.raises(InvalidParameterError, match="`beacon` must be a finite point"):
        as_initial(state, n, beacon="here")


def test_the_scan_takes_read_only_and_strided_states_without_compiling():
    n = coincide.LARGE_N
    state = ring_state(n, 1e4)
    frozen = InitialCondition("explicit", state).state  # read-only
    assert not frozen.flags.writeable
    fortran = np.asfortranarray(state)
    for s in (frozen, fortran, np.broadcast_to(state[:50], (3, 50, 3)).copy()[:, ::2]):
        as_initials(s[None] if s.ndim == 2 else s, s.shape[-2])
    beacon = np.broadcast_to(np.array([0.5, 0.5]), (3, 2))  # read-only
    as_initials(np.stack([ring_state(30, 2.0)] * 3), 30, beacon=beacon)
    for f in (coincide.scan_members, coincide.bucket_agents, coincide.bucket_twins):
        assert len(f.signatures) == 1


def test_initial_from_spec_registry_and_provenance():
    assert set(INITIAL_KINDS) == {"random", "ring", "explicit"}
    ic = initial_from_spec("random", 5, seed=9, radius=2.0)
    assert isinstance(ic, InitialCondition)
    np.testing.assert_array_equal(ic.state, random_state(5, seed=9, radius=2.0))
    assert ic.to_dict() == {"kind": "random", "n": 5, "seed": 9, "arguments": {"radius": 2.0}}
    assert not ic.state.flags.writeable

    fresh = initial_from_spec("random", 5)
    assert isinstance(fresh.seed, int)
    np.testing.assert_array_equal(fresh.state, random_state(5, seed=fresh.seed))

    ring = initial_from_spec("ring", 4, radius=1.5)
    assert ring.seed is None
    np.testing.assert_array_equal(ring.state, ring_state(4, 1.5))

    explicit = initial_from_spec("explicit", 4, state=ring.state)
    np.testing.assert_array_equal(explicit.state, ring.state)
    assert explicit.to_dict()["arguments"] == {}


def test_initial_from_spec_errors():
    with pytest.raises(InvalidParameterError, match=r"`kind` must be one of \['explicit'"):
        initial_from_spec("grid", 3)
    with pytest.raises(InvalidParameterError, match="unknown argument `raduis`"):
        initial_from_spec("random", 3, raduis=2.0)
    with pytest.raises(InvalidParameterError, match="`rng`"):
        initial_from_spec("random", 3, rng=np.random.default_rng(0))
    with pytest.raises(InvalidParameterError, match="radius"):
        initial_from_spec("ring", 3)
    with pytest.raises(ShapeError):
        initial_from_spec("explicit", 3, state=np.zeros((2, 3)))
