"""The Robotarium adapter: a fake simulator with the 2026 API, and the PyPI simulator if present."""

from __future__ import annotations

import contextlib
import io
import math

import numpy as np
import pytest

from beaconpursuit import InfeasibleDesignError, InvalidParameterError, PursuitParams, ShapeError
from beaconpursuit.robots import (
    ROBOTARIUM,
    ActuatorLimits,
    RobotariumAdapter,
    arc_step,
    design_for_robotarium,
    fit_to_arena,
    make_robotarium,
    run_robotarium,
)
from optional import require_module


class FakeRobotarium:
    """The 2026 (v2.x) API: poses 3 x N, dxu 2 x N, step(), debug(); GRITSBot constants.

    Like the real simulator it converts (v, omega) to wheel speeds, clips each wheel separately
    (which bends the curvature) and counts what went wrong: wheel-limit hits, collisions
    (centres within a robot diameter), robots outside the arena. It moves the robots on exact
    arcs for one time step.
    """

    time_step = 0.033
    wheel_radius = 0.016
    base_length = 0.11
    robot_diameter = 0.11
    max_linear_velocity = 0.2
    max_wheel_velocity = 12.5
    boundaries = (-1.6, -1.0, 3.2, 2.0)

    def __init__(
        self,
        number_of_robots=-1,
        show_figure=True,
        initial_conditions=None,
        sim_in_real_time=True,
        skip_initialization=False,
    ):
        assert isinstance(number_of_robots, int)
        assert initial_conditions.shape == (3, number_of_robots)
        self.number_of_robots = number_of_robots
        self.poses = np.array(initial_conditions, dtype=float)
        self.velocities = np.zeros((2, number_of_robots))
        self.errors = {"actuator": 0, "collision": 0, "boundary": 0}
        self.iterations = 0
        self.debugged = False
        self._poses_read = False

    def get_poses(self):
        assert not self._poses_read, "get_poses() twice without step()"
        self._poses_read = True
        return self.poses  # the real one hands out its own array

    def set_velocities(self, ids, velocities):
        r, L = self.wheel_radius, self.base_length
        v, w = velocities[0], velocities[1]
        left, right = (v - w * L / 2) / r, (v + w * L / 2) / r
        W = self.max_wheel_velocity
        if (np.abs(left) > W * (1 + 1e-9)).any() or (np.abs(right) > W * (1 + 1e-9)).any():
            self.errors["actuator"] += 1
        left, right = np.clip(left, -W, W), np.clip(right, -W, W)
        self.velocities[0, ids] = r * (left + right) / 2
        self.velocities[1, ids] = r * (right - left) / L

    def step(self):
        assert self._poses_read, "step() without get_poses()"
        self._poses_read = False
        self.iterations += 1
        p = self.poses
        x0, y0, w, h = self.boundaries
        outside = (p[0] < x0) | (p[0] > x0 + w) | (p[1] < y0) | (p[1] > y0 + h)
        self.errors["boundary"] += int(outside.any())
        gaps = np.hypot(*(p[:2, :, None] - p[:2, None, :]))
        gaps[np.diag_indices(self.number_of_robots)] = np.inf
        self.errors["collision"] += int((gaps <= self.robot_diameter).any())
        new = arc_step(p.T, self.velocities[0], self.velocities[1], self.time_step).T
        new[2] = np.arctan2(np.sin(new[2]), np.cos(new[2]))
        self.poses[:] = new  # in place, as the real one does

    def debug(self):
        self.debugged = True


def _run(design, iterations, perturbation, seed, **adapter):
    start = design.initial_state(perturbation=perturbation, seed=seed)
    r = make_robotarium(FakeRobotarium, start.T)
    run = run_robotarium(r, RobotariumAdapter(design.params, **adapter), iterations)
    return r, run


# docs/robots.md, "The Robotarium": robots, headroom, speed (m/s), worst radius error over the
# last 30 s, share of robot-steps with a limit active, smallest scale factor.
ROBOTARIUM_TABLE = [(5, 0.5, 0.090, 0.0010, 0.0, 1.0), (4, 1.0, 0.180, 0.00001, 0.485, 0.90)]


@pytest.mark.parametrize(("n", "headroom", "speed", "error", "active", "scale"), ROBOTARIUM_TABLE)
def test_designed_formation_reaches_its_radius_as_documented(
    n, headroom, speed, error, active, scale
):
    """Robotarium step, speed and wheel limits, driven through the adapter (docs/robots.md)."""
    d = design_for_robotarium(n, headroom=headroom)
    assert d.params.speed_common == pytest.approx(speed, abs=5e-4)
    r, run = _run(d, 3637, perturbation=0.3, seed=7)  # 120 s, one testbed experiment
    assert run.times[-1] == pytest.approx(3637 * 0.033) and 120.0 <= run.times[-1] < 120.1
    late = run.times >= run.times[-1] - 30.0
    worst = float(np.abs(run.beacon_distances()[late] / d.radius - 1).max())
    assert error / 3 < worst < 3 * error, worst  # the documented magnitude (0.10%, 0.001%)
    assert r.debugged and r.iterations == 3637
    assert r.errors == {"actuator": 0, "collision": 0, "boundary": 0}
    # The adapter scaled before the simulator's clip: the wheels never hit their limit.
    lim = ActuatorLimits.robotarium()
    left, right = lim.wheel_speeds(run.dxu[:, 0], run.dxu[:, 1])
    wheel = np.maximum(np.abs(left), np.abs(right))  # (steps, robots)
    assert wheel.max() <= 12.5 * (1 + 1e-12)
    # Where the limits acted, counted from the commands sent (not the adapter's own count): a
    # scaled command sits on a limit, a wheel's or the top speed.
    limited = (wheel >= 12.5 * (1 - 1e-9)) | (np.abs(run.dxu[:, 0]) >= 0.2 * (1 - 1e-9))
    stats = run.stats
    assert stats.steps == 3637
    # 0% and 48.5% of robot-steps, by the adapter's count and by the commands'
    assert abs(stats.fraction - active) <= 0.02, stats.fraction
    assert abs(limited.mean() - active) <= 0.02, limited.mean()
    assert stats.min_scale.min() == pytest.approx(scale, abs=0.005)
    assert stats.curvature_lost_steps.sum() == 0


def test_the_adapter_prevents_the_simulator_from_bending_the_curvature():
    """Sent raw, a sharp turn is clipped wheel by wheel and its curvature changes; sent through
    the limits, the same curvature arrives."""
    r = FakeRobotarium(1, initial_conditions=np.zeros((3, 1)))
    raw = np.array([[0.15], [3.0]])
    r.set_velocities(np.arange(1), raw.copy())
    assert r.errors["actuator"] == 1
    assert abs(r.velocities[1, 0] / r.velocities[0, 0] - 20.0) > 1.0
    s = ROBOTARIUM.limits.saturate(raw[0], raw[1])
    r.set_velocities(np.arange(1), np.vstack([s.v, s.omega]))
    assert r.errors["actuator"] == 1  # no new hit
    assert r.velocities[1, 0] / r.velocities[0, 0] == pytest.approx(20.0, rel=1e-12)


def test_design_fits_the_arena_and_the_wheels():
    d = design_for_robotarium(6)
    assert d.radius == 0.5 and tuple(d.params.beacon) == ROBOTARIUM.center
    v = d.params.speed_common
    rim = 12.5 * 0.016
    assert v * (1 + 0.055 / d.radius) == pytest.approx(0.5 * rim)  # half the wheel speed on orbit
    assert d.report.verdict == "stable"
    with pytest.raises(InfeasibleDesignError, match="does not fit the arena"):
        design_for_robotarium(4, radius=1.2)
    with pytest.raises(InfeasibleDesignError, match="two robot diameters"):
        design_for_robotarium(20, radius=0.3)
    with pytest.raises(InvalidParameterError, match="`speed` must lie in"):
        design_for_robotarium(4, speed=0.25)
    with pytest.raises(InvalidParameterError, match="`headroom` must lie in"):
        design_for_robotarium(4, headroom=0.0)


def test_fit_to_arena_keeps_the_shape_parameters():
    p = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=2.0, alpha=-0.6, speed=1.0)
    d = fit_to_arena(p)
    q = d.params
    np.testing.assert_allclose([q.lam, q.alpha[0], q.alpha0], [0.5, -0.6, 2.0], rtol=1e-14)
    assert d.equilibrium.rho_b == pytest.approx(0.5)
    # The same a = cos alpha0 + (1/lam - 1) sin alpha*: mu scales with 1 / R.
    a = math.cos(2.0) + math.sin(d.m * math.pi / 5 + 0.6)
    assert q.mu_common == pytest.approx(1 / (a * 0.5))
    with pytest.raises(InvalidParameterError, match="must satisfy A1-A4"):
        fit_to_arena(p.replace(alpha=[0.1, 0.2, 0.3, 0.4, 0.5]))


def test_adapter_checks_the_layout():
    d = design_for_robotarium(3)
    ad = RobotariumAdapter(d.params)
    with pytest.raises(ShapeError, match=r"3 x N = \(3, 3\)"):
        ad.step(ad.start(), np.zeros((3, 3 + 1)))
    with pytest.raises(InvalidParameterError, match="`iterations` must be an integer >= 1"):
        run_robotarium(FakeRobotarium(3, initial_conditions=np.ones((3, 3))), ad, 0)


# -- the simulator on PyPI (robotarium-python-simulator 0.0.0), where installed --------------------


def _pypi_robotarium():
    return require_module(
        "rps.robotarium",
        "robotarium-python-simulator is not installed (pip install "
        "robotarium-python-simulator; it also needs cvxopt)",
    )


def test_the_robotarium_constants_are_the_pypi_simulators():
    """0.033 s; 0.2 m/s, wheels 12.5 rad/s, r = 0.016 m; axle 0.11 m where the PyPI has 0.105."""
    robotarium = _pypi_robotarium()
    start = np.array([[0.0, 0.5], [0.0, 0.0], [0.0, 0.0]])
    with contextlib.redirect_stdout(io.StringIO()):
        r = make_robotarium(robotarium.Robotarium, start)
    assert ROBOTARIUM.time_step == r.time_step == 0.033
    lim = ActuatorLimits.robotarium()
    assert lim.max_speed == r.max_linear_velocity == 0.2
    assert lim.wheel_radius == r.wheel_radius == 0.016
    assert lim.max_wheel_speed == pytest.approx(r.max_wheel_velocity)
    assert lim.max_wheel_speed == 12.5
    assert r.base_length == 0.105 and lim.axle_length == 0.11
    # The longer axle asks more of the wheels for the same turn: limits kept there hold on both.
    w = np.array([0.5, 1.0, 2.0])
    ours = np.abs(lim.wheel_speeds(np.full(3, 0.1), w)[1])
    pypi = np.abs((0.1 + w * r.base_length / 2) / r.wheel_radius)
    assert np.all(ours > pypi)
    x0, y0, width, height = r.boundaries
    assert ROBOTARIUM.arena == (x0, x0 + width, y0, y0 + height) == (-1.6, 1.6, -1.0, 1.0)
    # The default radius: 0.5 m, at most the room to the wall (for a robot's centre) less 0.25 m.
    room = 1.0 - r.robot_diameter / 2
    assert design_for_robotarium(4).radius == min(0.5, room - 0.25) == 0.5
    with pytest.raises(InfeasibleDesignError, match="does not fit the arena"):
        design_for_robotarium(4, radius=room + 1e-3)


def test_adapter_runs_on_the_pypi_simulator_without_errors():
    robotarium = _pypi_robotarium()
    d = design_for_robotarium(5)
    start = d.initial_state(perturbation=0.2, seed=3)
    r = make_robotarium(robotarium.Robotarium, start.T)
    assert not hasattr(r, "debug")  # the old API: call_at_scripts_end()
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        run = run_robotarium(r, RobotariumAdapter(d.params), 3637)
    text = out.getvalue()
    assert "No errors in your simulation!" in text, text
    rho = run.beacon_distances()
    assert np.abs(rho[-300:] / d.radius - 1).max() < 0.02
