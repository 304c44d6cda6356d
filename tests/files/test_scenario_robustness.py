"""The [robustness] table of a scenario: defaults, round trip, and errors with key paths."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from beaconpursuit import ScenarioError
from beaconpursuit.files.scenario import load_scenario, parse_scenario, scenario_from_dict
from beaconpursuit.robots import ActuatorLimits, Disturbances

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

BASE = """
[params]
n = 3
lam = 0.5
mu = 1.0
alpha = "pi/6"
alpha0 = "pi/4"
[initial]
kind = "ring"
radius = 2.0
[time]
t_end = 10.0
[integrator]
dt = 0.02
"""

FULL = (
    BASE
    + """
[robustness]
seed = 4
period = 0.1
noise = "pi/180"
delay = 0.2
speeds = [1.0, 1.1, 0.9]
los_filter = 0.3
window = 4.0
tolerance = 0.05
[robustness.beacon]
waypoints = [[1.0, 0.0], [1.0, 1.0]]
waypoint_speed = 0.05
jump = [0.5, 0.0]
jump_time = 3.0
[robustness.limits]
preset = "robotarium"
min_speed = 0.01
[robustness.sweep]
disturbance = "delay"
levels = "0:0.4:5"
"""
)


def test_no_table_means_no_robustness():
    s = parse_scenario(BASE)
    assert s.robustness is None and "robustness" not in s.to_dict()
    assert Disturbances.from_mapping(s.robustness).to_dict() == Disturbances().to_dict()


def test_defaults_are_filled_in_and_the_seed_drawn():
    s = parse_scenario(BASE + "[robustness]\n")
    r = s.robustness
    assert r["period"] == 0.02  # integrator.dt
    assert (r["noise"], r["delay"], r["speed_spread"], r["los_filter"]) == (0.0, 0.0, 0.0, 0.0)
    assert r["window"] == 2.5 and r["tolerance"] == 0.02  # a quarter of the run; 2%
    assert isinstance(r["seed"], int) and r["seed"] >= 0
    assert dict(r["beacon"]) == {"velocity": (0.0, 0.0), "jump": (0.0, 0.0), "jump_time": 5.0}
    with pytest.raises(TypeError):
        r["noise"] = 1.0  # read-only
    again = scenario_from_dict(s.to_dict())
    assert again.to_dict() == s.to_dict()


def test_full_table_round_trips_and_builds_the_disturbances():
    s = parse_scenario(FULL)
    d = s.to_dict()["robustness"]
    assert d["noise"] == pytest.approx(np.pi / 180)
    assert d["sweep"] == {
        "disturbance": "delay",
        "levels": [0.0, 0.1, 0.2, 0.30000000000000004, 0.4],
    }
    assert d["limits"] == {"preset": "robotarium", "min_speed": 0.01}
    assert scenario_from_dict(s.to_dict()).to_dict() == s.to_dict()
    dist = Disturbances.from_mapping(s.robustness)
    assert dist.period == 0.1 and dist.delay == 0.2 and dist.los_filter == 0.3
    np.testing.assert_array_equal(dist.speeds, [1.0, 1.1, 0.9])
    assert dist.beacon.waypoint_speed == 0.05 and dist.beacon.jump_time == 3.0
    np.testing.assert_allclose(dist.beacon.offset(100.0), [1.5, 1.0])
    assert isinstance(dist.limits, ActuatorLimits)
    assert dist.limits.max_wheel_speed == 12.5 and dist.limits.min_speed == 0.01


def test_the_example_scenario():
    s = load_scenario(EXAMPLES / "robotarium.toml")
    assert s.robustness["period"] == 0.033 and s.robustness["limits"]["preset"] == "robotarium"
    assert s.robustness["sweep"]["disturbance"] == "noise"
    assert len(s.robustness["sweep"]["levels"]) == 6


@pytest.mark.parametrize(
    ("table", "key", "rule"),
    [
        ("noise = -0.1", "robustness.noise", "must be >= 0"),
        ("period = 0", "robustness.period", "must be > 0"),
        ("speed_spread = 1.0", "robustness.speed_spread", "must lie in [0, 1)"),
        ("speeds = [1, 2]", "robustness.speeds", "list of n = 3 values"),
        ("speeds = [1, -2, 1]", "robustness.speeds[1]", "must be > 0"),
        ("speeds = 1.0\nspeed_spread = 0.1", "robustness.speeds", "not both"),
        ("seed = -1", "robustness.seed", "must be >= 0"),
        ("noize = 0.1", "robustness.noize", "did you mean noise?"),
        ("[robustness.beacon]\nvelocity = [1]", "robustness.beacon.velocity", "point [x, y]"),
        (
            "[robustness.beacon]\nvelocity = [1, 0]\nwaypoints = [[1, 1]]\nwaypoint_speed = 1",
            "robustness.beacon.waypoints",
            "not both",
        ),
        (
            "[robustness.beacon]\nwaypoints = [[1, 1]]",
            "robustness.beacon.waypoint_speed",
            "required key is missing",
        ),
        ("[robustness.beacon]\nwaypoint_speed = 1", "robustness.beacon.waypoint_speed", "needs"),
        ("[robustness.beacon]\nwaypoints = []", "robustness.beacon.waypoints", "non-empty"),
        ("[robustness.beacon]\njump_time = -1", "robustness.beacon.jump_time", "must be >= 0"),
        ("[robustness.limits]\npreset = 'gritsbot'", "robustness.limits.preset", "one of"),
        (
            "[robustness.limits]\nmax_wheel_speed = 10",
            "robustness.limits.wheel_radius",
            "required with max_wheel_speed",
        ),
        ("[robustness.limits]\nmax_speed = 0", "robustness.limits.max_speed", "must be > 0"),
        (
            "[robustness.sweep]\ndisturbance = 'wind'\nlevels = [1]",
            "robustness.sweep.disturbance",
            "must be one of",
        ),
        (
            "[robustness.sweep]\ndisturbance = 'noise'\nlevels = '0:1'",
            "robustness.sweep.levels",
            "start:stop:count",
        ),
        (
            "[robustness.sweep]\ndisturbance = 'period'\nlevels = [0.1, 0]",
            "robustness.sweep.levels[1]",
            "must be > 0",
        ),
        (
            "[robustness.sweep]\ndisturbance = 'noise'\nlevels = [0.1, -1]",
            "robustness.sweep.levels[1]",
            "must be >= 0",
        ),
    ],
)
def test_errors_name_the_key(table, key, rule):
    text = BASE + "[robustness]\n" + table + "\n"
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text)
    assert info.value.key == key, str(info.value)
    assert rule in str(info.value)
