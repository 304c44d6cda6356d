"""Seeds from runs: the period and the index shift read off a run's shape signal."""

from __future__ import annotations

import numpy as np
import pytest

from beaconpursuit import InvalidParameterError, ShapeError, simulate
from beaconpursuit.theory.orbits import OrbitSeed, orbit_seed, sample_flow


def test_a_run_on_the_orbit_seeds_its_period(fig2_orbit, fig2_params):
    o = fig2_orbit
    times, states = sample_flow(fig2_params, o.state0, 4 * o.period, 1201)
    seed = orbit_seed(fig2_params, states, times)
    assert isinstance(seed, OrbitSeed)
    step = times[1] - times[0]
    assert abs(seed.period - o.period) < 0.1 * step
    assert seed.index_shift == 0 and seed.distance < 1e-3
    state, period, shift = seed[:3]  # unpacks like the tuple it is
    assert np.array_equal(state, states[-1]) and period == seed.period and shift == 0


def test_the_seed_of_figure2s_periodic_run_is_near_the_orbit(fig2_run, fig2_orbit):
    seed = orbit_seed(fig2_run.params, fig2_run.states, fig2_run.times)
    assert seed.period == pytest.approx(fig2_orbit.period, rel=0.01)


def test_a_rotating_wave_seeds_its_index_shift(wave_orbit, wave_params):
    o = wave_orbit
    times, states = sample_flow(wave_params, o.state0, 8 * o.period, 1601)
    seed = orbit_seed(wave_params, states, times)
    assert seed.index_shift == o.index_shift
    assert abs(seed.period - o.period) < 0.1 * (times[1] - times[0])


def test_a_settling_run_gives_no_seed(fig2_params):
    from beaconpursuit import load_scenario

    sc = load_scenario("examples/circling.toml")
    tr = simulate(fig2_params, sc.initial.state, 150.0, dt=0.01, save_every=10)
    with pytest.raises(InvalidParameterError, match="no return"):
        orbit_seed(fig2_params, tr.states[-500:], tr.times[-500:])


def test_mismatched_arrays_are_refused(fig2_params, fig2_orbit):
    states = np.repeat(fig2_orbit.state0[None], 10, axis=0)
    with pytest.raises(ShapeError):
        orbit_seed(fig2_params, states, np.arange(9.0))
    with pytest.raises(ShapeError, match="increase"):
        orbit_seed(fig2_params, states, np.zeros(10))
