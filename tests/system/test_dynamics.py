"""Closed-loop vector fields: compiled full space, `CL_dynamics_n_simplified`, general form."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from beaconpursuit import (
    InvalidParameterError,
    constraint_residuals,
    full_rhs,
    shape_from_state,
    shape_rhs,
    shape_rhs_simplified,
    u_top_level,
)
from beaconpursuit._types import wrap_angle
from beaconpursuit.system.model import model_rhs
from sampling import ANGLES, random_params, random_states


def random_state(rng, n, batch=()):
    return random_states(rng, batch, n)


def shape_rate_along_flow(state, params, h=1e-6):
    """Directional derivative of the shape map along the full-space field (central differences)."""
    f = full_rhs(0.0, state, params)
    d = shape_from_state(state + h * f, params.beacon) - shape_from_state(
        state - h * f, params.beacon
    )
    d[..., ANGLES] = wrap_angle(d[..., ANGLES])
    return d / (2 * h)


@seed(3)
@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 12), key=st.integers(0, 2**32 - 1))
def test_compiled_field_equals_model_with_vector_law(n, key):
    rng = np.random.default_rng(key)
    p = random_params(rng, n)
    state = random_state(rng, n, (2, 3))
    expected = model_rhs(state, u_top_level(state, p), p)
    got = full_rhs(0.0, state, p)
    assert got.shape == state.shape
    np.testing.assert_allclose(got, expected, rtol=1e-11, atol=1e-11)


@seed(5)
@settings(max_examples=30, deadline=None)
@given(n=st.integers(2, 10), key=st.integers(0, 2**32 - 1))
def test_general_shape_dynamics_is_the_shape_rate_of_the_full_flow(n, key):
    rng = np.random.default_rng(key)
    p = random_params(rng, n)
    state = random_state(rng, n)
    rate = shape_rate_along_flow(state, p)
    predicted = shape_rhs(0.0, shape_from_state(state, p.beacon), p)
    scale = 1.0 + np.abs(predicted).max()
    np.testing.assert_allclose(rate, predicted, atol=1e-6 * scale)


@seed(6)
@settings(max_examples=30, deadline=None)
@given(n=st.integers(2, 10), key=st.integers(0, 2**32 - 1))
def test_simplified_shape_dynamics_under_a1_a3(n, key):
    rng = np.random.default_rng(key)
    p = random_params(rng, n, homogeneous=True)
    state = random_state(rng, n)
    sh = shape_from_state(state, p.beacon)
    simplified = shape_rhs_simplified(0.0, sh, p)
    rate = shape_rate_along_flow(state, p)
    scale = 1.0 + np.abs(simplified).max()
    np.testing.assert_allclose(rate, simplified, atol=1e-6 * scale)
    np.testing.assert_allclose(shape_rhs(0.0, sh, p), simplified, rtol=1e-12, atol=1e-12)


def test_common_speed_only_rescales_time():
    rng = np.random.default_rng(9)
    p = random_params(rng, 6, homogeneous=True)
    sh = shape_from_state(random_state(rng, 6), p.beacon)
    fast = p.replace(speed=2.5)
    np.testing.assert_allclose(
        shape_rhs_simplified(0.0, sh, fast), 2.5 * shape_rhs_simplified(0.0, sh, p), rtol=1e-12
    )
    np.testing.assert_allclose(
        shape_rhs(0.0, sh, fast), shape_rhs_simplified(0.0, sh, fast), rtol=1e-12, atol=1e-12
    )


def test_simplified_refuses_heterogeneous_parameters():
    rng = np.random.default_rng(10)
    p = random_params(rng, 4)
    sh = shape_from_state(random_state(rng, 4), p.beacon)
    with pytest.raises(InvalidParameterError, match="A1-A3"):
        shape_rhs_simplified(0.0, sh, p)


@pytest.mark.parametrize("homogeneous", [True, False])
def test_shape_field_is_tangent_to_the_constraint_manifold(homogeneous):
    """d/dt g(xi) = (dg/dxi) F(xi) = 0: the constraints are preserved (Sec. `sec:CL_Dyna`)."""
    rng = np.random.default_rng(12)
    n = 6
    p = random_params(rng, n, homogeneous=homogeneous)
    sh = shape_from_state(random_state(rng, n), p.beacon)
    F = shape_rhs(0.0, sh, p)
    h = 1e-6
    dg = (constraint_residuals(sh + h * F) - constraint_residuals(sh - h * F)) / (2 * h)
    assert np.abs(dg).max() < 1e-6 * (1 + np.abs(F).max())


def test_shape_ode_alone_preserves_constraints_and_matches_full_simulation():
    rng = np.random.default_rng(2026)
    n = 5
    p = random_params(rng, n)
    # A well-separated ring start keeps the run away from collisions.
    ang = np.arange(n) * 2 * np.pi / n
    state0 = np.stack(
        [p.beacon[0] + 3 * np.cos(ang), p.beacon[1] + 3 * np.sin(ang), ang + np.pi / 2 + 0.3],
        axis=-1,
    )
    t_eval = np.linspace(0.0, 8.0, 41)
    tol = dict(rtol=1e-11, atol=1e-12, method="DOP853", t_eval=t_eval)
    full = solve_ivp(
        lambda t, y: full_rhs(t, y.reshape(n, 3), p).ravel(), (0, 8), state0.ravel(), **tol
    )
    sh0 = shape_from_state(state0, p.beacon)
    shp = solve_ivp(
        lambda t, y: shape_rhs(t, y.reshape(n, 5), p).ravel(), (0, 8), sh0.ravel(), **tol
    )
    assert full.success and shp.success
    shapes = shp.y.T.reshape(-1, n, 5)
    assert np.abs(constraint_residuals(shapes)).max() < 1e-8
    from_full = shape_from_state(full.y.T.reshape(-1, n, 3), p.beacon)
    diff = shapes - from_full
    diff[..., ANGLES] = wrap_angle(diff[..., ANGLES])
    assert np.abs(diff).max() < 1e-7


def test_a_table_of_one_row_comes_broadcast_on_request():
    from beaconpursuit.params import PursuitParams, PursuitParamsBatch
    from beaconpursuit.system.dynamics import kernel_coefficients

    def bits(a):
        return np.ascontiguousarray(a).view(np.int64)

    # every agent shares its parameters: the one row, stride 0 on the agent axis, read-only
    p = PursuitParams.from_common(9000, lam=0.35, mu=1.3, alpha0=-0.2, alpha=0.4, speed=1.1)
    row, full = kernel_coefficients(p, broadcast=True), kernel_coefficients(p)
    assert row.shape == full.shape and row.strides == (0, 8) and not row.flags.writeable
    assert np.array_equal(bits(row), bits(full))
    batch = PursuitParamsBatch.from_common(9000, lam=[0.35] * 3, mu=1.3, alpha0=-0.2, alpha=0.4)
    one = kernel_coefficients(batch, broadcast=True)
    assert one.shape == (3, 9000, 9) and one.strides == (0, 0, 8)
    assert np.array_equal(bits(one), bits(kernel_coefficients(batch)))
    # rows that differ (per agent, or per member) come whole, with the same bits
    rng = np.random.default_rng(5)
    varied = (
        p.replace(alpha=rng.uniform(0.1, 0.5, 9000)),
        PursuitParamsBatch.from_common(50, lam=[0.3, 0.6], mu=1.0, alpha0=0.7, alpha=0.2),
    )
    for params in varied:
        got, want = kernel_coefficients(params, broadcast=True), kernel_coefficients(params)
        assert got.flags.c_contiguous and got.flags.writeable
        assert np.array_equal(bits(got), bits(want))
