"""The compiled Dormand-Prince 5(4) ("dopri5"): accuracy against tolerance and DOP853,
per-member step control in a batch, decimation, collisions, and a step loop that ends for any
input."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.engine.drivers import STEP_NOT_FINITE, STEP_TOO_SMALL
from beaconpursuit.simulation.initial import random_state, ring_state
from beaconpursuit.simulation.integrate import (
    COLLISION_STATUS,
    FAILED_STATUS,
    FAILURES,
    SUCCESS_STATUS,
    dopri5_batch,
)
from beaconpursuit.simulation.simulate import simulate, simulate_batch
from beaconpursuit.system.dynamics import kernel_coefficients

ALPHA = np.array([np.pi / 6] * 3 + [np.pi / 7] * 3 + [np.pi / 8] * 4)


def fig2() -> PursuitParams:
    return PursuitParams.from_common(10, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=ALPHA)


def head_on() -> PursuitParams:
    return PursuitParams(
        n=2, lam=0.1, mu=1.0, mu_b=1.0, alpha=0.0, alpha_b=np.pi / 2, beacon=(0, 10)
    )


HEAD_ON = np.array([[-0.1, 0.0, 0.0], [0.1, 0.0, np.pi]])


@pytest.fixture(scope="module")
def exact():
    y0 = random_state(10, seed=0, radius=3.0)
    tr = simulate(fig2(), y0, 8.0, method="dop853", dt=0.1, rtol=1e-13, atol=1e-13)
    return y0, tr


def test_error_follows_the_tolerance_and_agrees_with_dop853(exact):
    y0, ref = exact
    errors, work = [], []
    for tol in (1e-4, 1e-6, 1e-8, 1e-10):
        tr = simulate(fig2(), y0, 8.0, method="dopri5", dt=0.1, rtol=tol, atol=tol)
        assert tr.success
        np.testing.assert_array_equal(tr.times, ref.times)
        errors.append(np.abs(tr.states - ref.states).max())
        work.append(tr.settings["nfev"])
    errors, work = np.array(errors), np.array(work)
    assert (np.diff(np.log10(errors)) < -1.0).all(), errors  # > 10x better per 100x tolerance
    assert (errors < 1e3 * np.array([1e-4, 1e-6, 1e-8, 1e-10])).all(), errors
    assert errors[-1] < 1e-7
    assert (np.diff(work) > 0).all()
    # fifth order: 100x tighter tolerance costs about 100^(1/5) = 2.5x the evaluations
    assert 1.5 < work[-1] / work[-2] < 4.0, work


def test_settings_record_the_step_counters(exact):
    y0, _ = exact
    tr = simulate(fig2(), y0, 1.0, method="dopri5", dt=0.1, rtol=1e-8, atol=1e-8)
    s = tr.settings
    assert s["method"] == "dopri5" and s["kernel"] == "member" and not s["fixed_step"]
    assert s["nfev"] == 2 + 6 * (s["accepted"] + s["rejected"])
    assert s["accepted"] > 0


def test_batch_equals_one_by_one_with_per_member_step_control():
    p = fig2()
    y0 = np.stack([random_state(10, seed=s, radius=3.0) for s in range(3)])
    y0[1] = ring_state(10, 0.6, jitter=0.05, seed=9)  # tighter start: smaller steps
    res = simulate_batch(p, y0, 2.0, method="dopri5", dt=0.05, save_every=4, rtol=1e-9, atol=1e-9)
    assert res.success.all() and res.settings["kernel"] == "member"
    counts = []
    for b in range(3):
        one = simulate(p, y0[b], 2.0, method="dopri5", dt=0.05, save_every=4, rtol=1e-9, atol=1e-9)
        np.testing.assert_array_equal(res.member(b).states, one.states)
        counts.append(one.settings["accepted"])
    assert len(set(counts)) > 1  # each member chose its own steps
    assert res.settings["accepted"] == sum(counts)


def test_decimation_equals_saving_everything_and_slicing():
    p = fig2()
    y0 = random_state(10, seed=4, radius=3.0)
    full = simulate(p, y0, 1.0, method="dopri5", dt=0.01, rtol=1e-9, atol=1e-9)
    for every in (7, 50):
        dec = simulate(p, y0, 1.0, method="dopri5", dt=0.01, save_every=every, rtol=1e-9, atol=1e-9)
        steps = list(range(0, 101, every)) + ([100] if 100 % every else [])
        np.testing.assert_array_equal(dec.states, full.states[steps])


def test_head_on_collision_stops_at_the_crossing_time_like_dop853():
    a = simulate(head_on(), HEAD_ON, 1.0, method="dopri5")
    b = simulate(head_on(), HEAD_ON, 1.0, method="dop853")
    assert a.status == b.status == "collision"
    assert a.collision.agents == (0, 1)
    assert a.collision.time == pytest.approx(b.collision.time, abs=1e-9)
    assert a.collision.distance == pytest.approx(1e-3, rel=1e-6)
    assert a.t_final == a.collision.time
    np.testing.assert_allclose(a.states[-1], b.states[-1], atol=1e-8)
    assert np.isfinite(a.states).all()


def test_agents_passing_between_samples_are_caught_and_the_others_carry_on():
    # Member 1 passes head on through its partner at speed 2 in 0.01 time units; member 0 is
    # a quiet ring, agent 0 of member 2 runs into the beacon (its partner is far, so it
    # hardly turns).
    p = PursuitParams(n=2, lam=0.1, mu=1e-3, mu_b=1e-3, alpha=0.0, alpha_b=0.0, beacon=(0, 50))
    ring = ring_state(2, 500.0, beacon=(0, 50))
    y0 = np.stack([ring, np.array([[-0.03, 0.0, 0.0], [0.03, 0.0, np.pi]]), ring])
    y0[2, 0] = [0.0, 49.9, np.pi / 2]
    coef = np.stack([kernel_coefficients(p)] * 3)
    raw = dopri5_batch(y0, coef, np.stack([p.beacon] * 3), dt=0.1, n_steps=10, rtol=1e-6, atol=1e-6)
    assert raw.status.tolist() == [SUCCESS_STATUS, COLLISION_STATUS, COLLISION_STATUS]
    assert raw.agents[1].tolist() == [0, 1] and raw.agents[2].tolist() == [0, -1]
    assert raw.stop_time[1] == pytest.approx((0.06 - 1e-3) / 2, abs=1e-4)
    assert raw.stop_time[2] == pytest.approx(0.1 - 1e-3, abs=1e-4)
    assert raw.stop_time[0] == pytest.approx(1.0)
    assert np.isfinite(raw.states).all()
    alone = dopri5_batch(y0[:1], coef[:1], p.beacon[None], dt=0.1, n_steps=10, rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(raw.states[:, 0], alone.states[:, 0])


# Inputs that made the step loop run forever (a NaN step size times 0.2 is NaN, and "h <= hmin"
# is false for NaN), run in a child process: compiled code cannot be interrupted, so a hang
# must fail the test (TimeoutExpired), not block the suite. The kernel runs without the
# boundary's checks (integrate._dopri5_raw); the public calls must raise before it.
_TERMINATION = textwrap.dedent(
    """
    import json
    import numpy as np
    from beaconpursuit import PursuitParams, simulate
    from beaconpursuit.simulation import integrate
    from beaconpursuit.simulation.initial import ring_state
    from beaconpursuit.system.dynamics import kernel_coefficients

    p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5)
    y0 = np.stack([ring_state(4, 2.0), ring_state(4, 3.0)])
    coef = np.stack([kernel_coefficients(p)] * 2)
    beacon = np.zeros((2, 2))
    grid = integrate.saved_steps(10, 1)
    out = {}

    def run(y=y0, c=coef, dt=0.01, tol=(1e-9, 1e-12)):
        with np.errstate(all="ignore"):  # 0 * inf in the grid of dt = inf
            return integrate._dopri5_raw(
                y, c, beacon[: len(y)], steps=grid, dt=dt, rtol=tol[0], atol=tol[1], thr=1e-3,
                extra=np.zeros((0, 2), np.int64), threads=1)

    def first(value, where):  # member 0 gets a non-finite value, member 1 is as before
        a = (y0 if where == "state" else coef).copy()
        a[0, 2, 0] = value
        return {"y" if where == "state" else "c": a}

    alone = run(y0[1:], coef[1:])
    cases = {
        "tol 1e-200": {"tol": (1e-200, 1e-200)},
        "tol 0": {"tol": (0.0, 0.0)},
        "tol 1e-150": {"tol": (1e-150, 1e-150)},
        "state nan": first(np.nan, "state"),
        "state inf": first(np.inf, "state"),
        "coef nan": first(np.nan, "coef"),
        "dt nan": {"dt": np.nan},
        "dt inf": {"dt": np.inf},
    }
    for name, kw in cases.items():
        r = run(**kw)
        out[name] = {
            "status": r.status.tolist(),
            "failure": r.failure.tolist(),
            "stop_time": r.stop_time.tolist(),
            "accepted": r.stats["accepted"].tolist(),
            "same": bool(np.array_equal(r.states[:, 1], alone.states[:, 0])),
            "finite": bool(np.isfinite(r.states[:, 0]).all()),
            "message": integrate._one_member(r, 0.0, 0.01).message,
        }
    errors = {}
    calls = {
        "simulate tol 1e-200": lambda: simulate(
            p, ring_state(4, 2.0), 0.1, method="dopri5", rtol=1e-200, atol=1e-200),
        "batch tol 0": lambda: integrate.dopri5_batch(
            y0, coef, beacon, dt=0.01, n_steps=10, rtol=0.0, atol=0.0),
        "batch state nan": lambda: integrate.dopri5_batch(
            first(np.nan, "state")["y"], coef, beacon, dt=0.01, n_steps=10),
        "batch coef nan": lambda: integrate.dopri5_batch(
            y0, first(np.nan, "coef")["c"], beacon, dt=0.01, n_steps=10),
    }
    for name, call in calls.items():
        try:
            call()
            errors[name] = None
        except Exception as exc:
            errors[name] = type(exc).__name__
    print(json.dumps({"runs": out, "errors": errors}))
    """
)


@pytest.fixture(scope="module")
def formerly_hanging():
    try:
        done = subprocess.run(
            [sys.executable, "-c", _TERMINATION], capture_output=True, text=True, timeout=120
        )
    except subprocess.TimeoutExpired:
        pytest.fail("a dopri5 member's step loop did not end within 120 s")
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


@pytest.mark.parametrize(
    ("case", "status", "failure"),
    [
        ("tol 1e-200", [FAILED_STATUS] * 2, [STEP_NOT_FINITE] * 2),  # the first step is NaN
        ("tol 0", [FAILED_STATUS] * 2, [STEP_NOT_FINITE] * 2),  # 0 / 0 in the error scale
        ("tol 1e-150", [FAILED_STATUS] * 2, [STEP_TOO_SMALL] * 2),
        ("state nan", [FAILED_STATUS, SUCCESS_STATUS], [STEP_NOT_FINITE, 0]),
        ("state inf", [FAILED_STATUS, SUCCESS_STATUS], [STEP_NOT_FINITE, 0]),
        ("coef nan", [FAILED_STATUS, SUCCESS_STATUS], [STEP_NOT_FINITE, 0]),
        ("dt nan", [FAILED_STATUS] * 2, [STEP_NOT_FINITE] * 2),  # the end time is NaN
        ("dt inf", [FAILED_STATUS] * 2, [STEP_NOT_FINITE] * 2),
    ],
)
def test_every_member_stops_with_a_reason_and_the_others_carry_on(
    formerly_hanging, case, status, failure
):
    run = formerly_hanging["runs"][case]
    assert run["status"] == status
    assert run["failure"] == failure
    assert run["message"] == FAILURES[failure[0]]  # what simulate adds to its message
    for b, s in enumerate(status):
        if s == FAILED_STATUS:  # it stopped where it started
            assert run["stop_time"][b] == 0.0 and run["accepted"][b] == 0
    if status[1] == SUCCESS_STATUS:
        assert run["same"], "member 1 changed with a failing member beside it"
        assert run["stop_time"][1] == pytest.approx(0.1)
    if not case.startswith("state"):
        assert run["finite"]  # the last good state (the initial one) fills the frames


def test_the_failure_messages_say_what_happened(formerly_hanging):
    runs = formerly_hanging["runs"]
    small = runs["tol 1e-150"]["message"]
    assert small.startswith("step size too small") and "10 eps max(1, |t|)" in small
    assert "non-finite" not in small.split("(")[0]
    assert runs["state nan"]["message"].startswith("the step size is not finite (NaN or inf")


def test_the_public_calls_raise_before_the_kernel(formerly_hanging):
    assert formerly_hanging["errors"] == {
        "simulate tol 1e-200": "InvalidParameterError",
        "batch tol 0": "InvalidParameterError",
        "batch state nan": "ShapeError",
        "batch coef nan": "InvalidParameterError",
    }


def test_a_successful_member_has_no_failure():
    p = fig2()
    y0 = np.stack([random_state(10, seed=s, radius=3.0) for s in range(2)])
    coef = np.stack([kernel_coefficients(p)] * 2)
    raw = dopri5_batch(y0, coef, np.zeros((2, 2)), dt=0.1, n_steps=5, rtol=1e-8, atol=1e-8)
    assert raw.status.tolist() == [SUCCESS_STATUS] * 2
    assert raw.failure.tolist() == [0, 0]
    assert FAILURES[0] == ""


def _may_meet_rule(y0, y1, nu, h, bx, by, thr, extra):
    """The meeting pre-test as the module notes state it, pair by pair (plain Python)."""
    n = y0.shape[1]
    pairs = [(i, (i + 1) % n) for i in range(n)] + [tuple(p) for p in extra]
    for ya in (y0, y1):
        for i in range(n):  # the beacon: agent i alone can close in on it
            if (bx - ya[0, i]) ** 2 + (by - ya[1, i]) ** 2 < (thr + 0.5 * h * nu[i]) ** 2:
                return True
        for i, j in pairs:
            reach = thr + 0.5 * h * (nu[i] + nu[j])
            if (ya[0, j] - ya[0, i]) ** 2 + (ya[1, j] - ya[1, i]) ** 2 < reach**2:
                return True
    return False


def test_the_meeting_pre_test_is_the_stated_rule():
    """The compiled test (counting, so that it vectorises) decides as the rule does, on
    states placed so that some steps come near a beacon, a neighbour or an extra pair."""
    from beaconpursuit.simulation.engine.dopri5 import _may_meet

    rng = np.random.default_rng(7)
    decided = set()
    for trial in range(400):
        n = int(rng.integers(2, 12))
        y0 = rng.uniform(-1.0, 1.0, (3, n)) * rng.choice([0.3, 1.0, 3.0])
        y1 = y0 + rng.normal(0.0, 0.2, (3, n))
        nu = rng.uniform(0.5, 1.5, n)
        extra = rng.integers(0, n, (int(rng.integers(0, 3)), 2)).astype(np.int64)
        h, thr = float(rng.uniform(0.0, 0.5)), float(rng.choice([0.0, 1e-3, 0.1]))
        bx, by = rng.uniform(-1.0, 1.0, 2)
        want = _may_meet_rule(y0, y1, nu, h, bx, by, thr, extra)
        assert _may_meet(y0, y1, nu, h, bx, by, thr, extra) == want, trial
        decided.add(want)
    assert decided == {True, False}  # both answers were tested
