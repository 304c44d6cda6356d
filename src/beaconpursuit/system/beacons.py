r"""Beacons and how they move: fixed, constant velocity, a circle, waypoints, or a compiled
function of time.

The paper's beacon is fixed (Sec. `sec:Model`); its conclusion leaves "slowly moving beacons"
and "multiple beacons" open. Here every agent references one beacon, b(i) (an assignment
vector, all 0 by default), and every beacon k has a position b_k(t) at the run's time t. The
law is unchanged: `u_Beacon_i` reads the beacon's position at the moment it is evaluated
(every stage of a step), and the shape variables (rho_i^b, kappa_i^b) are taken relative to
the moving beacon.

Each motion is a frozen object with :meth:`~BeaconMotion.position` (numpy, any times) and an
encoding for the compiled kernels (:func:`encode`): a kind code, a row of parameters and a
table of waypoints, read by the compiled :func:`position_at`. A :class:`Custom` motion passes
a user function ``path(t, p0, p1, p2, p3, p4, p5) -> (x, y)``, compiled with
``numba.njit``, and its six parameters (so that a sweep may vary them).
"""

from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numba as nb
import numpy as np
import numpy.typing as npt

from .._types import FloatArray
from ..checks import point, real
from ..errors import InvalidParameterError, show_value

__all__ = [
    "BEACON_PARAMS",
    "MOTIONS",
    "BeaconMotion",
    "Circle",
    "ConstantVelocity",
    "Custom",
    "Encoded",
    "Fixed",
    "Waypoints",
    "as_beacons",
    "encode",
    "path_of",
    "position_at",
]

BEACON_PARAMS = 6
"""Parameters per beacon in the compiled encoding (a row of :class:`Encoded`.params)."""

FIXED, DRIFT, CIRCLE, WAYPOINTS, CUSTOM = range(5)  # kind codes of the encoding


class BeaconMotion(abc.ABC):
    """A beacon's motion: its position b(t) at any time t.

    Subclasses are frozen dataclasses; ``kind`` is the name in scenario files (``motion =
    "circle"``).
    """

    kind: str = ""

    @abc.abstractmethod
    def position(self, t: npt.ArrayLike) -> FloatArray:
        """The position at times ``t``, shape (*t.shape, 2)."""

    @abc.abstractmethod
    def velocity_bound(self) -> float:
        """An upper bound of the beacon's speed (inf when unknown: a custom path)."""

    def to_dict(self) -> dict[str, Any]:
        """The motion as a scenario table (``motion`` and its keys)."""
        out: dict[str, Any] = {"motion": self.kind}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            v = getattr(self, f.name)
            if f.name == "path":
                v = f"{v.py_func.__module__}:{v.py_func.__qualname__}"
            out[f.name] = np.asarray(v).tolist() if isinstance(v, np.ndarray) else v
        return out

    @abc.abstractmethod
    def _code(self) -> tuple[int, list[float], FloatArray]:
        """The motion's kind code, parameter row and waypoint table (see :class:`Encoded`)."""

    def _key(self) -> tuple[Any, ...]:
        """What two equal motions share: their kind, values and (custom) function."""
        return (self.kind, repr(self._code()[1]), self._code()[2].tobytes(),
                id(getattr(self, "path", None)))  # fmt: skip

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and self._key() == other._key()  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash(self._key())


@dataclasses.dataclass(frozen=True, eq=False)
class Fixed(BeaconMotion):
    """A beacon at rest at ``position`` (the paper's)."""

    at: FloatArray = dataclasses.field(default=(0.0, 0.0))  # type: ignore[assignment]
    kind = "fixed"

    def __post_init__(self) -> None:
        object.__setattr__(self, "at", point("at", self.at))

    def position(self, t: npt.ArrayLike) -> FloatArray:
        t = np.asarray(t, dtype=float)
        return np.broadcast_to(self.at, (*t.shape, 2)).copy()

    def velocity_bound(self) -> float:
        return 0.0

    def _code(self) -> tuple[int, list[float], FloatArray]:
        return FIXED, [float(self.at[0]), float(self.at[1])], np.empty((0, 3))


@dataclasses.dataclass(frozen=True, eq=False)
class ConstantVelocity(BeaconMotion):
    """b(t) = ``start`` + ``velocity`` t."""

    start: FloatArray = dataclasses.field(default=(0.0, 0.0))  # type: ignore[assignment]
    velocity: FloatArray = dataclasses.field(default=(0.0, 0.0))  # type: ignore[assignment]
    kind = "constant_velocity"

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", point("start", self.start))
        object.__setattr__(self, "velocity", point("velocity", self.velocity))

    def position(self, t: npt.ArrayLike) -> FloatArray:
        t = np.asarray(t, dtype=float)[..., None]
        return self.start + self.velocity * t

    def velocity_bound(self) -> float:
        return float(np.hypot(*self.velocity))

    def _code(self) -> tuple[int, list[float], FloatArray]:
        p = [*map(float, self.start), *map(float, self.velocity)]
        return DRIFT, p, np.empty((0, 3))


@dataclasses.dataclass(frozen=True, eq=False)
class Circle(BeaconMotion):
    """b(t) = ``center`` + ``radius`` (cos(omega t + phase), sin(omega t + phase)); ``omega``
    in rad per unit time, counter-clockwise when positive."""

    center: FloatArray = dataclasses.field(default=(0.0, 0.0))  # type: ignore[assignment]
    radius: float = 1.0
    omega: float = 0.0
    phase: float = 0.0
    kind = "circle"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", point("center", self.center))
        object.__setattr__(self, "radius", real("radius", self.radius, at_least=0.0))
        object.__setattr__(self, "omega", real("omega", self.omega))
        object.__setattr__(self, "phase", real("phase", self.phase))

    def position(self, t: npt.ArrayLike) -> FloatArray:
        a = self.omega * np.asarray(t, dtype=float) + self.phase
        return self.center + self.radius * np.stack([np.cos(a), np.sin(a)], axis=-1)

    def velocity_bound(self) -> float:
        return abs(self.radius * self.omega)

    def _code(self) -> tuple[int, list[float], FloatArray]:
        p = [*map(float, self.center), self.radius, self.omega, self.phase]
        return CIRCLE, p, np.empty((0, 3))


@dataclasses.dataclass(frozen=True, eq=False)
class Waypoints(BeaconMotion):
    """Straight segments through ``points`` (W, 2) at constant ``speed``, from points[0] at
    t = 0; then at rest at the last point, or, with ``loop``, back to the first and round
    again."""

    points: FloatArray = dataclasses.field(default=((0.0, 0.0), (1.0, 0.0)))  # type: ignore[assignment]
    speed: float = 1.0
    loop: bool = False
    kind = "waypoints"

    def __post_init__(self) -> None:
        try:
            pts = np.array(self.points, dtype=float)
        except (TypeError, ValueError):
            pts = None
        if pts is None or pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise InvalidParameterError(
                "`points` must be a list of at least 2 points (x, y), got "
                f"{show_value(self.points)}"
            )
        if not np.isfinite(pts).all():
            raise InvalidParameterError(f"`points` must be finite, got {show_value(self.points)}")
        if not isinstance(self.loop, bool):
            raise InvalidParameterError(f"`loop` must be True or False, got {self.loop!r}")
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "speed", real("speed", self.speed, above=0.0))
        if self._table()[-1, 0] == 0.0:
            raise InvalidParameterError("`points` must not all be the same point")

    def _table(self) -> FloatArray:
        """Arrival times and points (t_k, x_k, y_k), shape (W, 3) (W + 1 with ``loop``)."""
        pts = np.concatenate([self.points, self.points[:1]]) if self.loop else self.points
        seg = np.hypot(*np.diff(pts, axis=0).T)
        times = np.concatenate([[0.0], np.cumsum(seg) / self.speed])
        return np.column_stack([times, pts])

    def position(self, t: npt.ArrayLike) -> FloatArray:
        tab = self._table()
        t = np.asarray(t, dtype=float)
        if self.loop:
            t = np.mod(t, tab[-1, 0])
        return np.stack([np.interp(t, tab[:, 0], tab[:, 1]), np.interp(t, tab[:, 0], tab[:, 2])],
                        axis=-1)  # fmt: skip

    def velocity_bound(self) -> float:
        return self.speed

    def _code(self) -> tuple[int, list[float], FloatArray]:
        tab = self._table()
        return WAYPOINTS, [float(self.loop), float(tab[-1, 0])], tab


@dataclasses.dataclass(frozen=True, eq=False)
class Custom(BeaconMotion):
    """b(t) = ``path(t, *params)``: a user function compiled with ``numba.njit`` that returns
    the pair (x, y), with up to six parameters (missing ones are 0).

    Examples
    --------
    >>> import math, numba
    >>> @numba.njit
    ... def figure_eight(t, a, w, p2, p3, p4, p5):
    ...     return a * math.sin(w * t), a * math.sin(w * t) * math.cos(w * t)
    >>> Custom(figure_eight, (2.0, 0.1)).position([0.0]).shape
    (1, 2)
    """

    path: Any = None
    params: tuple[float, ...] = ()
    kind = "custom"

    def __post_init__(self) -> None:
        if not callable(getattr(self.path, "py_func", None)):
            raise InvalidParameterError(
                f"`path` must be a numba-compiled function (numba.njit), got "
                f"{type(self.path).__name__}"
            )
        vals = tuple(real(f"params[{k}]", v) for k, v in enumerate(self.params))
        if len(vals) > BEACON_PARAMS:
            raise InvalidParameterError(
                f"`params` must hold at most {BEACON_PARAMS} values, got {len(vals)}"
            )
        object.__setattr__(self, "params", vals)

    def position(self, t: npt.ArrayLike) -> FloatArray:
        t = np.asarray(t, dtype=float)
        p = self._code()[1]
        flat = [self.path(float(s), *p) for s in t.reshape(-1)]
        out = np.array(flat, dtype=float).reshape(*t.shape, 2)
        if not np.isfinite(out).all():
            raise InvalidParameterError("the beacon's `path` returned NaN or inf")
        return out

    def velocity_bound(self) -> float:
        return math.inf

    def _code(self) -> tuple[int, list[float], FloatArray]:
        return CUSTOM, [*self.params] + [0.0] * (BEACON_PARAMS - len(self.params)), np.empty((0, 3))


MOTIONS: dict[str, type[BeaconMotion]] = {
    m.kind: m for m in (Fixed, ConstantVelocity, Circle, Waypoints, Custom)
}
"""The motions by their scenario name."""


@dataclasses.dataclass(frozen=True)
class Encoded:
    """The beacons of a run for the compiled kernels.

    Attributes
    ----------
    kinds : ndarray of int64, shape (K,)
        Kind code of each beacon.
    params : ndarray, shape (K, BEACON_PARAMS)
        Its parameters.
    table : ndarray, shape (K, W, 3)
        Waypoint tables (t_k, x_k, y_k), padded by repeating the last row.
    rows : ndarray of int64, shape (K,)
        Rows of each table in use.
    path : numba dispatcher or None
        The user function of the :class:`Custom` beacons (one per run).
    """

    kinds: npt.NDArray[np.int64]
    params: FloatArray
    table: FloatArray
    rows: npt.NDArray[np.int64]
    path: Any = None


def as_beacons(beacons: Any, default: npt.ArrayLike = (0.0, 0.0)) -> tuple[BeaconMotion, ...]:
    """``beacons`` (None, a motion, a point, or a sequence of them) as a tuple of motions;
    None gives one :class:`Fixed` beacon at ``default``; a point (x, y) a fixed beacon there.

    Raises
    ------
    InvalidParameterError
        If an entry is neither a motion nor a point, or the sequence is empty.
    """
    if beacons is None:
        return (Fixed(default),)
    if isinstance(beacons, BeaconMotion):
        return (beacons,)
    arr = np.asarray(beacons, dtype=object) if not isinstance(beacons, str) else None
    if (
        arr is not None
        and arr.shape == (2,)
        and all(isinstance(v, int | float | np.number) and not isinstance(v, bool) for v in arr)
    ):
        return (Fixed(beacons),)
    if isinstance(beacons, str) or not isinstance(beacons, Sequence | np.ndarray):
        raise InvalidParameterError(
            f"`beacons` must be a beacon motion, a point or a list of them, got "
            f"{show_value(beacons)}"
        )
    out = tuple(b if isinstance(b, BeaconMotion) else Fixed(point(f"beacons[{k}]", b))
                for k, b in enumerate(beacons))  # fmt: skip
    if not out:
        raise InvalidParameterError("`beacons` must hold at least one beacon, got none")
    return out


def encode(beacons: Sequence[BeaconMotion]) -> Encoded:
    """The compiled kernels' encoding of ``beacons``.

    Raises
    ------
    InvalidParameterError
        If two :class:`Custom` beacons use different functions (a run compiles one).
    """
    codes = [b._code() for b in beacons]
    paths = {id(b.path): b.path for b in beacons if isinstance(b, Custom)}
    if len(paths) > 1:
        raise InvalidParameterError("the custom beacons of a run must share one `path` function")
    K = len(codes)
    W = max([1] + [len(c[2]) for c in codes])
    params = np.zeros((K, BEACON_PARAMS))
    table = np.zeros((K, W, 3))
    rows = np.zeros(K, dtype=np.int64)
    kinds = np.array([c[0] for c in codes], dtype=np.int64)
    for k, (_, p, tab) in enumerate(codes):
        params[k, : len(p)] = p
        if len(tab):
            table[k, : len(tab)] = tab
            table[k, len(tab) :] = tab[-1]
            rows[k] = len(tab)
    return Encoded(kinds, params, table, rows, next(iter(paths.values()), None))


def path_of(beacons: Sequence[BeaconMotion], times: npt.ArrayLike) -> FloatArray:
    """Positions of every beacon at ``times``, shape (T, K, 2)."""
    t = np.asarray(times, dtype=float).reshape(-1)
    return np.stack([b.position(t) for b in beacons], axis=1)


@nb.njit(cache=True, nogil=True)
def custom_path(t, p0, p1, p2, p3, p4, p5):  # pragma: no cover - compiled
    """The engine's place for a :class:`Custom` beacon's function (this one rests at
    (p0, p1)); a run with a custom beacon binds the user's in its place."""
    return p0, p1


@nb.njit(cache=True, nogil=True)
def position_at(kind, p, table, rows, t):  # pragma: no cover - compiled
    """Position (x, y) at time t of one beacon of an :class:`Encoded` (its kind, parameter
    row (BEACON_PARAMS,), table (W, 3) and rows in use)."""
    if kind == FIXED:
        return p[0], p[1]
    if kind == DRIFT:
        return p[0] + p[2] * t, p[1] + p[3] * t
    if kind == CIRCLE:
        a = p[3] * t + p[4]
        return p[0] + p[2] * math.cos(a), p[1] + p[2] * math.sin(a)
    if kind == WAYPOINTS:
        if p[0] != 0.0:
            t = t - p[1] * math.floor(t / p[1])
        last = rows - 1
        if t <= table[0, 0]:
            return table[0, 1], table[0, 2]
        if t >= table[last, 0]:
            return table[last, 1], table[last, 2]
        lo, hi = 0, last
        while hi - lo > 1:  # bisection: table[lo, 0] <= t < table[hi, 0]
            mid = (lo + hi) // 2
            if table[mid, 0] <= t:
                lo = mid
            else:
                hi = mid
        w = (t - table[lo, 0]) / (table[hi, 0] - table[lo, 0])
        return (table[lo, 1] + w * (table[hi, 1] - table[lo, 1]),
                table[lo, 2] + w * (table[hi, 2] - table[lo, 2]))  # fmt: skip
    return custom_path(t, p[0], p[1], p[2], p[3], p[4], p[5])
