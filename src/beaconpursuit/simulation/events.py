r"""Events of a run, as :func:`scipy.integrate.solve_ivp` has them: zeros of ``g(t, state)``.

An event is a callable ``g(t, state) -> float`` of the time and the state, shape (n, 3)
((x, y, heading) per agent, the layout of :attr:`~beaconpursuit.simulation.trajectory.
Trajectory.states`), with two optional attributes, read as solve_ivp reads them:

``terminal`` : bool or int
    True (or 1): the run stops at the first zero; an integer k > 1: at the k-th. Default False.
``direction`` : float
    > 0: only zeros where g goes from negative to positive count; < 0: from positive to
    negative; 0 (the default): both.

:func:`~beaconpursuit.simulate` takes a list of them (``events=``) and records each one's zeros
in ``Trajectory.t_events[k]`` (shape (m,)) and ``Trajectory.y_events[k]`` (shape (m, n, 3)).
A zero is seen when g changes sign between two consecutive steps ``dt`` (the steps of "rk4";
for the adaptive methods the grid ``t0 + k dt``) and is then located within that interval by
integrating it again from its start with scipy's DOP853 at ``rtol = atol = 1e-12`` and
solve_ivp's own root finding on the dense output, so a zero is as accurate as that
re-integration. Two zeros within one ``dt`` that leave g with the same sign at both ends are
not seen (solve_ivp misses those within one of its steps too).

Built-in events, bound to the run's parameters (and its law, graph and beacons) when the run
starts; their distances and bearings to "the beacon" are each agent's to its own beacon where
it is at t:

* :func:`collision` - the run's own collision stop (its guard, ``collision_distance``).
* :func:`radius_band` - every agent's distance to the beacon enters a band ``[r_min, r_max]``.
* :func:`settled` - the ring has settled on a circle about the beacon: every agent at the same
  distance from it and moving at right angles to it (``kappa_ib = +-pi/2``), within ``tol``;
  the circling equilibria of Theorem 1 are such states (Sec. 4 of the paper).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from .._types import FloatArray
from ..checks import real
from ..errors import InvalidParameterError, show_value
from ..params import PursuitParams
from ..system.dynamics import kernel_coefficients, member_field
from ..system.field import member_rates
from ..system.laws import Resolved

__all__ = [
    "BuiltinEvent",
    "EventRecord",
    "check_events",
    "collision",
    "locate_events",
    "radius_band",
    "settled",
]

_RTOL = _ATOL = 1e-12
"""Tolerances of the re-integration that locates a zero within its interval."""

EventFunction = Callable[[float, FloatArray], float]


@dataclasses.dataclass(frozen=True)
class BuiltinEvent:
    """An event of this package: ``make(params)`` gives its ``g(t, state)`` for a run.

    Attributes
    ----------
    name : str
    make : callable
        ``make(params, resolved=None) -> g`` (None for :func:`collision`, which is the run's
        own stop); ``resolved`` is the run's law, graph and beacons
        (:meth:`~beaconpursuit.system.laws.LawSetup.resolve`; None: the paper's system).
    terminal : bool or int
    direction : float
    """

    name: str
    make: Callable[..., EventFunction] | None
    terminal: bool | int = False
    direction: float = 0.0

    def __call__(self, t: float, state: FloatArray) -> float:
        raise TypeError(
            f"the built-in event {self.name!r} needs the run's parameters: pass it to "
            "simulate(..., events=[...]), or call .make(params) for its g(t, state)"
        )


def collision() -> BuiltinEvent:
    """The run's own collision stop as an event: ``t_events`` holds the stop time of a run
    that ended with status "collision" (its last good state in ``y_events``), else nothing.

    The guard of :func:`~beaconpursuit.simulate` (``collision_distance``, ``collision_pairs``)
    decides; the event is terminal because the run stops there.
    """
    return BuiltinEvent("collision", None, True, -1.0)


def radius_band(
    r_min: float, r_max: float, *, terminal: bool | int = False, direction: float = -1.0
) -> BuiltinEvent:
    r"""Every agent's distance to the beacon lies within ``[r_min, r_max]``.

    .. math:: g = \max_i \max(r_{\min} - \rho_{ib},\; \rho_{ib} - r_{\max})

    is negative exactly when every agent is inside the band; with the default ``direction =
    -1`` an event is the moment the last agent enters it.

    Parameters
    ----------
    r_min, r_max : float
        The band, 0 <= r_min < r_max (units of length).
    terminal, direction
        As for any event (module docstring).
    """
    lo = real("r_min", r_min, at_least=0.0)
    hi = real("r_max", r_max)
    if not hi > lo:  # the bound in full: real() would show r_min to 3 digits
        raise InvalidParameterError(f"`r_max` must be finite and > {lo:g}, got {show_value(r_max)}")

    def make(params: PursuitParams, resolved: Resolved | None = None) -> EventFunction:
        where = _beacons_at(params, resolved)

        def g(t: float, state: FloatArray) -> float:
            rho = np.hypot(*(np.asarray(state)[:, :2] - where(t)).T)
            return float(np.max(np.maximum(lo - rho, rho - hi)))

        return g

    return BuiltinEvent(f"radius_band({lo:g}, {hi:g})", make, terminal, direction)


def settled(
    tol: float = 1e-3, *, terminal: bool | int = False, direction: float = -1.0
) -> BuiltinEvent:
    r"""The ring has settled on a circle about the beacon, within ``tol``.

    .. math::
        g = \max\Big(\frac{\max_i \rho_{ib} - \min_i \rho_{ib}}{\operatorname{mean}_i
            \rho_{ib}},\; \max_i \big|\,|\kappa_{ib}| - \tfrac{\pi}{2}\big|\Big) - \mathrm{tol}

    The first term is the spread of the beacon distances relative to their mean, the second
    how far the headings are from the tangent of a circle about the beacon (radians); both
    vanish at a circling equilibrium. With the default ``direction = -1`` an event is the
    moment g falls below 0.

    Parameters
    ----------
    tol : float
        > 0.
    terminal, direction
        As for any event (module docstring).
    """
    tol = real("tol", tol, above=0.0)

    def make(params: PursuitParams, resolved: Resolved | None = None) -> EventFunction:
        where = _beacons_at(params, resolved)

        def g(t: float, state: FloatArray) -> float:
            s = np.asarray(state)
            d = where(t) - s[:, :2]
            rho = np.hypot(d[:, 0], d[:, 1])
            kappa_b = np.angle(np.exp(1j * (np.arctan2(d[:, 1], d[:, 0]) - s[:, 2])))
            spread = (rho.max() - rho.min()) / rho.mean()
            return float(max(spread, np.max(np.abs(np.abs(kappa_b) - np.pi / 2))) - tol)

        return g

    return BuiltinEvent(f"settled({tol:g})", make, terminal, direction)


def _beacons_at(params: PursuitParams, resolved: Resolved | None) -> Callable[[float], FloatArray]:
    """``where(t)``: every agent's own beacon at t, shape (n, 2) (or (2,) for the paper's
    system)."""
    if resolved is None:
        beacon = np.asarray(params.beacon, dtype=float)
        return lambda t: beacon
    return lambda t: resolved.agent_beacons([float(t)])[0]


def _field(
    params: PursuitParams, resolved: Resolved | None
) -> Callable[[float, FloatArray], FloatArray]:
    """The run's closed-loop field ``fun(t, y (3n,)) -> (3n,)`` for solve_ivp."""
    n = params.n
    if resolved is None:
        coef = kernel_coefficients(params)
        bx, by = float(params.beacon[0]), float(params.beacon[1])
        trig = np.empty((n, 2))

        def paper(t: float, y: FloatArray) -> FloatArray:
            out = np.empty((n, 3))
            member_field(y.reshape(n, 3), coef, bx, by, trig, out)
            return out.reshape(-1)

        return paper
    r = resolved
    P = np.ascontiguousarray(r.law.fold(r.coefficients(params)))
    rates = member_rates(r.law)

    def law(t: float, y: FloatArray) -> FloatArray:
        out = np.empty((n, 3))
        bxy = np.ascontiguousarray(r.beacon_path([float(t)])[0])
        rates(np.ascontiguousarray(y.reshape(n, 3)), P, r.successor, r.beacon_of, bxy, out)
        return out.reshape(-1)

    return law


@dataclasses.dataclass(frozen=True)
class EventRecord:
    """What :func:`locate_events` found: solve_ivp's ``t_events``, ``y_events``, and where a
    terminal event stopped the run (``stop`` = (time, state, event index), or None)."""

    t_events: tuple[FloatArray, ...]
    y_events: tuple[FloatArray, ...]
    stop: tuple[float, FloatArray, int] | None


def check_events(events: Any) -> tuple[Any, ...]:
    """``events`` as a tuple (one callable or a sequence of them; None: none).

    Raises
    ------
    InvalidParameterError
        For an event that is not callable, or a bad ``terminal`` or ``direction``.
    """
    if events is None:
        return ()
    items = (events,) if callable(events) else events
    if not isinstance(items, Sequence) or isinstance(items, str):
        raise InvalidParameterError(
            f"`events` must be a callable g(t, state) or a sequence of them, got {events!r}"
        )
    for k, ev in enumerate(items):
        if not callable(ev):
            raise InvalidParameterError(f"`events[{k}]` must be callable, got {show_value(ev)}")
        _terminal(ev, k)
        _direction(ev, k)
    return tuple(items)


def _terminal(ev: Any, k: int) -> int:
    """How many zeros of event k stop the run (0: none)."""
    value = getattr(ev, "terminal", False)
    if isinstance(value, bool | np.bool_):
        return int(bool(value))
    if isinstance(value, numbers.Integral) and value >= 0:
        return int(value)
    raise InvalidParameterError(
        f"`events[{k}].terminal` must be True, False or an integer >= 0, got {show_value(value)}"
    )


def _direction(ev: Any, k: int) -> float:
    value = getattr(ev, "direction", 0.0)
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or math.isnan(value):
        raise InvalidParameterError(
            f"`events[{k}].direction` must be a real number, got {show_value(value)}"
        )
    return float(value)


def _crossings(values: FloatArray, direction: float) -> np.ndarray:
    """Intervals k (between frames k and k + 1) where ``values`` crosses 0 in ``direction``;
    solve_ivp's rule: up where g goes from <= 0 to >= 0, down from >= 0 to <= 0, the same
    value twice at 0 no crossing."""
    a, b = values[:-1], values[1:]
    up = (a <= 0) & (b >= 0)
    down = (a >= 0) & (b <= 0)
    hit = up | down if direction == 0 else (up if direction > 0 else down)
    return np.flatnonzero(hit & ~((a == 0) & (b == 0)))


def locate_events(
    events: Sequence[Any],
    params: PursuitParams,
    times: FloatArray,
    states: FloatArray,
    collision_stop: tuple[float, FloatArray] | None = None,
    *,
    resolved: Resolved | None = None,
) -> EventRecord:
    """The zeros of ``events`` along a run stored at ``times`` (T,), ``states`` (T, n, 3).

    Each interval where an event's values at the frames change sign (in its direction) is
    integrated again from its first frame with scipy's DOP853 (``rtol = atol = 1e-12``) and
    its zeros located by solve_ivp; a zero that re-integration does not confirm is placed by
    linear interpolation of g between the two frames. Zeros come out in time order per event;
    the first zero that completes a terminal event's count stops the run: the zeros after it
    are dropped. :func:`collision` records ``collision_stop`` (the run's own stop).
    ``resolved``: the run's law, graph and beacons (None: the paper's system), which the
    re-integration and the built-in events follow (the beacons where they are at t).
    """
    n = params.n
    fun = _field(params, resolved)

    found: list[list[tuple[float, FloatArray]]] = []
    for k, ev in enumerate(events):
        if isinstance(ev, BuiltinEvent) and ev.make is None:
            found.append([collision_stop] if collision_stop is not None else [])
            continue
        if isinstance(ev, BuiltinEvent):
            g = ev.make(params) if resolved is None else ev.make(params, resolved)
        else:
            g = ev
        direction = _direction(ev, k)
        values = np.array([float(g(float(t), s)) for t, s in zip(times, states, strict=True)])
        zeros: list[tuple[float, FloatArray]] = []
        for i in _crossings(values, direction).tolist():
            zeros.extend(_locate(fun, g, direction, times, states, values, i, n))
        found.append(sorted(zeros, key=lambda z: z[0]))
    stop = _terminal_stop(events, found)
    if stop is not None:
        found = [[z for z in zs if z[0] <= stop[0]] for zs in found]
    t_events = tuple(np.array([z[0] for z in zs], dtype=float) for zs in found)
    y_events = tuple(
        np.array([z[1] for z in zs], dtype=float).reshape(len(zs), n, 3) for zs in found
    )
    return EventRecord(t_events, y_events, stop)


def _locate(
    fun: Callable[[float, FloatArray], FloatArray],
    g: EventFunction,
    direction: float,
    times: FloatArray,
    states: FloatArray,
    values: FloatArray,
    i: int,
    n: int,
) -> list[tuple[float, FloatArray]]:
    """The zeros of g within frames i, i + 1, by re-integrating that interval."""
    t_a, t_b = float(times[i]), float(times[i + 1])
    if values[i] == 0:  # a zero on the frame itself
        return [(t_a, np.array(states[i]))]

    def event(t: float, y: FloatArray) -> float:
        return float(g(t, y.reshape(n, 3)))

    event.direction = direction  # type: ignore[attr-defined]
    sol = solve_ivp(
        fun, (t_a, t_b), np.asarray(states[i], dtype=float).ravel(), method="DOP853",
        rtol=_RTOL, atol=_ATOL, events=event,
    )  # fmt: skip
    if sol.success and sol.t_events[0].size:
        return [
            (float(t), np.asarray(y, dtype=float).reshape(n, 3))
            for t, y in zip(sol.t_events[0], sol.y_events[0], strict=True)
        ]
    w = values[i] / (values[i] - values[i + 1])
    return [(t_a + w * (t_b - t_a), (1 - w) * states[i] + w * states[i + 1])]


def _terminal_stop(
    events: Sequence[Any], found: list[list[tuple[float, FloatArray]]]
) -> tuple[float, FloatArray, int] | None:
    """The zero that completes the count of a terminal event first, (time, state, event)."""
    best: tuple[float, FloatArray, int] | None = None
    for k, ev in enumerate(events):
        count = _terminal(ev, k)
        if count and len(found[k]) >= count:
            t, y = found[k][count - 1]
            if best is None or t < best[0]:
                best = (t, y, k)
    return best
