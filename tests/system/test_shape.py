"""Shape variables `Scalar_Shape_DEFN`: round trips, invariances, constraints, errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from beaconpursuit import (
    CoincidentAgentsError,
    ShapeError,
    closure_residual,
    consistency_residual,
    constraint_residuals,
    shape_from_state,
    state_from_shape,
)
from beaconpursuit._types import wrap_angle
from sampling import ANGLES
from sampling import random_states as _random_states


def random_states(rng, batch, n, scale=3.0):
    return _random_states(rng, batch, n, scale)


def shape_close(a, b, atol):
    diff = a - b
    diff[..., ANGLES] = wrap_angle(diff[..., ANGLES])
    return np.abs(diff).max() <= atol


def rotate_about(state, centre, angle):
    c, s = np.cos(angle), np.sin(angle)
    rel = state[..., :2] - centre
    out = state.copy()
    out[..., 0] = centre[0] + c * rel[..., 0] - s * rel[..., 1]
    out[..., 1] = centre[1] + s * rel[..., 0] + c * rel[..., 1]
    out[..., 2] = wrap_angle(state[..., 2] + angle)
    return out


@seed(20261212)
@settings(max_examples=60, deadline=None)
@given(n=st.integers(2, 12), key=st.integers(0, 2**32 - 1))
def test_round_trip_up_to_rigid_motion(n, key):
    rng = np.random.default_rng(key)
    state = random_states(rng, (), n)
    beacon = rng.normal(size=2)
    sh = shape_from_state(state, beacon)
    rebuilt = state_from_shape(sh, beacon, heading0=state[0, 2])
    # With the beacon and agent 0's heading pinned, the state is recovered exactly ...
    np.testing.assert_allclose(rebuilt[:, :2], state[:, :2], atol=1e-9)
    assert np.abs(wrap_angle(rebuilt[:, 2] - state[:, 2])).max() < 1e-9
    # ... and with another heading it is the same formation rotated about the beacon.
    other = state_from_shape(sh, beacon, heading0=state[0, 2] + 1.0)
    np.testing.assert_allclose(other, rotate_about(state, beacon, 1.0), atol=1e-9)


@seed(7)
@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 10), key=st.integers(0, 2**32 - 1), angle=st.floats(-7, 7))
def test_invariance_under_rigid_motion(n, key, angle):
    rng = np.random.default_rng(key)
    state = random_states(rng, (), n)
    beacon = rng.normal(size=2)
    shift = rng.normal(size=2) * 10
    moved = rotate_about(state, beacon, angle)
    moved[..., :2] += shift
    assert shape_close(
        shape_from_state(state, beacon), shape_from_state(moved, beacon + shift), 1e-9
    )


@pytest.mark.parametrize("k", [1, 2, 5])
def test_cyclic_relabelling(k):
    rng = np.random.default_rng(k)
    state = random_states(rng, (), 7)
    sh = shape_from_state(state)
    relabelled = shape_from_state(np.roll(state, -k, axis=0))
    assert shape_close(relabelled, np.roll(sh, -k, axis=0), 1e-12)


def test_constraint_residuals_vanish_on_random_states_with_batch_axes():
    rng = np.random.default_rng(3)
    state = random_states(rng, (4, 3), 9)
    sh = shape_from_state(state, (0.5, -1.0))
    assert sh.shape == (4, 3, 9, 5)
    g = constraint_residuals(sh)
    assert g.shape == (4, 3, 2 * 9 + 1)
    assert np.abs(g).max() < 1e-12
    assert closure_residual(sh).shape == (4, 3)
    assert consistency_residual(sh).shape == (4, 3, 9, 2)


def test_residuals_detect_inconsistent_shapes():
    rng = np.random.default_rng(4)
    sh = shape_from_state(random_states(rng, (), 5))
    bad = sh.copy()
    bad[2, 0] += 0.1  # one rho_i off
    assert np.abs(consistency_residual(bad)[2, 0]) == pytest.approx(0.1)
    bad2 = sh.copy()
    bad2[1, 1] += 0.2  # kappa_1 off: closure breaks by 0.2
    assert closure_residual(bad2) == pytest.approx(0.2)
    with pytest.raises(ShapeError, match="not consistent"):
        state_from_shape(bad)


def test_known_configuration():
    # Square of side sqrt(2) about the beacon, heading counter-clockwise.
    phases = np.arange(4) * np.pi / 2
    state = np.stack([np.cos(phases), np.sin(phases), phases + np.pi / 2], axis=-1)
    sh = shape_from_state(state)
    np.testing.assert_allclose(sh[:, 0], np.sqrt(2))
    np.testing.assert_allclose(sh[:, 1], np.pi / 4)  # pursued agent ahead, 45 deg to the left
    np.testing.assert_allclose(sh[:, 2], np.pi / 2 + np.pi / 4)
    np.testing.assert_allclose(sh[:, 3], 1.0)
    np.testing.assert_allclose(sh[:, 4], np.pi / 2)  # beacon on the left: counter-clockwise


def test_coincident_agents_raise():
    state = np.array([[0.0, 1.0, 0.0], [0.0, 1.0, 1.0], [1.0, 1.0, 2.0]])
    with pytest.raises(CoincidentAgentsError, match="agents 1 and 2 coincide"):
        shape_from_state(state)
    on_beacon = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    with pytest.raises(CoincidentAgentsError, match="agent 1 sits on the beacon"):
        shape_from_state(on_beacon)


@pytest.mark.parametrize("bad", [np.zeros((3, 2)), np.zeros(3), np.full((2, 3), np.nan)])
def test_bad_state_arrays(bad):
    with pytest.raises(ShapeError):
        shape_from_state(bad)
