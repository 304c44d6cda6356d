"""Outcome labels on planted trajectories of every kind, each backed by its number."""

from __future__ import annotations

import math

import numpy as np
import pytest

from beaconpursuit.ensembles import LABELS, ClassifyOptions, classify_batch, label_code
from beaconpursuit.ensembles.classify import classify
from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.initial import random_state, ring_state
from beaconpursuit.simulation.simulate import simulate, simulate_batch
from beaconpursuit.simulation.trajectory import Trajectory
from beaconpursuit.theory.equilibria import identify_equilibrium, leftmost_equilibria
from beaconpursuit.theory.pure_shape import FIGURE5_K, figure5_params, manifold_state

FIG2_ALPHA = np.array([np.pi / 6] * 3 + [np.pi / 7] * 3 + [np.pi / 8] * 4)


def fig2_params() -> PursuitParams:
    return PursuitParams.from_common(10, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=FIG2_ALPHA)


@pytest.fixture(scope="module")
def fig2_batch():
    """Figure 2 parameters from 30 seeded random starts (radius 3), T = 200."""
    p = fig2_params()
    starts = np.stack([random_state(10, seed=s, radius=3.0) for s in range(30)])
    return simulate_batch(p, starts, 200.0, dt=0.01, save_every=50)


def test_settled_circle_names_its_equilibrium():
    p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    eq = leftmost_equilibria(p)[0]
    start = eq.place(p.beacon, phase=0.3)
    start[:, :2] *= 1.05  # off the orbit: it has to settle
    out = classify(simulate(p, start, 60.0, dt=0.01, save_every=20))
    assert out.label == "circling" and out.code == 0
    assert out.equilibrium.key == eq.key
    assert out.basin == eq.label
    # The numbers behind the label: a stationary shape, on the equilibrium, at its radius.
    opt = ClassifyOptions()
    assert out.shape_spread <= opt.tol and out.eq_distance <= opt.tol
    assert out.rho_b_spread < 1e-6
    assert out.final_radius == pytest.approx(eq.rho_b, rel=1e-6)
    assert 0.0 < out.settle_time < 45.0
    assert "settled at t" in out.reason
    assert math.isnan(out.period) and out.collision is None


def test_spiral_on_the_pure_shape_manifold():
    p = figure5_params()  # alpha_0 = 11pi/12, alpha = 7pi/12: no circling equilibrium on M_2
    start = manifold_state(3, FIGURE5_K, np.pi, 0.5)
    out = classify(simulate(p, start, 100.0, dt=0.01, save_every=20))
    assert out.label == "spiral_out"
    assert out.growth > ClassifyOptions().growth and out.monotonicity == 1.0
    assert out.pure_shape and out.pure_shape_spread < 1e-6
    assert out.manifold_k == FIGURE5_K and out.manifold_distance < 1e-9
    assert "pure shape kept" in out.reason


def _spiral(sign: float, wobble: float = 0.0) -> Trajectory:
    """A planted regular triangle whose size changes like exp(sign * 0.02 t)."""
    n, p = 3, figure5_params()
    t = np.linspace(0.0, 100.0, 201)
    rho1 = 3.0 * np.exp(sign * 0.02 * t) * (1.0 + wobble * np.sin(t))
    frames = [manifold_state(n, 1, 0.9, r, angle0=0.1 * ti) for r, ti in zip(rho1, t, strict=True)]
    states = np.stack(frames)
    if wobble:
        states[:, 0, :2] *= (1.0 + wobble * np.cos(1.7 * t))[:, None]
    return Trajectory(t, states, p, "success")


def test_spiral_in_and_a_spiral_that_does_not_keep_its_pure_shape():
    inward = classify(_spiral(-1.0))
    assert inward.label == "spiral_in"
    assert inward.growth < -ClassifyOptions().growth
    assert inward.pure_shape and inward.manifold_k == 1
    wobbly = classify(_spiral(+1.0, wobble=0.02))
    assert wobbly.label == "spiral_out"
    assert not wobbly.pure_shape and wobbly.pure_shape_spread > 1e-2
    assert "pure shape not kept" in wobbly.reason


def test_collision_carries_time_and_agents():
    p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 3)
    state = np.array([[1.0, 0.0, np.pi], [0.9, 0.0, 0.0], [-1.0, 0.5, 0.0]])
    traj = simulate(p, state, 2.0)
    assert traj.status == "collision"
    out = classify(traj)
    assert out.label == "collision"
    assert out.collision == traj.collision
    assert out.collision.time == pytest.approx(traj.t_final)
    assert "collision of agents" in out.reason


def _upward_crossings(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Times where x crosses zero upwards, linearly interpolated between frames."""
    k = np.flatnonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))
    return t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])


def test_known_persistent_non_settling_run_is_periodic(fig2_batch):
    # Figure 2 parameters, seed 26: bounded, never settles; rho_ib repeats every ~18.2.
    run = fig2_batch.member(26)
    out = classify(run)
    assert out.label == "periodic"
    assert out.periodicity > 0.95
    assert abs(out.growth) < ClassifyOptions().growth
    assert out.shape_spread > 1.0  # far from settled
    # The period from two routes that share nothing with the classifier's autocorrelation,
    # over the last half of the run (five periods): the spacing of the upward zero crossings
    # of every agent's mean-free rho_ib, and the peak of their summed (zero-padded) spectrum.
    tail = run.times >= 100.0
    t = run.times[tail]
    rho_b = np.hypot(*(run.states[tail][..., :2] - run.params.beacon).transpose(2, 0, 1))
    x = rho_b - rho_b.mean(axis=0)
    gaps = [np.diff(_upward_crossings(t, x[:, i])) for i in range(run.n)]
    assert all(g.size >= 3 for g in gaps)  # every agent repeats, several times
    gaps = np.concatenate(gaps)
    assert gaps.std() < 0.02 * gaps.mean()  # evenly spaced: one period, not a drift
    power = np.abs(np.fft.rfft(x * np.hanning(t.size)[:, None], n=1 << 16, axis=0)) ** 2
    freq = np.fft.rfftfreq(1 << 16, t[1] - t[0])
    fft_period = 1.0 / freq[1 + np.argmax(power.sum(axis=1)[1:])]
    assert gaps.mean() == pytest.approx(18.2, abs=0.3)
    assert fft_period == pytest.approx(18.2, abs=0.3)
    assert out.period == pytest.approx(gaps.mean(), rel=0.01)
    assert out.period == pytest.approx(fft_period, rel=0.015)


def test_still_moving_and_failed_runs():
    p = fig2_params()
    short = simulate(p, random_state(10, seed=2, radius=3.0), 10.0, dt=0.01, save_every=10)
    out = classify(short)
    assert out.label == "not_settled"
    assert out.shape_spread > ClassifyOptions().tol
    t = np.linspace(0.0, 10.0, 11)
    failed = Trajectory(t, np.repeat(short.states[:1], 11, axis=0), p, "failed")
    assert classify(failed).label == "failed"


def test_batch_agrees_with_one_run_at_a_time(fig2_batch):
    batch = classify_batch(fig2_batch)
    counts = batch.counts()
    assert counts["circling"] >= 20 and counts["periodic"] >= 1 and counts["collision"] >= 1
    for b in range(fig2_batch.size):
        one = classify(fig2_batch.member(b))
        many = batch.member(b)
        assert (many.label, many.basin) == (one.label, one.basin)
        # The same bits: a run's numbers do not depend on the rest of its batch.
        names = ["shape_spread", "rho_b_spread", "final_radius", "growth", "monotonicity",
                 "eq_distance", "settle_time", "pure_shape_spread", "manifold_distance",
                 "period", "periodicity"]  # fmt: skip
        if one.label != "collision":
            names.append("min_distance")
        for name in names:
            np.testing.assert_array_equal(getattr(many, name), getattr(one, name), err_msg=name)


def test_grouped_identification_matches_identify_equilibrium(fig2_batch):
    batch = classify_batch(fig2_batch)
    p = fig2_params()
    seen = set()
    for b in np.flatnonzero(batch.code == label_code("circling")):
        match = identify_equilibrium(fig2_batch.states[-1, b], p, tol=1e-3)
        assert match.matched
        assert batch.equilibria[b].key == match.equilibrium.key
        assert batch.eq_distance[b] == pytest.approx(match.distance, rel=1e-9, abs=1e-15)
        seen.add(match.equilibrium.m)
    assert len(seen) >= 2  # several basins: the grouping really groups


def test_options_are_checked():
    with pytest.raises(InvalidParameterError, match=r"`window` must lie in the interval \(0, 1\]"):
        ClassifyOptions(window=0.0)
    with pytest.raises(InvalidParameterError, match="`min_frames`"):
        ClassifyOptions(min_frames=2)
    with pytest.raises(InvalidParameterError, match="`label`"):
        label_code("spinning")
    assert LABELS[label_code("spiral_in")] == "spiral_in"
    with pytest.raises(InvalidParameterError, match="`trajectory`"):
        classify("not a run")


def test_compiled_window_numbers_match_the_shape_and_pure_shape_modules(fig2_batch):
    """The kernels' shape variables are shape_from_state's, their M_k distance is the theory's."""
    from beaconpursuit._types import wrap_angle
    from beaconpursuit.ensembles.signals import window_numbers
    from beaconpursuit.system.shape import shape_from_state
    from beaconpursuit.theory.pure_shape import manifold_distance, pure_shape_from_shape

    live = np.flatnonzero(fig2_batch.status == "success")[:8]
    assert live.size == 8
    tail = fig2_batch.states[-40:]
    beacon = np.zeros((fig2_batch.size, 2))
    win = window_numbers(tail, beacon, live)
    for j, b in enumerate(live):
        sh = shape_from_state(tail[:, b])
        d = sh - sh[-1]
        ang = np.abs(wrap_angle(d[..., [1, 2, 4]])).max()
        scale = sh[-1, :, 3].mean()
        spread = max(ang, np.abs(d[..., [0, 3]]).max() / scale)
        # abs: a settled member's spreads are differences of equal numbers, so two orders of
        # the same arithmetic give them to a few ulp of the shape variables (|z| ~ 10), not
        # relatively; the classifier compares them with tolerances of 1e-6 and more.
        assert win["shape_spread"][j] == pytest.approx(spread, rel=1e-9, abs=1e-12)
        z = pure_shape_from_shape(sh)[:, 2:].reshape(40, 10, 5)
        dz = z - z[-1]
        dz[..., :3] = wrap_angle(dz[..., :3])
        dz[..., 3:] /= np.abs(z[-1, :, 3:])
        assert win["pure_shape_spread"][j] == pytest.approx(np.abs(dz).max(), rel=1e-9, abs=1e-12)
        dist = [float(manifold_distance(sh[-1], k)) for k in range(1, 10)]
        assert win["manifold_k"][j] == 1 + int(np.argmin(dist))
        assert win["manifold_distance"][j] == pytest.approx(min(dist), rel=1e-12)
        logm = np.log(sh[..., 3].mean(axis=-1))
        thirds = [logm[idx].mean() for idx in np.array_split(np.arange(40), 3)]
        assert win["growth"][j] == pytest.approx(thirds[2] - thirds[0], rel=1e-9, abs=1e-13)


# -- the thresholds: a planted run just above and just below each one ------------------------
#
# A regular triangle about the beacon, scaled by exp(log_s(t)), 401 frames at t = 0, 1, ..., 400:
# the default window is the last 101 frames (t >= 300), every rho_ib is the same, and
# log(mean rho_ib) = log_s + const, so growth, monotonicity and the autocorrelation are set by
# log_s and measured here with numpy, independently of the compiled kernels.

TIMES = np.arange(401.0)
WINDOW = TIMES >= 300.0  # the last quarter of the span (window = 0.25)


def _scaled_ring(log_s: np.ndarray) -> Trajectory:
    p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    states = np.repeat(ring_state(3, 2.0)[None], TIMES.size, axis=0)
    states[..., :2] *= np.exp(log_s)[:, None, None]
    return Trajectory(TIMES, states, p, "success")


def _growth(log_s: np.ndarray) -> float:
    thirds = [part.mean() for part in np.array_split(log_s[WINDOW], 3)]
    return thirds[2] - thirds[0]


def _peak_autocorrelation(traj: Trajectory) -> tuple[float, int]:
    """(r(k), k) at the highest peak of rho_ib's autocorrelation after its first zero crossing.

    The estimator of :func:`period_of`'s docstring, written out with numpy.
    """
    x = np.hypot(traj.states[WINDOW, :, 0], traj.states[WINDOW, :, 1])
    x = x - x.mean(axis=0)
    L = x.shape[0]
    lags = np.arange(L // 2 + 1)
    r = np.array([(x[: L - k] * x[k:]).sum() / (L - k) for k in lags]) / ((x * x).sum() / L)
    first = int(np.argmax(r < 0))
    k = first + int(np.argmax(r[first:]))
    return float(r[k]), k


@pytest.mark.parametrize(
    ("threshold", "options"), [(0.05, ClassifyOptions()), (0.2, ClassifyOptions(growth=0.2))]
)
@pytest.mark.parametrize("sign", [+1.0, -1.0])
def test_a_steady_spiral_needs_growth_above_the_threshold(threshold, options, sign):
    """A steady exponential ramp: a spiral just above `growth`, not settled just below."""
    ramp = TIMES / _growth(TIMES)  # growth 1
    labels = {}
    for factor in (1.01, 0.99):
        log_s = sign * factor * threshold * ramp
        out = classify(_scaled_ring(log_s), options)
        assert out.growth == pytest.approx(sign * factor * threshold, rel=1e-9)
        assert out.monotonicity == 1.0 and out.shape_spread > options.tol
        labels[factor] = out.label
    spiral = "spiral_out" if sign > 0 else "spiral_in"
    assert labels == {1.01: spiral, 0.99: "not_settled"}


def _steps(n_up: int, up: float = 0.01, down: float = 0.002) -> np.ndarray:
    """log_s: constant before the window, then 100 interleaved steps, n_up of +up, others -down."""
    d = np.full(100, up)
    d[np.round(np.linspace(0, 99, 100 - n_up)).astype(int)] = -down
    assert (d > 0).sum() == n_up
    return np.concatenate([np.zeros(300), np.cumsum(np.concatenate([[0.0], d]))])


@pytest.mark.parametrize(
    ("threshold", "options"),
    [(0.8, ClassifyOptions()), (0.5, ClassifyOptions(monotonicity=0.5))],
)
def test_a_spiral_needs_monotonicity_at_least_the_threshold(threshold, options):
    """Growth far above `growth`, thirds ordered; the share of rising steps decides."""
    at = round(100 * threshold)
    labels = {}
    for n_up in (at + 1, at, at - 1):
        log_s = _steps(n_up)
        thirds = [part.mean() for part in np.array_split(log_s[WINDOW], 3)]
        assert thirds[0] < thirds[1] < thirds[2] and _growth(log_s) > 4 * options.growth
        out = classify(_scaled_ring(log_s), options)
        assert out.monotonicity == n_up / 100
        labels[n_up] = out.label
    # at the threshold itself counts (>=): n_up / 100 is the double nearest the threshold
    assert labels == {at + 1: "spiral_out", at: "spiral_out", at - 1: "not_settled"}


def _noisy_wave(c: float, period: int = 30) -> np.ndarray:
    noise = np.random.default_rng(7).standard_normal(TIMES.size)
    return 0.05 * (np.sin(2 * np.pi * TIMES / period) + c * noise)


def _wave_with_periodicity(target: float) -> Trajectory:
    """A sine of period 30 with as much seeded noise as brings its peak r(k) to `target`.

    One period fits in half the window, so the peak is near lag 30 (not at a multiple).
    """
    lo, hi = 0.0, 3.0  # r(30) falls from ~1 to well below 0.5 over this range
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _peak_autocorrelation(_scaled_ring(_noisy_wave(mid)))[0] > target:
            lo = mid
        else:
            hi = mid
    traj = _scaled_ring(_noisy_wave(0.5 * (lo + hi)))
    assert _peak_autocorrelation(traj)[0] == pytest.approx(target, rel=1e-9)
    return traj


@pytest.mark.parametrize(
    ("threshold", "options"),
    [(0.8, ClassifyOptions()), (0.6, ClassifyOptions(periodicity=0.6))],
)
def test_periodic_needs_the_autocorrelation_at_least_the_threshold(threshold, options):
    labels = {}
    for factor in (1.01, 0.99):
        traj = _wave_with_periodicity(factor * threshold)
        corr, lag = _peak_autocorrelation(traj)
        assert abs(lag - 30) <= 3  # the sine's period (frames of one time unit), give or take noise
        out = classify(traj, options)
        assert abs(out.growth) < 0.5 * options.growth and out.monotonicity < options.monotonicity
        assert out.shape_spread > options.tol
        if out.label == "periodic":
            assert out.periodicity == pytest.approx(corr, rel=1e-9)
            assert out.period == pytest.approx(lag, abs=1.0)  # refined by a parabola
        labels[factor] = out.label
    assert labels == {1.01: "periodic", 0.99: "not_settled"}


@pytest.mark.parametrize(
    ("threshold", "options"), [(0.05, ClassifyOptions()), (0.2, ClassifyOptions(growth=0.2))]
)
def test_periodic_needs_growth_at_most_the_threshold(threshold, options):
    """A clean sine (periodicity ~1, half its steps rising) on a drift: bounded or not."""
    wave = 0.3 * np.sin(2 * np.pi * TIMES / 20)
    ramp = TIMES / _growth(TIMES)
    labels = {}
    for factor in (0.99, 1.01):
        drift = factor * threshold - _growth(wave)
        log_s = wave + drift * ramp
        out = classify(_scaled_ring(log_s), options)
        assert out.growth == pytest.approx(factor * threshold, rel=1e-9)
        assert out.monotonicity < options.monotonicity
        assert _peak_autocorrelation(_scaled_ring(log_s))[0] > options.periodicity
        labels[factor] = out.label
    assert labels == {0.99: "periodic", 1.01: "not_settled"}
