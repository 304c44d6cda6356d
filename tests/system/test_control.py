"""The CB law: vector form (`u_CB_i`, `u_Beacon_i`) against the shape form `u_i_shape`."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from beaconpursuit import (
    CoincidentAgentsError,
    PursuitParams,
    shape_from_state,
    u_beacon,
    u_cb,
    u_shape,
    u_top_level,
)
from sampling import random_params, random_states


@seed(11)
@settings(max_examples=60, deadline=None)
@given(n=st.integers(2, 12), key=st.integers(0, 2**32 - 1))
def test_vector_form_equals_shape_form(n, key):
    rng = np.random.default_rng(key)
    p = random_params(rng, n)
    state = random_states(rng, (3,), n)
    u_vec = u_top_level(state, p)
    u_sh = u_shape(shape_from_state(state, p.beacon), p)
    assert u_vec.shape == (3, n)
    np.testing.assert_allclose(u_vec, u_sh, rtol=1e-10, atol=1e-10)


def test_rotation_term_is_angular_rate_of_line_of_sight():
    """Remark after `u_i_shape`: the last term of u_CB is the rate at which r_{i,i+1} turns."""
    rng = np.random.default_rng(5)
    n = 6
    p = random_params(rng, n).replace(mu=1e-300)  # keep only the rotation term of u_CB
    state = random_states(rng, (), n)
    h = 1e-6

    def los_angle(s):
        d = s[:, :2] - np.roll(s[:, :2], -1, axis=0)
        return np.unwrap(np.arctan2(d[:, 1], d[:, 0]))

    v = p.speed[:, None] * np.stack([np.cos(state[:, 2]), np.sin(state[:, 2])], axis=-1)
    plus, minus = state.copy(), state.copy()
    plus[:, :2] += h * v
    minus[:, :2] -= h * v
    rate = (los_angle(plus) - los_angle(minus)) / (2 * h)
    rate = np.mod(rate + 1 / h, 2 / h) - 1 / h  # guard against a branch jump
    # With mu ~ 0, u_CB is its rotation term alone: the turning rate of r_{i,i+1} over nu_i.
    np.testing.assert_allclose(u_cb(state, p), rate / p.speed, rtol=1e-6, atol=1e-8)


def test_limits_of_lambda():
    rng = np.random.default_rng(8)
    n = 5
    p = random_params(rng, n)
    state = random_states(rng, (), n)
    lo, hi = p.replace(lam=1e-12), p.replace(lam=1 - 1e-12)
    np.testing.assert_allclose(u_top_level(state, lo), u_cb(state, p), atol=1e-9)
    np.testing.assert_allclose(u_top_level(state, hi), u_beacon(state, p), atol=1e-9)


def test_beacon_term_on_a_circle():
    # Agent on the unit circle heading counter-clockwise: beacon on its left, kappa_ib = pi/2,
    # so u_B = mu_b sin(pi/2 - alpha_b).
    p = PursuitParams(n=2, lam=0.5, mu=1.0, mu_b=2.0, alpha=0.0, alpha_b=0.3)
    state = np.array([[1.0, 0.0, np.pi / 2], [-1.0, 0.0, -np.pi / 2]])
    np.testing.assert_allclose(u_beacon(state, p), 2.0 * np.sin(np.pi / 2 - 0.3))


def test_coincident_agents_raise():
    p = PursuitParams(n=3, lam=0.5, mu=1.0, mu_b=1.0, alpha=0.0, alpha_b=0.0)
    state = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.5], [2.0, 0.0, 0.0]])
    with pytest.raises(CoincidentAgentsError, match="coincide"):
        u_top_level(state, p)
