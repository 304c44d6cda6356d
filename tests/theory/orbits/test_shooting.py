"""Newton shooting: Figure 2's periodic orbit, checked by an independent integration."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from beaconpursuit import InvalidParameterError, ShapeError, shape_from_state
from beaconpursuit.theory.orbits import (
    PeriodicOrbit,
    act,
    find_periodic_orbit,
    floquet_multipliers,
    orbit_distance,
    same_orbit,
    sample_flow,
    shooting_residual,
)
from reference import BatchParams, field


def reference_flow(params, state, duration):
    """The state after ``duration`` by scipy's DOP853 at rtol 1e-12 on tests/reference.py's
    plain-numpy field (not the compiled field the shooting integrates)."""
    bp = BatchParams.of(params, 1)
    n = params.n

    def rhs(t, y):
        return field(y.reshape(1, n, 3), bp).reshape(-1)

    sol = solve_ivp(rhs, (0.0, duration), np.ravel(state), method="DOP853", rtol=1e-12,
                    atol=1e-12)  # fmt: skip
    assert sol.status == 0
    return sol.y[:, -1].reshape(n, 3)


def state_gap(a, b):
    d = np.asarray(a) - np.asarray(b)
    d[:, 2] = np.angle(np.exp(1j * d[:, 2]))
    return float(np.max(np.abs(d)))


def test_fig2_orbit_refines_below_1e9(fig2_orbit, fig2_run):
    assert fig2_orbit.converged
    assert fig2_orbit.residual < 1e-9
    assert fig2_orbit.index_shift == 0  # heterogeneous alpha_i: no relabelling is a symmetry
    # the classifier's rho_ib period of the run, read off its autocorrelation
    assert fig2_orbit.period == pytest.approx(fig2_run.period, rel=0.02)
    # a genuine orbit, not a circling equilibrium: the beacon distances swing
    assert fig2_orbit.amplitude[:, 3].min() > 1.0


def test_fig2_orbit_returns_rotated_under_an_independent_integration(fig2_orbit, fig2_params):
    o = fig2_orbit
    end = reference_flow(fig2_params, o.state0, o.period)
    target = act(o.state0, o.precession, 0, fig2_params.beacon)
    assert state_gap(end, target) < 1e-7
    # and it does not return unrotated: the precession is real
    assert state_gap(end, o.state0) > 0.1


def test_the_shape_is_periodic_and_not_before_the_period(fig2_orbit, fig2_params):
    o = fig2_orbit
    _, states = sample_flow(fig2_params, o.state0, o.period, 201, rtol=1e-12)
    sh = shape_from_state(states, fig2_params.beacon)
    gap = sh[-1] - sh[0]
    gap[:, [1, 2, 4]] = np.angle(np.exp(1j * gap[:, [1, 2, 4]]))
    assert np.abs(gap).max() < 1e-8
    # no earlier return: the period is the shape's least period
    d = sh[1:-1][..., [0, 3]] - sh[0][..., [0, 3]]
    assert np.abs(d).max(axis=(1, 2))[10:-10].min() > 1e-3


def test_the_shooting_jacobian_matches_finite_differences(fig2_orbit, fig2_params):
    o = fig2_orbit
    x, T, phi = o.state0, o.period, o.precession
    _, jac = shooting_residual(fig2_params, x, T, phi, jacobian=True)
    d = x.size
    h = 1e-6
    cols = [*range(0, d, 7), d, d + 1]  # a spread of state columns, then T and phi
    for c in cols:
        dx = np.zeros(d + 2)
        dx[c] = h
        plus = shooting_residual(fig2_params, x + dx[:d].reshape(x.shape), T + dx[d],
                                 phi + dx[d + 1])  # fmt: skip
        minus = shooting_residual(fig2_params, x - dx[:d].reshape(x.shape), T - dx[d],
                                  phi - dx[d + 1])  # fmt: skip
        fd = (plus - minus) / (2 * h)
        assert np.abs(fd - jac[:, c]).max() < 1e-5 * max(1.0, np.abs(jac[:, c]).max()), c


def test_scaling_lengths_is_a_symmetry_of_the_orbit(fig2_orbit, fig2_params):
    """With nu = 1, doubling mu = mu_b halves every length and time: the orbit scaled about the
    beacon by 1/2 is an orbit with half the period, the same precession and multipliers."""
    o = fig2_orbit
    p2 = dataclasses.replace(fig2_params, mu=fig2_params.mu * 2, mu_b=fig2_params.mu_b * 2)
    guess = o.state0.copy()
    guess[:, :2] = fig2_params.beacon + 0.5 * (guess[:, :2] - fig2_params.beacon)
    o2 = find_periodic_orbit(p2, guess, 0.5 * o.period * 1.01)
    assert o2.converged
    assert o2.period == pytest.approx(0.5 * o.period, rel=1e-9)
    assert o2.precession == pytest.approx(o.precession, abs=1e-9)
    f1, f2 = floquet_multipliers(fig2_params, o), floquet_multipliers(p2, o2)
    assert np.abs(f1.multipliers[:4] - f2.multipliers[:4]).max() < 1e-7


def test_a_start_elsewhere_on_the_orbit_refines_to_the_same_orbit(fig2_orbit, fig2_params):
    o = fig2_orbit
    later = reference_flow(fig2_params, o.state0, o.period / 3)
    # a guess off the orbit (perturbed) and off the period
    rng = np.random.default_rng(5)
    guess = later + 1e-3 * rng.standard_normal(later.shape)
    other = find_periodic_orbit(fig2_params, guess, o.period * 1.002)
    assert other.converged
    assert state_gap(other.state0, o.state0) > 0.1  # another start ...
    assert same_orbit(fig2_params, o, other)  # ... of the same orbit
    assert orbit_distance(fig2_params, o, later) < 1e-7
    assert orbit_distance(fig2_params, o, guess) > 1e-4


def test_different_orbits_are_not_the_same(fig2_orbit, fig2_params):
    o = fig2_orbit
    q = dataclasses.replace(fig2_params, lam=0.499)
    moved = find_periodic_orbit(q, o.state0, o.period)
    assert moved.converged
    assert not same_orbit(fig2_params, o, moved)
    double = find_periodic_orbit(fig2_params, o.state0, 2 * o.period)
    assert double.converged and double.period == pytest.approx(2 * o.period, rel=1e-9)
    assert not same_orbit(fig2_params, o, double)


def test_the_rotating_wave_returns_relabelled(wave_orbit, wave_params):
    o = wave_orbit
    assert o.converged and o.residual < 1e-9
    assert o.index_shift != 0
    end = reference_flow(wave_params, o.state0, o.period)
    assert state_gap(end, act(o.state0, o.precession, o.index_shift, wave_params.beacon)) < 1e-7
    assert state_gap(end, act(o.state0, o.precession, 0, wave_params.beacon)) > 1e-2
    # n / gcd(n, k) shifts give the identity relabelling: a plain relative periodic orbit
    m = wave_params.n // np.gcd(wave_params.n, o.index_shift)
    full = find_periodic_orbit(wave_params, o.state0, m * o.period)
    assert full.converged
    assert full.period == pytest.approx(m * o.period, rel=1e-9)
    assert np.angle(np.exp(1j * (full.precession - m * o.precession))) == pytest.approx(
        0.0, abs=1e-8
    )


def test_the_orbit_is_a_frozen_result(fig2_orbit):
    assert isinstance(fig2_orbit, PeriodicOrbit)
    with pytest.raises(dataclasses.FrozenInstanceError):
        fig2_orbit.period = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        fig2_orbit.state0[0, 0] = 0.0
    d = fig2_orbit.to_dict()
    assert np.array(d["state0"]).shape == (10, 3)
    assert "period=" in repr(fig2_orbit)


def test_bad_input_raises(fig2_params, fig2_orbit):
    x = fig2_orbit.state0
    with pytest.raises(InvalidParameterError, match="index_shift"):
        find_periodic_orbit(fig2_params, x, 18.0, index_shift=1)
    with pytest.raises(InvalidParameterError, match="period_guess"):
        find_periodic_orbit(fig2_params, x, -1.0)
    with pytest.raises(ShapeError):
        find_periodic_orbit(fig2_params, x[:5], 18.0)
    with pytest.raises(InvalidParameterError, match="tol"):
        find_periodic_orbit(fig2_params, x, 18.0, tol=0.0)


def test_a_guess_that_is_no_orbit_does_not_converge(fig2_params, fig2_orbit):
    o = find_periodic_orbit(fig2_params, fig2_orbit.state0, 3.0, max_iter=3)
    assert not o.converged
    assert o.iterations <= 3
    assert "Newton" in o.message or "period" in o.message
