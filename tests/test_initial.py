"""Initial conditions: seeded random draws, rings, validation, the kind registry."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from beaconpursuit.errors import CoincidentAgentsError, InvalidParameterError, ShapeError
from beaconpursuit.simulation.initial import (
    INITIAL_KINDS,
    InitialCondition,
    as_initial,
    initial_from_spec,
    random_state,
    ring_state,
)
from beaconpursuit.system.shape import shape_from_state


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
    with pytest.raises(CoincidentAgentsError, match="agents 0 and 2"):
        as_initial(bad, 3)
    with pytest.raises(CoincidentAgentsError, match="agent 1 sits on the beacon"):
        as_initial(good, 3, beacon=good[1, :2])
    with pytest.raises(ShapeError):
        as_initial("three agents", 3)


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
