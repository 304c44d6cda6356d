r"""Integrators of the closed loop `Explicit_MODEL` + `u_i_top_level`, with collision guards.

Every method in :data:`METHODS` has one contract, ``run(params, initial (n, 3), t0, options:
RunOptions) -> MethodOutput``, and saves frames at ``t0 + k dt`` for every ``save_every``-th step
k (plus the initial state; the last step is always stored). ``"rk4"`` is one compiled, parallel
numba call (:func:`rk4_batch`) that advances B independent members, each with its own
coefficient table, so parameter sweeps run in one call. ``"dop853"`` and ``"rk45"`` drive the
same compiled field (:func:`~beaconpursuit.system.dynamics.member_field`) through
:func:`scipy.integrate.solve_ivp`, with a terminal event on the smallest guarded distance.

The guard checks the pursuit pairs (i, i+1) (every pair with ``collision_pairs="all"``) and the
agent-beacon distances against ``collision_distance``, and that the state is finite. For RK4 the
distance is the closest approach along the straight segment between the step ends, so agents
cannot pass through each other unseen within one step. A member that violates the guard stops
and keeps its last good state: no NaN or inf ever leaves the integrator.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Mapping
from typing import Any

import numba as nb
import numpy as np
import numpy.typing as npt
from scipy.integrate import solve_ivp

from .._types import FloatArray
from ..params import PursuitParams
from ..system.dynamics import kernel_coefficients, member_field
from .trajectory import STATUS_NAMES, truncate_at_stop

__all__ = [
    "COLLISION_PAIRS",
    "COLLISION_STATUS",
    "FAILED_STATUS",
    "METHODS",
    "SUCCESS_STATUS",
    "MethodOutput",
    "RawBatch",
    "RunOptions",
    "rk4_batch",
    "saved_steps",
]

SUCCESS_STATUS, COLLISION_STATUS, FAILED_STATUS = 0, 1, 2
"""Integer status codes of the compiled kernel; ``STATUS_NAMES[code]`` is the name."""


def _pursuit_pairs(n: int) -> npt.NDArray[np.int64]:
    pairs = np.sort(np.stack([np.arange(n), (np.arange(n) + 1) % n], axis=-1), axis=-1)
    return np.ascontiguousarray(np.unique(pairs, axis=0), dtype=np.int64)


def _all_pairs(n: int) -> npt.NDArray[np.int64]:
    i, j = np.triu_indices(n, k=1)
    return np.ascontiguousarray(np.stack([i, j], axis=-1), dtype=np.int64)


COLLISION_PAIRS: dict[str, Callable[[int], npt.NDArray[np.int64]]] = {
    "pursuit": _pursuit_pairs,
    "all": _all_pairs,
}
"""Which agent pairs the guard checks: name -> (n -> unique pairs (P, 2), i < j)."""


def saved_steps(n_steps: int, save_every: int) -> npt.NDArray[np.int64]:
    """Step indices of the saved frames: 0, save_every, 2 save_every, ..., and always n_steps.

    Examples
    --------
    >>> saved_steps(7, 3).tolist()
    [0, 3, 6, 7]
    >>> saved_steps(6, 3).tolist()
    [0, 3, 6]
    """
    steps = np.arange(0, n_steps + 1, save_every, dtype=np.int64)
    if steps[-1] != n_steps:
        steps = np.append(steps, np.int64(n_steps))
    return steps


# -- the compiled batched RK4 -------------------------------------------------------------------
@nb.njit(cache=True, nogil=True)
def _segment_min(ax0, ay0, ax1, ay1):  # pragma: no cover - compiled
    """Smallest |a(s)| for a(s) = a0 + s (a1 - a0), s in [0, 1]."""
    ex, ey = ax1 - ax0, ay1 - ay0
    ee = ex * ex + ey * ey
    s = min(1.0, max(0.0, -(ax0 * ex + ay0 * ey) / ee)) if ee > 0.0 else 0.0
    px, py = ax0 + s * ex, ay0 + s * ey
    return np.sqrt(px * px + py * py)


@nb.njit(cache=True, nogil=True)
def _guard(prev, new, bx, by, pairs):  # pragma: no cover - compiled
    """Closest approach over one step and finiteness: (finite, distance, i, j); j=-1 beacon.

    The distances use positions only, so a step whose heading blew up because two agents met
    still reports the meeting (a collision) rather than a bare failure.
    """
    n = new.shape[0]
    finite = True
    best, bi, bj = np.inf, -1, -1
    for i in range(n):
        if not (np.isfinite(new[i, 0]) and np.isfinite(new[i, 1])):
            return False, best, bi, bj
        finite = finite and np.isfinite(new[i, 2])
    for p in range(pairs.shape[0]):
        i, j = pairs[p, 0], pairs[p, 1]
        d = _segment_min(
            prev[j, 0] - prev[i, 0], prev[j, 1] - prev[i, 1],
            new[j, 0] - new[i, 0], new[j, 1] - new[i, 1],
        )  # fmt: skip
        if d < best:
            best, bi, bj = d, i, j
    for i in range(n):
        d = _segment_min(bx - prev[i, 0], by - prev[i, 1], bx - new[i, 0], by - new[i, 1])
        if d < best:
            best, bi, bj = d, i, -1
    return finite, best, bi, bj


@nb.njit(cache=True, nogil=True)
def _stage(out, y, h, k):  # pragma: no cover - compiled
    """out = y + h k, elementwise over (n, 3)."""
    for i in range(y.shape[0]):
        for c in range(3):
            out[i, c] = y[i, c] + h * k[i, c]


@nb.njit(cache=True, nogil=True)
def _rk4_member(
    y0, coef, bx, by, dt, n_steps, save_every, threshold, pairs, frames
):  # pragma: no cover - compiled
    """Advance one member; frames (S, n, 3) is written in place. Scratch is allocated once.

    Returns (status, stop step, i, j, closest approach).
    """
    n = y0.shape[0]
    y = y0.copy()
    y_new = np.empty((n, 3))
    tmp = np.empty((n, 3))
    k1, k2, k3, k4 = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    trig = np.empty((n, 2))
    frames[0, :, :] = y
    frame = 1
    ok, best, bi, bj = _guard(y, y, bx, by, pairs)
    status = 1 if best < threshold else (0 if ok else 2)
    step = 0
    while status == 0 and step < n_steps:
        member_field(y, coef, bx, by, trig, k1)
        _stage(tmp, y, 0.5 * dt, k1)
        member_field(tmp, coef, bx, by, trig, k2)
        _stage(tmp, y, 0.5 * dt, k2)
        member_field(tmp, coef, bx, by, trig, k3)
        _stage(tmp, y, dt, k3)
        member_field(tmp, coef, bx, by, trig, k4)
        for i in range(n):
            for c in range(3):
                y_new[i, c] = y[i, c] + dt / 6.0 * (
                    k1[i, c] + 2.0 * k2[i, c] + 2.0 * k3[i, c] + k4[i, c]
                )
        ok, d, i, j = _guard(y, y_new, bx, by, pairs)
        if d < best:
            best, bi, bj = d, i, j
        # A meeting wins over a non-finite heading: the heading blows up because agents met.
        status = 1 if d < threshold else (0 if ok else 2)
        if status != 0:
            break
        y, y_new = y_new, y
        step += 1
        if step % save_every == 0 or step == n_steps:
            frames[frame, :, :] = y
            frame += 1
    for f in range(frame, frames.shape[0]):
        frames[f, :, :] = y
    return status, step, bi, bj, best


@nb.njit(cache=True, nogil=True)
def _rk4_into(b, y0, coef, beacon, dt, n, every, eps, pairs, out):  # pragma: no cover - compiled
    frames, status, stop, agents, dist = out
    s, k, i, j, d = _rk4_member(
        y0[b], coef[b], beacon[b, 0], beacon[b, 1], dt, n, every, eps, pairs, frames[:, b]
    )
    status[b], stop[b], dist[b] = s, k, d
    agents[b, 0], agents[b, 1] = i, j


@nb.njit(cache=True, parallel=True)
def _rk4_parallel(y0, coef, beacon, dt, n, every, eps, pairs, out):  # pragma: no cover - compiled
    for b in nb.prange(y0.shape[0]):
        _rk4_into(b, y0, coef, beacon, dt, n, every, eps, pairs, out)


@nb.njit(cache=True)
def _rk4_serial(y0, coef, beacon, dt, n, every, eps, pairs, out):  # pragma: no cover - compiled
    # One member needs no threads: waking a pool costs more than a short run on a busy machine.
    for b in range(y0.shape[0]):
        _rk4_into(b, y0, coef, beacon, dt, n, every, eps, pairs, out)


@dataclasses.dataclass(frozen=True, eq=False)
class RawBatch:
    """What :func:`rk4_batch` returns.

    Attributes
    ----------
    steps : ndarray of int, shape (S,)
        Step index of each saved frame (see :func:`saved_steps`).
    states : ndarray, shape (S, B, n, 3)
        Saved frames; after a member stops, its frames repeat its last good state.
    status : ndarray of int, shape (B,)
        :data:`SUCCESS_STATUS`, :data:`COLLISION_STATUS` or :data:`FAILED_STATUS`.
    stop_step : ndarray of int, shape (B,)
        Step index of the last good state (``n_steps`` on success).
    agents, distance : ndarray of int, shape (B, 2); ndarray, shape (B,)
        The closest approach the guard saw and its pair (i, j), j = -1 the beacon.
    """

    steps: npt.NDArray[np.int64]
    states: FloatArray
    status: npt.NDArray[np.int64]
    stop_step: npt.NDArray[np.int64]
    agents: npt.NDArray[np.int64]
    distance: FloatArray


def rk4_batch(
    states0: npt.ArrayLike,
    coef: npt.ArrayLike,
    beacon: npt.ArrayLike,
    *,
    dt: float,
    n_steps: int,
    save_every: int = 1,
    collision_distance: float = 1e-3,
    collision_pairs: str = "pursuit",
) -> RawBatch:
    """Classical fixed-step RK4 for B independent members in one compiled call.

    Members run in parallel threads (numba ``prange``) when B > 1; each member's arithmetic is
    the same either way, so results do not depend on B.

    Inputs are not validated here (that is :func:`beaconpursuit.simulation.simulate_batch`'s
    job); they are converted to contiguous float64 arrays.

    Parameters
    ----------
    states0 : array_like, shape (B, n, 3)
        Initial states.
    coef, beacon : array_like, shapes (B, n, 9) and (B, 2)
        Per-member coefficient tables (:func:`~beaconpursuit.system.dynamics.kernel_coefficients`)
        and beacon positions.
    dt, n_steps, save_every : float, int, int
        Step size, number of steps; save every ``save_every``-th step (and always the last).
    collision_distance : float
        Guard threshold on pair and agent-beacon distances.
    collision_pairs : {"pursuit", "all"}
        Key of :data:`COLLISION_PAIRS`.

    Returns
    -------
    RawBatch
    """
    y0, c, bc = (np.ascontiguousarray(a, dtype=np.float64) for a in (states0, coef, beacon))
    B, n = y0.shape[0], y0.shape[1]
    steps = saved_steps(int(n_steps), int(save_every))
    frames = np.empty((steps.size, B, n, 3))
    status, stop, dist = np.empty(B, np.int64), np.empty(B, np.int64), np.empty(B)
    agents = np.empty((B, 2), dtype=np.int64)
    pairs = COLLISION_PAIRS[collision_pairs](n)
    eps = float(collision_distance)
    kernel = _rk4_serial if B == 1 else _rk4_parallel
    out = (frames, status, stop, agents, dist)
    kernel(y0, c, bc, float(dt), int(n_steps), int(save_every), eps, pairs, out)
    return RawBatch(steps, frames, status, stop, agents, dist)


# -- one contract for every method ----------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class RunOptions:
    """Validated options of one run (built by :func:`~beaconpursuit.simulate`).

    ``n_steps`` steps of ``dt`` span ``t_span``; the adaptive methods use ``dt`` and
    ``save_every`` only for the output grid, and ``rk4`` ignores ``rtol`` and ``atol``.
    """

    dt: float
    n_steps: int
    save_every: int = 1
    rtol: float = 1e-9
    atol: float = 1e-12
    collision_distance: float = 1e-3
    collision_pairs: str = "pursuit"


@dataclasses.dataclass(frozen=True, eq=False)
class MethodOutput:
    """One run of a method in :data:`METHODS`, truncated at its stop.

    ``times`` (T,) and ``states`` (T, n, 3) end at ``stop_time``, the time of the last good
    state; ``agents`` (j = -1: the beacon) and ``distance`` describe the collision when
    ``status == "collision"``; ``stats`` holds counters (``nfev``).
    """

    times: FloatArray
    states: FloatArray
    status: str
    stop_time: float
    agents: tuple[int, int]
    distance: float
    message: str = ""
    stats: Mapping[str, Any] = dataclasses.field(default_factory=dict)


def _run_rk4(
    params: PursuitParams, initial: FloatArray, t0: float, opt: RunOptions
) -> MethodOutput:
    raw = rk4_batch(
        initial[None], kernel_coefficients(params)[None], params.beacon[None], dt=opt.dt,
        n_steps=opt.n_steps, save_every=opt.save_every,
        collision_distance=opt.collision_distance, collision_pairs=opt.collision_pairs,
    )  # fmt: skip
    stop_time = t0 + int(raw.stop_step[0]) * opt.dt
    t, s = truncate_at_stop(t0 + raw.steps * opt.dt, raw.states[:, 0], stop_time)
    agents = (int(raw.agents[0, 0]), int(raw.agents[0, 1]))
    status = STATUS_NAMES[int(raw.status[0])]
    stats = {"nfev": 4 * int(raw.stop_step[0])}
    return MethodOutput(t, s, status, stop_time, agents, float(raw.distance[0]), stats=stats)


def _closest(
    state: FloatArray, beacon: FloatArray, pairs: npt.NDArray[np.int64]
) -> tuple[float, int, int]:
    """Smallest guarded distance of one state (n, 3) and its pair (j = -1: the beacon)."""
    r = state[:, :2]
    d_pair = np.hypot(*(r[pairs[:, 1]] - r[pairs[:, 0]]).T)
    d_all = np.concatenate([d_pair, np.hypot(*(beacon - r).T)])
    k = int(np.argmin(d_all))
    if k < d_pair.size:
        return float(d_all[k]), int(pairs[k, 0]), int(pairs[k, 1])
    return float(d_all[k]), k - d_pair.size, -1


def _run_scipy(
    solver: str, params: PursuitParams, initial: FloatArray, t0: float, opt: RunOptions
) -> MethodOutput:
    n = params.n
    grid = t0 + saved_steps(opt.n_steps, opt.save_every) * opt.dt
    coef = kernel_coefficients(params)
    bx, by = float(params.beacon[0]), float(params.beacon[1])
    pairs = COLLISION_PAIRS[opt.collision_pairs](n)
    trig = np.empty((n, 2))
    d0, i0, j0 = _closest(initial, params.beacon, pairs)
    if d0 < opt.collision_distance:
        return MethodOutput(grid[:1], initial[None].copy(), "collision", t0, (i0, j0), d0)

    def fun(t: float, y: FloatArray) -> FloatArray:
        out = np.empty((n, 3))
        member_field(y.reshape(n, 3), coef, bx, by, trig, out)
        return out.reshape(-1)

    def event(t: float, y: FloatArray) -> float:
        return _closest(y.reshape(n, 3), params.beacon, pairs)[0] - opt.collision_distance

    event.terminal = True  # type: ignore[attr-defined]
    event.direction = -1  # type: ignore[attr-defined]
    sol = solve_ivp(
        fun, (t0, grid[-1]), initial.reshape(-1), method=solver, t_eval=grid, rtol=opt.rtol,
        atol=opt.atol, events=event,
    )  # fmt: skip
    stats = {"nfev": int(sol.nfev)}
    times = np.asarray(sol.t, dtype=float)
    states = np.asarray(sol.y, dtype=float).T.reshape(-1, n, 3)
    good = np.isfinite(states).all(axis=(1, 2))
    if not good.all():
        times, states = times[: np.argmin(good)], states[: np.argmin(good)]
        sol.status, sol.message = -1, "the solver produced a non-finite state"
    if sol.status == 1:
        t_e = float(sol.t_events[0][0])
        y_e = np.asarray(sol.y_events[0][0], dtype=float).reshape(n, 3)
        times = np.append(times[times < t_e], t_e)
        states = np.concatenate([states[: times.size - 1], y_e[None]])
        d, i, j = _closest(y_e, params.beacon, pairs)
        return MethodOutput(times, states, "collision", t_e, (i, j), d, stats=stats)
    if times.size == 0:
        times, states = grid[:1], initial[None].copy()
    status = "success" if sol.status == 0 else "failed"
    d, i, j = _closest(states[-1], params.beacon, pairs)
    t_stop = float(times[-1])
    return MethodOutput(times, states, status, t_stop, (i, j), d, str(sol.message), stats)


METHODS: dict[str, Callable[[PursuitParams, FloatArray, float, RunOptions], MethodOutput]] = {
    "rk4": _run_rk4,
    "dop853": functools.partial(_run_scipy, "DOP853"),
    "rk45": functools.partial(_run_scipy, "RK45"),
}
"""Integration methods: name -> runner with the contract in the module docstring."""

FIXED_STEP_METHODS: frozenset[str] = frozenset({"rk4"})
"""Methods that take the fixed step ``dt`` (the others use ``dt`` only for the output grid)."""
