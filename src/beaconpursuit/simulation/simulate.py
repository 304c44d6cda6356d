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
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import (
    CoincidentAgentsError,
    CollisionError,
    IntegrationError,
    InvalidParameterError,
    StepTooLargeError,
)
from ..params import PursuitParams, _check_int
from ..system.dynamics import kernel_coefficients
from .initial import InitialCondition, as_initial
from .integrate import (
    FAILURES,
    FIXED_STEP_METHODS,
    METHODS,
    STEP_TOO_LARGE_STATUS,
    RunOptions,
    _check_pairs,
    _check_real,
    check_kernel,
    dopri5_batch,
    rk4_batch,
    step_too_large_reason,
)
from .trajectory import STATUS_NAMES, BatchResult, CollisionInfo, Trajectory, stop_message

__all__ = ["simulate", "simulate_batch"]

_STEP_RTOL = 1e-9  # t1 - t0 must be a whole number of steps dt to this relative tolerance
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
    n_steps = round(steps)
    if n_steps < 1 or abs(steps - n_steps) > _STEP_RTOL * max(1.0, steps):
        raise InvalidParameterError(
            f"`t_span` = ({t0:g}, {t1:g}) must span a whole number of steps `dt` = {dt:g} "
            f"(to {_STEP_RTOL:g} relative), got {steps:.12g} steps"
        )
    return t0, t1, n_steps


_PAIRWISE_MAX_N = 2000
"""Up to this n the initial state goes through :func:`as_initial`, which compares every pair
of agents (n^2 / 2 index pairs in memory); above it the same rules are checked by sorting."""


def _initial(initial: Any, n: int, beacon: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """:func:`as_initial`'s rules (shape (n, 3), finite, no coincident agents, none on the
    beacon), in O(n log n) for large n."""
    if n <= _PAIRWISE_MAX_N:
        return as_initial(initial, n, beacon=beacon)
    head = initial.state if isinstance(initial, InitialCondition) else initial
    try:
        s = np.array(head, dtype=float)
    except (TypeError, ValueError):
        return as_initial(initial, n, beacon=beacon)  # raises its ShapeError
    if s.shape != (n, 3) or not np.isfinite(s).all():
        return as_initial(s, n, beacon=beacon)  # raises its ShapeError before comparing pairs
    r = s[:, :2]
    order = np.lexsort((r[:, 1], r[:, 0]))
    same = np.all(r[order[1:]] == r[order[:-1]], axis=-1)
    if same.any():
        k = int(np.argmax(same))
        i, j = sorted((int(order[k]), int(order[k + 1])))
        raise CoincidentAgentsError(f"`initial`: agents {i} and {j} coincide at {r[i].tolist()}")
    on_beacon = np.all(r == beacon, axis=-1)
    if on_beacon.any():
        raise CoincidentAgentsError(
            f"`initial`: agent {int(np.argmax(on_beacon))} sits on the beacon "
            "(kappa_ib is undefined)"
        )
    return s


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


def _coefficients(plist: Sequence[PursuitParams]) -> npt.NDArray[np.float64]:
    """Coefficient tables (B, n, 9), computed once per distinct parameter set."""
    tables: dict[int, npt.NDArray[np.float64]] = {}
    for p in plist:
        if id(p) not in tables:
            tables[id(p)] = kernel_coefficients(p)
    return np.stack([tables[id(p)] for p in plist])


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
    t0, _, n_steps = _check_span(t_span, dt)
    extra = _check_attrs(attrs)
    y0 = _initial(initial, params.n, params.beacon)
    if isinstance(initial, InitialCondition):
        extra = {"initial": initial.to_dict(), "seed": initial.seed, **extra}

    options = RunOptions(dt, n_steps, save_every, rtol, atol, threshold, pairs, kernel)
    run = METHODS[method]
    out = run(params, y0, t0, options)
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
    collision = None
    if out.status == "collision":
        collision = CollisionInfo(out.stop_time, out.agents, out.distance)
        if throw:
            raise CollisionError(message, time=out.stop_time, agents=out.agents)
    elif out.status == "step_too_large" and throw:
        raise StepTooLargeError(message, dt=dt, stable_dt=out.stable_dt, time=out.stop_time)
    elif out.status == "failed" and throw:
        raise IntegrationError(message)
    return Trajectory(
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


def simulate_batch(
    params: PursuitParams | Sequence[PursuitParams],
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
    params : PursuitParams or sequence of B PursuitParams
        One set shared by every member, or one per member (all with the same n).
    initials : array_like, shape (B, n, 3)
        Initial states, each validated as in :func:`simulate`.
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
    if isinstance(params, PursuitParams):
        plist = [params] * B
    else:
        plist = [_check_params(p) for p in params]
        if len(plist) != B:
            raise InvalidParameterError(
                f"`params` must be one PursuitParams or B={B} of them, got {len(plist)}"
            )
    if B == 0:
        raise InvalidParameterError("`initials` must hold at least one member, got B=0")
    n = plist[0].n
    if any(p.n != n for p in plist):
        raise InvalidParameterError(
            f"every member of `params` must have the same n, got {sorted({p.n for p in plist})}"
        )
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
    y0 = np.stack([_initial(arr[b], n, plist[b].beacon) for b in range(B)])
    coef = _coefficients(plist)
    beacon = np.stack([p.beacon for p in plist])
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
        status=np.array([STATUS_NAMES[int(s)] for s in raw.status]),
        stop_time=t0 + raw.stop_time,
        agents=raw.agents,
        distances=raw.distance,
        params=plist,
        settings=settings,
        attrs=extra,
        reasons=tuple(
            step_too_large_reason(dt, float(raw.stable_dt[b]))
            if raw.stable_dt is not None and int(raw.status[b]) == STEP_TOO_LARGE_STATUS
            else FAILURES[int(c)]
            for b, c in enumerate(raw.failure)
        ),
        _owned=True,
    )
