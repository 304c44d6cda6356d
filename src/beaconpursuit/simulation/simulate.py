r"""The one entry point: integrate `Explicit_MODEL` closed with `u_i_top_level`.

:func:`simulate` runs one member with any method of
:data:`~beaconpursuit.simulation.integrate.METHODS` and returns a
:class:`~beaconpursuit.simulation.trajectory.Trajectory`; :func:`simulate_batch` advances many
members (each with its own parameters) in one compiled call, fixed-step RK4 or Dormand-Prince
5(4) with per-member step control, and returns a
:class:`~beaconpursuit.simulation.trajectory.BatchResult`. Both take ``kernel=`` to force one of
the compiled kernels (:data:`~beaconpursuit.simulation.integrate.KERNELS`; default "auto").
"""

from __future__ import annotations

import dataclasses
import numbers
import signal
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import (
    CollisionError,
    IntegrationError,
    InvalidParameterError,
    RunInterrupted,
    StepTooLargeError,
)
from ..params import PursuitParams, PursuitParamsBatch, _check_int
from ..system.dynamics import kernel_coefficients
from .initial import InitialCondition, as_initial, as_initials
from .integrate import (
    FAILURES,
    FIXED_STEP_METHODS,
    METHODS,
    STEP_TOO_LARGE_STATUS,
    MethodOutput,
    RawBatch,
    RunOptions,
    _check_pairs,
    _check_real,
    check_frames_memory,
    check_kernel,
    dopri5_batch,
    member_output,
    rk4_batch,
    saved_steps,
    step_too_large_reason,
)
from .trajectory import STATUS_NAMES, BatchResult, CollisionInfo, Trajectory, stop_message

__all__ = ["simulate", "simulate_batch"]

_STEP_RTOL = 1e-9  # t1 - t0 must be a whole number of steps dt to this relative tolerance
_MAX_STEPS = 2**53
"""Most steps of one run: beyond 2^53 the float64 grid t0 + k dt no longer tells consecutive
steps apart (and no machine finishes that many)."""
SLICE_WORK = 20_000_000
"""Work of one slice of a long run, in steps x (n + 16): the cost of a step is about that of
n + 16 agents (a fixed part per step), so a slice takes 0.1-0.4 s on one core of the
development machine, and Ctrl-C stops a run that soon. A run of at most this much work is
one compiled call."""
_SLICE_MIN_STEPS = 120
"""Fewest steps of a slice: each call costs about 6 steps' worth of set-up for large rings
(reading the state into the kernel's rows, guarding it, checking the coefficients), so a
slice of 120 steps or more keeps that under 5 % (at 10^6 agents a slice then takes 1-2 s)."""
_SLICED_METHODS = frozenset({"rk4", "dopri5"})
"""Methods whose compiled calls :func:`simulate` cuts into slices (the scipy methods run
Python code at every step, where Ctrl-C arrives at once)."""
_BATCH_METHODS = {"rk4": rk4_batch, "dopri5": dopri5_batch}
_BUILTIN_METHODS = dict(METHODS)
"""The runners this package ships, which return arrays they allocated for the call: their
output is handed to the Trajectory without a copy. A runner registered later (or put in place
of one of these) may keep references to what it returns, so its output is copied."""


def _check_settings(
    dt: Any, save_every: Any, rtol: Any, atol: Any, collision_distance: Any, collision_pairs: Any
) -> tuple[float, int, float, float, float, str]:
    """The settings of simulate and simulate_batch, checked by the engine's own rules."""
    return (
        _check_real("dt", dt, 0.0, strict=True),
        _check_int("save_every", save_every, 1),
        _check_real("rtol", rtol, 0.0, strict=True),
        _check_real("atol", atol, 0.0, strict=True),
        _check_real("collision_distance", collision_distance, 0.0, strict=False),
        _check_pairs(collision_pairs),
    )


def _check_span(t_span: Any, dt: float) -> tuple[float, float, int]:
    """(t0, t1, n_steps); t1 - t0 must be a whole number of steps dt."""
    if isinstance(t_span, numbers.Real) and not isinstance(t_span, bool):
        t0, t1 = 0.0, float(t_span)
    else:
        try:
            t0, t1 = (float(v) for v in t_span)
        except (TypeError, ValueError):
            raise InvalidParameterError(
                f"`t_span` must be a final time t1 or a pair (t0, t1), got {t_span!r}"
            ) from None
    if not (np.isfinite(t0) and np.isfinite(t1) and t1 > t0):
        raise InvalidParameterError(
            f"`t_span` must be finite with t1 > t0, got (t0, t1) = ({t0!r}, {t1!r})"
        )
    steps = (t1 - t0) / dt
    if not steps <= _MAX_STEPS:  # also inf
        raise InvalidParameterError(
            f"`dt` = {dt:g} gives {steps:.3g} steps over `t_span` ({t0:g}, {t1:g}), more than "
            f"2^53 = {_MAX_STEPS:.3g} (the float64 grid t0 + k dt cannot count them): take a "
            "larger `dt` or shorten `t_span`"
        )
    n_steps = round(steps)
    if n_steps < 1 or abs(steps - n_steps) > _STEP_RTOL * max(1.0, steps):
        raise InvalidParameterError(
            f"`t_span` = ({t0:g}, {t1:g}) must span a whole number of steps `dt` = {dt:g} "
            f"(to {_STEP_RTOL:g} relative), got {steps:.12g} steps"
        )
    return t0, t1, n_steps


def _check_params(params: Any) -> PursuitParams:
    if not isinstance(params, PursuitParams):
        raise InvalidParameterError(f"`params` must be a PursuitParams, got {type(params)!r}")
    return params


def _check_attrs(attrs: Any) -> dict[str, Any]:
    if attrs is None:
        return {}
    if not isinstance(attrs, Mapping):
        raise InvalidParameterError(f"`attrs` must be a mapping or None, got {attrs!r}")
    return dict(attrs)


def _members(
    params: Any, B: int
) -> tuple[Sequence[PursuitParams], int, npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """simulate_batch's ``params`` for B members: (the members' params as the result keeps
    them, n, beacons (B, 2), coefficient tables (B, n, 9)); one set shared by every member
    gives one table, broadcast."""
    if isinstance(params, PursuitParams):
        coef = kernel_coefficients(params, broadcast=True)
        return (
            (params,) * B,
            params.n,
            np.broadcast_to(params.beacon, (B, 2)),
            np.broadcast_to(coef, (B, *coef.shape)),
        )
    if isinstance(params, PursuitParamsBatch):
        batch = members = params
    elif isinstance(params, Sequence):
        members = tuple(_check_params(p) for p in params)
    else:
        raise InvalidParameterError(
            "`params` must be a PursuitParams, a sequence of them or a PursuitParamsBatch, got "
            f"{type(params)!r}"
        )
    if len(members) != B:
        raise InvalidParameterError(
            f"`params` must be one PursuitParams or B={B} of them, got {len(members)}"
        )
    if not isinstance(params, PursuitParamsBatch):
        batch = PursuitParamsBatch.from_params(members)
    return members, batch.n, batch.beacon, kernel_coefficients(batch)


def _reasons(raw: RawBatch, dt: float) -> list[str]:
    """Why each member failed or took too large a step ("" for the others), vectorised."""
    codes = np.array(sorted(FAILURES))
    table = np.array([FAILURES[int(c)] for c in codes], dtype=object)
    reasons = table[np.searchsorted(codes, raw.failure)]
    if raw.stable_dt is not None:
        for b in np.flatnonzero(raw.status == STEP_TOO_LARGE_STATUS).tolist():
            reasons[b] = step_too_large_reason(dt, float(raw.stable_dt[b]))
    return reasons.tolist()


class _CtrlC:
    """Ctrl-C noted, not raised, while a sliced run is inside its compiled calls.

    On the main thread, while Python's own SIGINT handler is in place, a handler that sets
    ``hit`` replaces it for the duration of the ``with`` block; the run checks ``hit``
    between slices. Elsewhere (another thread, a handler of the caller's) nothing changes.
    """

    def __init__(self) -> None:
        self.hit = False
        self._previous: Any = None

    def _note(self, signum: int, frame: Any) -> None:
        self.hit = True

    def __enter__(self) -> _CtrlC:
        if (
            threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is signal.default_int_handler
        ):
            self._previous = signal.signal(signal.SIGINT, self._note)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)


def _slice_steps(n: int, save_every: int) -> int:
    """Steps of one slice: :data:`SLICE_WORK` / (n + 16), at least ``_SLICE_MIN_STEPS``, a
    whole number of ``save_every`` when it is longer than that."""
    length = max(_SLICE_MIN_STEPS, SLICE_WORK // (n + 16))
    return length - length % save_every if length >= save_every else length


def _grid_time(t0: float, dt: float, base: int, tau: float) -> tuple[float, int | None]:
    """The absolute time of ``tau`` after grid step ``base`` and its grid step (None off the
    grid): on the grid it is ``t0 + step * dt``, the bits of an unsliced run."""
    k = round(tau / dt)
    if k * dt == tau:
        return t0 + (base + k) * dt, base + k
    return t0 + (base * dt + tau), None


def _slice_runner(
    method: str, params: PursuitParams
) -> Callable[[PursuitParams, Any, float, RunOptions], MethodOutput]:
    """The runner of ``method`` ("rk4" or "dopri5") with the coefficient table computed once
    for all the slices (at n = 2 x 10^5 it takes as long as 10 steps)."""
    coef, beacon = kernel_coefficients(params, broadcast=True)[None], params.beacon[None]

    def run(params: PursuitParams, y: Any, t0: float, opt: RunOptions) -> MethodOutput:
        grid = {"dt": opt.dt, "n_steps": opt.n_steps, "save_every": opt.save_every}
        guard = {"collision_distance": opt.collision_distance, "kernel": opt.kernel}
        guard["collision_pairs"] = opt.collision_pairs
        if method == "rk4":
            raw = rk4_batch(y[None], coef, beacon, **grid, **guard)
        else:
            raw = dopri5_batch(y[None], coef, beacon, **grid, **guard, rtol=opt.rtol, atol=opt.atol)
        return member_output(raw, t0, opt.dt)

    return run


def _run_sliced(
    run: Callable[[PursuitParams, Any, float, RunOptions], MethodOutput],
    params: PursuitParams,
    y0: npt.NDArray[np.float64],
    t0: float,
    opt: RunOptions,
    progress: Callable[[float, float], None] | None,
) -> tuple[MethodOutput, bool]:
    """``run`` in slices of :func:`_slice_steps` steps; (its output, whether Ctrl-C cut it).

    Each slice starts from the last state of the one before, at relative time 0 (the field is
    autonomous); its boundaries are whole numbers of ``save_every`` (or lie between two saved
    steps), so the saved frames and their times are those of one call. For "rk4" the states
    are the same bits too; "dopri5" restarts its step control at each boundary. The closest
    approach is the smallest of the slices' (the first on a tie).
    """
    n, every, total, dt = params.n, opt.save_every, opt.n_steps, opt.dt
    grid = saved_steps(total, every)
    frames = np.empty((grid.size, n, 3))
    length = _slice_steps(n, every)
    count, s0, y = 0, 0, y0
    best: tuple[float, tuple[int, int]] | None = None
    stats: dict[str, Any] = {}
    final: tuple[float, npt.NDArray[np.float64], int | None] | None = None
    out: MethodOutput | None = None
    t_end = t0 + total * dt
    with _CtrlC() as ctrl_c:
        while True:
            s1 = min(total, s0 + length)
            if length < every:
                s1 = min(s1, (s0 // every + 1) * every)
            out = run(params, y, 0.0, dataclasses.replace(opt, n_steps=s1 - s0))
            ended = out.status != "success"
            on = saved_steps(s1 - s0, every)[: out.times.size - ended] + s0
            last = grid[count - 1] if count else -1
            keep = ((on % every == 0) | (on == total)) & (on > last)
            picked = out.states[: on.size][keep]
            frames[count : count + picked.shape[0]] = picked
            count += picked.shape[0]
            if best is None or out.distance < best[0]:
                best = (out.distance, out.agents)
            for key, value in out.stats.items():
                stats[key] = stats.get(key, 0) + value if key != "kernel" else value
            if ended:
                t_stop, step = _grid_time(t0, dt, s0, out.stop_time)
                if step is None or step > (grid[count - 1] if count else -1):
                    final = (t_stop, out.states[-1], step)
                break
            y = np.array(out.states[-1])
            s0 = s1
            if progress is not None:
                progress(t0 + s0 * dt, t_end)
            if s0 == total or ctrl_c.hit:
                break
    assert out is not None and best is not None
    interrupted = ctrl_c.hit and s0 < total and not ended
    if interrupted and s0 > grid[count - 1]:
        final = (t0 + s0 * dt, y, s0)
    times = t0 + grid[:count] * dt
    if final is not None:
        frames[count] = final[1]
        times = np.append(times, final[0])
        count += 1
    status = "interrupted" if interrupted else out.status
    stop_time = float(times[-1])
    result = MethodOutput(
        times,
        frames[:count],
        status,
        stop_time,
        best[1],
        best[0],
        out.message,
        stats,
        out.stable_dt,  # the last slice's: where the run stopped
    )
    return result, ctrl_c.hit


def simulate(
    params: PursuitParams,
    initial: npt.ArrayLike | InitialCondition,
    t_span: float | tuple[float, float],
    *,
    method: str = "rk4",
    dt: float = 0.01,
    save_every: int = 1,
    rtol: float = 1e-9,
    atol: float = 1e-12,
    collision_distance: float = 1e-3,
    collision_pairs: str = "pursuit",
    kernel: str = "auto",
    throw: bool = False,
    attrs: Mapping[str, Any] | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> Trajectory:
    """Integrate the closed loop `Explicit_MODEL` + `u_i_top_level` from one initial state.

    Parameters
    ----------
    params : PursuitParams
    initial : array_like, shape (n, 3), or InitialCondition
        (x, y, heading) per agent; an :class:`InitialCondition` also adds its provenance
        (``attrs["initial"]``, ``attrs["seed"]``).
    t_span : float or (float, float)
        ``(t0, t1)``, or ``t1`` with ``t0 = 0``; ``t1 - t0`` must be a whole number of ``dt``.
    method : str
        Key of :data:`~beaconpursuit.simulation.integrate.METHODS`: "rk4" (fixed step,
        compiled), "dopri5" (adaptive, compiled), "dop853", "rk45" (adaptive, scipy).
    dt : float
        Step of "rk4"; for every method the output grid is ``t0 + k * save_every * dt`` (and
        ``t1``).
    save_every : int
        Keep every ``save_every``-th frame of the grid (the last is always kept).
    rtol, atol : float
        Tolerances of the adaptive methods (recorded but unused by "rk4").
    collision_distance : float
        Stop when a guarded distance falls below this, >= 0 (0: only non-finite states stop).
    collision_pairs : {"pursuit", "all"}
        Guard the pursuit pairs (i, i+1) or every pair of agents; agent-beacon distances are
        always guarded.
    kernel : str
        "auto", or a compiled kernel of the method to force
        (:data:`~beaconpursuit.simulation.integrate.KERNELS`: "lanes", "member", "blocks"
        for "rk4"; "member" for "dopri5"); the scipy methods take only "auto". The kernel that
        ran is recorded in ``settings["kernel"]``; every RK4 kernel gives the same bits.
    throw : bool
        Raise instead of returning a collision, failure or step-too-large status.
    attrs : Mapping or None
        Provenance to attach (scenario name, ...).
    progress : callable or None
        ``progress(t, t1)`` after each slice of a long run, with the time reached (a run of
        one slice never calls it).

    Returns
    -------
    Trajectory
        Status "success", "collision" (truncated at the last good state), "failed", or for
        "rk4" "step_too_large": a step turned an agent by more than pi rad, so ``dt`` cannot
        resolve the motion (the run stops at the last good state; the message names ``dt``
        and the estimate of the largest stable step,
        :func:`~beaconpursuit.simulation.integrate.stable_dt`).

    Raises
    ------
    InvalidParameterError
        For a bad option, naming the argument, the rule and the value.
    ShapeError, CoincidentAgentsError
        For a bad initial state.
    CollisionError
        With ``throw=True``, on a collision (``.time``, ``.agents``).
    StepTooLargeError
        With ``throw=True``, on status "step_too_large" (``.dt``, ``.stable_dt``, ``.time``);
        a subclass of IntegrationError.
    IntegrationError
        With ``throw=True``, when the solver fails.
    ResourceError
        When the saved frames would not fit in the memory available (the message names their
        size; raise ``save_every``, shorten ``t_span`` or take a larger ``dt``).
    RunInterrupted
        On Ctrl-C (SIGINT); a :class:`KeyboardInterrupt` whose ``trajectory`` holds what was
        integrated, with status "interrupted" and ``t_final`` the time reached (the finished
        run, with its own status, when the signal came during the last slice).

    Notes
    -----
    Long runs of the compiled methods go in slices of about :data:`SLICE_WORK` steps x (n +
    16) (0.1-0.4 s each; at least 120 steps), so that Ctrl-C stops them within a slice: on
    Ctrl-C the run stops after the running slice and raises
    :class:`~beaconpursuit.errors.RunInterrupted`. A slice starts from
    the last state of the one before; its boundaries fall on saved steps (or between two of
    them), so the frames and times are those of one call. For "rk4" (fixed step, an
    autonomous field) the states are the same bits as one call. "dopri5" starts its step
    control afresh at each boundary (the first step by its heuristic, the last step of a slice
    cut to the boundary), so a run longer than one slice differs from one call within the
    tolerances; the slices depend only on n, ``save_every`` and the grid, so a run repeats
    bit for bit. The scipy methods are not sliced: Ctrl-C reaches their Python code at once,
    and their interrupted trajectory holds the initial state only.

    Examples
    --------
    >>> from beaconpursuit.simulation.initial import ring_state
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    >>> traj = simulate(p, ring_state(3, 1.0), 1.0, dt=0.1)
    >>> traj.status, traj.states.shape
    ('success', (11, 3, 3))
    """
    params = _check_params(params)
    if method not in METHODS:
        raise InvalidParameterError(f"`method` must be one of {sorted(METHODS)}, got {method!r}")
    dt, save_every, rtol, atol, threshold, pairs = _check_settings(
        dt, save_every, rtol, atol, collision_distance, collision_pairs
    )
    kernel = check_kernel(method, kernel)
    if not isinstance(throw, bool):
        raise InvalidParameterError(f"`throw` must be True or False, got {throw!r}")
    if progress is not None and not callable(progress):
        raise InvalidParameterError(f"`progress` must be callable or None, got {progress!r}")
    t0, t1, n_steps = _check_span(t_span, dt)
    extra = _check_attrs(attrs)
    check_frames_memory(
        n_steps, save_every, 1, params.n, copies=1 if method in _SLICED_METHODS else 3
    )
    run = METHODS[method]
    # the compiled runners only read the start: no copy of it for them
    y0 = as_initial(
        initial, params.n, beacon=params.beacon, copy=run is not _BUILTIN_METHODS.get(method)
    )
    if isinstance(initial, InitialCondition):
        extra = {"initial": initial.to_dict(), "seed": initial.seed, **extra}

    options = RunOptions(dt, n_steps, save_every, rtol, atol, threshold, pairs, kernel)
    sliced = method in _SLICED_METHODS and run is _BUILTIN_METHODS.get(method)
    ctrl_c = False
    if sliced and n_steps > _slice_steps(params.n, save_every):
        out, ctrl_c = _run_sliced(_slice_runner(method, params), params, y0, t0, options, progress)
    elif sliced:  # one compiled call: a Ctrl-C during it keeps the finished run
        with _CtrlC() as noted:
            out = run(params, y0, t0, options)
        ctrl_c = noted.hit
    else:
        try:
            out = run(params, y0, t0, options)
        except KeyboardInterrupt:
            out = MethodOutput(np.array([t0]), y0[None].copy(), "interrupted", t0, (-1, -1), np.nan)
            ctrl_c = True
    settings = {
        "method": method,
        **{f.name: getattr(options, f.name) for f in dataclasses.fields(options)},
        "fixed_step": method in FIXED_STEP_METHODS,
        **dict(out.stats),
    }
    reason = f"{method}: {out.message}" if out.status == "failed" and out.message else ""
    if out.status == "step_too_large":
        reason = out.message
    message = stop_message(out.status, out.stop_time, out.agents, out.distance, threshold, reason)
    if out.status == "interrupted":
        message = f"interrupted (Ctrl-C) at t = {out.stop_time:.6g} of t1 = {t1:g}"
    collision = None
    if out.status == "collision":
        collision = CollisionInfo(out.stop_time, out.agents, out.distance)
        if throw:
            raise CollisionError(message, time=out.stop_time, agents=out.agents)
    elif out.status == "step_too_large" and throw:
        raise StepTooLargeError(message, dt=dt, stable_dt=out.stable_dt, time=out.stop_time)
    elif out.status == "failed" and throw:
        raise IntegrationError(message)
    traj = Trajectory(
        times=out.times,
        states=out.states,
        params=params,
        status=out.status,
        message=message,
        method=method,
        settings=settings,
        collision=collision,
        attrs=extra,
        _owned=run is _BUILTIN_METHODS.get(method),
    )
    if ctrl_c:
        raise RunInterrupted(f"interrupted at t = {traj.t_final:.6g}", trajectory=traj)
    return traj


def simulate_batch(
    params: PursuitParams | Sequence[PursuitParams] | PursuitParamsBatch,
    initials: npt.ArrayLike,
    t_span: float | tuple[float, float],
    *,
    method: str = "rk4",
    dt: float = 0.01,
    save_every: int = 1,
    rtol: float = 1e-9,
    atol: float = 1e-12,
    collision_distance: float = 1e-3,
    collision_pairs: str = "pursuit",
    kernel: str = "auto",
    attrs: Mapping[str, Any] | None = None,
) -> BatchResult:
    """Advance B independent members in one compiled call, on parallel threads.

    Parameters
    ----------
    params : PursuitParams, sequence of B PursuitParams, or PursuitParamsBatch
        One set shared by every member, or one per member (all with the same n): a
        :class:`~beaconpursuit.params.PursuitParamsBatch` of B members holds them as arrays
        with a leading member axis, validated once (the cheapest form for many members).
    initials : array_like, shape (B, n, 3)
        Initial states, validated by the rules of :func:`simulate` in one pass over the array
        (:func:`~beaconpursuit.simulation.initial.as_initials`); an error names the first
        member that breaks a rule (```initials[b]`: agents i and j coincide ...``).
    method : {"rk4", "dopri5"}
        Fixed-step RK4, or Dormand-Prince 5(4) with each member's own step control
        (accuracy set by ``rtol``, ``atol``; ``dt`` and ``save_every`` then set the output
        grid only).
    t_span, dt, save_every, rtol, atol, collision_distance, collision_pairs, kernel, attrs
        As in :func:`simulate`. For "rk4", "auto" runs members innermost ("lanes") for
        ensembles large enough to fill groups of 8 members (about 16 or more on 2 threads,
        rings up to 4096 agents), a member per thread ("member") otherwise, and shares one
        large ring's steps among the threads ("blocks") from 20,000 agents when there are
        fewer members than threads (see
        :func:`~beaconpursuit.simulation.integrate.choose_kernel`).

    Returns
    -------
    BatchResult
        Per-member status, stop time and closest approach; ``member(b)`` gives a
        :class:`Trajectory`. Members never raise: a collision, a failure or a step too large
        for a member (status "step_too_large", its reason naming ``dt`` and the stable step
        estimate) is a status, and the other members carry on. ``settings["kernel"]`` names
        the kernel that ran; ``settings["nfev"]`` (and for "dopri5" ``"accepted"``,
        ``"rejected"``) are totals.

    Raises
    ------
    InvalidParameterError, ShapeError, CoincidentAgentsError, ResourceError
        As in :func:`simulate`.

    Examples
    --------
    >>> from beaconpursuit.simulation.initial import ring_state
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    >>> res = simulate_batch(p, np.stack([ring_state(3, 1.0), ring_state(3, 2.0)]), 1.0, dt=0.1)
    >>> res.states.shape, res.status.tolist()
    ((11, 2, 3, 3), ['success', 'success'])
    """
    arr = np.asarray(initials, dtype=float)
    if arr.ndim != 3:
        raise InvalidParameterError(f"`initials` must have shape (B, n, 3), got shape {arr.shape}")
    B = arr.shape[0]
    if B == 0:
        raise InvalidParameterError("`initials` must hold at least one member, got B=0")
    members, n, beacon, coef = _members(params, B)
    if method not in _BATCH_METHODS:
        raise InvalidParameterError(
            f"`method` must be one of {sorted(_BATCH_METHODS)} for simulate_batch, got {method!r}"
        )
    dt, save_every, rtol, atol, threshold, pairs = _check_settings(
        dt, save_every, rtol, atol, collision_distance, collision_pairs
    )
    kernel = check_kernel(method, kernel)
    t0, _, n_steps = _check_span(t_span, dt)
    extra = _check_attrs(attrs)
    check_frames_memory(n_steps, save_every, B, n)
    y0 = as_initials(arr, n, beacon=beacon)
    common = {
        "dt": dt, "n_steps": n_steps, "save_every": save_every,
        "collision_distance": threshold, "collision_pairs": pairs, "kernel": kernel,
    }  # fmt: skip
    adaptive = method == "dopri5"
    tolerances = {"rtol": rtol, "atol": atol} if adaptive else {}
    raw = _BATCH_METHODS[method](y0, coef, beacon, **common, **tolerances)
    settings = {
        "method": method,
        "dt": dt,
        "save_every": save_every,
        "rtol": rtol if adaptive else None,
        "atol": atol if adaptive else None,
        "collision_distance": threshold,
        "collision_pairs": pairs,
        "n_steps": n_steps,
        "fixed_step": not adaptive,
        "kernel": raw.kernel,
        **{name: int(np.sum(v)) for name, v in raw.stats.items()},
    }
    return BatchResult(
        times=t0 + raw.steps * dt,
        states=raw.states,
        status=np.array(STATUS_NAMES)[raw.status],
        stop_time=t0 + raw.stop_time,
        agents=raw.agents,
        distances=raw.distance,
        params=members,
        settings=settings,
        attrs=extra,
        reasons=_reasons(raw, dt),
        _owned=True,
    )
