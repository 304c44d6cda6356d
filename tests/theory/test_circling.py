"""Theory meets simulation: runs of examples/circling.toml end on a Theorem 1 equilibrium."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from beaconpursuit.files.scenario import load_scenario
from beaconpursuit.simulation.initial import initial_from_spec
from beaconpursuit.simulation.simulate import simulate_batch
from beaconpursuit.theory.equilibria import find_equilibria, identify_equilibrium

CIRCLING = Path(__file__).resolve().parents[2] / "examples" / "circling.toml"
SEEDS = [19, 0, 3, 4, 7, 11]


@pytest.fixture(scope="module")
def runs():
    scenario = load_scenario(CIRCLING)
    args = scenario.simulate_arguments()
    initials = np.stack(
        [
            initial_from_spec(
                "random", scenario.params.n, **{**scenario.initial.arguments, "seed": seed}
            ).state
            for seed in SEEDS
        ]
    )
    t_span = (args["t_span"][0], 250.0)
    batch = simulate_batch(scenario.params, initials, t_span, dt=0.01, save_every=100)
    return scenario, batch


def test_each_seed_ends_on_an_enumerated_equilibrium(runs):
    scenario, batch = runs
    params = scenario.params
    enumerated = find_equilibria(params, branch="all")
    radii = np.array([eq.rho_b for eq in enumerated.equilibria])
    reached = set()
    settled = 0
    for b, _seed in enumerate(SEEDS):
        traj = batch.member(b)
        if not traj.success:
            continue  # a random start may collide; those are reported, not judged here
        final = traj.beacon_distances()[-1]
        last = traj.beacon_distances()[-11:]  # the last 10 time units
        if np.ptp(last) > 1e-6:
            continue  # not settled within the horizon (slow modes); the others must be exact
        settled += 1
        match = identify_equilibrium(traj.final_state, params)
        assert match.matched, match.reason
        eq = match.equilibrium
        # the identified equilibrium is one of the enumeration's, and its radius is the run's
        assert any(e.key == eq.key for e in enumerated.equilibria)
        assert np.min(np.abs(radii - final.mean())) < 1e-6
        np.testing.assert_allclose(final, eq.rho_b, rtol=1e-6)
        reached.add(eq.key)
    assert settled >= 4
    assert len(reached) >= 2  # different seeds settle on different circles (m = 1, 2, 3)


def test_the_example_reaches_theorem_1s_m2_equilibrium():
    scenario = load_scenario(CIRCLING)
    args = scenario.simulate_arguments()
    from beaconpursuit.simulation.simulate import simulate

    traj = simulate(**{**args, "save_every": 100})
    match = identify_equilibrium(traj.final_state, scenario.params)
    assert match.matched
    eq = match.equilibrium
    assert (eq.direction, eq.m, set(eq.sigma)) == (1, 2, {1})
    # Theorem 1 (leftmost branch, alpha* = (2 pi - sum alpha_i)/10): rho_b = 1/(cos a0 + sin a*)
    a_star = (2 * np.pi - np.sum(scenario.params.alpha)) / 10
    expected = 0.5 / (0.5 * np.cos(np.pi / 4) + 0.5 * np.sin(a_star))
    np.testing.assert_allclose(traj.beacon_distances()[-1], expected, rtol=1e-6)
