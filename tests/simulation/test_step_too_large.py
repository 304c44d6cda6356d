"""A fixed RK4 step too large for the motion stops the member with status "step_too_large".

The kernels stop a member whose step turns an agent by more than pi rad (``TURN_MAX``): the
issue's example (mu = 50, dt = 0.5) used to report "success" with agents jumping 1e6 to 8e10
per frame at unit speed. Well-resolved runs must not notice the test: their numbers are those
of a run alone, on every kernel.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner

from beaconpursuit.cli import EXIT_BAD_INPUT, cli
from beaconpursuit.ensembles import SweepSpec, classify_batch, run_sweep
from beaconpursuit.ensembles.chunks import STATUS_CODES
from beaconpursuit.ensembles.classify import classify
from beaconpursuit.errors import IntegrationError, StepTooLargeError
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.engine.arith import TURN_MAX
from beaconpursuit.simulation.initial import random_state
from beaconpursuit.simulation.integrate import KERNELS, STEP_TOO_LARGE_STATUS, stable_dt
from beaconpursuit.simulation.simulate import simulate, simulate_batch
from beaconpursuit.simulation.trajectory import STATUS_NAMES
from beaconpursuit.system.dynamics import kernel_coefficients

RK4 = KERNELS["rk4"]
STIFF = PursuitParams.from_common(10, lam=0.5, mu=50, alpha0=math.pi / 4, alpha=math.pi / 6)
CALM = PursuitParams.from_common(10, lam=0.5, mu=1.0, alpha0=math.pi / 4, alpha=math.pi / 6)
START = random_state(10, seed=2, radius=3)


def _largest_move(states: np.ndarray) -> float:
    """Largest distance an agent moved between two saved frames."""
    if states.shape[0] < 2:
        return 0.0
    d = np.diff(states[..., :2], axis=0)
    return float(np.hypot(d[..., 0], d[..., 1]).max())


@pytest.mark.parametrize("kernel", RK4)
def test_the_issue_example_stops_with_step_too_large(kernel):
    tr = simulate(STIFF, START, 10, dt=0.5, kernel=kernel)
    assert tr.status == "step_too_large" and not tr.success
    # its first step turned an agent by more than pi: the last good state is the start
    assert tr.t_final == 0.0
    np.testing.assert_array_equal(tr.final_state, START)
    assert "dt = 0.5" in tr.message and "largest stable dt is about 0.053" in tr.message
    assert tr.settings["kernel"] == kernel


@pytest.mark.parametrize("kernel", RK4)
@pytest.mark.parametrize("dt", [0.1, 0.05, 0.04])
def test_a_run_stops_before_its_positions_run_away(kernel, dt):
    """At unit speed an agent moves at most dt a step; the lifted RK4 lets a turn near pi
    stretch that by its stages' vectors, never by orders of magnitude. The estimate agrees
    with the kernel's verdict: the step that stopped exceeds the stable step at the state."""
    tr = simulate(STIFF, START, 10, dt=dt, kernel=kernel)
    assert tr.status == "step_too_large"
    assert _largest_move(tr.states) <= 2.5 * dt
    estimate = float(stable_dt(kernel_coefficients(STIFF)[None], tr.final_state[None])[0])
    assert estimate < dt
    assert f"about {estimate:.2g}" in tr.message


@pytest.mark.parametrize("kernel", RK4)
def test_resolved_runs_are_not_stopped(kernel):
    # the same stiff gains at a step that resolves them: agents meet (a collision, as before)
    tr = simulate(STIFF, START, 10, dt=0.01, kernel=kernel)
    assert tr.status == "collision"
    assert np.abs(np.diff(tr.states[..., 2], axis=0)).max() <= TURN_MAX
    # Figure 2's gains from the same start circle the beacon
    calm = simulate(CALM, START, 50, dt=0.01, save_every=10, kernel=kernel)
    assert calm.status == "success"


def test_a_close_pass_the_step_cannot_resolve_is_not_reported_as_success():
    """Figure 2's gains from random start 69: agents 0 and 1 meet at t = 1.593, which steps
    of 0.001 and 0.0001 agree on. At dt = 0.01 the pass turned an agent by 5.6 rad in one
    step, and the run used to go on to "success"; it stops at the step before instead."""
    start = random_state(10, seed=69, radius=3.0)
    fine = simulate(CALM, start, 3.0, dt=0.001, save_every=10)
    assert fine.status == "collision" and fine.t_final == pytest.approx(1.593)
    coarse = simulate(CALM, start, 3.0, dt=0.01)
    assert coarse.status == "step_too_large"
    assert coarse.t_final == pytest.approx(1.59)
    np.testing.assert_allclose(coarse.final_state[:, :2], fine.states[159, :, :2], atol=5e-3)


def test_throw_raises_step_too_large_error():
    with pytest.raises(StepTooLargeError, match=r"dt = 0\.1 turned an agent") as info:
        simulate(STIFF, START, 10, dt=0.1, throw=True)
    err = info.value
    assert isinstance(err, IntegrationError) and isinstance(err, RuntimeError)
    assert err.dt == 0.1 and err.time == 0.0
    assert err.stable_dt == pytest.approx(0.0534, abs=5e-4)
    assert err.stable_dt == stable_dt(kernel_coefficients(STIFF)[None], START[None])[0]


@pytest.mark.parametrize("kernel", RK4)
def test_a_batch_stops_only_the_member_whose_step_is_too_large(kernel):
    starts = np.stack([START, START, random_state(10, seed=5, radius=3)])
    plist = [CALM, STIFF, CALM]
    mixed = simulate_batch(plist, starts, 5.0, dt=0.1, save_every=5, kernel=kernel)
    assert mixed.status.tolist() == ["success", "step_too_large", "success"]
    assert "step_too_large: 1" in repr(mixed)
    assert mixed.stop_time[1] == 0.0
    assert "dt = 0.1 turned an agent" in mixed.reasons[1]
    assert mixed.reasons[0] == mixed.reasons[2] == ""
    one = mixed.member(1)
    assert one.status == "step_too_large" and "largest stable dt is about" in one.message
    np.testing.assert_array_equal(one.final_state, START)
    # the resolved members get exactly the numbers of a batch without the stiff one
    calm = simulate_batch([CALM, CALM], starts[[0, 2]], 5.0, dt=0.1, save_every=5, kernel=kernel)
    np.testing.assert_array_equal(mixed.states[:, [0, 2]], calm.states)
    np.testing.assert_array_equal(mixed.distances[[0, 2]], calm.distances)


def test_classify_labels_it_failed_with_its_reason():
    tr = simulate(STIFF, START, 10, dt=0.5)
    out = classify(tr)
    assert (out.label, out.status) == ("failed", "step_too_large")
    assert "step was too large" in out.reason
    starts = np.stack([START, START])
    batch = simulate_batch([CALM, STIFF], starts, 10.0, dt=0.1, save_every=10)
    outs = classify_batch(batch)
    assert outs.status.tolist() == ["success", "step_too_large"]
    assert outs.labels[1] == "failed" and outs.labels[0] != "failed"
    assert math.isnan(outs.t_window[1])


def test_a_sweep_stores_the_status():
    assert STATUS_CODES[STEP_TOO_LARGE_STATUS] == STATUS_NAMES[STEP_TOO_LARGE_STATUS]
    assert STATUS_NAMES[: len(STATUS_CODES)] == STATUS_CODES
    spec = SweepSpec(CALM, axes=[("mu", [1.0, 50.0])], replicates=2, seed=3, dt=0.1,
                     initial={"kind": "random", "radius": 3.0}, t_span=(0.0, 5.0))  # fmt: skip
    ds = run_sweep(spec).dataset
    status = ds["status"].to_numpy()
    assert (status[1] == "step_too_large").all() and not (status[0] == "step_too_large").any()
    assert (ds["outcome"].to_numpy()[1] == "failed").all()


def test_run_exits_2_with_one_line_naming_dt(tmp_path):
    text = """
name = "stiff"
[params]
n = 10
lam = 0.5
mu = 50.0
alpha = "pi/6"
alpha0 = "pi/4"
[initial]
kind = "random"
seed = 2
radius = 3.0
[time]
t_end = 10.0
[integrator]
dt = 0.5
"""
    path = tmp_path / "stiff.toml"
    path.write_text(text)
    out = tmp_path / "out"
    result = CliRunner().invoke(cli, ["run", str(path), "--out", str(out)])
    assert result.exit_code == EXIT_BAD_INPUT
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: integrator.dt: ")
    assert "dt = 0.5" in lines[0] and "largest stable dt is about" in lines[0]
    assert not out.exists() or not any(out.iterdir())


def test_a_sliced_run_keeps_the_stop_and_its_estimate(monkeypatch):
    """Long runs go in slices (Ctrl-C); one that stops in a later slice reports the same
    status, time, state and stable-dt estimate as the run in one call."""
    from beaconpursuit.simulation import simulate as simulate_module

    one = simulate(STIFF, START, 10, dt=0.05, throw=False)
    assert one.status == "step_too_large" and one.t_final > 0.0
    monkeypatch.setattr(simulate_module, "SLICE_WORK", 3 * (STIFF.n + 16))
    monkeypatch.setattr(simulate_module, "_SLICE_MIN_STEPS", 1)
    sliced = simulate(STIFF, START, 10, dt=0.05, throw=False)
    assert sliced.status == one.status and sliced.t_final == one.t_final
    np.testing.assert_array_equal(sliced.final_state, one.final_state)
    assert sliced.message == one.message and "largest stable dt is about" in sliced.message
    with pytest.raises(StepTooLargeError) as info:
        simulate(STIFF, START, 10, dt=0.05, throw=True)
    assert math.isfinite(info.value.stable_dt) and 0.0 < info.value.stable_dt < 0.05


def test_rk4_is_stable_on_the_real_axis_up_to_2_785():
    """The constant of the stable-dt estimate: RK4's amplification 1 + z + z^2/2 + z^3/6 +
    z^4/24 stays within the unit disc on the negative real axis up to |z| = 2.785 (its root
    of R = 1 is -2.78529...), and leaves it just beyond."""
    R = np.polynomial.Polynomial([1, 1, 1 / 2, 1 / 6, 1 / 24])
    z = -np.linspace(0.0, 2.785, 20_001)
    assert np.all(np.abs(R(z)) <= 1.0)
    assert abs(R(-2.786)) > 1.0
    edge = [r.real for r in (R - 1).roots() if abs(r.imag) < 1e-12 and r.real < 0]
    assert min(edge) == pytest.approx(-2.785293, abs=1e-6)
    p = PursuitParams.from_common(3, lam=0.5, mu=2.0, alpha0=0.3, alpha=0.2)
    y = random_state(3, seed=1, radius=2.0)
    gain = 2.785 / float(stable_dt(kernel_coefficients(p)[None], y[None])[0])
    rho = np.hypot(*(np.roll(y[:, :2], -1, axis=0) - y[:, :2]).T)
    expected = np.max(0.5 * 2.0 + 0.5 * 2.0 + 0.5 * 2.0 / rho)  # lam mu_b + (1-lam) (mu + 2/rho)
    assert gain == pytest.approx(expected, rel=1e-12)
