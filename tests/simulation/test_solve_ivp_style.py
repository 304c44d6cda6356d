"""simulate() called as scipy.integrate.solve_ivp users call it: method names, t_eval, dt."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from tests import reference

from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.initial import random_state, ring_state
from beaconpursuit.simulation.integrate import METHODS, resolve_method
from beaconpursuit.simulation.simulate import simulate


def ring_params(n: int = 4) -> PursuitParams:
    return PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)


def reference_solution(p: PursuitParams, y0: np.ndarray, t_span, t_eval) -> np.ndarray:
    """The same run by scipy's DOP853 on the plain-numpy field of tests/reference.py,
    frames (T, n, 3)."""
    bp = reference.BatchParams.of(p, 1)

    def fun(t, y):
        return reference.field(y.reshape(1, p.n, 3), bp).ravel()

    sol = solve_ivp(fun, t_span, y0.ravel(), method="DOP853", t_eval=t_eval, rtol=1e-12,
                    atol=1e-12)  # fmt: skip
    assert sol.success
    return sol.y.T.reshape(-1, p.n, 3)


@pytest.mark.parametrize(
    ("name", "key"),
    [("RK45", "rk45"), ("DOP853", "dop853"), ("LSODA", "lsoda"), ("Radau", "radau"),
     ("BDF", "bdf"), ("RK23", "rk23"), ("RK4", "rk4"), ("Dopri5", "dopri5"),
     ("dop853", "dop853")],
)  # fmt: skip
def test_method_names_are_case_insensitive_and_take_scipys(name, key):
    assert resolve_method(name) == key
    assert key in METHODS


def test_an_unknown_method_lists_the_choices():
    with pytest.raises(InvalidParameterError, match=r"`method` must be one of rk4, dopri5, .*bdf"):
        simulate(ring_params(), ring_state(4, 1.0), 1.0, method="euler")
    with pytest.raises(InvalidParameterError, match="got 3"):
        resolve_method(3)


@pytest.mark.parametrize("method", ["RK45", "DOP853", "RK23", "LSODA", "Radau", "BDF", "dopri5"])
def test_every_adaptive_method_matches_scipy_on_the_reference_field(method):
    p, y0 = ring_params(), random_state(4, seed=3, radius=2.0)
    times = np.linspace(0.25, 2.0, 8)
    tr = simulate(p, y0, (0.0, 2.0), method=method, t_eval=times, rtol=1e-10, atol=1e-12)
    assert tr.success and tr.method == resolve_method(method)
    np.testing.assert_array_equal(tr.times, times)
    ref = reference_solution(p, y0, (0.0, 2.0), times)
    tol = 1e-5 if method in ("RK23", "LSODA", "BDF", "Radau") else 1e-7
    np.testing.assert_allclose(tr.states, ref, atol=tol)


@pytest.mark.parametrize("method", ["dopri5", "DOP853", "RK45"])
def test_t_eval_on_the_old_grid_gives_the_old_numbers(method):
    p, y0 = ring_params(), random_state(4, seed=1, radius=2.0)
    old = simulate(p, y0, 1.0, method=method, dt=0.1)
    new = simulate(p, y0, 1.0, method=method, t_eval=np.arange(11) * 0.1)
    np.testing.assert_array_equal(new.times, old.times)
    if method == "dopri5":  # the same compiled call at the same output times
        np.testing.assert_array_equal(new.states, old.states)
    else:  # solve_ivp with the same t_eval: the same steps
        np.testing.assert_allclose(new.states, old.states, rtol=0, atol=1e-12)


def test_adaptive_methods_take_any_span_without_dt():
    p, y0 = ring_params(), random_state(4, seed=2, radius=2.0)
    tr = simulate(p, y0, 1.005, method="dopri5", dt=0.1)  # rk4 refuses this span
    assert tr.success
    np.testing.assert_allclose(tr.times, np.append(np.arange(11) * 0.1, 1.005), atol=1e-15)
    ref = reference_solution(p, y0, (0.0, 1.005), tr.times)
    np.testing.assert_allclose(tr.states, ref, atol=1e-7)
    with pytest.raises(InvalidParameterError, match="whole number of steps"):
        simulate(p, y0, 1.005, dt=0.1)
    default = simulate(p, y0, 0.05, method="DOP853")  # no dt: the 0.01 grid
    np.testing.assert_allclose(default.times, np.arange(6) * 0.01, atol=1e-15)


def test_t_eval_starting_after_t0_leaves_out_the_initial_state():
    p, y0 = ring_params(), ring_state(4, 1.0)
    tr = simulate(p, y0, (1.0, 3.0), method="DOP853", t_eval=[2.0, 2.5])
    assert tr.times.tolist() == [2.0, 2.5]
    assert not np.allclose(tr.states[0], y0)


def test_rk4_t_eval_must_lie_on_the_step_grid():
    p, y0 = ring_params(), random_state(4, seed=4, radius=2.0)
    full = simulate(p, y0, 1.0, dt=0.05)
    picked = simulate(p, y0, 1.0, dt=0.05, t_eval=[0.0, 0.15, 0.6, 1.0])
    np.testing.assert_array_equal(picked.states, full.states[[0, 3, 12, 20]])
    assert picked.times.tolist() == [0.0, 0.15, 0.6, 1.0]
    with pytest.raises(InvalidParameterError, match=r"step grid .* t_eval\[1\] = 0.12"):
        simulate(p, y0, 1.0, dt=0.05, t_eval=[0.0, 0.12])


@pytest.mark.parametrize(
    ("t_eval", "pattern"),
    [([0.5, 0.2], "increasing"), ([0.5, 1.5], "within `t_span`"), ([[0.1]], "1-D"),
     ([], "non-empty"), (["a"], "array of times")],
)  # fmt: skip
def test_bad_t_eval_names_the_rule(t_eval, pattern):
    with pytest.raises(InvalidParameterError, match=pattern):
        simulate(ring_params(), ring_state(4, 1.0), 1.0, method="dopri5", t_eval=t_eval)


def test_t_eval_and_save_every_do_not_mix():
    with pytest.raises(InvalidParameterError, match="not both"):
        simulate(ring_params(), ring_state(4, 1.0), 1.0, t_eval=[0.5], save_every=2)


def test_simulate_batch_takes_method_names_in_any_case():
    from beaconpursuit.simulation.simulate import simulate_batch

    p, y0 = ring_params(), np.stack([ring_state(4, 1.0), ring_state(4, 2.0)])
    a = simulate_batch(p, y0, 1.0, method="DOPRI5", dt=0.1)
    b = simulate_batch(p, y0, 1.0, method="dopri5", dt=0.1)
    np.testing.assert_array_equal(a.states, b.states)
    assert a.settings["method"] == "dopri5"
    with pytest.raises(InvalidParameterError, match="for simulate_batch"):
        simulate_batch(p, y0, 1.0, method="RK45")


def test_dopri5_at_t_eval_reads_a_shared_table_on_its_one_row(monkeypatch):
    """simulate(t_eval=...) on "dopri5" hands the engine the broadcast coefficient table of a
    ring whose agents share their parameters, as every other compiled run does, with the
    bits of the full table."""
    from beaconpursuit.simulation import integrate

    seen = []
    inputs = integrate._engine.inputs

    def recording(states0, coef, beacon):
        seen.append(np.asarray(coef).strides)
        return inputs(states0, coef, beacon)

    def full_table(states0, coef, beacon):
        return inputs(states0, np.array(coef), beacon)

    p, y0, t_eval = ring_params(), ring_state(4, 1.0), [0.0, 0.25, 0.6, 1.0]
    monkeypatch.setattr(integrate._engine, "inputs", recording)
    at = simulate(p, y0, 1.0, method="dopri5", t_eval=t_eval)
    assert seen and all(strides[1] == 0 for strides in seen)
    monkeypatch.setattr(integrate._engine, "inputs", full_table)
    full = simulate(p, y0, 1.0, method="dopri5", t_eval=t_eval)
    assert at.status == full.status == "success"
    assert at.times.tolist() == full.times.tolist()
    assert at.states.tobytes() == full.states.tobytes()
