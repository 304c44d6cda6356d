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

from ..checks import choice, instance, integer, real
from ..errors import (
    CoincidentAgentsError,
    CollisionError,
    IntegrationError,
    InvalidParameterError,
    RunInterrupted,
    StepTooLargeError,
)
from ..params import PursuitParams, PursuitParamsBatch
from ..system.dynamics import kernel_coefficients
from ..system.laws import Law, LawSetup, Resolved
from .events import BuiltinEvent, check_events, locate_events
from .initial import InitialCondition, as_initial, as_initials
from .integrate import (
    COLLISION_PAIRS,
    FAILURES,
    FIXED_STEP_METHODS,
    METHODS,
    STEP_TOO_LARGE_STATUS,
    MethodOutput,
    RawBatch,
    RunOptions,
    check_frames_memory,
    check_kernel,
    dopri5_batch,
    member_output,
    resolve_method,
    rk4_batch,
    saved_steps,
    step_too_large_reason,
)
from .trajectory import STATUS_NAMES, BatchResult, CollisionInfo, Trajectory, stop_message

__all__ = ["DEFAULT_DT", "simulate", "simulate_batch"]

DEFAULT_DT = 0.01
"""``dt`` when none is given: the step of "rk4", and for the adaptive methods the step of the
output grid ``t0 + k save_every dt`` (and t1) when no ``t_eval`` is given."""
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
        real("dt", dt, above=0.0),
        integer("save_every", save_every, 1),
        real("rtol", rtol, above=0.0),
        real("atol", atol, above=0.0),
        real("collision_distance", collision_distance, at_least=0.0),
        choice("collision_pairs", collision_pairs, sorted(COLLISION_PAIRS)),
    )


def _span(t_span: Any) -> tuple[float, float]:
    """(t0, t1) of ``t_span``: finite, t1 > t0."""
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
    return t0, t1


def _check_span(t_span: Any, dt: float) -> tuple[float, float, int]:
    """(t0, t1, n_steps); t1 - t0 must be a whole number of steps dt."""
    t0, t1 = _span(t_span)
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


def _whole_steps(t0: float, t1: float, dt: float) -> int | None:
    """The number of steps dt in t1 - t0 when it is a whole one (to ``_STEP_RTOL``), else None."""
    steps = (t1 - t0) / dt
    if not steps <= _MAX_STEPS:
        return None
    k = round(steps)
    return k if k >= 1 and abs(steps - k) <= _STEP_RTOL * max(1.0, steps) else None


def _check_t_eval(t_eval: Any, t0: float, t1: float) -> npt.NDArray[np.float64] | None:
    """``t_eval`` as a read-only float array: 1-D, finite, increasing, within [t0, t1]."""
    if t_eval is None:
        return None
    try:
        arr = np.array(t_eval, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"`t_eval` must be an array of times or None, got {t_eval!r}"
        ) from None
    if arr.ndim != 1 or arr.size == 0 or not np.isfinite(arr).all():
        raise InvalidParameterError(
            f"`t_eval` must be a non-empty 1-D array of finite times, got shape {arr.shape}"
        )
    if np.any(np.diff(arr) <= 0):
        k = int(np.argmax(np.diff(arr) <= 0))
        raise InvalidParameterError(
            f"`t_eval` must be increasing, got t_eval[{k}] = {arr[k]:g} then {arr[k + 1]:g}"
        )
    if arr[0] < t0 or arr[-1] > t1:
        raise InvalidParameterError(
            f"`t_eval` must lie within `t_span` ({t0:g}, {t1:g}), got times from {arr[0]:g} "
            f"to {arr[-1]:g}"
        )
    arr.setflags(write=False)
    return arr


def _adaptive_grid(t0: float, t1: float, dt: float, save_every: int) -> npt.NDArray[np.float64]:
    """Output times of an adaptive run whose ``t_span`` is not a whole number of ``dt``:
    ``t0 + k save_every dt`` below t1, then t1."""
    step = save_every * dt
    k = np.arange(0, int(np.floor((t1 - t0) / step)) + 1, dtype=np.float64)
    times = t0 + k * step
    times = times[times < t1 - _STEP_RTOL * step]
    return np.append(times, t1)


def _rk4_picks(
    t_eval: npt.NDArray[np.float64], t0: float, dt: float, n_steps: int
) -> tuple[npt.NDArray[np.int64], int]:
    """The grid steps of ``t_eval`` for fixed-step "rk4" and the ``save_every`` that saves
    them (their greatest common divisor); each time must be a whole number of steps ``dt``
    after t0 (to ``_STEP_RTOL``)."""
    steps = (t_eval - t0) / dt
    k = np.rint(steps)
    off = np.abs(steps - k) > _STEP_RTOL * np.maximum(1.0, steps)
    if off.any():
        i = int(np.argmax(off))
        raise InvalidParameterError(
            f'`t_eval` must lie on the step grid t0 + k dt of the fixed-step method "rk4" '
            f"(t0 = {t0:g}, dt = {dt:g}), got t_eval[{i}] = {t_eval[i]:.12g}, {steps[i]:.12g} "
            'steps from t0; pick times on the grid, or an adaptive method ("dopri5", '
            '"DOP853", ...) for times anywhere'
        )
    picks = k.astype(np.int64)
    every = int(np.gcd.reduce(picks[picks > 0])) if np.any(picks > 0) else n_steps
    return picks, max(1, every)


def _pick_frames(
    out: MethodOutput, t0: float, dt: float, picks: npt.NDArray[np.int64], t_eval: Any
) -> MethodOutput:
    """The frames of an "rk4" run at the steps ``picks`` (at the times ``t_eval``), and the
    stop frame of a run that stopped early."""
    steps = np.rint((out.times - t0) / dt).astype(np.int64)
    keep = np.isin(steps, picks)
    if out.status != "success":
        keep[-1] = True
    times = out.times[keep].copy()
    on = np.isin(steps[keep], picks)
    times[on] = np.asarray(t_eval)[np.searchsorted(picks, steps[keep][on])]
    return dataclasses.replace(out, times=times, states=out.states[keep])


def _kept_frames(
    out: MethodOutput,
    t0: float,
    dt: float,
    picks: npt.NDArray[np.int64] | None,
    rk4_times: Any,
    wanted: npt.NDArray[np.float64] | None,
) -> MethodOutput:
    """The frames asked for of a run stored at every step for its events (and the stop
    frame of a run that stopped early)."""
    if picks is not None:
        return _pick_frames(out, t0, dt, picks, rk4_times)
    assert wanted is not None
    keep = np.isin(out.times, wanted)
    if out.status != "success":
        keep[-1] = True
    return dataclasses.replace(out, times=out.times[keep], states=out.states[keep])


def _is_collision(event: Any) -> bool:
    return isinstance(event, BuiltinEvent) and event.make is None


def _stopped_by_event(out: MethodOutput, stop: tuple[float, Any, int]) -> MethodOutput:
    """``out`` cut at a terminal event: the frames before it, then the event's state."""
    t_stop, y_stop, k = stop
    before = out.times < t_stop
    times = np.append(out.times[before], t_stop)
    states = np.concatenate([out.states[before], np.asarray(y_stop)[None]])
    return dataclasses.replace(
        out, times=times, states=states, status="event", stop_time=float(t_stop),
        message=f"events[{k}]",
    )  # fmt: skip


def _check_attrs(attrs: Any) -> dict[str, Any]:
    if attrs is None:
        return {}
    if not isinstance(attrs, Mapping):
        raise InvalidParameterError(f"`attrs` must be a mapping or None, got {attrs!r}")
    return dict(attrs)


def _members(
    params: Any, B: int
) -> tuple[
    Sequence[PursuitParams],
    int,
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    PursuitParams | PursuitParamsBatch,
]:
    """simulate_batch's ``params`` for B members: (the members' params as the result keeps
    them, n, beacons (B, 2), coefficient tables (B, n, 9), the params as one object: the
    shared set or the batch); one set shared by every member gives one table, broadcast."""
    if isinstance(params, PursuitParams):
        coef = kernel_coefficients(params, broadcast=True)
        return (
            (params,) * B,
            params.n,
            np.broadcast_to(params.beacon, (B, 2)),
            np.broadcast_to(coef, (B, *coef.shape)),
            params,
        )
    if isinstance(params, PursuitParamsBatch):
        batch = members = params
    elif isinstance(params, Sequence):
        members = tuple(instance("params", p, PursuitParams) for p in params)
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
    return members, batch.n, batch.beacon, kernel_coefficients(batch), batch


def _batch_inputs(
    params: PursuitParams | PursuitParamsBatch,
    r: Resolved,
    beacon: npt.NDArray[np.float64],
    coef: npt.NDArray[np.float64],
    t0: float,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], dict[str, Any]]:
    """The beacons (B, 2), coefficient tables (B, n, 9) and the law's keywords of a batch
    that runs the setup ``r`` (the members' own beacons and tables are ``beacon``, ``coef``)."""
    B = beacon.shape[0]
    if r.fixed_beacon is not None:  # the paper's kernels, generated from the law's field
        if r.setup.beacons is not None:
            beacon = np.broadcast_to(np.asarray(r.fixed_beacon, dtype=float), (B, 2))
        return beacon, coef, {"law": r.law}
    if r.setup.beacons is None and np.any(beacon != beacon[:1]):
        raise InvalidParameterError(
            "the members' `params.beacon` differ: with a pursuit graph other than the ring "
            "the members share one setup; give the beacon in `beacons`"
        )
    table = r.coefficients(params)
    table = np.broadcast_to(table, (B, *table.shape[-2:])) if table.ndim == 2 else table
    return np.zeros((B, 2)), table, {"law": r.law, "resolved": r, "t0": t0}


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


def _setup_of(
    params: PursuitParams | PursuitParamsBatch, law: Any, graph: Any, beacons: Any, beacon_of: Any
) -> Resolved | None:
    """The run's law, graph and beacons for the n agents of ``params``, checked; None for the
    paper's system (the law of the paper on the ring with one beacon at rest at
    ``params.beacon``), which runs the package's own code."""
    if law is not None and not isinstance(law, Law):
        raise InvalidParameterError(
            f"`law` must be a Law (beaconpursuit.Law) or None, got {type(law).__name__}"
        )
    setup = LawSetup.of(law, graph, beacons, beacon_of)
    plain = setup.beacon_of is None and (setup.graph is None or setup.graph.n == params.n)
    if setup.is_default() and plain:
        return None  # nothing to check: resolving would build the ring's successor map
    resolved = setup.resolve(params)  # checks the graph, beacon_of and beacons against params
    return None if setup.is_default() else resolved


def _setup_settings(r: Resolved) -> dict[str, Any]:
    """What ``settings`` records of a run's setup (nothing for the paper's system)."""
    return {
        "law": r.law.name,
        "graph": [int(v) for v in r.successor],
        "beacons": [b.to_dict() for b in r.beacons],
        "beacon_of": [int(v) for v in r.beacon_of],
    }


def _guard_point(initial: Any, r: Resolved | None, beacon: Any) -> Any:
    """The beacon that ``as_initial`` checks the start against: ``beacon`` for the paper's
    system, the one beacon at rest of the paper's kernels, else a point off every agent (the
    agents are checked against their own beacons at t0 by :func:`_check_own_beacons`)."""
    if r is None:
        return beacon
    if r.fixed_beacon is not None:
        return r.fixed_beacon if r.setup.beacons is not None else beacon
    if isinstance(initial, InitialCondition):
        initial = initial.state
    try:
        xy = np.asarray(initial, dtype=float)[..., :2]
    except (TypeError, ValueError, IndexError):
        return (0.0, 0.0)  # as_initial names what is wrong with it
    finite = np.abs(xy[np.isfinite(xy)])
    return (float(finite.max(initial=0.0)) + 1.0, 0.0)


def _check_own_beacons(states: npt.NDArray[np.float64], r: Resolved | None, t0: float) -> None:
    """Refuse a start (n, 3) or (B, n, 3) where an agent sits on its own beacon at t0 (the
    bearing kappa_ib is undefined there), as ``as_initial`` refuses one on the beacon."""
    if r is None or r.fixed_beacon is not None:
        return  # as_initial has checked the one beacon at rest
    own = r.agent_beacons([t0])[0]
    on = (states[..., 0] == own[:, 0]) & (states[..., 1] == own[:, 1])
    if on.any():
        where = np.unravel_index(int(np.argmax(on)), on.shape)
        label = "`initial`" if states.ndim == 2 else f"`initials[{int(where[0])}]`"
        i = int(where[-1])
        raise CoincidentAgentsError(
            f"{label}: agent {i + 1} sits on its beacon (beacon {int(r.beacon_of[i]) + 1} of "
            f"{len(r.beacons)}) at t0 = {t0:g} (kappa_ib is undefined)"
        )


def _compiled_inputs(
    params: PursuitParams, r: Resolved | None
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], dict[str, Any]]:
    """The coefficient table (1, n, 9), the beacon (1, 2) and the law's keywords of one
    member's compiled call; with the general kernels the call also takes ``t0``."""
    if r is None:
        return kernel_coefficients(params, broadcast=True)[None], params.beacon[None], {}
    if r.fixed_beacon is not None:
        coef = kernel_coefficients(params, broadcast=True)[None]
        return coef, np.asarray(r.fixed_beacon, dtype=float)[None], {"law": r.law}
    return r.coefficients(params)[None], np.zeros((1, 2)), {"law": r.law, "resolved": r}


def _slice_runner(
    method: str, params: PursuitParams, resolved: Resolved | None
) -> Callable[[PursuitParams, Any, float, RunOptions, float], MethodOutput]:
    """The runner of ``method`` ("rk4" or "dopri5") with the coefficient table computed once
    for all the slices (at n = 2 x 10^5 it takes as long as 10 steps); ``start`` is the
    absolute time where a slice starts (where the beacons are)."""
    coef, beacon, law = _compiled_inputs(params, resolved)

    def run(
        params: PursuitParams, y: Any, t0: float, opt: RunOptions, start: float
    ) -> MethodOutput:
        grid = {"dt": opt.dt, "n_steps": opt.n_steps, "save_every": opt.save_every}
        guard = {"collision_distance": opt.collision_distance, "kernel": opt.kernel}
        guard["collision_pairs"] = opt.collision_pairs
        keywords = {**law, "t0": start} if "resolved" in law else law
        if method == "rk4":
            raw = rk4_batch(y[None], coef, beacon, **grid, **guard, **keywords)
        else:
            raw = dopri5_batch(
                y[None], coef, beacon, **grid, **guard, rtol=opt.rtol, atol=opt.atol, **keywords
            )
        return member_output(raw, t0, opt.dt)

    return run


def _run_sliced(
    run: Callable[[PursuitParams, Any, float, RunOptions, float], MethodOutput],
    params: PursuitParams,
    y0: npt.NDArray[np.float64],
    t0: float,
    opt: RunOptions,
    progress: Callable[[float, float], None] | None,
) -> tuple[MethodOutput, bool]:
    """``run`` in slices of :func:`_slice_steps` steps; (its output, whether Ctrl-C cut it).

    Each slice starts from the last state of the one before, at relative time 0 (the paper's
    field is autonomous; a setup with moving beacons is told the slice's absolute start time
    ``t0 + s0 dt``); its boundaries are whole numbers of ``save_every`` (or lie between two saved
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
            out = run(params, y, 0.0, dataclasses.replace(opt, n_steps=s1 - s0), t0 + s0 * dt)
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
    dt: float | None = None,
    t_eval: npt.ArrayLike | None = None,
    save_every: int = 1,
    rtol: float = 1e-9,
    atol: float = 1e-12,
    collision_distance: float = 1e-3,
    collision_pairs: str = "pursuit",
    kernel: str = "auto",
    events: Any = None,
    throw: bool = False,
    attrs: Mapping[str, Any] | None = None,
    progress: Callable[[float, float], None] | None = None,
    law: Law | None = None,
    graph: Any = None,
    beacons: Any = None,
    beacon_of: Any = None,
) -> Trajectory:
    """Integrate the closed loop `Explicit_MODEL` + `u_i_top_level` from one initial state.

    By default the system is the paper's: its law on the ring i -> i + 1, with one beacon at
    rest at ``params.beacon``. ``law``, ``graph``, ``beacons`` and ``beacon_of`` choose
    another member of the law family (:class:`~beaconpursuit.system.laws.LawSetup`).

    Parameters
    ----------
    params : PursuitParams
    initial : array_like, shape (n, 3), or InitialCondition
        (x, y, heading) per agent; an :class:`InitialCondition` also adds its provenance
        (``attrs["initial"]``, ``attrs["seed"]``).
    t_span : float or (float, float)
        ``(t0, t1)``, or ``t1`` with ``t0 = 0``. For "rk4" ``t1 - t0`` must be a whole number
        of ``dt``; the adaptive methods take any span.
    method : str
        Key of :data:`~beaconpursuit.simulation.integrate.METHODS`, in any case: "rk4" (fixed
        step, compiled), "dopri5" (adaptive Dormand-Prince 5(4), compiled), or one of
        :func:`scipy.integrate.solve_ivp`'s methods by its own name ("RK45", "DOP853", "RK23",
        "LSODA", "Radau", "BDF"), run on the compiled field. An unknown name raises, listing
        the choices.
    dt : float or None
        Step of "rk4" (None: :data:`DEFAULT_DT` = 0.01). The adaptive methods choose their own
        steps: for them ``dt`` only sets the output grid ``t0 + k * save_every * dt`` (and
        ``t1``) when no ``t_eval`` is given (None: 0.01).
    t_eval : array_like, shape (T,), or None
        The times to store, as in :func:`scipy.integrate.solve_ivp`: increasing, within
        ``t_span``; the trajectory holds exactly these times (the initial state only if
        ``t0`` is among them), and the run still integrates to ``t1``. For "rk4" each time
        must lie on the step grid ``t0 + k * dt`` (to 1e-9 of a step; an InvalidParameterError
        names the first that does not); the adaptive methods take any times. Not with
        ``save_every``.
    save_every : int
        Keep every ``save_every``-th frame of the grid (the last is always kept).
    rtol, atol : float
        Tolerances of the adaptive methods (recorded but unused by "rk4").
    collision_distance : float
        Stop when a guarded distance falls below this, >= 0 (0: only non-finite states stop).
    collision_pairs : {"pursuit", "all"}
        Guard the pursuit pairs (i, s(i)) of the graph (the ring's (i, i+1) by default) or
        every pair of agents; each agent's distance to its own beacon is always guarded.
    kernel : str
        "auto", or a compiled kernel of the method to force
        (:data:`~beaconpursuit.simulation.integrate.KERNELS`: "lanes", "member", "blocks"
        for "rk4"; "member" for "dopri5"); the scipy methods take only "auto". The kernel that
        ran is recorded in ``settings["kernel"]``; every RK4 kernel gives the same bits.
    events : callable, sequence of callables, or None
        Events as in :func:`scipy.integrate.solve_ivp`: each ``g(t, state) -> float`` with
        ``state`` of shape (n, 3), optional attributes ``terminal`` (True, or the number of
        zeros that stop the run) and ``direction``; or the built-in ones of
        :mod:`~beaconpursuit.simulation.events` (``collision()``, ``radius_band(r_min,
        r_max)``, ``settled(tol)``). Their zeros go to ``Trajectory.t_events`` and
        ``y_events``, one array per event; a terminal one stops the run at its zero (status
        "event"). Zeros are searched between steps ``dt`` (the run is stored at every step
        for the search, then reduced to the frames asked for) and located by re-integrating
        that step (see :mod:`~beaconpursuit.simulation.events`).
    throw : bool
        Raise instead of returning a collision, failure or step-too-large status.
    attrs : Mapping or None
        Provenance to attach (scenario name, ...).
    progress : callable or None
        ``progress(t, t1)`` after each slice of a long run, with the time reached (a run of
        one slice never calls it).
    law : Law or None
        The closed-loop field of one agent (:class:`~beaconpursuit.system.laws.Law`); None:
        the paper's law `u_i_top_level` (:data:`~beaconpursuit.system.laws.PAPER_LAW`), for
        any lambda in [0, 1] (0: cyclic pursuit alone, 1: beacon tracking alone).
    graph : PursuitGraph, sequence of int, shape (n,), or None
        The pursuit graph: ``graph[i]`` is the agent s(i) that agent i pursues (0-based; -1:
        none, the agent steers by its beacon alone),
        :class:`~beaconpursuit.system.model.PursuitGraph` (``cyclic(n, step)``, ``chain(n)``,
        ``cycles(sizes)``). None: the ring s(i) = i + 1 mod n. The guard (``collision_pairs=
        "pursuit"``) watches the pairs (i, s(i)).
    beacons : BeaconMotion, point (x, y), sequence of them, or None
        The beacons and how they move (:mod:`~beaconpursuit.system.beacons`: ``Fixed``,
        ``ConstantVelocity``, ``Circle``, ``Waypoints``, ``Custom``); time is the run's own
        (a beacon is at ``position(t)`` at time t of ``t_span``). None: one beacon at rest at
        ``params.beacon``; when given, ``params.beacon`` must be left at (0, 0).
    beacon_of : sequence of int, shape (n,), or None
        The beacon (0-based) that each agent references, its `u_Beacon_i` term and its shape
        variables (rho_ib, kappa_ib); needed with several beacons. None: every agent beacon 0.

    Returns
    -------
    Trajectory
        Status "success", "event" (a terminal event stopped it at its zero), "collision"
        (truncated at the last good state), "failed", or for
        "rk4" "step_too_large": a step turned an agent by more than pi rad, so ``dt`` cannot
        resolve the motion (the run stops at the last good state; the message names ``dt``
        and the estimate of the largest stable step,
        :func:`~beaconpursuit.simulation.integrate.stable_dt`).

    Raises
    ------
    InvalidParameterError
        For a bad option, naming the argument, the rule and the value; for a ``graph`` or
        ``beacon_of`` that is not for n agents, or ``beacons`` given with ``params.beacon``
        not (0, 0).
    ShapeError, CoincidentAgentsError
        For a bad initial state (two agents on one point, or an agent on its own beacon at
        t0).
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
    Coming from :func:`scipy.integrate.solve_ivp`: ``simulate(params, y0, (t0, t1),
    method="DOP853", t_eval=times)`` is the call ``solve_ivp(fun, (t0, t1), y0.ravel(),
    method="DOP853", t_eval=times)`` on this system; ``traj.t`` and ``traj.y`` are the
    solution's ``t`` and ``y`` (``y`` of shape (3n, T)). A run with ``t_eval`` (or an adaptive
    run whose span is not a whole number of ``dt``) is one compiled call, not sliced.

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

    The law family: the paper's system runs the package's own kernels (the same bits as
    without these keywords); another law on the ring with one beacon at rest runs the same
    kernels generated from its field; any other setup (another graph, moving or several
    beacons) runs the general compiled kernels, which read each agent's target and its
    beacon at the stage times. The scipy methods evaluate the law's field
    (:func:`~beaconpursuit.system.field.member_rates`) with the beacons where they are at t.
    A slice of a long run with moving beacons starts at its absolute time; "rk4" then gives
    the same states as one call to rounding (the stage times are summed from the slice's
    start). ``settings`` records the setup of a run that is not the paper's system:
    ``"law"`` (its name), ``"graph"`` (the successor list), ``"beacons"`` (each beacon's
    ``to_dict()``) and ``"beacon_of"``.

    Examples
    --------
    >>> from beaconpursuit.simulation.initial import ring_state
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    >>> traj = simulate(p, ring_state(3, 1.0), 1.0, dt=0.1)
    >>> traj.status, traj.states.shape
    ('success', (11, 3, 3))
    """
    params = instance("params", params, PursuitParams)
    resolved = _setup_of(params, law, graph, beacons, beacon_of)
    method = resolve_method(method)
    dt, save_every, rtol, atol, threshold, pairs = _check_settings(
        DEFAULT_DT if dt is None else dt, save_every, rtol, atol, collision_distance,
        collision_pairs,
    )  # fmt: skip
    kernel = check_kernel(method, kernel)
    if not isinstance(throw, bool):
        raise InvalidParameterError(f"`throw` must be True or False, got {throw!r}")
    if progress is not None and not callable(progress):
        raise InvalidParameterError(f"`progress` must be callable or None, got {progress!r}")
    t0, t1 = _span(t_span)
    t_eval = _check_t_eval(t_eval, t0, t1)
    if t_eval is not None and save_every != 1:
        raise InvalidParameterError(
            f"give `t_eval` or `save_every`, not both (got save_every = {save_every})"
        )
    picks, rk4_times = None, None
    whole = _whole_steps(t0, t1, dt)
    if method in FIXED_STEP_METHODS or (t_eval is None and whole is not None):
        t0, t1, n_steps = _check_span(t_span, dt)
        if t_eval is not None:
            picks, save_every = _rk4_picks(t_eval, t0, dt, n_steps)
            rk4_times, t_eval = t_eval, None
    elif t_eval is None:
        t_eval = _adaptive_grid(t0, t1, dt, save_every)
    events = check_events(events)
    wanted = None  # with events: the times to keep of a run stored at every step dt
    if events and method in FIXED_STEP_METHODS:
        if picks is None:
            picks = saved_steps(n_steps, save_every)
            rk4_times = t0 + picks * dt
        save_every = 1
    elif events:
        wanted = t0 + saved_steps(n_steps, save_every) * dt if t_eval is None else t_eval
        fine = t0 + np.arange(int(np.floor((t1 - t0) / dt)) + 1) * dt
        t_eval = np.union1d(wanted, fine[fine <= t1])
    extra = _check_attrs(attrs)
    copies = 1 if method in _SLICED_METHODS else 3
    if t_eval is None:
        check_frames_memory(n_steps, save_every, 1, params.n, copies=copies)
    else:  # the span as one step: the adaptive methods take their output times from t_eval
        n_steps, span_dt = 1, t1 - t0
        check_frames_memory(t_eval.size + 1, 1, 1, params.n, copies=copies)
    run = METHODS[method]
    # the compiled runners only read the start: no copy of it for them
    y0 = as_initial(
        initial, params.n, beacon=_guard_point(initial, resolved, params.beacon),
        copy=run is not _BUILTIN_METHODS.get(method),
    )  # fmt: skip
    _check_own_beacons(y0, resolved, t0)
    if isinstance(initial, InitialCondition):
        extra = {"initial": initial.to_dict(), "seed": initial.seed, **extra}

    grid = (dt, n_steps, save_every) if t_eval is None else (span_dt, 1, 1)
    options = RunOptions(
        *grid, rtol, atol, threshold, pairs, kernel, t_eval=t_eval, resolved=resolved
    )
    compiled = method in _SLICED_METHODS and run is _BUILTIN_METHODS.get(method)
    ctrl_c = False
    if compiled and t_eval is None and n_steps > _slice_steps(params.n, save_every):
        runner = _slice_runner(method, params, resolved)
        out, ctrl_c = _run_sliced(runner, params, y0, t0, options, progress)
    elif compiled:  # one compiled call (a t_eval run too): a Ctrl-C during it keeps the run
        with _CtrlC() as noted:
            out = run(params, y0, t0, options)
        ctrl_c = noted.hit
    else:
        try:
            out = run(params, y0, t0, options)
        except KeyboardInterrupt:
            out = MethodOutput(np.array([t0]), y0[None].copy(), "interrupted", t0, (-1, -1), np.nan)
            ctrl_c = True
    record = None
    if events:
        stop = (out.stop_time, out.states[-1]) if out.status == "collision" else None
        record = locate_events(events, params, out.times, out.states, stop, resolved=resolved)
        out = _kept_frames(out, t0, dt, picks, rk4_times, wanted)
        if record.stop is not None and not _is_collision(events[record.stop[2]]):
            out = _stopped_by_event(out, record.stop)
    elif picks is not None:
        out = _pick_frames(out, t0, dt, picks, rk4_times)
    recorded = dataclasses.replace(options, dt=dt, n_steps=n_steps, save_every=save_every)
    if options.t_eval is not None:  # the output times are the trajectory's own
        recorded = dataclasses.replace(options, dt=dt, n_steps=whole, save_every=save_every)
    settings = {
        "method": method,
        **{
            f.name: getattr(recorded, f.name)
            for f in dataclasses.fields(recorded)
            if f.name not in ("t_eval", "resolved")
        },
        "fixed_step": method in FIXED_STEP_METHODS,
        **dict(out.stats),
    }
    if resolved is not None:
        settings.update(_setup_settings(resolved))
    if options.t_eval is not None or picks is not None:
        settings["t_eval"] = True
    reason = f"{method}: {out.message}" if out.status == "failed" and out.message else ""
    if out.status == "event":
        reason = out.message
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
        t_events=record.t_events if record is not None else (),
        y_events=record.y_events if record is not None else (),
        setup=None if resolved is None else resolved.setup,
        _owned=run is _BUILTIN_METHODS.get(method) and record is None,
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
    law: Law | None = None,
    graph: Any = None,
    beacons: Any = None,
    beacon_of: Any = None,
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
        In any case. Fixed-step RK4, or Dormand-Prince 5(4) with each member's own step control
        (accuracy set by ``rtol``, ``atol``; ``dt`` and ``save_every`` then set the output
        grid only).
    t_span, dt, save_every, rtol, atol, collision_distance, collision_pairs, kernel, attrs
        As in :func:`simulate`.
    law, graph, beacons, beacon_of
        As in :func:`simulate`: one setup for the whole batch (every member runs the same
        law, graph and beacons, each with its own parameters). With ``beacons`` None and a
        setup other than the ring with one beacon at rest, the members must share
        ``params.beacon``. For "rk4", "auto" runs members innermost ("lanes") for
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
    members, n, beacon, coef, whole = _members(params, B)
    resolved = _setup_of(whole, law, graph, beacons, beacon_of)
    method = resolve_method(method)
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
    law_keywords: dict[str, Any] = {}
    if resolved is not None:
        beacon, coef, law_keywords = _batch_inputs(whole, resolved, beacon, coef, t0)
    y0 = as_initials(arr, n, beacon=_guard_point(arr, resolved, beacon))
    _check_own_beacons(y0, resolved, t0)
    common = {
        "dt": dt, "n_steps": n_steps, "save_every": save_every,
        "collision_distance": threshold, "collision_pairs": pairs, "kernel": kernel,
    }  # fmt: skip
    adaptive = method == "dopri5"
    tolerances = {"rtol": rtol, "atol": atol} if adaptive else {}
    raw = _BATCH_METHODS[method](y0, coef, beacon, **common, **tolerances, **law_keywords)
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
    if resolved is not None:
        settings.update(_setup_settings(resolved))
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
        setup=None if resolved is None else resolved.setup,
        _owned=True,
    )
