"""Plots of robot runs and robustness sweeps return what they drew on."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from beaconpursuit import InvalidParameterError
from beaconpursuit.files.scenario import parse_scenario
from beaconpursuit.robots import (
    DISTURBANCE_KINDS,
    BeaconMotion,
    Disturbances,
    robustness_sweep,
    simulate_robots,
)
from beaconpursuit.theory.design import design_orbit
from beaconpursuit.views.plots import plot_robot_run, plot_robustness


@pytest.fixture(scope="module")
def design():
    return design_orbit(3, 1.0, lam=0.5)


def test_plot_robustness_draws_both_errors_and_marks_failures(design):
    text = design.to_scenario_toml(name="p", t_end=10.0, dt=0.05, perturbation=0.05, seed=1)
    res = robustness_sweep(parse_scenario(text), "beacon_speed", [0.0, 0.05], seed=1)
    ra, sa = plot_robustness(res)
    assert ra.figure is sa.figure
    np.testing.assert_allclose(ra.lines[0].get_ydata(), 100 * res.radius_error)
    np.testing.assert_allclose(sa.lines[0].get_ydata(), res.spacing_error)
    assert "beacon speed" in ra.get_xlabel()
    with pytest.raises(InvalidParameterError, match="two Axes"):
        plot_robustness(res, axes=[ra])


def test_plot_robot_run_shows_the_beacon_track(design):
    dist = Disturbances(beacon=BeaconMotion(velocity=(0.05, 0.0)))
    run = simulate_robots(design.params, design.initial_state(), 10.0, period=0.05,
                          disturbances=dist)  # fmt: skip
    ax = plot_robot_run(run)
    track = next(line for line in ax.lines if line.get_label() == "beacon track")
    x = track.get_xdata()
    np.testing.assert_allclose(x[[0, -1]], design.params.beacon[0] + np.array([0.0, 0.5]))
    assert ax.get_aspect() == 1.0


@pytest.mark.parametrize("kind", sorted(DISTURBANCE_KINDS))
def test_robustness_axis_names_its_unit_once(kind):
    unit = DISTURBANCE_KINDS[kind].unit
    levels = np.array([0.0, 0.05, 0.1])
    result = SimpleNamespace(
        levels=levels, status=("ok", "ok", "collision"), disturbance=kind, unit=unit,
        settings={"tolerance": 0.02, "scenario": "s"}, radius_error=levels,
        max_radius_error=2 * levels, spacing_error=levels, reference_radius=1.0,
    )  # fmt: skip
    for ax in plot_robustness(result):
        label = ax.get_xlabel()
        assert label.count(unit) == 1, label  # "(rad) [rad]" named it twice
        assert label.endswith(f"({unit})")
        assert "[" not in label
