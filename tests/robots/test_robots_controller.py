"""The deployable controller: sensed-bearing form = pose form, limits that keep the curvature."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from beaconpursuit import InvalidParameterError, PursuitParams, ShapeError, shape_from_state
from beaconpursuit.robots import (
    ActuatorLimits,
    BeaconController,
    SaturationStats,
    sense_bearings,
    steering_from_bearings,
    steering_from_poses,
    unicycle_commands,
)
from sampling import random_params, random_states


@seed(3)
@settings(max_examples=60, deadline=None)
@given(n=st.integers(2, 10), key=st.integers(0, 2**32 - 1))
def test_sensed_bearing_form_equals_pose_form(n, key):
    """Bearings + line-of-sight rate (no range) give `u_i_top_level` exactly."""
    rng = np.random.default_rng(key)
    p = random_params(rng, n)
    poses = random_states(rng, (), n)
    u_sensed = steering_from_bearings(sense_bearings(poses, p), p)
    np.testing.assert_allclose(u_sensed, steering_from_poses(poses, p), rtol=1e-10, atol=1e-10)


def test_sensed_form_with_a_moved_beacon():
    rng = np.random.default_rng(8)
    p = random_params(rng, 5)
    poses = random_states(rng, (), 5)
    b = np.array([0.7, -1.3])
    u1 = steering_from_bearings(sense_bearings(poses, p, beacon=b), p)
    np.testing.assert_allclose(u1, steering_from_poses(poses, p.replace(beacon=b)), atol=1e-12)
    np.testing.assert_allclose(u1, steering_from_poses(poses, p, beacon=b), atol=1e-12)


def test_bearings_are_the_shape_variables_and_the_rate_is_the_remark():
    """kappa_i, kappa_ib of `Scalar_Shape_DEFN`; the rate is the remark's (u_i_shape) times nu_i."""
    rng = np.random.default_rng(2)
    p = random_params(rng, 6)
    poses = random_states(rng, (), 6)
    b = sense_bearings(poses, p)
    sh = shape_from_state(poses, p.beacon)
    np.testing.assert_allclose(np.exp(1j * b.neighbour), np.exp(1j * sh[:, 1]), atol=1e-12)
    np.testing.assert_allclose(np.exp(1j * b.beacon), np.exp(1j * sh[:, 4]), atol=1e-12)
    nu = p.speed
    remark = (nu * np.sin(sh[:, 1]) + np.roll(nu, -1) * np.sin(np.roll(sh[:, 2], -1))) / sh[:, 0]
    np.testing.assert_allclose(b.los_rate, remark, rtol=1e-10, atol=1e-12)
    # The rate by finite differences of the line-of-sight angle along the motion.
    eps = 1e-6
    vel = np.stack([nu * np.cos(poses[:, 2]), nu * np.sin(poses[:, 2])], axis=1)

    def psi(q):
        d = np.roll(q, -1, axis=0) - q
        return np.arctan2(d[:, 1], d[:, 0])

    fd = np.angle(np.exp(1j * (psi(poses[:, :2] + eps * vel) - psi(poses[:, :2] - eps * vel))))
    np.testing.assert_allclose(b.los_rate, fd / (2 * eps), rtol=1e-6, atol=1e-6)


def test_commands_are_speed_and_speed_times_curvature():
    p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.2, speed=0.25)
    c = unicycle_commands([1.0, -2.0, 0.0], p)
    np.testing.assert_array_equal(c.v, 0.25)
    np.testing.assert_allclose(c.omega, [0.25, -0.5, 0.0])
    assert c.dxu.shape == (2, 3) and c.saturation is None
    with pytest.raises(ShapeError, match="`u` must have shape"):
        unicycle_commands([1.0, 2.0], p)


# -- actuator limits -----------------------------------------------------------------------------

LIMITS = st.builds(
    ActuatorLimits,
    max_speed=st.one_of(st.none(), st.floats(0.05, 2.0)),
    max_turn_rate=st.one_of(st.none(), st.floats(0.1, 10.0)),
    max_wheel_speed=st.floats(1.0, 50.0),
    wheel_radius=st.floats(0.01, 0.1),
    axle_length=st.floats(0.05, 0.5),
)
COMMANDS = st.tuples(st.floats(-3.0, 3.0), st.floats(-30.0, 30.0))


@seed(5)
@settings(max_examples=200, deadline=None)
@given(lim=LIMITS, cmds=st.lists(COMMANDS, min_size=1, max_size=6))
def test_saturation_never_exceeds_a_limit_and_keeps_the_curvature(lim, cmds):
    v, w = (np.array(c, dtype=float) for c in zip(*cmds, strict=True))
    s = lim.saturate(v, w)
    left, right = lim.wheel_speeds(s.v, s.omega)
    slack = 1 + 1e-12
    assert np.all(np.abs(left) <= lim.max_wheel_speed * slack)
    assert np.all(np.abs(right) <= lim.max_wheel_speed * slack)
    if lim.max_speed is not None:
        assert np.all(np.abs(s.v) <= lim.max_speed * slack)
    if lim.max_turn_rate is not None:
        assert np.all(np.abs(s.omega) <= lim.max_turn_rate * slack)
    # One common factor: the curvature omega / v is kept exactly (min_speed = 0).
    assert np.all((s.scale > 0) & (s.scale <= 1))
    np.testing.assert_allclose(s.v, s.scale * v, rtol=1e-15, atol=0)
    np.testing.assert_allclose(s.omega, s.scale * w, rtol=1e-15, atol=0)
    assert s.curvature_kept.all()
    # Commands within the limits pass unchanged, and a limited one touches a limit.
    np.testing.assert_array_equal(s.saturated, s.scale < 1 - 1e-12)
    inside = ~s.saturated
    np.testing.assert_array_equal(s.v[inside], v[inside])
    if s.saturated.any():
        tight = np.abs(np.abs(left) - lim.max_wheel_speed) < 1e-9 * lim.max_wheel_speed
        tight |= np.abs(np.abs(right) - lim.max_wheel_speed) < 1e-9 * lim.max_wheel_speed
        for cap, val in ((lim.max_speed, s.v), (lim.max_turn_rate, s.omega)):
            if cap is not None:
                tight |= np.abs(np.abs(val) - cap) < 1e-9 * cap
        assert tight[s.saturated].all()


@seed(6)
@settings(max_examples=150, deadline=None)
@given(
    vmin=st.floats(0.01, 0.15),
    v=st.floats(0.0, 0.3),
    w=st.floats(-20.0, 20.0),
)
def test_min_speed_keeps_moving_and_still_respects_the_wheels(vmin, v, w):
    lim = ActuatorLimits.robotarium(min_speed=vmin)
    s = lim.saturate(np.array([v]), np.array([w]))
    left, right = lim.wheel_speeds(s.v, s.omega)
    assert max(abs(left[0]), abs(right[0])) <= lim.max_wheel_speed * (1 + 1e-12)
    assert abs(s.v[0]) >= min(v, vmin) * (1 - 1e-12)
    plain = ActuatorLimits.robotarium().saturate(np.array([v]), np.array([w]))
    if plain.v[0] >= min(v, vmin):  # scaling alone reaches the limits: curvature kept
        assert s.curvature_kept[0]
        np.testing.assert_allclose([s.v[0], s.omega[0]], [plain.v[0], plain.omega[0]])
    elif not s.curvature_kept[0]:
        assert abs(s.omega[0]) < abs(w)


def test_robotarium_limits_and_the_clip_they_prevent():
    lim = ActuatorLimits.robotarium()
    assert lim.speed_limit == pytest.approx(0.2)
    assert float(lim.turn_rate_limit(0.0)) == pytest.approx(2 * 0.2 / 0.11)
    v, w = np.array([0.18]), np.array([2.0])
    s = lim.saturate(v, w)
    assert s.saturated[0] and s.omega[0] / s.v[0] == pytest.approx(w[0] / v[0], rel=1e-14)
    # Clipping each wheel separately, as the Robotarium does, bends the curvature instead.
    left, right = lim.wheel_speeds(v, w)
    lc, rc = np.clip(left, -12.5, 12.5), np.clip(right, -12.5, 12.5)
    v_c, w_c = 0.016 * (lc + rc) / 2, 0.016 * (rc - lc) / 0.11
    assert abs(w_c[0] / v_c[0] - w[0] / v[0]) > 1.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"max_speed": 0.0}, "`max_speed` must be finite and > 0"),
        ({"max_turn_rate": -1.0}, "`max_turn_rate` must be finite and > 0"),
        ({"max_wheel_speed": 10.0}, "needs `wheel_radius` and `axle_length`"),
        ({"max_speed": 0.2, "min_speed": 0.3}, "`min_speed` = 0.3 must be below"),
        ({"min_speed": -1.0}, "`min_speed` must be finite and >= 0"),
        ({"wheel_radius": "x"}, "`wheel_radius` must be a real number or None, got 'x'"),
    ],
)
def test_bad_limits_name_the_argument(kwargs, match):
    with pytest.raises(InvalidParameterError, match=match):
        ActuatorLimits(**kwargs)


def test_saturation_stats_count_what_happened():
    lim = ActuatorLimits(max_speed=1.0, max_turn_rate=1.0)
    stats = SaturationStats.empty(2)
    stats = stats.add(lim.saturate(np.array([0.5, 2.0]), np.array([0.1, 0.0])))
    stats = stats.add(lim.saturate(np.array([0.5, 0.5]), np.array([4.0, 0.0])))
    assert stats.steps == 2
    assert stats.saturated_steps.tolist() == [1, 1]
    np.testing.assert_allclose(stats.min_scale, [0.25, 0.5])
    assert stats.fraction == 0.5 and stats.first_saturated
    assert stats.to_dict()["saturated_steps"] == [1, 1]
    assert "50.0%" in stats.summary()


# -- the sampled controller ----------------------------------------------------------------------


def test_sampled_controller_estimates_the_rate_from_successive_bearings():
    """On the circling equilibrium every bearing is constant and the line of sight turns at the
    orbit rate nu / R: two samples recover it, and the law's curvature is 1 / R."""
    from beaconpursuit.theory.design import design_orbit

    d = design_orbit(5, 2.0, lam=0.5)
    p = d.params
    state = d.equilibrium.place(p.beacon)
    T = 0.01
    ctl = BeaconController(p, T)
    mem = ctl.start()
    omega = d.turn_rate  # nu / R
    for _ in range(3):
        kappa = sense_bearings(state, p)
        cmd, mem = ctl.step(mem, kappa.neighbour, kappa.beacon, turned=omega * T)
        # Rotate the whole formation about the beacon by the orbit angle (a relative equilibrium).
        c, s = np.cos(omega * T), np.sin(omega * T)
        xy = state[:, :2] @ np.array([[c, s], [-s, c]])
        state = np.column_stack([xy, state[:, 2] + omega * T])
    np.testing.assert_allclose(mem.los_rate, omega, rtol=1e-12)
    np.testing.assert_allclose(cmd.u, 1.0 / d.radius, rtol=1e-9)
    np.testing.assert_allclose(cmd.omega, omega, rtol=1e-9)


def test_controller_filter_and_default_turn():
    p = PursuitParams.from_common(2, lam=0.5, mu=1.0, alpha0=0.0, alpha=0.0)
    ctl = BeaconController(p, 0.1, los_filter=0.9)
    mem = ctl.start(los_rate=[1.0, 1.0])
    k = np.array([0.0, 0.0])
    _, mem = ctl.step(mem, k, k)
    assert mem.neighbour is not None and np.allclose(mem.los_rate, 1.0)  # first sample: no estimate
    omega0 = mem.omega.copy()
    _, mem = ctl.step(mem, k + 0.1, k)  # raw (0.1 + omega0 T) / T, low-passed with gain T/(tau+T)
    raw = (0.1 + omega0 * 0.1) / 0.1
    np.testing.assert_allclose(mem.los_rate, 1.0 + 0.1 * (raw - 1.0), rtol=1e-14)
    with pytest.raises(InvalidParameterError, match="`period` must be finite and > 0"):
        BeaconController(p, 0.0)
    with pytest.raises(InvalidParameterError, match="`los_filter` must be finite and >= 0"):
        BeaconController(p, 0.1, los_filter=-1)
    with pytest.raises(ShapeError, match="`neighbour` must have shape"):
        ctl.step(mem, [0.0, 0.0, 0.0], k)
