"""Periodic outcomes named by the relative periodic orbit they approach.

Figure 2's parameters (examples/circling.toml): of the seeded random starts 0..31 (the
scenario's recipe, t = 150, RK4 at dt = 0.01) the classifier calls some ``periodic``; each is
named by an orbit refined from its frames, and the orbit is checked against Newton shooting
from that run's own seed and against an independent integration (scipy DOP853 at rtol 1e-12
on tests/reference.py's plain-numpy field).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp

from beaconpursuit import InvalidParameterError, load_scenario, random_state, simulate_batch
from beaconpursuit.cli import EXIT_OK, cli
from beaconpursuit.ensembles import (
    LABELS,
    basins,
    classify_batch,
    name_orbits,
    orbits_apply,
    with_orbit_names,
)
from beaconpursuit.ensembles.classify import classify
from beaconpursuit.system.beacons import Circle
from beaconpursuit.system.laws import LawSetup
from beaconpursuit.theory.orbits import (
    act,
    find_periodic_orbit,
    orbit_distance,
    orbit_seed,
)
from reference import BatchParams, field

ROOT = Path(__file__).resolve().parents[2]
CIRCLING = ROOT / "examples" / "circling.toml"
SEEDS = 32


@pytest.fixture(scope="module")
def fig2():
    params = load_scenario(CIRCLING).params
    starts = np.stack([
        random_state(params.n, seed=s, radius=3.0, min_separation=0.1) for s in range(SEEDS)
    ])  # fmt: skip
    batch = simulate_batch(params, starts, 150.0, dt=0.01, save_every=10)
    outcome = classify_batch(batch)
    return params, batch, outcome, name_orbits(batch, outcome)


def reference_return(params, state, duration):
    bp = BatchParams.of(params, 1)
    n = params.n
    sol = solve_ivp(
        lambda t, y: field(y.reshape(1, n, 3), bp).reshape(-1), (0.0, duration), np.ravel(state),
        method="DOP853", rtol=1e-12, atol=1e-12,
    )  # fmt: skip
    assert sol.status == 0
    return sol.y[:, -1].reshape(n, 3)


def test_a_periodic_run_is_named_by_the_orbit_shooting_finds(fig2):
    params, batch, outcome, names = fig2
    assert names.applies
    periodic = np.flatnonzero(outcome.labels == "periodic")
    assert periodic.size and int(periodic[0]) == 26  # the first periodic seed of 0..31
    b = int(periodic[0])
    k = int(names.index[b])
    assert k >= 0
    named = names.orbits[k]
    # the orbit refined straight from this run's own seed
    run = np.asarray(batch.states[:, b])
    seed = orbit_seed(params, run, batch.times)
    own = find_periodic_orbit(params, seed.state, seed.period, index_shift=seed.index_shift)
    assert own.converged
    assert named.orbit.period == pytest.approx(own.period, rel=1e-8)
    assert named.orbit.precession == pytest.approx(own.precession, abs=1e-8)
    assert named.orbit.index_shift == own.index_shift == 0
    # and the label says so, to the digits it shows
    assert named.label == (
        f"periodic orbit {named.name} (T = {own.period:.2f}, phi = {own.precession:.2f})"
    )
    assert names.basins(outcome)[b] == named.label


def test_every_named_orbit_is_a_true_orbit_and_its_runs_approach_it(fig2):
    params, batch, _, names = fig2
    assert names.orbits
    for o in names.orbits:
        assert o.orbit.residual < 1e-9
        end = reference_return(params, o.orbit.state0, o.orbit.period)
        target = act(o.orbit.state0, o.orbit.precession, o.orbit.index_shift, params.beacon)
        gap = end - target
        gap[:, 2] = np.angle(np.exp(1j * gap[:, 2]))
        assert np.max(np.abs(gap)) < 1e-7
        assert o.stable == (o.largest < 1.0)
        assert o.stable  # runs settle on it: an attractor
    runs = np.flatnonzero(names.index >= 0)
    # run on for another 150 time units: every named run comes closer to its orbit (the
    # theory's own distance, on dense output) than to any other, and closer than at t = 150
    later = simulate_batch(params, np.asarray(batch.states[-1, runs]), 150.0, dt=0.01,
                           save_every=10)  # fmt: skip
    for j, b in enumerate(runs.tolist()):
        k = int(names.index[b])
        now = orbit_distance(params, names.orbits[k].orbit, batch.states[-1, b])
        after = [orbit_distance(params, o.orbit, later.states[-1, j]) for o in names.orbits]
        assert now < 0.1
        assert after[k] < 0.5 * now
        assert after[k] == min(after)


def test_one_trajectory_is_named_as_in_its_batch(fig2):
    _, batch, outcome, names = fig2
    b = int(np.flatnonzero(names.index >= 0)[0])
    run = batch.member(b)
    one = classify(run)
    assert one.label == "periodic"
    single = name_orbits(run, one)
    assert single.index.tolist() == [0]
    assert single.orbits[0].orbit.period == pytest.approx(
        names.orbits[int(names.index[b])].orbit.period, rel=1e-8
    )
    assert single.basins(one) == [single.orbits[0].label]
    with pytest.raises(InvalidParameterError, match="`outcome`"):
        name_orbits(run, outcome)


def test_names_follow_the_share_and_only_periodic_runs_get_one(fig2):
    _, _, outcome, names = fig2
    periodic = outcome.labels == "periodic"
    assert (names.index[~periodic] == -1).all()
    assert int((names.index[periodic] >= 0).sum()) + names.unrefined == int(periodic.sum())
    runs = [o.runs for o in names.orbits]
    assert runs == sorted(runs, reverse=True)
    assert [o.name for o in names.orbits] == [f"P{i}" for i in range(1, len(runs) + 1)]
    for k, o in enumerate(names.orbits):
        assert int((names.index == k).sum()) == o.runs
    assert set(names.labels()) - {""} == {o.label for o in names.orbits}
    record = names.to_dict()["orbits"][0]
    assert {"period", "precession", "index_shift", "stable", "largest", "state0"} <= set(record)


def test_a_moving_beacon_keeps_the_plain_periodic_label(fig2):
    params, batch, outcome, _ = fig2
    moving = LawSetup(beacons=(Circle(center=(0.0, 0.0), radius=0.5, omega=0.1),))
    assert moving.closed_forms_apply(params) is not None
    assert not orbits_apply(params, moving)
    assert orbits_apply(params)
    names = name_orbits(batch, outcome, setup=moving)
    assert not names.applies
    assert names.orbits == () and (names.index == -1).all()
    assert names.basins(outcome) == outcome.basins()
    assert "periodic" in LABELS


def test_bad_input_is_refused(fig2):
    _, batch, outcome, _ = fig2
    with pytest.raises(InvalidParameterError, match="`batch`"):
        name_orbits(outcome, outcome)
    with pytest.raises(InvalidParameterError, match="`outcome`"):
        name_orbits(batch, batch)
    with pytest.raises(InvalidParameterError, match="`near`"):
        name_orbits(batch, outcome, near=0.0)


@pytest.fixture(scope="module")
def fig2_basins():
    scenario = load_scenario(CIRCLING)
    # the scenario's root seed: replicates 7 and 8 of the first ten end periodic
    return basins(scenario, 10), basins(scenario, 10, orbits=True)


def test_basins_name_the_periodic_runs_and_record_the_orbits(fig2_basins):
    plain, named = fig2_basins
    assert "periodic" in plain.labels
    assert "periodic" not in named.labels
    assert named.orbits
    ds = named.dataset
    periodic = ds["outcome"].to_numpy() == "periodic"  # the outcome itself is kept
    assert periodic.sum() == plain.counts[plain.labels.index("periodic")]
    assert (ds["orbit"].to_numpy()[periodic] != "").all()
    assert (ds["orbit"].to_numpy()[~periodic] == "").all()
    records = json.loads(ds.attrs["periodic_orbits"])
    assert [r["name"] for r in records] == [o.name for o in named.orbits]
    for o, r in zip(named.orbits, records, strict=True):
        assert o.label in named.labels
        k = named.labels.index(o.label)
        assert named.counts[k] == o.runs == r["runs"]
        assert r["period"] == o.orbit.period and r["precession"] == o.orbit.precession
        assert r["stable"] == o.stable and r["index_shift"] == o.orbit.index_shift
    # the other basins are untouched, and the fractions still add up
    for label in plain.labels:
        if label != "periodic":
            assert (
                named.counts[named.labels.index(label)] == plain.counts[plain.labels.index(label)]
            )
    assert named.counts.sum() == 10 and named.fractions.sum() == pytest.approx(1.0)
    assert named.to_dict()["orbits"][0]["label"] == named.orbits[0].label
    assert named.never_settled == plain.never_settled


def test_with_orbit_names_refuses_a_mismatch(fig2_basins, fig2):
    plain, _ = fig2_basins
    _, _, _, names = fig2
    with pytest.raises(InvalidParameterError, match="periodic runs"):
        with_orbit_names(plain.dataset, names)


def test_basins_command_prints_the_orbits(tmp_path):
    args = ["basins", str(CIRCLING), "--replicates", "10", "--out", str(tmp_path), "--orbits"]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == EXIT_OK, result.output
    assert "periodic orbit P1 (T = " in result.output
    assert "shooting residual" in result.output
    result = CliRunner().invoke(cli, [*args[:-1], "--json", "--force"])
    assert result.exit_code == EXIT_OK, result.output
    assert "orbits" not in json.loads(result.output)
