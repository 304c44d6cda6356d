"""simulate(..., events=...): solve_ivp's events, checked against scipy's own event location."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from tests import reference

from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.events import collision, radius_band, settled
from beaconpursuit.simulation.initial import random_state, ring_state
from beaconpursuit.simulation.simulate import simulate

FIG2_ALPHA = np.array([np.pi / 6] * 3 + [np.pi / 7] * 3 + [np.pi / 8] * 4)


def fig2_params() -> PursuitParams:
    return PursuitParams.from_common(10, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=FIG2_ALPHA)


def y0() -> np.ndarray:
    return random_state(10, seed=0, radius=3.0)


def scipy_events(p, state0, t1, events):
    """The same events found by solve_ivp itself: DOP853 at rtol = atol = 1e-12 on the
    plain-numpy field of tests/reference.py, with the events on the flat state."""
    bp = reference.BatchParams.of(p, 1)

    def fun(t, y):
        return reference.field(y.reshape(1, p.n, 3), bp).ravel()

    flat = []
    for g in events:

        def h(t, y, g=g):
            return g(t, y.reshape(p.n, 3))

        h.terminal = getattr(g, "terminal", False)
        h.direction = getattr(g, "direction", 0.0)
        flat.append(h)
    sol = solve_ivp(fun, (0.0, t1), state0.ravel(), method="DOP853", rtol=1e-12, atol=1e-12,
                    events=flat)  # fmt: skip
    assert sol.status >= 0
    return sol


def beacon_distance_of_agent0(p, r):
    def g(t, state):
        return float(np.hypot(*(state[0, :2] - p.beacon)) - r)

    return g


@pytest.mark.parametrize("method", ["rk4", "dopri5", "DOP853"])
def test_event_times_agree_with_scipy_solve_ivp(method):
    p = fig2_params()
    g = beacon_distance_of_agent0(p, 1.0)
    down = beacon_distance_of_agent0(p, 0.95)
    down.direction = -1
    tr = simulate(p, y0(), 30.0, method=method, dt=0.01, save_every=10, events=[g, down])
    ref = scipy_events(p, y0(), 30.0, [g, down])
    for k in range(2):
        assert tr.t_events[k].size == ref.t_events[k].size >= 2
        # rk4 at dt = 0.01 carries its own O(dt^4) error into the re-integration's start
        np.testing.assert_allclose(tr.t_events[k], ref.t_events[k], atol=1e-6)
        np.testing.assert_allclose(tr.y_events[k], ref.y_events[k].reshape(-1, p.n, 3), atol=1e-6)
        for t, y in zip(tr.t_events[k], tr.y_events[k], strict=True):
            assert abs([g, down][k](t, y)) < 1e-9  # located on the zero itself
    # the frames asked for, not the finer ones the events were searched on
    np.testing.assert_allclose(tr.times, np.arange(301) * 0.1, atol=1e-12)


def test_built_in_band_event_matches_scipy():
    p = fig2_params()
    band = radius_band(0.8, 0.9)
    g = band.make(p)
    tr = simulate(p, y0(), 60.0, method="DOP853", dt=0.01, save_every=50, events=[band])
    g.direction = -1
    ref = scipy_events(p, y0(), 60.0, [g])
    assert tr.t_events[0].size == ref.t_events[0].size >= 1
    np.testing.assert_allclose(tr.t_events[0], ref.t_events[0], atol=1e-7)
    rho = np.hypot(*(tr.y_events[0][0][:, :2] - p.beacon).T)
    assert rho.min() >= 0.8 - 1e-9 and rho.max() <= 0.9 + 1e-9


def test_a_terminal_event_stops_the_run_where_scipy_stops():
    p = fig2_params()
    ev = settled(1e-2, terminal=True)
    tr = simulate(p, y0(), 200.0, dt=0.01, save_every=10, events=[ev])
    g = ev.make(p)
    g.terminal, g.direction = True, -1
    ref = scipy_events(p, y0(), 200.0, [g])
    assert ref.status == 1
    assert tr.status == "event" and tr.success
    assert tr.t_final == pytest.approx(float(ref.t_events[0][0]), abs=1e-6)
    np.testing.assert_array_equal(tr.final_state, tr.y_events[0][0])
    assert np.all(np.diff(tr.times) > 0) and "terminal event" in tr.message
    assert abs(g(tr.t_final, tr.final_state)) < 1e-9


def test_terminal_count_and_direction_as_in_solve_ivp():
    p = fig2_params()
    g = beacon_distance_of_agent0(p, 1.0)
    g.terminal = 3
    tr = simulate(p, y0(), 30.0, method="dopri5", events=[g])
    free = simulate(p, y0(), 30.0, method="dopri5", events=[beacon_distance_of_agent0(p, 1.0)])
    assert tr.t_events[0].size == 3
    np.testing.assert_allclose(tr.t_events[0], free.t_events[0][:3], atol=1e-9)
    assert tr.t_final == tr.t_events[0][2]
    up = beacon_distance_of_agent0(p, 1.0)
    up.direction = 1
    rising = simulate(p, y0(), 30.0, method="dopri5", events=[up]).t_events[0]
    np.testing.assert_allclose(rising, free.t_events[0][1::2], atol=1e-9)  # it starts outside


def test_the_collision_event_is_the_runs_own_stop():
    p = PursuitParams(n=2, lam=0.1, mu=1.0, mu_b=1.0, alpha=0.0, alpha_b=np.pi / 2,
                      beacon=(0.0, 10.0))  # fmt: skip
    head_on = np.array([[-0.1025, 0.0, 0.0], [0.1025, 0.0, np.pi]])
    tr = simulate(p, head_on, 1.0, method="dopri5", events=[collision()])
    assert tr.status == "collision"
    assert tr.t_events[0].tolist() == [tr.collision.time]
    np.testing.assert_array_equal(tr.y_events[0][0], tr.final_state)
    calm = simulate(fig2_params(), y0(), 1.0, events=[collision()])
    assert calm.t_events[0].size == 0 and calm.y_events[0].shape == (0, 10, 3)


def test_no_events_leaves_the_run_as_it_was():
    p = fig2_params()
    plain = simulate(p, y0(), 5.0, dt=0.01, save_every=10)
    with_events = simulate(p, y0(), 5.0, dt=0.01, save_every=10, events=[radius_band(0, 0.1)])
    np.testing.assert_array_equal(plain.states, with_events.states)
    np.testing.assert_array_equal(plain.times, with_events.times)
    assert plain.t_events == () and with_events.t_events[0].size == 0


def test_solve_ivp_aliases_t_and_y():
    p = fig2_params()
    tr = simulate(p, y0(), 1.0, dt=0.1)
    assert tr.t is tr.times
    assert tr.y.shape == (30, 11)
    np.testing.assert_array_equal(tr.y[:, 4], tr.states[4].ravel())
    np.testing.assert_array_equal(tr.y[3 * 2 + 2], tr.states[:, 2, 2])  # heading of agent 2
    with pytest.raises(ValueError, match="read-only"):
        tr.y[0, 0] = 1.0


@pytest.mark.parametrize(
    ("events", "pattern"),
    [(3, "callable"), ([3], r"`events\[0\]` must be callable"), ("x", "sequence")],
)
def test_bad_events_name_the_rule(events, pattern):
    with pytest.raises(InvalidParameterError, match=pattern):
        simulate(fig2_params(), y0(), 1.0, events=events)


def test_bad_event_attributes_name_the_rule():
    def g(t, s):
        return 1.0

    g.terminal = -1
    with pytest.raises(InvalidParameterError, match=r"`events\[0\].terminal`"):
        simulate(fig2_params(), y0(), 1.0, events=[g])
    with pytest.raises(InvalidParameterError, match="`r_max`"):
        radius_band(1.0, 0.5)
    with pytest.raises(TypeError, match="needs the run's parameters"):
        settled()(0.0, ring_state(3, 1.0))


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: radius_band(-1.0, 2.0), "`r_min` must be finite and >= 0, got -1.0"),
        (lambda: radius_band(1.2345, 1.234), "`r_max` must be finite and > 1.2345, got 1.234"),
        (lambda: radius_band(0.5, float("inf")), "`r_max` must be finite, got inf"),
        (lambda: radius_band(True, 2.0), "`r_min` must be a real number, got True"),
        (lambda: settled(0.0), "`tol` must be finite and > 0, got 0.0"),
    ],
)
def test_event_arguments_are_checked_by_the_rules_of_checks(make, message):
    with pytest.raises(InvalidParameterError) as err:
        make()
    assert str(err.value) == message
