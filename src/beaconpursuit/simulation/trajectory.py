"""Results of integrating the closed loop: :class:`Trajectory` (one run), :class:`BatchResult`.

Arrays put time first: ``times`` (T,), ``states`` (T, n, 3) = (x, y, heading), shape variables
(T, n, 5) in the order of `Scalar_Shape_DEFN`. Results are frozen, carry a status (a name in
:data:`STATUS_NAMES`: ``"success"``, ``"collision"``, ``"failed"``, ...), a message, the
integrator settings and the provenance the caller adds (``attrs``: seed, initial condition,
scenario).
"""

from __future__ import annotations

import dataclasses
import json
import types
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from .._types import SHAPE_NAMES, FloatArray, html_summary, text_summary, wrap_angle
from ..checks import instance, readonly
from ..errors import ShapeError, show_value
from ..params import PursuitParams, PursuitParamsBatch
from ..system.control import u_top_level
from ..system.field import member_rates
from ..system.laws import LawSetup, Resolved
from ..system.shape import shape_from_state

__all__ = [
    "STATUS_NAMES",
    "BatchResult",
    "CollisionInfo",
    "Trajectory",
    "stop_message",
    "truncate_at_stop",
]

STATUS_NAMES: tuple[str, ...] = (
    "success", "collision", "failed", "step_too_large", "interrupted", "event",
)  # fmt: skip
"""Run outcomes; the index is the integer status code of the compiled integrator.

"step_too_large": a fixed step under-resolved the motion (the run stopped before it turned to
garbage); "interrupted": the caller stopped the run (Ctrl-C) and it holds what was integrated;
"event": a terminal event of ``simulate(..., events=...)`` stopped it (solve_ivp's status 1).
"""

_CF_CONVENTIONS = "CF-1.10"  # the global Conventions attribute of to_xarray's datasets

_SHAPE_ATTRS: dict[str, tuple[str, str]] = {
    "rho": ("distance to the pursued agent i+1, |r_{i+1,i}|", "m"),
    "kappa": ("bearing of agent i+1 relative to the heading of agent i", "rad"),
    "theta": ("bearing of agent i-1 relative to the heading of agent i", "rad"),
    "rho_b": ("distance to the beacon, |r_{b,i}|", "m"),
    "kappa_b": ("bearing of the beacon relative to the heading of agent i", "rad"),
}
_GRAPH_SHAPE_ATTRS: dict[str, tuple[str, str]] = {
    "rho": ("distance to the pursued agent s(i), |r_{s(i),i}| (NaN: no target)", "m"),
    "kappa": ("bearing of agent s(i) relative to the heading of agent i (NaN: no target)", "rad"),
    "theta": (
        "bearing of the agent that pursues i (the first by index) relative to the heading of "
        "agent i (NaN: nobody pursues i)",
        "rad",
    ),
    "rho_b": ("distance to the agent's own beacon where it is at the time, |r_{b(i),i}|", "m"),
    "kappa_b": ("bearing of the agent's own beacon relative to the heading of agent i", "rad"),
}
"""The shape variables' attributes for a run on another pursuit graph or beacons."""


def _readonly(a: npt.ArrayLike, *, owned: bool = False) -> FloatArray:
    """A read-only float array of ``a``: a copy, or with ``owned`` the array itself.

    ``owned`` means the caller hands over an array that nothing else refers to (the
    integrator's fresh frames): it is kept without a copy, and its buffer is made read-only,
    unless it is a short slice of a larger buffer, which is copied so that the rest is freed.
    """
    if not owned:
        return readonly(a)
    arr = np.asarray(a, dtype=float, order="C")
    root = arr
    while isinstance(root.base, np.ndarray):
        root = root.base
    if 2 * arr.nbytes < root.nbytes:
        arr = root = arr.copy()
    root.setflags(write=False)
    if arr is not root:
        arr.setflags(write=False)
    return arr


def _frozen_map(m: Mapping[str, Any] | None) -> Mapping[str, Any]:
    return types.MappingProxyType(dict(m or {}))


def truncate_at_stop(
    times: FloatArray, frames: FloatArray, stop_time: float
) -> tuple[FloatArray, FloatArray]:
    """Frames up to ``stop_time``, ending with the last good state at ``stop_time``.

    ``frames`` (S, ...) repeat the last good state after the stop (the integrator's
    convention), so the first frame at or after ``stop_time`` holds it. The frames returned
    are a view of ``frames`` (a slice, not a copy); the times are a new array.

    Examples
    --------
    >>> t, f = truncate_at_stop(np.array([0.0, 1.0, 2.0]), np.array([5.0, 6.0, 6.0]), 1.5)
    >>> t.tolist(), f.tolist()
    ([0.0, 1.0, 1.5], [5.0, 6.0, 6.0])
    """
    m = min(int(np.searchsorted(times, stop_time, side="left")), times.size - 1)
    return np.append(times[:m], stop_time), frames[: m + 1]


def stop_message(
    status: str,
    stop_time: float,
    agents: tuple[int, int],
    distance: float,
    threshold: float,
    reason: str = "",
) -> str:
    """One readable line on how a run ended; ``reason`` says why a failed run failed (default:
    its state left the finite range), or why its step was too large."""
    if status == "success":
        return f"reached t = {stop_time:g}"
    if status == "step_too_large":
        why = reason or "the fixed step dt turned an agent by more than pi rad"
        return f"step too large after t = {stop_time:.6g}: {why}"
    if status == "event":
        return f"stopped by the terminal event {reason or 'of the run'} at t = {stop_time:.6g}"
    i, j = agents
    who = f"agent {i + 1} and the beacon" if j == -1 else f"agents {i + 1} and {j + 1}"
    if status == "collision":
        return (
            f"collision: {who} came within {distance:.3g} (collision_distance = {threshold:g}); "
            f"stopped at t = {stop_time:.6g}, the last good state"
        )
    why = reason or "the state left the finite range"
    return (
        f"failed after t = {stop_time:.6g}: {why} (closest approach so far: {who} at "
        f"{distance:.3g}); stopped at the last good state"
    )


@dataclasses.dataclass(frozen=True)
class CollisionInfo:
    """Where a run stopped for a collision.

    Attributes
    ----------
    time : float
        Time of the last good state (the end of the trajectory); the guard fired in the next step
        (for the adaptive scipy methods, at the event time itself).
    agents : tuple of int
        The pair (i, j); j = -1 means the beacon.
    distance : float
        The guarded distance that fell below ``collision_distance``.
    """

    time: float
    agents: tuple[int, int]
    distance: float

    def to_dict(self) -> dict[str, Any]:
        return {"time": self.time, "agents": list(self.agents), "distance": self.distance}


def _graph_shape(
    states: FloatArray, successor: npt.NDArray[np.int64], own: FloatArray
) -> FloatArray:
    """`Scalar_Shape_DEFN` on a pursuit graph, shape (T, n, 5): rho_i, kappa_i towards the
    target s(i) (NaN without one), theta_i the bearing of the agent that pursues i (the first
    by index when several do; NaN when none does), rho_ib, kappa_ib towards each agent's own
    beacon ``own`` (T, n, 2). On the ring with one beacon it is :func:`shape_from_state`."""
    n = successor.size
    r, h = states[..., :2], states[..., 2]
    has = successor >= 0
    target = np.where(has, successor, np.arange(n))
    d = r[..., target, :] - r
    db = own - r
    ang_d = np.arctan2(d[..., 1], d[..., 0])
    ang_b = np.arctan2(db[..., 1], db[..., 0])
    pred = np.full(n, -1, dtype=np.int64)
    for i in range(n - 1, -1, -1):  # the lowest index that pursues j is written last
        if successor[i] >= 0:
            pred[successor[i]] = i
    nan = np.nan
    rho = np.where(has, np.hypot(d[..., 0], d[..., 1]), nan)
    kappa = np.where(has, wrap_angle(ang_d - h), nan)
    theta = np.where(pred >= 0, wrap_angle(ang_d[..., np.maximum(pred, 0)] + np.pi - h), nan)
    rho_b = np.hypot(db[..., 0], db[..., 1])
    kappa_b = wrap_angle(ang_b - h)
    return np.stack([rho, kappa, theta, rho_b, kappa_b], axis=-1)


def _law_controls(
    states: FloatArray, times: FloatArray, params: PursuitParams, r: Resolved
) -> FloatArray:
    """u_i of the setup's law at every frame, shape (T, n): dh_i/dt over nu_i."""
    n = params.n
    P = np.ascontiguousarray(r.law.fold(r.coefficients(params)))
    rates = member_rates(r.law)
    where = r.beacon_path(times)
    out = np.empty((n, 3))
    u = np.empty(states.shape[:-1])
    for k in range(times.size):
        rates(
            np.ascontiguousarray(states[k]), P, r.successor, r.beacon_of,
            np.ascontiguousarray(where[k]), out,
        )  # fmt: skip
        u[k] = out[:, 2]
    return u / params.speed


def _resolve(setup: LawSetup | None, params: PursuitParams) -> tuple[Any, Resolved | None]:
    """(the setup as a result keeps it, None for the paper's system; its resolution)."""
    if setup is None:
        return None, None
    instance("setup", setup, LawSetup)
    r = setup.resolve(params)
    return (None, None) if setup.is_default() else (setup, r)


def _attr_value(value: Any) -> Any:
    """A NetCDF-storable attribute: str, int64, float as they are; anything else as JSON."""
    if isinstance(value, str | float | np.floating):
        return value
    if isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_):
        return int(value) if -(2**63) <= int(value) < 2**63 else str(int(value))
    return json.dumps(value, default=_json_default)


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Mapping):
        return dict(obj)
    if isinstance(obj, PursuitParams):
        return obj.to_dict()
    if hasattr(obj, "to_dict"):
        return obj.to_dict()
    raise TypeError(f"cannot store {type(obj).__name__} as JSON")


@dataclasses.dataclass(frozen=True, eq=False)
class Trajectory:
    """One integrated run of the closed loop `Explicit_MODEL` + `u_i_top_level`.

    Attributes
    ----------
    times : ndarray, shape (T,)
        Saved times, increasing; on a collision or failure the last is the stop time.
    states : ndarray, shape (T, n, 3)
        (x, y, heading) per saved time and agent; always finite. Read-only.
    params : PursuitParams
    status : str
        A name in :data:`STATUS_NAMES` ("success", "collision", "failed", "step_too_large").
    message : str
    method : str
        Key of :data:`beaconpursuit.simulation.integrate.METHODS`.
    settings : Mapping
        method, dt, save_every, rtol, atol, collision_distance, collision_pairs, n_steps;
        for a run that is not the paper's system also law (its name), graph (the successor
        list), beacons (each beacon's ``to_dict()``) and beacon_of (a list, 0-based).
    collision : CollisionInfo or None
        Set when ``status == "collision"``.
    attrs : Mapping
        Provenance added by the caller (seed, initial condition, scenario).
    t_events : tuple of ndarray, shape (m_k,)
        As solve_ivp's ``t_events``: for each event of ``simulate(..., events=...)``, the
        times of its zeros (empty tuple: no events were given).
    y_events : tuple of ndarray, shape (m_k, n, 3)
        The states at those times, in the layout of ``states``.
    setup : LawSetup or None
        The law, pursuit graph and beacons of the run
        (:class:`~beaconpursuit.system.laws.LawSetup`); None for the paper's system (its law
        on the ring i -> i + 1 with one beacon at rest at ``params.beacon``). The beacon
        quantities (:attr:`beacon_path`, :meth:`beacon_distances`, the shape variables) are
        each agent's own beacon where it is at each time, and the pursuit quantities its
        target s(i).

    Notes
    -----
    Coming from :func:`scipy.integrate.solve_ivp`: ``t`` is ``times``; ``y`` is the states in
    solve_ivp's layout, shape (3n, T), one column per time with the agents' (x, y, heading)
    one after another (``y[:, k] == states[k].ravel()``, ``y[3 * i + 2]`` the heading of agent
    i), a read-only view of ``states``. ``success`` is True for status "success" and, as in
    solve_ivp, for a run that a terminal event stopped ("event").

    ``times`` and ``states`` are copied, so a Trajectory never changes when the caller's
    arrays do. The private keyword ``_owned=True`` (used by :func:`~beaconpursuit.simulate`)
    hands over arrays nothing else refers to, such as the integrator's fresh frames: they are
    kept without a copy and made read-only.
    """

    times: FloatArray
    states: FloatArray
    params: PursuitParams
    status: str
    message: str = ""
    method: str = ""
    settings: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    collision: CollisionInfo | None = None
    attrs: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    t_events: Sequence[FloatArray] = ()
    y_events: Sequence[FloatArray] = ()
    setup: LawSetup | None = None
    _: dataclasses.KW_ONLY
    _owned: dataclasses.InitVar[bool] = False

    def __post_init__(self, _owned: bool) -> None:
        set_ = object.__setattr__
        setup, resolved = _resolve(self.setup, self.params)
        set_(self, "setup", setup)
        set_(self, "_resolved", resolved)
        set_(self, "t_events", tuple(readonly(np.asarray(t, dtype=float)) for t in self.t_events))
        set_(self, "y_events", tuple(readonly(np.asarray(y, dtype=float)) for y in self.y_events))
        if len(self.t_events) != len(self.y_events):
            raise ShapeError("`t_events` and `y_events` must hold one array per event")
        times = _readonly(self.times, owned=_owned)
        states = _readonly(self.states, owned=_owned)
        n = self.params.n
        if times.ndim != 1 or times.size == 0:
            raise ShapeError(f"`times` must have shape (T,) with T >= 1, got {times.shape}")
        if states.shape != (times.size, n, 3):
            raise ShapeError(
                f"`states` must have shape (T, n, 3) = {(times.size, n, 3)}, got {states.shape}"
            )
        if self.status not in STATUS_NAMES:
            raise ShapeError(
                f"`status` must be one of {STATUS_NAMES}, got {show_value(self.status)}"
            )
        set_(self, "times", times)
        set_(self, "states", states)
        set_(self, "settings", _frozen_map(self.settings))
        set_(self, "attrs", _frozen_map(self.attrs))

    def _summary(self) -> list[tuple[str, str]]:
        rows = [
            ("n", str(self.n)),
            ("frames", str(self.times.size)),
            ("t", f"[{self.times[0]:g}, {self.t_final:g}]"),
            ("method", repr(self.method)),
            ("status", repr(self.status)),
        ]
        if self.collision is not None:
            i, j = self.collision.agents
            who = f"agent {i} and the beacon" if j == -1 else f"agents {i} and {j}"
            rows.append(("collision", f"{who} at t = {self.collision.time:.6g}"))
        if self.t_events:
            rows.append(("events", str([int(t.size) for t in self.t_events])))
        r = self._resolved
        if r is not None:
            kinds = ", ".join(b.kind for b in r.beacons)
            rows.append(("law", repr(r.law.name)))
            rows.append(("graph", str(r.successor.tolist())))
            rows.append(("beacons", f"{len(r.beacons)} ({kinds})"))
        rho = self.beacon_distances()[-1]
        rows.append(("final_rho_b", f"{float(rho.min()):.6g} to {float(rho.max()):.6g}"))
        return rows

    def __repr__(self) -> str:
        return text_summary("Trajectory", self._summary())

    def _repr_html_(self) -> str:
        """A small table for Jupyter: n, frames, times, method, status, the final distances
        to the beacon, and the message."""
        return html_summary("Trajectory", [*self._summary(), ("message", self.message)])

    @property
    def success(self) -> bool:
        """True when the run reached the end of ``t_span`` or a terminal event stopped it."""
        return self.status in ("success", "event")

    @property
    def t(self) -> FloatArray:
        """``times``, by solve_ivp's name, shape (T,)."""
        return self.times

    @property
    def y(self) -> FloatArray:
        """The states in solve_ivp's layout, shape (3n, T): ``y[:, k] == states[k].ravel()``
        (a read-only view)."""
        return self.states.reshape(self.times.size, -1).T

    @property
    def n(self) -> int:
        """Number of agents."""
        return self.params.n

    @property
    def final_state(self) -> FloatArray:
        """The last saved state, shape (n, 3)."""
        return self.states[-1]

    @property
    def t_final(self) -> float:
        """The last saved time."""
        return float(self.times[-1])

    @property
    def beacon_path(self) -> FloatArray:
        """Every beacon's position at ``times``, shape (T, K, 2) (K = 1 for the paper's
        system: ``params.beacon`` at every time)."""
        r: Resolved | None = self._resolved
        if r is None:
            out = np.broadcast_to(self.params.beacon, (self.times.size, 1, 2)).copy()
        else:
            out = r.beacon_path(self.times)
        return readonly(out)

    @property
    def beacon_of(self) -> npt.NDArray[np.int64]:
        """The beacon (0-based) that each agent references, shape (n,)."""
        r: Resolved | None = self._resolved
        out = np.zeros(self.n, dtype=np.int64) if r is None else np.array(r.beacon_of)
        out.setflags(write=False)
        return out

    @property
    def successor(self) -> npt.NDArray[np.int64]:
        """The pursuit graph: the agent s(i) that agent i pursues (-1: none), shape (n,)."""
        r: Resolved | None = self._resolved
        out = (np.arange(1, self.n + 1) % self.n) if r is None else np.array(r.successor)
        out = out.astype(np.int64)
        out.setflags(write=False)
        return out

    def agent_beacons(self) -> FloatArray:
        """Each agent's own beacon at every frame, shape (T, n, 2)."""
        return self.beacon_path[:, self.beacon_of]

    def shape_variables(self, frames: Any = None) -> FloatArray:
        """Scalar shape variables `Scalar_Shape_DEFN` of every frame, shape (T, n, 5).

        On another pursuit graph or beacons, rho_i and kappa_i are taken towards the target
        s(i) (NaN for an agent without one), theta_i is the bearing of the agent that pursues
        i (the first by index when several do; NaN when none does), and rho_ib, kappa_ib
        towards the agent's own beacon where it is at each time.

        Parameters
        ----------
        frames : slice or array of int, optional
            Only these frames (an index into the time axis), shape (F, n, 5) then.
        """
        pick = slice(None) if frames is None else frames
        r: Resolved | None = self._resolved
        if r is None:
            return shape_from_state(self.states[pick], self.params.beacon)
        beacons = self.agent_beacons()[pick]
        return _graph_shape(self.states[pick], np.asarray(r.successor), beacons)

    def beacon_distances(self) -> FloatArray:
        """Agent-beacon distances rho_ib of every frame, shape (T, n): each agent's to its
        own beacon at that time."""
        if self._resolved is None:
            d = self.params.beacon - self.states[..., :2]
        else:
            d = self.agent_beacons() - self.states[..., :2]
        return np.hypot(d[..., 0], d[..., 1])

    def orbit_radii(self) -> FloatArray:
        """Instantaneous turning radii ``1/abs(u_i)`` (`u_i_top_level`, or the run's law),
        shape (T, n).

        inf where u = 0.
        """
        r: Resolved | None = self._resolved
        if r is None:
            u = np.abs(u_top_level(self.states, self.params))
        else:
            u = np.abs(_law_controls(self.states, self.times, self.params, r))
        with np.errstate(divide="ignore"):
            return np.where(u > 0, 1.0 / np.where(u > 0, u, 1.0), np.inf)

    def to_xarray(self) -> Any:
        """An :class:`xarray.Dataset` with dims (time, agent) and the provenance as attrs.

        Data variables x, y, heading and the shape variables rho, kappa, theta, rho_b,
        kappa_b (`Scalar_Shape_DEFN`); for a run on another law, pursuit graph or beacons
        also ``beacon_x``, ``beacon_y`` (time, beacon): the beacons' path, ``beacon_of`` and
        ``successor`` (agent), the shape variables taken as in :meth:`shape_variables`;
        non-scalar provenance is stored as JSON strings, so
        the dataset can be written to NetCDF as it is. The attributes follow the CF
        conventions (global ``Conventions = "CF-1.10"``): units ``m`` for distances, ``s``
        for time and ``rad`` for angles (the model has no units of its own; as on the
        robots, a length reads as metres and a time as seconds), a ``long_name`` on every
        variable and the ``standard_name`` "time" on the time axis.
        """
        import xarray as xr

        from .. import __version__

        dims = ("time", "agent")
        data: dict[str, Any] = {
            "x": (dims, self.states[..., 0], {"long_name": "position x", "units": "m"}),
            "y": (dims, self.states[..., 1], {"long_name": "position y", "units": "m"}),
            "heading": (
                dims,
                self.states[..., 2],
                {"long_name": "heading (unwrapped), x_i = (cos, sin)", "units": "rad"},
            ),
        }
        shape = self.shape_variables()
        names = _SHAPE_ATTRS if self._resolved is None else _GRAPH_SHAPE_ATTRS
        for k, name in enumerate(SHAPE_NAMES):
            long_name, units = names[name]
            data[name] = (
                dims,
                shape[..., k],
                {"long_name": long_name, "units": units, "definition": "Scalar_Shape_DEFN"},
            )
        attrs: dict[str, Any] = {
            "Conventions": _CF_CONVENTIONS,
            "beaconpursuit_version": __version__,
            "params": json.dumps(self.params.to_dict()),
            "settings": json.dumps(dict(self.settings), default=_json_default),
            "status": self.status,
            "message": self.message,
            "method": self.method,
            "collision": json.dumps(self.collision.to_dict() if self.collision else None),
        }
        for key, value in self.attrs.items():
            attrs[str(key)] = _attr_value(value)
        coords = {
            "time": (
                "time",
                np.array(self.times),
                {"standard_name": "time", "long_name": "time", "units": "s", "axis": "T"},
            ),
            "agent": ("agent", np.arange(self.n), {"long_name": "agent index (0-based)"}),
        }
        if self._resolved is not None:
            path = self.beacon_path
            for axis, key in enumerate(("beacon_x", "beacon_y")):
                long_name = f"beacon position {key[-1]} (the beacon's path)"
                data[key] = (
                    ("time", "beacon"),
                    path[..., axis],
                    {"long_name": long_name, "units": "m"},
                )
            data["beacon_of"] = (
                "agent",
                np.array(self.beacon_of),
                {"long_name": "beacon of the agent (0-based)"},
            )
            data["successor"] = (
                "agent",
                np.array(self.successor),
                {"long_name": "agent pursued, s(i) (0-based; -1: none)"},
            )
            coords["beacon"] = (
                "beacon",
                np.arange(path.shape[1]),
                {"long_name": "beacon index (0-based)"},
            )
        return xr.Dataset(data, coords=coords, attrs=attrs)


@dataclasses.dataclass(frozen=True, eq=False)
class BatchResult:
    """B independent runs on one time grid (from :func:`~beaconpursuit.simulate_batch`).

    Attributes
    ----------
    times : ndarray, shape (S,)
        The saved time grid.
    states : ndarray, shape (S, B, n, 3)
        Saved frames; after a member stops its frames repeat its last good state.
    status : ndarray of str, shape (B,)
    stop_time : ndarray, shape (B,)
        Time of each member's last good state (the final time on success).
    agents : ndarray of int, shape (B, 2)
        Closest approach pair seen by the guard (j = -1: the beacon); the colliding pair on a
        collision.
    distances : ndarray, shape (B,)
        That closest approach.
    params : tuple of PursuitParams, or PursuitParamsBatch
        One per member (the batch that ``simulate_batch`` was given, as it was given).
    settings, attrs : Mapping
        As in :class:`Trajectory`.
    reasons : sequence of str, optional
        Per member, why a failed member failed, or why the step of a "step_too_large" member
        was too large ("" for the others, and for a state that left the finite range); empty:
        no reasons given.
    setup : LawSetup or None
        The law, pursuit graph and beacons that every member ran (as in
        :class:`Trajectory`; None: the paper's system).

    Notes
    -----
    The arrays are copied unless the private keyword ``_owned=True`` (used by
    :func:`~beaconpursuit.simulate_batch`) hands them over, as for :class:`Trajectory`.
    """

    times: FloatArray
    states: FloatArray
    status: npt.NDArray[np.str_]
    stop_time: FloatArray
    agents: npt.NDArray[np.int64]
    distances: FloatArray
    params: Sequence[PursuitParams] | PursuitParamsBatch
    settings: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    attrs: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    reasons: Sequence[str] = ()
    setup: LawSetup | None = None
    _: dataclasses.KW_ONLY
    _owned: dataclasses.InitVar[bool] = False

    def __post_init__(self, _owned: bool) -> None:
        set_ = object.__setattr__
        set_(self, "reasons", tuple(map(str, self.reasons)))
        if self.setup is not None and len(self.params):
            set_(self, "setup", _resolve(self.setup, self.params[0])[0])
        for name in ("times", "states", "stop_time", "distances"):
            set_(self, name, _readonly(getattr(self, name), owned=_owned))
        for name, dtype in (("status", np.str_), ("agents", np.int64)):
            arr = np.array(getattr(self, name), dtype=dtype)
            arr.setflags(write=False)
            set_(self, name, arr)
        if not isinstance(self.params, PursuitParamsBatch):  # a batch is a sequence already
            set_(self, "params", tuple(self.params))
        set_(self, "settings", _frozen_map(self.settings))
        set_(self, "attrs", _frozen_map(self.attrs))
        B = self.states.shape[1] if self.states.ndim == 4 else -1
        if self.states.ndim != 4 or self.states.shape[0] != self.times.size:
            raise ShapeError(f"`states` must have shape (S, B, n, 3), got {self.states.shape}")
        if len(self.params) != B or self.status.shape != (B,) or self.agents.shape != (B, 2):
            raise ShapeError(f"`params`, `status`, `agents` must hold B={B} members")

    def _summary(self) -> list[tuple[str, str]]:
        counts = {s: int(np.sum(self.status == s)) for s in STATUS_NAMES}
        return [
            ("size", str(self.size)),
            ("n", str(self.n)),
            ("frames", str(self.times.size)),
            ("t", f"[{self.times[0]:g}, {self.times[-1]:g}]"),
            ("method", repr(str(self.settings.get("method", "")))),
            ("status", ", ".join(f"{k}: {v}" for k, v in counts.items() if v)),
        ]

    def __repr__(self) -> str:
        return text_summary("BatchResult", self._summary())

    def _repr_html_(self) -> str:
        """A small table for Jupyter: members, n, frames, times, method, status counts."""
        return html_summary("BatchResult", self._summary())

    @property
    def size(self) -> int:
        """Number of members B."""
        return int(self.states.shape[1])

    @property
    def n(self) -> int:
        """Number of agents per member."""
        return int(self.states.shape[2])

    @property
    def success(self) -> npt.NDArray[np.bool_]:
        """Which members reached the final time, shape (B,)."""
        return self.status == "success"

    def beacon_path(self, b: int = 0) -> FloatArray:
        """The beacons' positions of member b at ``times``, shape (S, K, 2): the same for
        every member when the setup gives its beacons, else member b's ``params.beacon``."""
        if not -self.size <= b < self.size:
            raise IndexError(f"member index {b} out of range for a batch of {self.size}")
        params = self.params[b % self.size]
        if self.setup is None:
            return readonly(np.broadcast_to(params.beacon, (self.times.size, 1, 2)).copy())
        return readonly(self.setup.resolve(params).beacon_path(self.times))

    def member(self, b: int) -> Trajectory:
        """Member b as a :class:`Trajectory`, truncated at its stop time."""
        if not -self.size <= b < self.size:
            raise IndexError(f"member index {b} out of range for a batch of {self.size}")
        b = b % self.size
        stop = float(self.stop_time[b])
        status = str(self.status[b])
        times, states = truncate_at_stop(self.times, self.states[:, b], stop)
        agents = (int(self.agents[b, 0]), int(self.agents[b, 1]))
        dist = float(self.distances[b])
        threshold = float(self.settings.get("collision_distance", 0.0))
        collision = CollisionInfo(stop, agents, dist) if status == "collision" else None
        return Trajectory(
            times=times,
            states=states,
            params=self.params[b],
            status=status,
            message=stop_message(
                status, stop, agents, dist, threshold, self.reasons[b] if self.reasons else ""
            ),
            method=str(self.settings.get("method", "rk4")),
            settings=self.settings,
            collision=collision,
            attrs={**self.attrs, "member": b},
            setup=self.setup,
        )
