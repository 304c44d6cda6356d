"""simulate() and simulate_batch(): statuses, collisions, validation, the Figure 2 scenario."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from beaconpursuit.errors import (
    CoincidentAgentsError,
    CollisionError,
    IntegrationError,
    InvalidParameterError,
    ResourceError,
    ShapeError,
)
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation import integrate
from beaconpursuit.simulation.initial import initial_from_spec, random_state, ring_state
from beaconpursuit.simulation.simulate import simulate, simulate_batch
from beaconpursuit.system.dynamics import kernel_coefficients

simulate_module = importlib.import_module("beaconpursuit.simulation.simulate")

FIG2_ALPHA = np.array([np.pi / 6] * 3 + [np.pi / 7] * 3 + [np.pi / 8] * 4)
FIG2_SEED, FIG2_RADIUS, FIG2_HORIZON = 0, 3.0, 200.0


def fig2_params() -> PursuitParams:
    return PursuitParams.from_common(10, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=FIG2_ALPHA)


def head_on_params() -> PursuitParams:
    # alpha = 0 and alpha_b = pi/2 with the beacon on the bisector: almost no turning head on.
    return PursuitParams(
        n=2, lam=0.1, mu=1.0, mu_b=1.0, alpha=0.0, alpha_b=np.pi / 2, beacon=(0.0, 10.0)
    )


HEAD_ON = np.array([[-0.1025, 0.0, 0.0], [0.1025, 0.0, np.pi]])


def test_figure2_scenario_converges_to_a_circle_about_the_beacon():
    p = fig2_params()
    y0 = random_state(10, seed=FIG2_SEED, radius=FIG2_RADIUS)
    tr = simulate(p, y0, FIG2_HORIZON, dt=0.01, save_every=10)
    assert tr.success
    last = tr.times >= FIG2_HORIZON - 10.0
    d = tr.beacon_distances()[last]
    assert d.max() - d.min() < 1e-6  # one beacon distance, constant over the last 10 time units
    # Theorem 1 (eqn:equilibriumValuesFromTheorem), sigma = +1, m = 3, kappa_ib = +pi/2.
    alpha_star = (3 - FIG2_ALPHA.sum() / np.pi) * np.pi / 10
    rho_b = 0.5 / (0.5 * np.cos(np.pi / 4) + 0.5 * np.sin(alpha_star))
    assert d.mean() == pytest.approx(rho_b, rel=1e-7)
    kappa_b = tr.shape_variables()[-1, :, 4]
    np.testing.assert_allclose(kappa_b, np.pi / 2, atol=1e-6)
    np.testing.assert_allclose(tr.orbit_radii()[-1], rho_b, rtol=1e-6)


def test_head_on_start_stops_with_collision():
    tr = simulate(head_on_params(), HEAD_ON, 1.0, dt=0.01)
    assert tr.status == "collision"
    assert not tr.success
    assert tr.collision.agents == (0, 1)
    assert tr.collision.time == pytest.approx(0.10)
    assert tr.collision.distance < 1e-3
    assert tr.t_final == tr.collision.time
    assert tr.times.size == 11
    assert np.isfinite(tr.states).all()
    assert "agents 1 and 2" in tr.message
    assert "t = 0.1" in tr.message


def test_head_on_start_with_throw_raises_collision_error():
    with pytest.raises(CollisionError, match="agents 1 and 2") as info:
        simulate(head_on_params(), HEAD_ON, 1.0, throw=True)
    assert info.value.time == pytest.approx(0.10)
    assert info.value.agents == (0, 1)
    with pytest.raises(CollisionError):
        simulate(head_on_params(), HEAD_ON, 1.0, method="dop853", throw=True)


def test_agent_beacon_collision_names_the_beacon():
    p = PursuitParams(n=2, lam=0.1, mu=1e-3, mu_b=1e-3, alpha=0.0, alpha_b=0.0)
    y0 = np.array([[-0.05, 0.0, 0.0], [0.0, 5.0, 0.0]])
    tr = simulate(p, y0, 1.0)
    assert tr.status == "collision"
    assert tr.collision.agents == (0, -1)
    assert "agent 1 and the beacon" in tr.message


def test_start_inside_the_threshold_is_a_collision_at_t0():
    y0 = np.array([[0.0, 1.0, 0.0], [0.0, 1.0005, 0.0]])
    for method in ("rk4", "dop853"):
        tr = simulate(head_on_params(), y0, 1.0, method=method)
        assert tr.status == "collision"
        assert tr.t_final == 0.0
        assert tr.times.size == 1


def test_solver_failure_is_a_status_or_an_integration_error(monkeypatch):
    def broken(params, initial, t0, options):
        return integrate.MethodOutput(
            np.array([t0]), initial[None], "failed", t0, (0, 1), 0.5, "step size underflow"
        )

    monkeypatch.setitem(integrate.METHODS, "broken", broken)
    p = head_on_params()
    y0 = ring_state(2, 1.0)
    tr = simulate(p, y0, 1.0, method="broken")
    assert tr.status == "failed"
    assert "step size underflow" in tr.message
    with pytest.raises(IntegrationError, match="step size underflow"):
        simulate(p, y0, 1.0, method="broken", throw=True)


def _spy_rk4(monkeypatch):
    """Record the frames buffer of every compiled RK4 call of simulate and simulate_batch."""
    seen = []
    real = integrate.rk4_batch

    def spy(*args, **kwargs):
        raw = real(*args, **kwargs)
        seen.append(raw.states)
        return raw

    monkeypatch.setattr(integrate, "rk4_batch", spy)
    monkeypatch.setitem(simulate_module._BATCH_METHODS, "rk4", spy)
    return seen


def test_the_trajectory_holds_the_engine_frames_without_a_copy(monkeypatch):
    seen = _spy_rk4(monkeypatch)
    tr = simulate(fig2_params(), ring_state(10, 1.0), 1.0, dt=0.1)
    assert tr.success
    assert np.shares_memory(tr.states, seen[-1])
    assert not tr.states.flags.writeable and not seen[-1].flags.writeable
    # A collision late in the run keeps a view of the frames; an early one a short copy.
    late = simulate(head_on_params(), HEAD_ON, 0.15, dt=0.01)
    assert late.status == "collision" and late.times.size == 11
    assert np.shares_memory(late.states, seen[-1])
    early = simulate(head_on_params(), HEAD_ON, 1.0, dt=0.01)
    assert early.status == "collision" and early.times.size == 11
    assert not np.shares_memory(early.states, seen[-1])
    np.testing.assert_array_equal(early.states, late.states)


def test_a_runner_registered_later_has_its_output_copied(monkeypatch):
    kept = {}

    def keeps(params, initial, t0, options):
        kept["states"] = initial[None].copy()
        return integrate.MethodOutput(np.array([t0]), kept["states"], "success", t0, (0, 1), 0.5)

    monkeypatch.setitem(integrate.METHODS, "keeps", keeps)
    tr = simulate(head_on_params(), HEAD_ON, 1.0, method="keeps")
    assert not np.shares_memory(tr.states, kept["states"])
    assert kept["states"].flags.writeable
    kept["states"][...] = 0.0
    np.testing.assert_array_equal(tr.states[0], HEAD_ON)


def test_settings_and_provenance_are_recorded():
    p = fig2_params()
    ic = initial_from_spec("random", 10, seed=5, radius=3.0)
    tr = simulate(p, ic, (1.0, 2.0), dt=0.05, save_every=4, attrs={"scenario": "test"})
    assert tr.times[0] == 1.0
    assert tr.t_final == pytest.approx(2.0)
    assert dict(tr.settings) == {
        "method": "rk4",
        "dt": 0.05,
        "n_steps": 20,
        "save_every": 4,
        "rtol": 1e-9,
        "atol": 1e-12,
        "collision_distance": 1e-3,
        "collision_pairs": "pursuit",
        "kernel": "member",
        "fixed_step": True,
        "nfev": 80,
    }
    assert tr.attrs["seed"] == 5
    assert tr.attrs["initial"]["kind"] == "random"
    assert tr.attrs["scenario"] == "test"
    np.testing.assert_array_equal(tr.states[0], ic.state)


def test_t_span_must_be_a_whole_number_of_steps():
    p = fig2_params()
    y0 = ring_state(10, 1.0)
    with pytest.raises(InvalidParameterError, match=r"`t_span`.*`dt`"):
        simulate(p, y0, 1.005, dt=0.01)
    with pytest.raises(InvalidParameterError, match="t1 > t0"):
        simulate(p, y0, (1.0, 1.0))
    with pytest.raises(InvalidParameterError, match="`t_span`"):
        simulate(p, y0, "long")
    assert simulate(p, y0, 0.3, dt=0.1).times.size == 4  # 0.3 / 0.1 = 2.9999999999999996


@pytest.mark.parametrize(
    ("option", "value", "pattern"),
    [
        ("method", "euler", r"`method` must be one of rk4, dopri5, dop853, rk45"),
        ("dt", 0.0, "`dt` must be finite and > 0"),
        ("dt", float("nan"), "`dt`"),
        ("save_every", 0, "`save_every` must be an integer >= 1"),
        ("save_every", 2.5, "`save_every`"),
        ("rtol", -1.0, "`rtol`"),
        ("atol", "small", "`atol` must be a real number"),
        ("collision_distance", -1e-3, "`collision_distance` must be finite and >= 0"),
        ("collision_pairs", "some", r"`collision_pairs` must be one of \['all', 'pursuit'\]"),
        ("throw", 1, "`throw`"),
        ("attrs", [1, 2], "`attrs`"),
    ],
)
def test_bad_options_name_the_argument(option, value, pattern):
    with pytest.raises(InvalidParameterError, match=pattern):
        simulate(fig2_params(), ring_state(10, 1.0), 1.0, **{option: value})


def test_bad_params_and_initial_states():
    y0 = ring_state(10, 1.0)
    with pytest.raises(InvalidParameterError, match="`params`"):
        simulate({"n": 10}, y0, 1.0)
    with pytest.raises(ShapeError, match=r"\(10, 3\)"):
        simulate(fig2_params(), y0[:5], 1.0)
    bad = y0.copy()
    bad[3, :2] = bad[4, :2]
    with pytest.raises(CoincidentAgentsError, match="agents 4 and 5"):
        simulate(fig2_params(), bad, 1.0)


def test_batch_with_one_shared_params_and_mixed_outcomes():
    p = head_on_params()
    y0 = np.stack([HEAD_ON, ring_state(2, 1.0)])
    res = simulate_batch(p, y0, 1.0, dt=0.01, save_every=25)
    assert res.status.tolist() == ["collision", "success"]
    assert res.stop_time.tolist() == pytest.approx([0.10, 1.0])
    assert res.agents[0].tolist() == [0, 1]
    assert res.success.tolist() == [False, True]
    assert np.isfinite(res.states).all()
    hit = res.member(0)
    assert hit.status == "collision"
    assert hit.times.tolist() == pytest.approx([0.0, 0.1])
    np.testing.assert_array_equal(hit.states[-1], res.states[-1, 0])
    single = simulate(p, HEAD_ON, 1.0, dt=0.01)
    np.testing.assert_array_equal(hit.states[-1], single.states[-1])
    assert hit.collision == single.collision
    assert res.member(-1).success
    assert not res.states.flags.writeable
    assert not np.shares_memory(hit.states, res.states)  # a member is a copy of its column


def test_batch_result_holds_the_engine_frames_without_a_copy(monkeypatch):
    seen = _spy_rk4(monkeypatch)
    res = simulate_batch(head_on_params(), np.stack([ring_state(2, 1.0)] * 2), 1.0, dt=0.1)
    assert np.shares_memory(res.states, seen[-1])
    assert not seen[-1].flags.writeable


def test_batch_validation():
    p = head_on_params()
    y0 = np.stack([HEAD_ON, ring_state(2, 1.0)])
    with pytest.raises(InvalidParameterError, match=r"`initials` must have shape \(B, n, 3\)"):
        simulate_batch(p, HEAD_ON, 1.0)
    with pytest.raises(InvalidParameterError, match="B=2"):
        simulate_batch([p], y0, 1.0)
    with pytest.raises(InvalidParameterError, match="same n"):
        simulate_batch([p, fig2_params()], y0, 1.0)
    with pytest.raises(InvalidParameterError, match="`dt`"):
        simulate_batch(p, y0, 1.0, dt=-0.1)
    with pytest.raises(CoincidentAgentsError):
        simulate_batch(p, np.zeros((2, 2, 3)), 1.0)


def test_batch_start_errors_name_the_first_member_that_breaks_a_rule():
    """Every member's start is checked in one pass; the error is the one that checking the
    members in order would give first, with the member's index."""
    p = head_on_params()
    good = np.stack([ring_state(2, 1.0 + b) for b in range(5)])
    bad = good.copy()
    bad[3, 1, 2] = np.nan
    bad[4, 1, :2] = bad[4, 0, :2]
    with pytest.raises(ShapeError, match=r"`initials\[3\]` must be finite, got NaN or inf"):
        simulate_batch(p, bad, 1.0)
    bad[1, 1, :2] = bad[1, 0, :2]
    with pytest.raises(CoincidentAgentsError, match=r"`initials\[1\]`: agents 1 and 2 coincide"):
        simulate_batch(p, bad, 1.0)
    bad = good.copy()
    bad[2, 0, :2] = p.beacon
    with pytest.raises(CoincidentAgentsError, match=r"`initials\[2\]`: agent 1 sits on the"):
        simulate_batch(p, bad, 1.0)
    # each member's own beacon: on another member's beacon is no error
    plist = [p.replace(beacon=(5.0 + b, 0.0)) for b in range(5)]
    bad[2, 0, :2] = plist[3].beacon
    assert simulate_batch(plist, bad, 0.1).success.all()
    bad[3, 1, :2] = plist[3].beacon
    with pytest.raises(CoincidentAgentsError, match=r"`initials\[3\]`: agent 2 sits on the"):
        simulate_batch(plist, bad, 0.1)
    with pytest.raises(ShapeError, match=r"`initials` must have shape \(B, 2, 3\)"):
        simulate_batch(p, np.zeros((2, 3, 3)), 1.0)


def test_large_initial_states_are_checked_without_comparing_every_pair():
    n = 5000  # above the pairwise limit: as_initial would hold n^2 / 2 index pairs
    p = PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=0.3 * np.pi / n)
    y0 = ring_state(n, n / (2 * np.pi), jitter=0.01, seed=1)
    assert simulate(p, y0, 0.02).success
    bad = y0.copy()
    bad[4000, :2] = bad[17, :2]
    with pytest.raises(CoincidentAgentsError, match="agents 18 and 4001 coincide"):
        simulate(p, bad, 0.02)
    bad = y0.copy()
    bad[3, :2] = p.beacon
    with pytest.raises(CoincidentAgentsError, match="agent 4 sits on the beacon"):
        simulate(p, bad, 0.02)
    with pytest.raises(ShapeError, match="finite"):
        simulate(p, np.where(y0 == y0[9, 0], np.nan, y0), 0.02)
    with pytest.raises(ShapeError, match=r"\(5000, 3\)"):
        simulate(p, y0[:-1], 0.02)


def test_a_failed_run_says_why_it_failed():
    """dopri5's step control gives up (an atol far below any state's scale): the message names
    that cause, not a state that left the finite range, for a run and for a batch member."""
    p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5)
    y0 = ring_state(4, 2.0)
    tr = simulate(p, y0, 0.1, method="dopri5", rtol=1e-13, atol=1e-300)
    assert tr.status == "failed"
    assert tr.message.startswith("failed after t = 0: dopri5: step size too small")
    assert "the state left the finite range" not in tr.message
    batch = simulate_batch(p, np.stack([y0, y0]), 0.1, method="dopri5", rtol=1e-13, atol=1e-300)
    assert batch.reasons[0] == integrate.FAILURES[int(integrate._engine.STEP_TOO_SMALL)]
    assert batch.member(1).message.startswith("failed after t = 0: step size too small")
    # RK4 fails only when the state leaves the finite range, and says so
    ok = simulate_batch(p, np.stack([y0, y0]), 0.1)
    assert ok.reasons == ("", "") and ok.member(0).message == "reached t = 0.1"


def test_frames_beyond_the_memory_available_are_refused_before_allocating(monkeypatch):
    p = head_on_params()
    # 10^11 frames of 2 agents, 64 bytes each (6.4 TB): more than any machine has
    with pytest.raises(
        ResourceError, match=r"the saved frames need 6\.4 TB \(1e\+11 frames"
    ) as info:
        simulate(p, HEAD_ON, 1e9, dt=0.01)
    assert isinstance(info.value, MemoryError)
    assert "raise `save_every` (now 1), shorten `t_span` or take a larger `dt`" in str(info.value)
    # the same for every entry point, with the memory the machine reports
    monkeypatch.setattr(integrate, "available_memory", lambda: 50_000)
    simulate(p, HEAD_ON, 1.0, dt=0.01)  # 101 frames: 6.5 kB
    with pytest.raises(ResourceError, match="more than the 50 kB of memory available"):
        simulate(p, HEAD_ON, 10.0, dt=0.01, method="dop853")  # scipy holds 3 copies
    batch = np.stack([HEAD_ON] * 8)
    with pytest.raises(ResourceError, match=r"\(1001 frames of 8 x 2 agents\)"):
        simulate_batch(p, batch, 10.0, dt=0.01)
    coef = np.stack([kernel_coefficients(p)] * 8)
    beacon = np.stack([p.beacon] * 8)
    for run in (integrate.rk4_batch, integrate.dopri5_batch):
        with pytest.raises(ResourceError):
            run(batch, coef, beacon, dt=0.01, n_steps=1000)


@pytest.mark.parametrize(("t_span", "dt"), [(10.0, 1e-300), (1e300, 1e-300), (1e9, 1e-9)])
def test_an_absurd_step_count_is_refused_before_any_loop(t_span, dt):
    with pytest.raises(InvalidParameterError, match=r"steps over `t_span` .* more than 2\^53"):
        simulate(head_on_params(), HEAD_ON, t_span, dt=dt, save_every=10**300)
