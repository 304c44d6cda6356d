"""The measurements docs/robots.md quotes, repeated from plain robot runs.

Each figure is recomputed here from :func:`simulate_robots` runs and numpy, not from
``robustness_sweep``'s own metrics, so the sweep's measurement is checked as well as the doc.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from beaconpursuit._types import wrap_angle
from beaconpursuit.files.scenario import load_scenario
from beaconpursuit.robots import (
    BeaconMotion,
    Disturbances,
    design_for_robotarium,
    simulate_robots,
)
from beaconpursuit.theory.design import design_orbit

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[2]

# "lost": the largest radius error over the last quarter passes 3 R (the robots no longer
# circle the beacon; just past the threshold it is soon more than 30 R).
LOST = 3.0


@pytest.fixture(scope="module")
def unit():
    return design_orbit(4, 1.0, lam=0.5)  # n = 4, R = 1, nu = 1


@pytest.fixture(scope="module")
def arena():
    return load_scenario(ROOT / "examples" / "robotarium.toml")


def _follow(params, start, radius, speed, duration, period, limits=None):
    """Largest |rho / R - 1| over the last quarter of a run with the beacon moving at `speed`."""
    motion = BeaconMotion(velocity=(speed, 0.0))
    run = simulate_robots(params, start, duration, period=period,
                          disturbances=Disturbances(beacon=motion, limits=limits))  # fmt: skip
    assert run.success, run.message
    d = run.poses[:, :, :2] - (params.beacon + np.outer(run.times, [speed, 0.0]))[:, None, :]
    late = run.times >= 0.75 * duration
    return float(np.abs(np.hypot(d[late, :, 0], d[late, :, 1]) / radius - 1).max())


def _unit_error(design, speed):
    start = design.initial_state(perturbation=0.05, seed=1)
    return _follow(design.params, start, design.radius, speed, 200.0, 0.05)


def _arena_error(scenario, speed):
    limits = Disturbances.from_mapping(scenario.robustness).limits
    return _follow(scenario.params, scenario.initial.state, 0.5, speed, 180.0, 0.033, limits)


def test_the_margin_of_these_designs(unit, arena):
    """margin -0.41 for the unit design; |margin| R / nu = 0.41 and 0.40."""
    assert unit.margin == pytest.approx(-0.41, abs=0.005)
    scaled = abs(unit.margin) * unit.radius / unit.params.speed_common
    assert scaled == pytest.approx(0.41, abs=5e-3)
    # examples/robotarium.toml is design_for_robotarium(5).
    d = design_for_robotarium(5)
    np.testing.assert_allclose([d.params.lam, d.params.mu_common, d.params.speed_common],
                               [arena.params.lam, arena.params.mu_common,
                                arena.params.speed_common], rtol=1e-12)  # fmt: skip
    assert d.params.speed_common == pytest.approx(0.09, abs=5e-4) and d.radius == 0.5
    assert abs(d.margin) * d.radius / d.params.speed_common == pytest.approx(0.40, abs=5e-3)


def test_a_moving_beacon_is_followed_with_the_documented_lag(unit):
    """Unit design: 5% at V = 0.02, 12% at 0.05, 56% at 0.2, 100% at 0.30."""
    speeds = [0.02, 0.05, 0.2, 0.30]
    got = np.array([_unit_error(unit, v) for v in speeds])
    np.testing.assert_allclose(got, [0.05, 0.12, 0.56, 1.00], rtol=0.1)
    # The lag law V / (|margin| R) for slow beacons.
    np.testing.assert_allclose(got[:2], np.array(speeds[:2]) / 0.41, rtol=0.1)


def test_the_unit_formation_loses_the_beacon_between_031_and_032(unit):
    """Bisection on the beacon speed: the threshold lies in [0.31, 0.32] (a third of nu = 1)."""
    lo, hi = 0.25, 0.40
    assert _unit_error(unit, lo) < LOST < _unit_error(unit, hi)
    evaluations = 0
    while hi - lo > 2e-3:
        mid = 0.5 * (lo + hi)
        if _unit_error(unit, mid) > LOST:
            hi = mid
        else:
            lo = mid
        evaluations += 1
    assert evaluations == 7
    assert 0.31 <= lo < hi <= 0.32, (lo, hi)
    assert _unit_error(unit, 0.32) > 30.0  # the error jumps to more than 30 R


def test_station_keeping_within_ten_percent_up_to_four_percent_of_the_speed(unit, arena):
    """The 10% band is left near V = 0.04 nu, for both designs."""
    assert _unit_error(unit, 0.035) < 0.1 < _unit_error(unit, 0.045)
    nu = arena.params.speed_common
    assert _arena_error(arena, 0.035 * nu) < 0.1 < _arena_error(arena, 0.045 * nu)


def test_the_robotarium_design_follows_and_loses_the_beacon_as_documented(arena):
    """8% at 3 mm/s, 12% at 4.5 mm/s; lost between 32 and 33 mm/s (V / nu = 0.36)."""
    got = [_arena_error(arena, v) for v in (0.003, 0.0045)]
    np.testing.assert_allclose(got, [0.08, 0.12], rtol=0.1)
    assert _arena_error(arena, 0.032) < LOST < _arena_error(arena, 0.033)
    assert 0.0325 / arena.params.speed_common == pytest.approx(0.36, abs=5e-3)


def test_a_jump_is_recovered_at_the_formations_decay_rate(unit):
    """A jump of 0.3 R: the radius error then decays like exp(margin t)."""
    motion = BeaconMotion(jump=(0.3, 0.0), jump_time=100.0)
    run = simulate_robots(unit.params, unit.initial_state(perturbation=0.05, seed=1), 150.0,
                          period=0.05, disturbances=Disturbances(beacon=motion))  # fmt: skip
    rel = np.abs(run.beacon_distances() / unit.radius - 1).max(axis=1)
    before = (run.times > 90.0) & (run.times < 100.0)
    assert rel[before].max() < 1e-6 and rel[np.searchsorted(run.times, 100.1)] > 0.1
    fit = (run.times >= 110.0) & (run.times <= 130.0)
    rate = np.polyfit(run.times[fit], np.log(rel[fit]), 1)[0]
    assert 0.7 < rate / unit.margin < 1.3, (rate, unit.margin)
    assert rel[-1] < 1e-4


# -- the robustness table: examples/robotarium.toml, 180 s, last 30 s ---------------------------


def _arena_runs(scenario, make, levels):
    """RMS radius error, RMS spacing error and share of limited robot-steps at each level."""
    base = Disturbances.from_mapping(scenario.robustness)
    seed = scenario.robustness["seed"]
    p, s0 = scenario.params, scenario.initial.state
    spacing = 2 * np.pi / p.n  # m = 1: neighbours a fifth of a turn apart
    out = []
    for level in levels:
        dist, period = make(base, level)
        run = simulate_robots(p, s0, 180.0, period=period, disturbances=dist, seed=seed)
        assert run.success, run.message
        late = run.times >= 150.0 - 1e-9
        pos = run.poses[late, :, :2] - p.beacon
        rel = np.hypot(pos[..., 0], pos[..., 1]) / 0.5 - 1
        phi = np.arctan2(pos[..., 1], pos[..., 0])
        gap = wrap_angle(np.roll(phi, -1, axis=1) - phi)
        gap_error = wrap_angle(gap - np.sign(np.median(gap)) * spacing)
        out.append((np.sqrt(np.mean(rel**2)), np.sqrt(np.mean(gap_error**2)),
                    run.stats.fraction))  # fmt: skip
    return np.array(out).T


T_ARENA = 0.033
ROWS = {
    "noise": (lambda b, x: (b.replace(noise=x, los_filter=0.0), T_ARENA),
              [0.01, 0.02, 0.04, 0.08], ["0.03%", "0.07%", "4.0%", "46%"]),
    "noise_filtered": (lambda b, x: (b.replace(noise=x, los_filter=0.3), T_ARENA),
                       [0.01, 0.02, 0.04, 0.08], ["0.03%", "0.07%", "0.17%", "0.47%"]),
    "delay": (lambda b, x: (b.replace(delay=x), T_ARENA),
              [0.5, 1.0, 2.0, 4.0], ["0.01%", "0.01%", "0.03%", "41%"]),
    "speed_spread": (lambda b, x: (b.replace(speed_spread=x), T_ARENA),
                     [0.02, 0.05, 0.1], ["0.9%", "2.3%", "4.7%"]),
}  # fmt: skip


@pytest.mark.parametrize("row", list(ROWS))
def test_the_robustness_table(arena, row):
    """Each row of the table, to within one unit of the last digit it prints."""
    make, levels, printed = ROWS[row]
    radius, spacing, limited = _arena_runs(arena, make, levels)
    stated = np.array([float(x.rstrip("%")) / 100 for x in printed])
    unit = np.array([10.0 ** -len((x.rstrip("%") + ".").split(".")[1]) / 100 for x in printed])
    assert np.all(np.abs(radius - stated) <= unit), (radius, printed)
    if row == "noise":
        assert abs(limited[-1] - 0.28) <= 0.01  # limits active 28% at 0.08
    if row == "speed_spread":
        np.testing.assert_allclose(spacing, [0.04, 0.10, 0.23], atol=0.01)


def test_the_sample_period_row(arena):
    """Periods of 0.5-4 s leave the radius within 0.05%: the orbit turns only 0.18 rad/s."""
    assert arena.params.speed_common / 0.5 == pytest.approx(0.18, abs=5e-3)
    radius, _, _ = _arena_runs(arena, lambda b, x: (b, x), [0.5, 1.0, 2.0, 4.0])
    assert np.all(radius < 0.0005), radius
    assert radius[-1] > 0.0001  # not trivially zero: the hold is felt
