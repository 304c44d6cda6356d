r"""Integrators of the closed loop `Explicit_MODEL` + `u_i_top_level`, with collision guards.

Every method in :data:`METHODS` has one contract, ``run(params, initial (n, 3), t0, options:
RunOptions) -> MethodOutput``, and saves frames at ``t0 + k dt`` for every ``save_every``-th step
k (plus the initial state; the last step is always stored).

* ``"rk4"`` - fixed-step RK4, compiled (:func:`rk4_batch`): B independent members, each with
  its own parameters, in one call, on one of the kernels of :data:`KERNELS` (chosen from B and
  n, or forced with ``kernel=``); they agree bitwise. It is the classical RK4 tableau applied
  to the lifted state (x, y, h, x_i) in which the heading vector x_i = (cos h, sin h) is a
  state of its own within a step (dx_i/dt = (dh/dt) y_i), projected back to
  (cos h, sin h) at every step's end: one sine and cosine per agent-step instead of four.
  It is fourth order like RK4 on (x, y, h) and differs from it by O(dt^4) (1.6e-9 after one
  time unit at dt = 0.01 for the six-agent rings of tests/test_engine_kernels.py).
* ``"dopri5"`` - Dormand-Prince 5(4) with per-member step control and dense output, compiled
  (:func:`dopri5_batch`); accuracy set by ``rtol``/``atol``.
* ``"dop853"``, ``"rk45"``, ``"rk23"``, ``"lsoda"``, ``"radau"``, ``"bdf"`` -
  :func:`scipy.integrate.solve_ivp` (its method of that name) on the compiled field
  (:func:`~beaconpursuit.system.dynamics.member_field`), with a terminal event on the
  smallest guarded distance.

The guard checks the pursuit pairs (i, i+1) (every pair with ``collision_pairs="all"``) and the
agent-beacon distances against ``collision_distance``, and that the state is finite. For RK4 the
distance is the closest approach along the straight segment between the step ends, so agents
cannot pass through each other unseen within one step; "dopri5" resamples a suspicious step on
its dense output and stops at the crossing time. A member that violates the guard stops with
status "collision" (or "failed" for a non-finite state) and keeps its last good state, while
the other members carry on: no NaN or inf ever leaves the integrator.

RK4 also stops a member whose step turns an agent by more than pi rad (half a turn), with
status "step_too_large": such a step cannot resolve the motion, and the positions of the
lifted scheme run away from there (``engine.arith.TURN_MAX``). ``RawBatch.stable_dt`` then
estimates the largest stable step, :data:`RK4_STABLE` over the largest heading gain at the last
good state (:func:`stable_dt`). "dopri5" needs no such test: its step control rejects the
steps that its error estimate does not accept.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.integrate import solve_ivp

from .._types import FloatArray
from ..checks import choice, instance, integer, real
from ..errors import InvalidParameterError, ResourceError, ShapeError, show_value
from ..params import PursuitParams
from ..system.dynamics import kernel_coefficients, member_field
from ..system.field import member_rates
from ..system.laws import PAPER_LAW, Law, Resolved, folded_coefficients
from .engine import drivers as _engine
from .engine.arith import RK4_STABLE, heading_gain
from .engine.generate import kernels
from .trajectory import STATUS_NAMES, truncate_at_stop

__all__ = [
    "COLLISION_PAIRS",
    "COLLISION_STATUS",
    "FAILED_STATUS",
    "FAILURES",
    "FIXED_STEP_METHODS",
    "GENERAL_KERNEL",
    "KERNELS",
    "METHODS",
    "RK4_STABLE",
    "RTOL_MIN",
    "STEP_TOO_LARGE_STATUS",
    "SUCCESS_STATUS",
    "MethodOutput",
    "RawBatch",
    "RunOptions",
    "available_memory",
    "check_frames_memory",
    "check_kernel",
    "choose_kernel",
    "dopri5_batch",
    "member_output",
    "resolve_method",
    "rk4_batch",
    "saved_count",
    "saved_steps",
    "stable_dt",
    "step_too_large_reason",
]

SUCCESS_STATUS, COLLISION_STATUS, FAILED_STATUS, STEP_TOO_LARGE_STATUS = 0, 1, 2, 3
"""Integer status codes of the compiled kernel; ``STATUS_NAMES[code]`` is the name."""

_STATE_NOT_FINITE = 1
FAILURES: Mapping[int, str] = MappingProxyType(
    {
        0: "",
        _STATE_NOT_FINITE: "the state left the finite range",
        _engine.STEP_TOO_SMALL: "step size too small: the step control took the step below "
        "10 eps max(1, |t|) without meeting the tolerances (too tight for this state, or trial "
        "steps that left the finite range)",
        _engine.STEP_NOT_FINITE: "the step size is not finite (NaN or inf, from a non-finite "
        "initial state, coefficient, tolerance or end time)",
    }
)
"""Why a member stopped with :data:`FAILED_STATUS`: code (``RawBatch.failure``) -> reason (0: it
did not fail). RK4 fails only when its state leaves the finite range; Dormand-Prince when its
step control gives up."""

RTOL_MIN = 100 * np.finfo(np.float64).eps
"""Smallest ``rtol`` of "dopri5", scipy's floor (which scipy clamps to, with a warning): below
it the error estimate is rounding error, which no step size brings under the tolerance."""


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


def saved_count(n_steps: int, save_every: int) -> int:
    """How many frames :func:`saved_steps` gives, without building them.

    Examples
    --------
    >>> saved_count(7, 3), saved_count(6, 3), saved_count(0, 1)
    (4, 3, 1)
    """
    return n_steps // save_every + 1 + (n_steps % save_every != 0)


def available_memory() -> int | None:
    """Bytes of memory the system can give a process now without swapping: ``MemAvailable``
    of ``/proc/meminfo`` (Linux), else the free physical pages (``os.sysconf``), else None."""
    import os

    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):
        return None


def _size(nbytes: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes:.3g} bytes"


def check_frames_memory(
    n_steps: int, save_every: int, members: int, n: int, *, copies: int = 1
) -> int:
    """The bytes of a run's saved frames (S, B, n, 3) and their times; raises if they exceed
    the memory available (:func:`available_memory`; no check where it is unknown).

    ``copies`` counts the frames held at once (the scipy methods hold their solution and
    its reshaped copy). Returns the number of frames S.

    Raises
    ------
    ResourceError
        Naming the size, the memory available and the settings that reduce it (`save_every`,
        `t_span`, `dt`).
    """
    frames = saved_count(n_steps, save_every)
    need = copies * frames * (members * n * 3 * 8 + 16)
    free = available_memory()
    if free is not None and need > free:
        who = f"{members} x {n} agents" if members > 1 else f"{n} agents"
        raise ResourceError(
            f"`save_every`: the saved frames need {_size(need)} ({frames:.4g} frames of {who}), "
            f"more than the {_size(free)} of memory available; raise `save_every` (now "
            f"{save_every}), shorten `t_span` or take a larger `dt`"
        )
    return frames


def _extra_pairs(n: int, collision_pairs: str) -> npt.NDArray[np.int64]:
    """The guarded pairs beyond the pursuit pairs (i, i+1), which every kernel checks itself."""
    if collision_pairs == "pursuit":
        return np.zeros((0, 2), dtype=np.int64)
    pairs = COLLISION_PAIRS[collision_pairs](n)
    i, j = pairs[:, 0], pairs[:, 1]
    pursuit = (j - i == 1) | ((i == 0) & (j == n - 1))
    return np.ascontiguousarray(pairs[~pursuit])


def _graph_extra(successor: npt.NDArray[np.int64], collision_pairs: str) -> npt.NDArray[np.int64]:
    """The guarded pairs beyond the graph's pursuit pairs (i, s(i)), which the general kernels
    check themselves: none for "pursuit", every other pair for "all"."""
    n = successor.size
    if collision_pairs == "pursuit":
        return np.zeros((0, 2), dtype=np.int64)
    pairs = COLLISION_PAIRS[collision_pairs](n)
    i = np.flatnonzero(successor >= 0)
    j = successor[i]
    own = np.minimum(i, j) * n + np.maximum(i, j)  # the graph's pairs as keys i n + j, i < j
    return np.ascontiguousarray(pairs[~np.isin(pairs[:, 0] * n + pairs[:, 1], own)])


GENERAL_KERNEL = "general"
"""The name in ``RawBatch.kernel`` of the kernels that run any graph, beacons and law (a run
with ``resolved`` whose ``fixed_beacon`` is None): ``engine.general``."""


def _general(resolved: Any, n: int) -> Resolved | None:
    """``resolved`` checked for n agents: the general kernels' setup, or None for today's
    kernels (``resolved`` None, or the paper's configuration, ``fixed_beacon`` set)."""
    if resolved is None:
        return None
    instance("resolved", resolved, Resolved)
    if resolved.n != n:
        raise ShapeError(
            f"`resolved` is for n = {resolved.n} agents but `states0` holds {n} agents"
        )
    return None if resolved.fixed_beacon is not None else resolved


def _law_of(law: Law, resolved: Any) -> Law:
    """The law of a run: ``law`` when given, else that of ``resolved`` (when given)."""
    instance("law", law, Law)
    if law is PAPER_LAW and isinstance(resolved, Resolved):
        return resolved.law
    return law


def _fixed_beacon(resolved: Resolved | None, bc: FloatArray) -> FloatArray:
    """The beacons (B, 2) of today's kernels: those given, or the one of ``resolved``'s own
    ``beacons`` (a setup whose beacon is a Fixed motion rather than ``params.beacon``)."""
    if resolved is None or resolved.fixed_beacon is None or resolved.setup.beacons is None:
        return bc
    return np.ascontiguousarray(np.broadcast_to(resolved.fixed_beacon, bc.shape), np.float64)


# -- kernels ----------------------------------------------------------------------------------
KERNELS: Mapping[str, tuple[str, ...]] = _engine.KERNELS
"""The compiled kernels of each compiled method: "rk4" -> ("lanes", "member", "blocks"),
"dopri5" -> ("member",). ``kernel="auto"`` picks one with :func:`choose_kernel`."""


def choose_kernel(method: str, size: int, n: int, threads: int | None = None) -> str:
    """The kernel that ``kernel="auto"`` runs for ``size`` members of ``n`` agents.

    An ensemble runs members innermost ("lanes") when its groups of 8 fill enough lanes and
    threads to beat a member per thread at 3/4 of the speed per core (about 16 members or more
    on 2 threads), up to rings of ``LANES_MAX_N`` = 4096 agents; one run (or fewer members than
    threads) of at least ``BLOCKS_MIN_N`` = 20,000 agents shares each step's blocks among the
    threads ("blocks"); everything else runs a member per thread, SIMD across its agents
    ("member"). ``threads`` None: ``numba.get_num_threads()``.

    Examples
    --------
    >>> choose_kernel("rk4", 10_000, 10, threads=2), choose_kernel("rk4", 1, 10**6, threads=2)
    ('lanes', 'blocks')
    >>> choose_kernel("rk4", 3, 10, threads=2), choose_kernel("dopri5", 500, 10, threads=2)
    ('member', 'member')
    """
    return _engine.choose_kernel(method, size, n, _threads(threads))


def check_kernel(method: str, kernel: Any) -> str:
    """``kernel`` validated for ``method``: "auto" or a name in ``KERNELS[method]``.

    Raises
    ------
    InvalidParameterError
        Naming the method, the allowed kernels and the value.
    """
    allowed = ("auto", *KERNELS.get(method, ()))
    return choice("kernel", kernel, allowed, context=f" for method {show_value(method)}")


def _threads(threads: Any) -> int:
    """``threads``, an integer >= 1, or None: the engine's default."""
    checked = integer("threads", threads, 1, or_none=True)
    return _engine.default_threads() if checked is None else checked


def _check_grid(dt: Any, n_steps: Any, save_every: Any) -> tuple[float, int, int]:
    """(dt, n_steps, save_every): dt finite and > 0, integers n_steps >= 0 and save_every >= 1,
    and a finite end time n_steps dt."""
    dt = real("dt", dt, above=0.0)
    n_steps = integer("n_steps", n_steps, 0)
    save_every = integer("save_every", save_every, 1)
    if not math.isfinite(n_steps * dt):
        raise InvalidParameterError(
            f"`n_steps * dt` (the end time) must be finite, got {n_steps} * {show_value(dt)}"
        )
    return dt, n_steps, save_every


@dataclasses.dataclass(frozen=True, eq=False)
class RawBatch:
    """What :func:`rk4_batch` and :func:`dopri5_batch` return.

    Attributes
    ----------
    steps : ndarray of int, shape (S,)
        Grid step index of each saved frame (see :func:`saved_steps`): frame s is at
        ``t0 + steps[s] * dt``.
    states : ndarray, shape (S, B, n, 3)
        Saved frames; after a member stops, its frames repeat its last good state.
    status : ndarray of int, shape (B,)
        :data:`SUCCESS_STATUS`, :data:`COLLISION_STATUS` or :data:`FAILED_STATUS`.
    stop_step : ndarray of int, shape (B,)
        RK4: step index of the last good state (``n_steps`` on success). Dormand-Prince:
        the number of accepted steps.
    agents, distance : ndarray of int, shape (B, 2); ndarray, shape (B,)
        The closest approach the guard saw and its pair (i, j), j = -1 the beacon.
    stop_time : ndarray, shape (B,)
        Time of the last good state after t0 (RK4: ``stop_step * dt``; Dormand-Prince: the
        crossing time of a collision).
    failure : ndarray of int, shape (B,)
        Why a member with :data:`FAILED_STATUS` failed, a key of :data:`FAILURES` (0 for the
        others).
    kernel : str
        The kernel that ran (a name in ``KERNELS[method]``).
    stats : Mapping
        Per-member counters, arrays (B,): ``nfev`` and, for Dormand-Prince, ``accepted``
        and ``rejected``.
    stable_dt : ndarray, shape (B,), or None
        For a member with :data:`STEP_TOO_LARGE_STATUS`, the estimate of the largest stable
        step of :func:`stable_dt` at its last good state; NaN for the others (None: not given).
    """

    steps: npt.NDArray[np.int64]
    states: FloatArray
    status: npt.NDArray[np.int64]
    stop_step: npt.NDArray[np.int64]
    agents: npt.NDArray[np.int64]
    distance: FloatArray
    stop_time: FloatArray
    failure: npt.NDArray[np.int64]
    kernel: str
    stats: Mapping[str, npt.NDArray[np.int64]] = dataclasses.field(default_factory=dict)
    stable_dt: FloatArray | None = None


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
    kernel: str = "auto",
    threads: int | None = None,
    law: Law = PAPER_LAW,
    resolved: Resolved | None = None,
    t0: float = 0.0,
) -> RawBatch:
    """Fixed-step RK4 (the lifted form of the module docstring) for B independent members in
    one compiled call.

    Every kernel evaluates the same IEEE operations in the same order, so the result does not
    depend on the kernel, on B or on the number of threads (bitwise). A member whose step turns
    an agent by more than pi rad stops at its last good state with
    :data:`STEP_TOO_LARGE_STATUS`, its estimate of the largest stable step in ``stable_dt``.

    The arguments are validated (shapes, finiteness, the options' rules, as in
    :func:`~beaconpursuit.simulation.simulate_batch`) in one pass over the arrays; they are then
    converted to contiguous float64 arrays (any real dtype and layout is accepted). Initial
    states are not checked for coincident agents: a guarded pair that starts within
    ``collision_distance`` stops at step 0 with status "collision".

    Parameters
    ----------
    states0 : array_like, shape (B, n, 3)
        Initial states.
    coef, beacon : array_like, shapes (B, n, 9) and (B, 2)
        Per-member coefficient tables (:func:`~beaconpursuit.system.dynamics.kernel_coefficients`)
        and beacon positions.
    dt, n_steps, save_every : float, int, int
        Step size (finite, > 0), number of steps (>= 0; 0 gives the initial frame only); save
        every ``save_every``-th step (>= 1; and always the last). ``n_steps * dt`` must be
        finite.
    collision_distance : float
        Guard threshold on pair and agent-beacon distances, finite and >= 0.
    collision_pairs : {"pursuit", "all"}
        Key of :data:`COLLISION_PAIRS`.
    kernel : {"auto", "lanes", "member", "blocks"}
        See :data:`KERNELS` and :func:`choose_kernel`.
    threads : int or None
        Worker threads (None: ``numba.get_num_threads()``).
    law : Law
        The closed-loop law (:mod:`~beaconpursuit.system.laws`); ``coef`` is folded by its
        ``fold``. Left at :data:`~beaconpursuit.system.laws.PAPER_LAW` with ``resolved``
        given: ``resolved.law``.
    resolved : Resolved or None
        A :class:`~beaconpursuit.system.laws.LawSetup` resolved for the n agents. When its
        ``fixed_beacon`` is None (a pursuit graph other than the ring i + 1, moving or several
        beacons), the general kernels run it (``RawBatch.kernel`` is :data:`GENERAL_KERNEL`,
        whatever ``kernel`` names): ``coef`` is ``resolved.coefficients(params)``, ``beacon``
        is ignored, the beacons are placed at every stage's time ``t0 + k dt + c dt``, and
        ``collision_pairs="pursuit"`` guards the graph's pairs (i, s(i)); every agent is
        guarded against its own beacon. Otherwise (None, or the paper's configuration) the
        kernels above run, with the same bits as without it.
    t0 : float
        The time of the initial state (where the moving beacons are), finite.

    Returns
    -------
    RawBatch

    Raises
    ------
    ShapeError
        If an array does not convert to float64, ``states0`` is not (B, n, 3) with B >= 1 and
        n >= 2, ``coef`` not (B, n, 9) or ``beacon`` not (B, 2) (the same B and n), or
        ``states0`` holds NaN or inf.
    InvalidParameterError
        If ``coef`` or ``beacon`` holds NaN or inf, or an option breaks its rule above (or
        ``kernel``, ``threads``); the message names the argument, the rule and the value.
    ResourceError
        If the saved frames would not fit in the memory available
        (:func:`check_frames_memory`).
    """
    kernel = check_kernel("rk4", kernel)
    nthreads = _threads(threads)
    dt, n_steps, save_every = _check_grid(dt, n_steps, save_every)
    eps = real("collision_distance", collision_distance, at_least=0.0)
    extra_pairs = choice("collision_pairs", collision_pairs, sorted(COLLISION_PAIRS))
    t0 = real("t0", t0)
    law = _law_of(law, resolved)
    y0, raw, bc = _states_and_table(states0, coef, beacon, resolved)
    B, n = y0.shape[0], y0.shape[1]
    general = _general(resolved, n)
    if general is not None:
        kernel = GENERAL_KERNEL
    elif kernel == "auto":
        kernel = _engine.choose_kernel("rk4", B, n, nthreads)
    check_frames_memory(n_steps, save_every, B, n)
    steps = saved_steps(n_steps, save_every)
    out = _engine.rk4_outputs(steps.size, B, n)
    frames, status, stop, agents, dist = out
    succ = None
    if general is None:
        extra = _extra_pairs(n, extra_pairs)
        run = kernels(law).run_rk4
        bc = _fixed_beacon(resolved, bc)
        run(kernel, y0, raw, bc, dt, n_steps, save_every, eps * eps, extra, out, nthreads)
    else:
        succ = general.successor
        extra = _graph_extra(succ, extra_pairs)
        kern = kernels(law, general.encoded.path)
        kern.general_rk4(
            y0, raw, succ, general.beacon_of, general.encoded, t0, dt,
            n_steps, save_every, eps * eps, extra, out, nthreads,
        )  # fmt: skip
    failure = np.where(status == FAILED_STATUS, _STATE_NOT_FINITE, 0).astype(np.int64)
    stable = np.full(B, np.nan)
    big = np.flatnonzero(status == STEP_TOO_LARGE_STATUS)
    if big.size:  # frames after a stop repeat the last good state
        stable[big] = stable_dt(raw[big], frames[-1, big], successor=succ)
    return RawBatch(
        steps, frames, status, stop, agents, dist, stop * dt, failure, kernel, {"nfev": 4 * stop},
        stable,
    )  # fmt: skip


def stable_dt(
    coef: npt.ArrayLike, states: npt.ArrayLike, *, successor: npt.ArrayLike | None = None
) -> FloatArray:
    r"""Estimate of the largest stable RK4 step of each member at a state.

    :data:`RK4_STABLE` (2.785, RK4's stability interval on the negative real axis) over the
    largest heading gain G of the member's agents,

    .. math::
        G = \max_i\; \nu_i \lambda \mu_{ib} + \nu_i (1 - \lambda) \mu_i
            + \nu_i (1 - \lambda) (1 + \nu_{i+1} / \nu_i) / \rho_i,

    which bounds both the heading rates ``|dh_i/dt|`` of `u_i_top_level` and the row sums of their
    Jacobian in the headings (the headings are the stiff part of the state: the positions move
    at the speeds nu_i). The pursuit distances rho_i are those of ``states``: close agents turn
    faster. An estimate, not a guarantee: the step that is stable for the linearised headings
    may still be too coarse for accuracy.

    Parameters
    ----------
    coef : array_like, shape (B, n, 9)
        :func:`~beaconpursuit.system.dynamics.kernel_coefficients` per member.
    states : array_like, shape (B, n, 3)
    successor : array_like of int, shape (n,), or None
        The pursuit graph s(i) (-1: no target) whose distances rho_i (the length of
        r_{s(i)} - r_i) enter G; None: the ring i + 1.

    Returns
    -------
    ndarray, shape (B,)

    Examples
    --------
    >>> from beaconpursuit.simulation.initial import ring_state
    >>> p = PursuitParams.from_common(10, lam=0.5, mu=50.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    >>> y = ring_state(10, 5.0)
    >>> round(float(stable_dt(kernel_coefficients(p)[None], y[None])[0]), 4)
    0.0553
    """
    folded = folded_coefficients(np.asarray(coef, dtype=np.float64))
    return RK4_STABLE / heading_gain(folded, states, successor=successor)


def step_too_large_reason(dt: float, stable: float) -> str:
    """Why a member stopped with status "step_too_large": dt and the stable step estimate.

    Examples
    --------
    >>> step_too_large_reason(0.5, 0.0534).split(" (")[0]
    'the step dt = 0.5 turned an agent by more than pi rad; the largest stable dt is about 0.053'
    """
    return (
        f"the step dt = {dt:g} turned an agent by more than pi rad; the largest stable dt is "
        f"about {stable:.2g} ({RK4_STABLE:g} over the largest heading gain at the last good "
        f"state)"
    )


def dopri5_batch(
    states0: npt.ArrayLike,
    coef: npt.ArrayLike,
    beacon: npt.ArrayLike,
    *,
    dt: float,
    n_steps: int,
    save_every: int = 1,
    rtol: float = 1e-9,
    atol: float = 1e-12,
    collision_distance: float = 1e-3,
    collision_pairs: str = "pursuit",
    kernel: str = "auto",
    threads: int | None = None,
    law: Law = PAPER_LAW,
    resolved: Resolved | None = None,
    t0: float = 0.0,
) -> RawBatch:
    """Dormand-Prince 5(4) for B independent members, each with its own step control.

    The members integrate from t0 to ``t0 + n_steps dt`` with steps chosen by the error
    estimate; frames are the dense output on the grid of :func:`rk4_batch` (``dt`` and
    ``save_every`` set the grid only). A colliding member stops at the time its guarded
    distance crosses ``collision_distance`` (located on the dense output).

    A member whose step control gives up stops with :data:`FAILED_STATUS` at its last
    accepted state, its reason in ``failure`` (:data:`FAILURES`): the step fell below
    ``10 eps max(1, |t|)``, or is not finite. Every member's loop ends, whatever the input.

    Parameters
    ----------
    states0, coef, beacon, dt, n_steps, save_every, collision_distance, collision_pairs
        As in :func:`rk4_batch`.
    rtol, atol : float
        Relative and absolute tolerances of the local error, per component: ``rtol`` finite
        and >= 100 eps = 2.2e-14 (scipy's floor; it clamps a smaller ``rtol`` with a warning,
        here it is an error), ``atol`` finite and > 0 (as in :func:`~beaconpursuit.simulate`:
        with ``atol = 0`` a component that is exactly 0 makes the error scale 0 / 0).
    kernel : {"auto", "member"}
    threads, law, resolved, t0
        As in :func:`rk4_batch` (a general setup's ``RawBatch.kernel`` is
        :data:`GENERAL_KERNEL`; its guard bounds how fast an agent closes on its beacon by the
        beacon's ``velocity_bound()``, and resamples every step of a custom path, whose bound
        is unknown).

    Returns
    -------
    RawBatch
        ``stop_step`` holds the number of accepted steps; ``stats`` the counters.

    Raises
    ------
    ShapeError, InvalidParameterError, ResourceError
        As in :func:`rk4_batch`, and for ``rtol`` or ``atol`` outside the rules above.
    """
    check_kernel("dopri5", kernel)
    nthreads = _threads(threads)
    dt, n_steps, save_every = _check_grid(dt, n_steps, save_every)
    rtol = real("rtol", rtol, at_least=RTOL_MIN, note=" (100 eps)")
    atol = real("atol", atol, above=0.0)
    thr = real("collision_distance", collision_distance, at_least=0.0)
    extra_pairs = choice("collision_pairs", collision_pairs, sorted(COLLISION_PAIRS))
    t0 = real("t0", t0)
    law = _law_of(law, resolved)
    y0, raw, bc = _states_and_table(states0, coef, beacon, resolved)
    general = _general(resolved, y0.shape[1])
    check_frames_memory(n_steps, save_every, y0.shape[0], y0.shape[1])
    steps = saved_steps(n_steps, save_every)
    if general is None:
        return _dopri5_raw(
            y0, raw, _fixed_beacon(resolved, bc), steps=steps, dt=dt, rtol=rtol, atol=atol,
            thr=thr, extra=_extra_pairs(y0.shape[1], extra_pairs), threads=nthreads, law=law,
        )  # fmt: skip
    return _dopri5_general(
        y0, raw, general, steps=steps, dt=dt, rtol=rtol, atol=atol, thr=thr,
        extra=_graph_extra(general.successor, extra_pairs), threads=nthreads, law=law, t0=t0,
    )  # fmt: skip


def _dopri5_general(
    y0: FloatArray,
    raw: FloatArray,
    general: Resolved,
    *,
    steps: npt.NDArray[np.int64],
    dt: float,
    rtol: float,
    atol: float,
    thr: float,
    extra: npt.NDArray[np.int64],
    threads: int,
    law: Law,
    t0: float,
    times: FloatArray | None = None,
) -> RawBatch:
    """:func:`dopri5_batch` on the general kernels, on arrays as :func:`_engine.inputs`
    returns them, unchecked (``extra`` from the graph, as ``_graph_extra`` gives it); the
    frames at ``times`` after t0 (``steps * dt`` unless given), as :func:`_dopri5_raw`."""
    B, n = y0.shape[0], y0.shape[1]
    grid = steps * dt if times is None else times
    out = _engine.dopri5_outputs(grid.size, B, n)
    frames, status, stop_time, counts, agents, dist, failure = out
    bound = [b.velocity_bound() for b in general.beacons]
    kern = kernels(law, general.encoded.path)
    kern.general_dopri5(
        y0, raw, general.successor, general.beacon_of, general.encoded, bound, t0, grid, rtol,
        atol, thr, extra, out, threads,
    )  # fmt: skip
    stats = {"nfev": counts[:, 0], "accepted": counts[:, 1], "rejected": counts[:, 2]}
    return RawBatch(
        steps, frames, status, counts[:, 1].copy(), agents, dist, stop_time, failure,
        GENERAL_KERNEL, stats,
    )  # fmt: skip


def _states_and_table(
    states0: Any, coef: Any, beacon: Any, resolved: Any
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`_engine.inputs` of the arguments; a general setup's ``beacon`` is ignored (its
    beacons are its own), so zeros of the members' shape stand in for it."""
    if resolved is not None and getattr(resolved, "fixed_beacon", 0) is None:
        size = np.shape(states0)[0] if np.ndim(states0) >= 1 else 0
        beacon = np.zeros((size, 2))
    return _engine.inputs(states0, coef, beacon)


def _dopri5_raw(
    y0: FloatArray,
    raw: FloatArray,
    bc: FloatArray,
    *,
    steps: npt.NDArray[np.int64],
    dt: float,
    rtol: float,
    atol: float,
    thr: float,
    extra: npt.NDArray[np.int64],
    threads: int,
    law: Law = PAPER_LAW,
    times: FloatArray | None = None,
) -> RawBatch:
    """:func:`dopri5_batch` on arrays as :func:`_engine.inputs` returns them, unchecked; the
    frames at ``times`` after the start (``steps * dt`` unless given)."""
    B, n = y0.shape[0], y0.shape[1]
    out = _engine.dopri5_outputs(steps.size, B, n)
    frames, status, stop_time, counts, agents, dist, failure = out
    grid = steps * dt if times is None else times
    kernels(law).run_dopri5(y0, raw, bc, grid, rtol, atol, thr, extra, out, threads)
    stats = {"nfev": counts[:, 0], "accepted": counts[:, 1], "rejected": counts[:, 2]}
    return RawBatch(
        steps, frames, status, counts[:, 1].copy(), agents, dist, stop_time, failure, "member",
        stats,
    )  # fmt: skip


# -- one contract for every method ----------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class RunOptions:
    """Validated options of one run (built by :func:`~beaconpursuit.simulate`).

    ``n_steps`` steps of ``dt`` span ``t_span``; the adaptive methods use ``dt`` and
    ``save_every`` only for the output grid, and ``rk4`` ignores ``rtol`` and ``atol``.
    ``kernel`` is "auto" or one of ``KERNELS[method]`` (only "auto" for the scipy methods).
    ``t_eval``, for the adaptive methods, replaces that grid: the absolute output times,
    increasing, within ``(t0, t0 + n_steps dt]`` or starting at ``t0`` (the frames are the
    states at exactly those times, as :func:`scipy.integrate.solve_ivp` stores them); None:
    the grid. A runner that does not read it is a fixed-step one (see
    :data:`FIXED_STEP_METHODS`). ``resolved``: the law, pursuit graph and beacons of the run
    (:meth:`~beaconpursuit.system.laws.LawSetup.resolve`); None: the paper's system, with the
    beacon at rest at ``params.beacon``.
    """

    dt: float
    n_steps: int
    save_every: int = 1
    rtol: float = 1e-9
    atol: float = 1e-12
    collision_distance: float = 1e-3
    collision_pairs: str = "pursuit"
    kernel: str = "auto"
    t_eval: FloatArray | None = None
    resolved: Resolved | None = None


@dataclasses.dataclass(frozen=True, eq=False)
class MethodOutput:
    """One run of a method in :data:`METHODS`, truncated at its stop.

    ``times`` (T,) and ``states`` (T, n, 3) end at ``stop_time``, the time of the last good
    state; ``agents`` (j = -1: the beacon) and ``distance`` describe the collision when
    ``status == "collision"``; ``stats`` holds counters (``nfev``) and, for the compiled
    methods, the ``kernel`` that ran; ``stable_dt`` the estimate of :func:`stable_dt` when
    ``status == "step_too_large"`` (else NaN).
    """

    times: FloatArray
    states: FloatArray
    status: str
    stop_time: float
    agents: tuple[int, int]
    distance: float
    message: str = ""
    stats: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    stable_dt: float = math.nan


def _one_member(raw: RawBatch, t0: float, dt: float) -> MethodOutput:
    stop_time = t0 + float(raw.stop_time[0])
    grid = t0 + raw.steps * dt
    if raw.status[0] == SUCCESS_STATUS:  # every frame is on the grid: a view, not a copy
        t, s = grid, raw.states[:, 0]
    else:
        t, s = truncate_at_stop(grid, raw.states[:, 0], stop_time)
    agents = (int(raw.agents[0, 0]), int(raw.agents[0, 1]))
    status = STATUS_NAMES[int(raw.status[0])]
    stats: dict[str, Any] = {k: int(v[0]) for k, v in raw.stats.items()}
    stats["kernel"] = raw.kernel
    # RK4's one failure, a non-finite state, is what the stop message says already
    code = int(raw.failure[0])
    message = FAILURES[code] if code != _STATE_NOT_FINITE else ""
    stable = math.nan if raw.stable_dt is None else float(raw.stable_dt[0])
    if raw.status[0] == STEP_TOO_LARGE_STATUS:
        message = step_too_large_reason(dt, stable)
    return MethodOutput(
        t, s, status, stop_time, agents, float(raw.distance[0]), message, stats, stable
    )


def member_output(raw: RawBatch, t0: float, dt: float) -> MethodOutput:
    """Member 0 of ``raw`` (from :func:`rk4_batch` or :func:`dopri5_batch`, started at t0)
    as the output of a method of :data:`METHODS`, truncated at its stop."""
    return _one_member(raw, t0, dt)


def _member_inputs(
    params: PursuitParams, t0: float, opt: RunOptions
) -> tuple[FloatArray, FloatArray, dict[str, Any]]:
    """The coefficient table (1, n, 9), the beacon (1, 2) and the law's keywords of one
    member's call of :func:`rk4_batch` or :func:`dopri5_batch` that starts at t0.

    The paper's system (``opt.resolved`` None) and any law on the ring with one beacon at rest
    run the paper's kernels (the law's); every other setup the general ones, which read the
    graph and the beacons from ``resolved`` at the stage times."""
    r = opt.resolved
    if r is None:
        return kernel_coefficients(params, broadcast=True)[None], params.beacon[None], {}
    if r.fixed_beacon is not None:
        coef = kernel_coefficients(params, broadcast=True)[None]
        return coef, np.asarray(r.fixed_beacon, dtype=float)[None], {"law": r.law}
    keywords = {"law": r.law, "resolved": r, "t0": t0}
    return r.coefficients(params)[None], np.zeros((1, 2)), keywords


def _run_rk4(
    params: PursuitParams, initial: FloatArray, t0: float, opt: RunOptions
) -> MethodOutput:
    coef, beacon, law = _member_inputs(params, t0, opt)
    raw = rk4_batch(
        initial[None], coef, beacon, dt=opt.dt, n_steps=opt.n_steps, save_every=opt.save_every,
        collision_distance=opt.collision_distance, collision_pairs=opt.collision_pairs,
        kernel=opt.kernel, **law,
    )  # fmt: skip
    return _one_member(raw, t0, opt.dt)


def _output_times(t0: float, opt: RunOptions) -> tuple[FloatArray, bool, bool]:
    """The output times after t0 of an adaptive run at ``opt.t_eval``, from 0 (the initial
    frame the integrators start with) to the end of the span ``n_steps dt``; whether that
    initial frame and that end are extra ones (not in ``t_eval``)."""
    assert opt.t_eval is not None
    rel = np.asarray(opt.t_eval, dtype=float) - t0
    end = opt.n_steps * opt.dt
    lead, tail = bool(rel[0] > 0), bool(rel[-1] < end)
    return np.concatenate([[0.0] if lead else [], rel, [end] if tail else []]), lead, tail


def _drop_extra(out: MethodOutput, lead: bool, tail: bool) -> MethodOutput:
    """``out`` without the frames at t0 and at the end of the span that the caller's
    ``t_eval`` did not ask for; a frame where the run stopped early is kept."""
    t, s = out.times, out.states
    if tail and out.status == "success":
        t, s = t[:-1], s[:-1]
    if lead and t.size > 1:
        t, s = t[1:], s[1:]
    return dataclasses.replace(out, times=t, states=s)


def _run_dopri5_at(
    params: PursuitParams, initial: FloatArray, t0: float, opt: RunOptions
) -> MethodOutput:
    """ "dopri5" with the frames at ``opt.t_eval`` (its dense output at those times)."""
    assert opt.t_eval is not None
    if opt.resolved is not None and opt.resolved.fixed_beacon is None:
        return _run_dopri5_pieces(params, initial, t0, opt)
    grid, lead, tail = _output_times(t0, opt)
    rtol = real("rtol", opt.rtol, at_least=RTOL_MIN, note=" (100 eps)")
    coef, beacon, law = _member_inputs(params, t0, opt)
    y0, raw, bc = _engine.inputs(initial[None], coef, beacon)
    pairs = _extra_pairs(
        params.n, choice("collision_pairs", opt.collision_pairs, sorted(COLLISION_PAIRS))
    )
    result = _dopri5_raw(
        y0, raw, bc, steps=np.zeros(grid.size, dtype=np.int64), dt=opt.dt, rtol=rtol,
        atol=opt.atol, thr=opt.collision_distance, extra=pairs, threads=1, times=grid, **law,
    )  # fmt: skip
    member = _one_member(result, t0, opt.dt)
    times = t0 + grid
    times[int(lead) : int(lead) + len(opt.t_eval)] = opt.t_eval  # the caller's times exactly
    t, s = times, result.states[:, 0]
    if member.status != "success":
        t, s = truncate_at_stop(times, result.states[:, 0], member.stop_time)
    return _drop_extra(dataclasses.replace(member, times=t, states=s), lead, tail)


def _run_dopri5_pieces(
    params: PursuitParams, initial: FloatArray, t0: float, opt: RunOptions
) -> MethodOutput:
    """ "dopri5" at ``opt.t_eval`` for a setup of the general kernels: one call of
    :func:`dopri5_batch` from each output time to the next (each starts its step control
    afresh, at the absolute time of its start, where the beacons are)."""
    assert opt.t_eval is not None and opt.resolved is not None
    grid, lead, tail = _output_times(t0, opt)
    times = t0 + grid
    times[int(lead) : int(lead) + len(opt.t_eval)] = opt.t_eval
    frames = [np.array(initial, dtype=float)]
    stats: dict[str, Any] = {}
    best: MethodOutput | None = None
    y = frames[0]
    for k in range(grid.size - 1):
        gap = float(grid[k + 1] - grid[k])
        piece = dataclasses.replace(opt, dt=gap, n_steps=1, save_every=1, t_eval=None)
        out = _run_dopri5(params, y, float(times[k]), piece)
        for key, value in out.stats.items():
            stats[key] = stats.get(key, 0) + value if key != "kernel" else value
        if best is None or out.distance < best.distance:
            best = out
        if out.status != "success":
            t = np.append(times[: k + 1], out.stop_time)
            s = np.stack([*frames, out.states[-1]])
            stop = dataclasses.replace(out, times=t, states=s, stats=stats)
            return _drop_extra(stop, lead, tail)
        y = np.array(out.states[-1])
        frames.append(y)
    assert best is not None
    done = dataclasses.replace(
        best, times=times, states=np.stack(frames), status="success",
        stop_time=float(times[-1]), message="", stats=stats,
    )  # fmt: skip
    return _drop_extra(done, lead, tail)


def _run_dopri5(
    params: PursuitParams, initial: FloatArray, t0: float, opt: RunOptions
) -> MethodOutput:
    if opt.t_eval is not None:
        return _run_dopri5_at(params, initial, t0, opt)
    coef, beacon, law = _member_inputs(params, t0, opt)
    raw = dopri5_batch(
        initial[None], coef, beacon, dt=opt.dt, n_steps=opt.n_steps, save_every=opt.save_every,
        rtol=opt.rtol, atol=opt.atol, collision_distance=opt.collision_distance,
        collision_pairs=opt.collision_pairs, kernel=opt.kernel, **law,
    )  # fmt: skip
    return _one_member(raw, t0, opt.dt)


def _closest(
    state: FloatArray, beacon: FloatArray, pairs: npt.NDArray[np.int64]
) -> tuple[float, int, int]:
    """Smallest guarded distance of one state (n, 3) and its pair (j = -1: the beacon);
    ``beacon`` (2,), or (n, 2): every agent's own."""
    r = state[:, :2]
    d_pair = np.hypot(*(r[pairs[:, 1]] - r[pairs[:, 0]]).T)
    d_all = np.concatenate([d_pair, np.hypot(*(beacon - r).T)])
    k = int(np.argmin(d_all))
    if k < d_pair.size:
        return float(d_all[k]), int(pairs[k, 0]), int(pairs[k, 1])
    return float(d_all[k]), k - d_pair.size, -1


def _graph_pairs(successor: npt.NDArray[np.int64], collision_pairs: str) -> npt.NDArray[np.int64]:
    """The guarded pairs of a pursuit graph: its pairs (i, s(i)) (unique, i < j) for
    "pursuit", every pair for "all"."""
    n = successor.size
    if collision_pairs != "pursuit":
        return COLLISION_PAIRS[collision_pairs](n)
    has = successor >= 0
    pairs = np.sort(np.stack([np.arange(n)[has], successor[has]], axis=-1), axis=-1)
    return np.ascontiguousarray(np.unique(pairs.reshape(-1, 2), axis=0), dtype=np.int64)


def _scipy_field(
    params: PursuitParams, r: Resolved | None
) -> tuple[Callable[[float, FloatArray], FloatArray], Callable[[float], FloatArray]]:
    """The field ``fun(t, y (3n,)) -> (3n,)`` of the run and ``where(t)``: every agent's own
    beacon at t, shape (n, 2) (or (2,): one beacon at rest for all)."""
    n = params.n
    trig = np.empty((n, 2))
    if r is None or (r.fixed_beacon is not None and r.law is PAPER_LAW):
        coef = kernel_coefficients(params)
        at = params.beacon if r is None else np.asarray(r.fixed_beacon, dtype=float)
        bx, by = float(at[0]), float(at[1])

        def fixed(t: float, y: FloatArray) -> FloatArray:
            out = np.empty((n, 3))
            member_field(y.reshape(n, 3), coef, bx, by, trig, out)
            return out.reshape(-1)

        return fixed, lambda t: at
    P = np.ascontiguousarray(r.law.fold(r.coefficients(params)))
    rates = member_rates(r.law)
    moving = r.fixed_beacon is None and any(b.velocity_bound() != 0.0 for b in r.beacons)
    still = np.ascontiguousarray(r.beacon_path([0.0])[0])

    def general(t: float, y: FloatArray) -> FloatArray:
        out = np.empty((n, 3))
        bxy = np.ascontiguousarray(r.beacon_path([t])[0]) if moving else still
        rates(np.ascontiguousarray(y.reshape(n, 3)), P, r.successor, r.beacon_of, bxy, out)
        return out.reshape(-1)

    def where(t: float) -> FloatArray:
        bxy = r.beacon_path([t])[0] if moving else still
        return bxy[r.beacon_of]

    return general, where


def _run_scipy(
    solver: str, params: PursuitParams, initial: FloatArray, t0: float, opt: RunOptions
) -> MethodOutput:
    n = params.n
    lead = tail = False
    if opt.t_eval is None:
        grid = t0 + saved_steps(opt.n_steps, opt.save_every) * opt.dt
    else:
        rel, lead, tail = _output_times(t0, opt)
        grid = t0 + rel
        grid[int(lead) : int(lead) + len(opt.t_eval)] = opt.t_eval
    r = opt.resolved
    fun, where = _scipy_field(params, r)
    if r is None:
        pairs = COLLISION_PAIRS[opt.collision_pairs](n)
    else:
        pairs = _graph_pairs(np.asarray(r.successor), opt.collision_pairs)
    d0, i0, j0 = _closest(initial, where(t0), pairs)
    if d0 < opt.collision_distance:
        return MethodOutput(grid[:1], initial[None].copy(), "collision", t0, (i0, j0), d0)

    def event(t: float, y: FloatArray) -> float:
        return _closest(y.reshape(n, 3), where(t), pairs)[0] - opt.collision_distance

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
        d, i, j = _closest(y_e, where(t_e), pairs)
        hit = MethodOutput(times, states, "collision", t_e, (i, j), d, stats=stats)
        return _drop_extra(hit, lead, tail)
    if times.size == 0:
        times, states = grid[:1], initial[None].copy()
    status = "success" if sol.status == 0 else "failed"
    t_stop = float(times[-1])
    d, i, j = _closest(states[-1], where(t_stop), pairs)
    out = MethodOutput(times, states, status, t_stop, (i, j), d, str(sol.message), stats)
    return _drop_extra(out, lead, tail)


METHODS: dict[str, Callable[[PursuitParams, FloatArray, float, RunOptions], MethodOutput]] = {
    "rk4": _run_rk4,
    "dopri5": _run_dopri5,
    "dop853": functools.partial(_run_scipy, "DOP853"),
    "rk45": functools.partial(_run_scipy, "RK45"),
    "rk23": functools.partial(_run_scipy, "RK23"),
    "lsoda": functools.partial(_run_scipy, "LSODA"),
    "radau": functools.partial(_run_scipy, "Radau"),
    "bdf": functools.partial(_run_scipy, "BDF"),
}
"""Integration methods: name -> runner with the contract in the module docstring.

"rk4" and "dopri5" are compiled; the others are :func:`scipy.integrate.solve_ivp`'s methods of
the same name ("dop853" is scipy's "DOP853", "rk45" its "RK45", and so on; "radau", "bdf" and
"lsoda" are implicit or stiffness-switching and estimate the Jacobian by finite differences, so
they suit small rings). :func:`resolve_method` accepts any of them in any case, scipy's
spelling included."""

FIXED_STEP_METHODS: frozenset[str] = frozenset({"rk4"})
"""Methods that take the fixed step ``dt`` (the others use ``dt`` only for the output grid)."""


def resolve_method(method: Any) -> str:
    """The key of :data:`METHODS` that ``method`` names, in any case.

    scipy's names (``"RK45"``, ``"DOP853"``, ``"RK23"``, ``"LSODA"``, ``"Radau"``, ``"BDF"``)
    name the scipy routes; ``"RK4"`` and ``"DOPRI5"`` the compiled methods.

    Raises
    ------
    InvalidParameterError
        For a name that is not a method, listing the choices.

    Examples
    --------
    >>> resolve_method("RK45"), resolve_method("Radau"), resolve_method("rk4")
    ('rk45', 'radau', 'rk4')
    """
    if isinstance(method, str):
        if method in METHODS:
            return method
        folded = {name.lower(): name for name in METHODS}
        if method.lower() in folded:
            return folded[method.lower()]
    raise InvalidParameterError(
        f'`method` must be one of {", ".join(METHODS)} (in any case: scipy\'s "RK45", '
        f'"DOP853", "Radau", ... too), got {show_value(method)}'
    )
