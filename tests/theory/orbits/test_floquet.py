"""Floquet multipliers: the variational monodromy against finite differences, and the verdict
against perturbed runs of the simulation engine (an integrator the orbit code never uses)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from beaconpursuit import InvalidParameterError, simulate_batch
from beaconpursuit.theory.orbits import (
    Floquet,
    act,
    find_periodic_orbit,
    floquet_multipliers,
    monodromy_fd,
    multipliers_of,
    orbit_distance,
)


def test_multipliers_agree_with_a_finite_difference_monodromy(fig2_orbit, fig2_params):
    fl = floquet_multipliers(fig2_params, fig2_orbit)
    fd = monodromy_fd(fig2_params, fig2_orbit)
    assert np.abs(fd - fl.monodromy).max() < 1e-5 * np.abs(fl.monodromy).max()
    other = multipliers_of(fig2_params, fig2_orbit, fd)
    assert np.abs(other.multipliers - fl.multipliers).max() < 1e-5
    assert other.largest == pytest.approx(fl.largest, abs=1e-5)


def test_the_two_trivial_multipliers_are_one(fig2_orbit, fig2_params):
    fl = floquet_multipliers(fig2_params, fig2_orbit)
    assert fl.trivial.shape == (2,)
    assert np.abs(fl.trivial - 1.0).max() < 1e-7
    assert fl.leakage < 1e-8
    assert fl.multipliers.shape == (3 * fig2_params.n - 2,)
    # set apart by their directions, not by their values: none of the others is near 1
    assert np.abs(fl.multipliers - 1.0).min() > 0.1
    # the trivial ones are eigenvalues of the whole monodromy too
    full = np.linalg.eigvals(fl.monodromy)
    assert np.sort(np.abs(full - 1.0))[1] < 1e-6


def test_figure2_orbit_is_stable(fig2_orbit, fig2_params):
    fl = floquet_multipliers(fig2_params, fig2_orbit)
    assert isinstance(fl, Floquet)
    assert fl.stable and fl.margin > 0.2
    assert fl.margin == pytest.approx(1.0 - fl.largest)
    assert np.abs(fl.multipliers[0]) == pytest.approx(fl.largest)
    assert "stable=True" in repr(fl)
    d = fl.to_dict()
    assert len(d["multipliers"]) == 3 * fig2_params.n - 2 and d["stable"] is True


def perturbed_distances(params, orbit, runs, periods, size, seed):
    """Distances to the orbit's shape curve after ``periods`` periods of ``runs`` starts
    perturbed by ``size`` (normal, seeded), integrated by the engine's dopri5."""
    rng = np.random.default_rng(seed)
    starts = orbit.state0 + size * rng.standard_normal((runs, *orbit.state0.shape))
    span = periods * orbit.period
    batch = simulate_batch(params, starts, span, method="dopri5", rtol=1e-10, atol=1e-12,
                           dt=span / 4)  # fmt: skip
    assert (np.asarray(batch.status) == "success").all()
    ends = np.asarray(batch.states[-1])
    return np.array([orbit_distance(params, orbit, e) for e in ends]), starts


def test_the_stable_orbit_persists_in_perturbed_runs(fig2_orbit, fig2_params):
    dist, starts = perturbed_distances(fig2_params, fig2_orbit, 20, 10, 1e-3, seed=3)
    start = np.array([orbit_distance(fig2_params, fig2_orbit, s) for s in starts])
    # contraction by about largest**10 (0.65**10 ~ 0.014) of the shape offset
    assert (dist < 0.1 * start).all()
    assert dist.max() < 1e-4


@pytest.fixture(scope="module")
def unstable(fig2_orbit, fig2_params):
    """Figure 2's orbit continued in alpha0 (secant steps of 0.02) to alpha0 = 0.985, past the
    torus bifurcation near 0.91 where a complex pair of multipliers leaves the unit circle."""
    prev, orbit = None, fig2_orbit
    a0 = float(fig2_params.alpha_b[0])
    while a0 < 0.985 - 1e-9:
        a0 = min(a0 + 0.02, 0.985)
        params = dataclasses.replace(fig2_params, alpha_b=np.full(fig2_params.n, a0))
        x, T, phi = orbit.state0, orbit.period, orbit.precession
        if prev is not None:
            x = 2 * x - prev.state0
            x[:, 2] = orbit.state0[:, 2] + np.angle(np.exp(1j * (orbit.state0[:, 2] -
                                                                  prev.state0[:, 2])))  # fmt: skip
            T, phi = 2 * T - prev.period, 2 * phi - prev.precession
        found = find_periodic_orbit(params, x, T, precession_guess=phi)
        assert found.converged, (a0, found.message)
        prev, orbit = orbit, found
    return params, orbit


def test_past_the_torus_bifurcation_the_orbit_is_unstable(unstable):
    params, orbit = unstable
    fl = floquet_multipliers(params, orbit)
    assert not fl.stable and fl.largest > 1.1
    assert fl.largest == pytest.approx(1.25, abs=0.005)  # docs/orbits.md
    assert abs(fl.multipliers[0].imag) > 0.1  # a complex pair: Neimark-Sacker
    fd = multipliers_of(params, orbit, monodromy_fd(params, orbit))
    assert fd.largest == pytest.approx(fl.largest, abs=1e-5)


def test_the_unstable_orbit_is_left_by_perturbed_runs(unstable):
    params, orbit = unstable
    # the unstable pair grows by about largest**25 (1.25**25 ~ 260) in 25 periods
    dist, starts = perturbed_distances(params, orbit, 8, 25, 1e-5, seed=4)
    start = np.array([orbit_distance(params, orbit, s) for s in starts])
    assert (dist > 10 * start).all()
    # unperturbed, the same integration stays on it: leaving is the instability's doing
    batch = simulate_batch(params, orbit.state0[None], orbit.period, method="dopri5",
                           rtol=1e-10, atol=1e-12, dt=orbit.period / 4)  # fmt: skip
    end = np.asarray(batch.states[-1, 0])
    target = act(orbit.state0, orbit.precession, 0, params.beacon)
    assert np.abs(end[:, :2] - target[:, :2]).max() < 1e-6


def test_an_orbit_of_other_parameters_is_refused(fig2_orbit, wave_params):
    with pytest.raises(InvalidParameterError, match="n=6"):
        floquet_multipliers(wave_params, fig2_orbit)


def test_the_rotating_wave_has_unit_trivial_multipliers(wave_orbit, wave_params):
    fl = floquet_multipliers(wave_params, wave_orbit)
    assert np.abs(fl.trivial - 1.0).max() < 1e-7
    fd = multipliers_of(wave_params, wave_orbit, monodromy_fd(wave_params, wave_orbit))
    assert np.abs(fd.multipliers - fl.multipliers).max() < 1e-5
