"""Sampled robots against the continuous law: exact arcs, first-order convergence in the period."""

from __future__ import annotations

import numpy as np
import pytest

from beaconpursuit import InvalidParameterError, PursuitParams, simulate
from beaconpursuit._types import wrap_angle
from beaconpursuit.robots import (
    ActuatorLimits,
    BeaconMotion,
    Disturbances,
    arc_step,
    simulate_robots,
)
from beaconpursuit.robots import unicycle as _unicycle
from beaconpursuit.theory.design import design_orbit


@pytest.fixture(scope="module")
def design():
    return design_orbit(4, 2.0, lam=0.5)


def test_arc_step_is_the_exact_unicycle_motion():
    rng = np.random.default_rng(4)
    poses = rng.normal(size=(6, 3))
    v = rng.uniform(0.1, 2.0, 6)
    w = np.array([0.0, 1e-9, -0.7, 2.0, 5.0, -3.0])
    tau = 0.37
    out = arc_step(poses, v, w, tau)
    # RK4 with a tiny step on (x', y', h') = (v cos h, v sin h, w).
    ref = poses.copy()
    steps = 2000
    h = tau / steps

    def f(s):
        return np.stack([v * np.cos(s[:, 2]), v * np.sin(s[:, 2]), w], axis=1)

    for _ in range(steps):
        k1 = f(ref)
        k2 = f(ref + h / 2 * k1)
        k3 = f(ref + h / 2 * k2)
        k4 = f(ref + h * k3)
        ref = ref + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(out, ref, atol=1e-12)
    # Two half arcs are one arc (the hold is exact, not a one-step method).
    np.testing.assert_allclose(
        arc_step(arc_step(poses, v, w, tau / 2), v, w, tau / 2), out, atol=1e-14
    )


def test_discrete_controller_converges_to_the_continuous_law_at_first_order(design):
    """Zero-order hold plus a backward-difference line-of-sight rate: error ~ C T."""
    p = design.params
    s0 = design.initial_state(perturbation=0.2, seed=1)
    t_end = 4.0
    ref = simulate(p, s0, t_end, method="rk4", dt=1e-3)
    periods = np.array([0.04, 0.02, 0.01, 0.005])
    errors = []
    for T in periods:
        run = simulate_robots(p, s0, t_end, period=T)
        assert run.success and run.t_final == pytest.approx(t_end)
        errors.append(np.abs(run.poses[-1, :, :2] - ref.final_state[:, :2]).max())
    order = np.polyfit(np.log(periods), np.log(errors), 1)[0]
    # docs/robots.md: 0.0170, 0.0085, 0.0043, 0.0021; fitted order 0.997 (to the last digit)
    np.testing.assert_allclose(errors, [0.0170, 0.0085, 0.0043, 0.0021], rtol=0, atol=1e-4)
    assert order == pytest.approx(0.997, abs=1e-3), (order, errors)


def test_sampled_robots_settle_on_the_designed_radius(design):
    p = design.params
    run = simulate_robots(p, design.initial_state(perturbation=0.1, seed=2), 150.0, period=0.02,
                          record_every=50)  # fmt: skip
    rho = run.beacon_distances()[-1]
    np.testing.assert_allclose(rho, design.radius, rtol=2e-3)
    assert len(run.times) == 151 and run.times[-1] == pytest.approx(150.0)


def test_limits_are_respected_and_counted(design):
    p = design.params
    lim = ActuatorLimits(max_speed=2.0, max_wheel_speed=12.0, wheel_radius=0.1, axle_length=0.4)
    run = simulate_robots(p, design.initial_state(perturbation=0.4, seed=3), 20.0, period=0.01,
                          disturbances=Disturbances(limits=lim))  # fmt: skip
    assert run.success
    left, right = lim.wheel_speeds(run.v, run.omega)
    assert max(np.abs(left).max(), np.abs(right).max()) <= 12.0 * (1 + 1e-12)
    assert run.stats.steps == 2000 and run.stats.first_saturated
    assert 0 < run.stats.fraction < 1 and run.stats.min_scale.min() < 1
    assert run.to_dict()["saturation"]["steps"] == 2000


def _seen_poses(monkeypatch, *args, **kwargs):
    """Run simulate_robots and return it with the poses its controller sensed at each sample."""
    seen = []
    real = _unicycle.body_bearings

    def spy(poses, beacon):
        seen.append(np.array(poses, copy=True))
        return real(poses, beacon)

    monkeypatch.setattr(_unicycle, "body_bearings", spy)
    run = simulate_robots(*args, **kwargs)
    monkeypatch.undo()
    return run, np.array(seen)


def test_a_delay_of_whole_periods_shifts_the_samples(design, monkeypatch):
    """A delay of k periods feeds the controller the poses of k samples ago, exactly."""
    p = design.params
    s0 = design.initial_state(perturbation=0.1, seed=5)
    T, k = 0.01, 5
    run, seen = _seen_poses(monkeypatch, p, s0, 3.0, period=T,
                            disturbances=Disturbances(delay=k * T))  # fmt: skip
    assert run.success and len(seen) == len(run.times) - 1 == 300
    true = run.poses  # every sample (record_every=1), headings wrapped
    sensed = seen.copy()
    sensed[..., 2] = wrap_angle(sensed[..., 2])
    # Before t = delay the robots see where they started; from then on step j sees step j - k.
    np.testing.assert_array_equal(sensed[:k], np.broadcast_to(true[0], sensed[:k].shape))
    np.testing.assert_allclose(sensed[k:], true[: len(seen) - k], rtol=0, atol=1e-15)
    # It is a shift, not the undelayed world: the controller's view lags the robots.
    assert np.abs(sensed[k:] - true[k : len(seen)]).max() > 1e-3


def test_a_fractional_delay_sees_the_exact_arc_between_samples(design, monkeypatch):
    """A delay of 3.3 periods: the pose 0.7 T after sample j - 4, on the held arc."""
    p = design.params
    s0 = design.initial_state(perturbation=0.1, seed=5)
    T, delay = 0.01, 0.033
    run, seen = _seen_poses(monkeypatch, p, s0, 3.0, period=T,
                            disturbances=Disturbances(delay=delay))  # fmt: skip
    assert run.success and len(seen) == 300
    j = np.arange(4, len(seen))
    tau = j * T - delay - (j - 4) * T  # 0.7 T, up to rounding
    assert np.allclose(tau, 0.7 * T, rtol=0, atol=1e-12)
    expect = np.array([arc_step(run.poses[i - 4], run.v[i - 4], run.omega[i - 4], t)
                       for i, t in zip(j, tau, strict=True)])  # fmt: skip
    got = seen[4:].copy()
    dh = wrap_angle(got[..., 2] - expect[..., 2])
    np.testing.assert_allclose(got[..., :2], expect[..., :2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(dh, 0.0, atol=1e-12)
    # Before the delay has passed, the start is seen.
    np.testing.assert_array_equal(seen[:4], np.broadcast_to(s0, seen[:4].shape))
    # The sampled run still settles near the designed radius with this delay.
    long = simulate_robots(p, s0, 30.0, period=T, disturbances=Disturbances(delay=delay))
    np.testing.assert_allclose(long.beacon_distances()[-1], design.radius, rtol=0.05)


def test_moving_beacon_is_recorded_and_speeds_can_differ(design):
    p = design.params
    motion = BeaconMotion(velocity=(0.05, 0.0))
    dist = Disturbances(beacon=motion, speeds=[1.0, 1.05, 0.95, 1.0])
    run = simulate_robots(p, design.initial_state(seed=6), 10.0, period=0.05, disturbances=dist)
    np.testing.assert_allclose(run.beacon[-1], p.beacon + np.array([0.5, 0.0]))
    np.testing.assert_allclose(run.params.speed, [1.0, 1.05, 0.95, 1.0])
    np.testing.assert_allclose(run.v[0], [1.0, 1.05, 0.95, 1.0])


def test_collision_is_a_status_not_an_error():
    p = PursuitParams.from_common(2, lam=0.5, mu=1.0, alpha0=0.0, alpha=0.0)
    s0 = np.array([[1.0, 0.0, np.pi], [-1.0, 0.0, 0.0]])  # head-on along the x axis
    run = simulate_robots(p, s0, 5.0, period=0.01, collision_distance=0.5)
    assert run.status == "collision" and "robot-" in run.message
    assert run.t_final < 5.0 and not run.success


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"period": 0.0}, "`period` must be finite and > 0"),
        ({"duration": -1.0}, "`duration` must be finite and > 0"),
        ({"record_every": 0}, "`record_every` must be an integer >= 1"),
        ({"collision_pairs": "some"}, r"`collision_pairs` must be one of \['pursuit', 'all'\]"),
    ],
)
def test_bad_run_arguments(design, kwargs, match):
    args = {"duration": 1.0, "period": 0.1, **kwargs}
    duration = args.pop("duration")
    with pytest.raises(InvalidParameterError, match=match):
        simulate_robots(design.params, design.initial_state(), duration, **args)
