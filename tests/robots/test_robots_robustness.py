"""Robustness beyond the paper: each disturbance measured against the undisturbed robots."""

from __future__ import annotations

import json

import numpy as np
import pytest

from beaconpursuit import InvalidParameterError
from beaconpursuit.files.scenario import SWEEP_KINDS, parse_scenario
from beaconpursuit.robots import (
    DISTURBANCE_KINDS,
    BeaconMotion,
    Disturbances,
    parse_levels,
    robustness_sweep,
    scenario_disturbances,
    scenario_sweep,
    simulate_robots,
)
from beaconpursuit.theory.design import design_orbit


@pytest.fixture(scope="module")
def design():
    return design_orbit(4, 1.0, lam=0.5)  # nu = R = 1: margin -0.41 / time


def scenario(design, extra="", t_end=60.0):
    text = design.to_scenario_toml(name="unit", t_end=t_end, dt=0.05, perturbation=0.05, seed=1)
    return parse_scenario(text + "\n[robustness]\nseed = 3\nperiod = 0.05\n" + extra)


def test_the_registry_is_the_scenario_format(design):
    assert tuple(DISTURBANCE_KINDS) == SWEEP_KINDS
    s = scenario(design, "[robustness.sweep]\ndisturbance = 'delay'\nlevels = '0:1:3'\n")
    kind, levels = scenario_sweep(s)
    assert kind == "delay" and levels.tolist() == [0.0, 0.5, 1.0]
    assert scenario_sweep(scenario(design)) is None


def test_slowly_moving_beacon_is_followed(design):
    """A beacon at 1% of the robots' speed: the formation follows at its radius (within ~2.5%)."""
    s = scenario(design, "[robustness.beacon]\nvelocity = [0.01, 0.0]\n", t_end=100.0)
    dist = scenario_disturbances(s)
    run = simulate_robots(s.params, s.initial.state, 100.0, period=0.05, disturbances=dist)
    assert run.success
    assert run.beacon[-1, 0] == pytest.approx(1.0)
    late = run.times >= 60.0
    rel = run.beacon_distances()[late] / design.radius - 1
    assert np.abs(rel).max() < 0.03
    centre = run.poses[late, :, :2].mean(axis=1)
    assert np.abs(centre - run.beacon[late]).max() < 0.05  # the formation's centre tracks it


def test_moving_beacon_breaks_the_formation_at_a_third_of_the_speed(design):
    """Measured (docs/robots.md): the radius error grows like V / (|margin| R); past V ~ nu / 3
    the robots lose the beacon."""
    s = scenario(design, t_end=80.0)
    res = robustness_sweep(s, "beacon_speed", [0.0, 0.02, 0.05, 0.2, 0.45])
    assert res.status == ("ok",) * 5
    assert res.max_radius_error[0] < 1e-3
    # 5% and 12% (docs/robots.md), close to the lag law V / (|margin| R) with |margin| = 0.41
    np.testing.assert_allclose(res.max_radius_error[1:3], [0.05, 0.12], rtol=0.1)
    np.testing.assert_allclose(res.max_radius_error[1:3], np.array([0.02, 0.05]) / 0.41, rtol=0.1)
    assert res.max_radius_error[3] == pytest.approx(0.56, abs=0.01)  # circling, a large lag
    assert res.max_radius_error[4] > 5.0  # lost
    assert res.breaking_level(0.1) == 0.05 and res.breaking_level(5.0) == 0.45


def test_beacon_waypoints_and_jump(design):
    s = scenario(
        design,
        "[robustness.beacon]\nwaypoints = [[0.5, 0.0], [0.5, 0.5]]\nwaypoint_speed = 0.01\n"
        "jump = [0.3, 0.0]\njump_time = 10.0\n",
        t_end=150.0,
    )
    dist = scenario_disturbances(s)
    assert dist.beacon.last_event() == pytest.approx(100.0)
    run = simulate_robots(s.params, s.initial.state, 150.0, period=0.05, disturbances=dist)
    np.testing.assert_allclose(run.beacon[-1], s.params.beacon + np.array([0.8, 0.5]))
    rel = run.beacon_distances()[run.times >= 140.0] / design.radius - 1
    assert np.abs(rel).max() < 0.01  # caught up after the path ended
    res = robustness_sweep(s, "beacon_jump", [0.0, 0.3])
    assert res.settling_time[1] > 10.0  # out of the band after the jump, back in before the end


def test_noise_delay_period_and_speeds(design):
    s = scenario(design)
    noise = robustness_sweep(s, "noise", "0:0.02:3")
    assert noise.radius_error[0] < 1e-6  # level 0 is the (settled) reference run
    assert np.all(np.diff(noise.radius_error) > 0)
    filtered = robustness_sweep(
        parse_scenario(s_text(design, "los_filter = 0.5\n")), "noise", [0.02]
    )
    assert filtered.radius_error[0] < noise.radius_error[2]  # the filter takes noise out
    delay = robustness_sweep(s, "delay", [0.0, 0.1, 0.3])
    assert delay.status == ("ok",) * 3 and delay.radius_error[2] < 0.05
    period = robustness_sweep(s, "period", [0.05, 0.2, 0.5])
    assert period.status == ("ok",) * 3 and period.radius_error[1] < 0.02
    spread = robustness_sweep(s, "speed_spread", [0.0, 0.05])
    assert spread.radius_error[1] > spread.radius_error[0]
    row = spread.rows()[1]
    assert tuple(row) == spread.COLUMNS and row["status"] == "ok"
    json.dumps(spread.to_dict())  # JSON-ready (NaN as null)


def s_text(design, extra):
    text = design.to_scenario_toml(name="unit", t_end=60.0, dt=0.05, perturbation=0.05, seed=1)
    return text + "\n[robustness]\nseed = 3\nperiod = 0.05\n" + extra


def test_common_random_numbers_and_explicit_seed(design):
    s = scenario(design, t_end=20.0)
    a = robustness_sweep(s, "noise", [0.01], seed=5)
    b = robustness_sweep(s, "noise", [0.01], seed=5)
    c = robustness_sweep(s, "noise", [0.01], seed=6)
    assert a.radius_error[0] == b.radius_error[0] != c.radius_error[0]
    assert a.seed == 5 and robustness_sweep(s, "noise", [0.0]).seed == 3


def test_levels_and_bad_sweeps(design):
    assert parse_levels("0:1:5").tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
    s = scenario(design, t_end=5.0)
    with pytest.raises(InvalidParameterError, match="`disturbance` must be one of"):
        robustness_sweep(s, "wind", [0.1])
    with pytest.raises(InvalidParameterError, match="must be >= 0"):
        robustness_sweep(s, "noise", [-0.1])
    with pytest.raises(InvalidParameterError, match="must be > 0"):
        robustness_sweep(s, "period", [0.0])
    with pytest.raises(InvalidParameterError, match="'start:stop:count'"):
        parse_levels("0:1")
    with pytest.raises(InvalidParameterError, match="`scenario` must be a Scenario"):
        robustness_sweep(object(), "noise", [0.1])


def test_disturbance_objects_validate():
    with pytest.raises(InvalidParameterError, match="`noise` must be finite and >= 0"):
        Disturbances(noise=-1)
    with pytest.raises(InvalidParameterError, match="`speed_spread` must be < 1"):
        Disturbances(speed_spread=1.0)
    with pytest.raises(InvalidParameterError, match="give `velocity` or `waypoints`"):
        BeaconMotion(velocity=(1, 0), waypoints=[[1, 1]], waypoint_speed=1)
    with pytest.raises(InvalidParameterError, match="`waypoint_speed` must be > 0"):
        BeaconMotion(waypoints=[[1, 1]])
    m = BeaconMotion(velocity=(0.1, 0.2))
    assert m.speed == pytest.approx(np.hypot(0.1, 0.2)) and not m.is_stationary
    assert BeaconMotion().is_stationary
