"""Initial conditions: states (n, 3) = (x, y, heading) to start an integration from.

* :func:`random_state` - seeded uniform draws in a disc about the beacon, with a minimum
  separation;
* :func:`ring_state` - agents evenly spaced on a circle about the beacon, tangent to it;
* :func:`as_initial` - validation of an explicit array; :func:`as_initials` of B of them at
  once, (B, n, 3), in one vectorised pass.

A scenario loader uses :func:`initial_from_spec` with the registry :data:`INITIAL_KINDS`; it
returns an :class:`InitialCondition`, which keeps the state with its provenance (kind, seed,
arguments), so a run can be repeated.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import types
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from .._types import FloatArray
from ..checks import choice, integer, point, positive, real
from ..errors import CoincidentAgentsError, InvalidParameterError, ShapeError, show_value

__all__ = [
    "INITIAL_KINDS",
    "InitialCondition",
    "as_initial",
    "as_initials",
    "initial_from_spec",
    "random_state",
    "ring_state",
]


@dataclasses.dataclass(frozen=True, eq=False)
class InitialCondition:
    """A state (n, 3) with the recipe that made it.

    Attributes
    ----------
    kind : str
        Key of :data:`INITIAL_KINDS`.
    state : ndarray, shape (n, 3)
        Read-only.
    seed : int or None
        The seed that reproduces the draw (``None`` for deterministic kinds).
    arguments : Mapping
        The other keyword arguments of the recipe.
    """

    kind: str
    state: FloatArray
    seed: int | None = None
    arguments: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        s = np.array(self.state, dtype=float)
        s.setflags(write=False)
        object.__setattr__(self, "state", s)
        object.__setattr__(self, "arguments", types.MappingProxyType(dict(self.arguments)))

    @property
    def n(self) -> int:
        return int(self.state.shape[0])

    def to_dict(self) -> dict[str, Any]:
        """Provenance as plain Python (no state array): kind, n, seed, arguments."""
        args = {
            k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.arguments.items()
        }
        return {"kind": self.kind, "n": self.n, "seed": self.seed, "arguments": args}


def as_initial(
    initial: Any, n: int, *, beacon: npt.ArrayLike = (0.0, 0.0), copy: bool = True
) -> FloatArray:
    """Validate an initial state and return it as a float array, shape (n, 3).

    Parameters
    ----------
    initial : array_like, shape (n, 3), or InitialCondition
    n : int
        Expected number of agents.
    beacon : array_like, shape (2,)
    copy : bool
        Return a copy (True), or ``initial`` itself where it is a float64 array already.

    Raises
    ------
    ShapeError
        If the shape is not (n, 3) or a value is not finite.
    CoincidentAgentsError
        If two agents share a position or an agent sits on the beacon (the law is undefined).

    Examples
    --------
    >>> as_initial([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]], 2).shape
    (2, 3)
    """
    if isinstance(initial, InitialCondition):
        initial = initial.state
    try:
        s = np.array(initial, dtype=float) if copy else np.asarray(initial, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(
            f"`initial` must be an array of shape ({n}, 3), got {show_value(initial)}"
        ) from None
    if s.shape != (n, 3):
        raise ShapeError(f"`initial` must have shape ({n}, 3) = (x, y, heading), got {s.shape}")
    try:
        b = point("beacon", beacon)[None]
    except InvalidParameterError:
        _check_states(s[None], None, lambda m: "`initial`")  # a bad state names itself first
        raise
    _check_states(s[None], b, lambda m: "`initial`")
    return s


def as_initials(initials: Any, n: int, *, beacon: npt.ArrayLike = (0.0, 0.0)) -> FloatArray:
    """Validate B initial states at once, by the rules of :func:`as_initial`, shape (B, n, 3).

    One vectorised pass over the array: no member is checked on its own unless it breaks a
    rule. The result is ``initials`` itself where it is a float64 array already.

    Parameters
    ----------
    initials : array_like, shape (B, n, 3)
    n : int
        Expected number of agents.
    beacon : array_like, shape (2,) or (B, 2)
        One beacon for every member, or one per member.

    Raises
    ------
    ShapeError
        If the shape is not (B, n, 3) with B >= 1, or a value is not finite; the message
        names the first member that breaks a rule (```initials[b]` must be finite``).
    CoincidentAgentsError
        If two agents of a member share a position or one sits on its beacon, naming the
        member and the agents (```initials[b]`: agents i and j coincide at ...``).

    Examples
    --------
    >>> y = as_initials([[[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]] * 4, 2)
    >>> y.shape
    (4, 2, 3)
    """
    try:
        s = np.asarray(initials, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(
            f"`initials` must be an array of shape (B, {n}, 3), got {show_value(initials)}"
        ) from None
    if s.ndim != 3 or s.shape[1:] != (n, 3) or s.shape[0] < 1:
        raise ShapeError(
            f"`initials` must have shape (B, {n}, 3) = (member, agent, (x, y, heading)) with "
            f"B >= 1, got shape {s.shape}"
        )
    try:
        b = np.asarray(beacon)
    except (TypeError, ValueError):  # ragged
        b = np.asarray(None)
    if b.shape == (2,):
        b = point("beacon", beacon)[None]
    elif b.shape == (s.shape[0], 2) and b.dtype.kind in "iuf" and np.isfinite(b).all():
        b = b.astype(float, copy=False)
    else:
        raise InvalidParameterError(
            f"`beacon` must be a finite point (x, y) or one per member, shape ({s.shape[0]}, 2), "
            f"got {show_value(beacon)}"
        )
    _check_states(s, b, lambda m: f"`initials[{m}]`")
    return s


_FEW = 1024
"""Up to this many agents one state is checked in numpy alone (exactly, O(n log n)), so that a
small start (a scenario's) loads no compiled code."""


def _check_states(s: FloatArray, beacon: FloatArray | None, label: Callable[[int], str]) -> None:
    """Raise for the first member of s (B, n, 3) that is not finite, has two coincident agents
    or (``beacon`` (B, 2) or (1, 2); None: not checked) an agent on its beacon.

    One compiled pass over the members (:func:`~.engine.coincide.flag_members`: exact, O(n)
    a member) codes each member; only a member that breaks a rule, or that the pass left
    unsure, is checked on its own, exactly, to name the agents. One state of at most
    :data:`_FEW` agents is checked on its own at once.
    """
    if s.shape[0] == 1 and s.shape[1] <= _FEW:
        # (member, not finite, may have coincident agents, may have an agent on the beacon)
        flagged = [(0, not np.isfinite(s).all(), True, True)]
    else:
        from ..numba_cache import seed_shipped
        from .engine import coincide

        seed_shipped()  # before the compiled pass's first use: the wheel's cache
        codes = coincide.flag_members(s, np.zeros((0, 2)) if beacon is None else beacon)
        twins, on = (coincide.COINCIDENT, coincide.UNSURE), (coincide.ON_BEACON, coincide.UNSURE)
        flagged = [
            (m, c == coincide.NOT_FINITE, c in twins, c in on)
            for m, c in zip(np.flatnonzero(codes).tolist(), codes[codes != 0].tolist(), strict=True)
        ]
    for m, not_finite, pairs, on_beacon in flagged:
        if not_finite:
            raise ShapeError(f"{label(m)} must be finite, got NaN or inf")
        r = s[m, :, :2]
        pair = _first_coincident_pair(r) if pairs else None
        if pair is not None:
            i, j = pair
            raise CoincidentAgentsError(
                f"{label(m)}: agents {i + 1} and {j + 1} coincide at {r[i].tolist()}"
            )
        if beacon is not None and on_beacon:
            at = np.all(r == beacon[m if beacon.shape[0] > 1 else 0], axis=-1)
            if at.any():
                raise CoincidentAgentsError(
                    f"{label(m)}: agent {int(np.argmax(at)) + 1} sits on the beacon "
                    "(kappa_ib is undefined)"
                )


def _first_coincident_pair(r: FloatArray) -> tuple[int, int] | None:
    """The first pair (i < j, in row-major order of i then j) of equal rows of r, or None.

    Sorting the rows (ties by index) puts equal ones side by side, in increasing index
    (O(n log n), where comparing every pair is O(n^2) in time and memory). The first pair is
    (i, j) with i the smallest index that has a twin and j the smallest of its twins: the
    first two entries of a run of equal rows.
    """
    order = np.lexsort((np.arange(len(r)), r[:, 1], r[:, 0]))
    rs = r[order]
    dup = np.all(rs[1:] == rs[:-1], axis=-1)
    starts = np.flatnonzero(dup & np.concatenate([[True], ~dup[:-1]]))
    if starts.size == 0:
        return None
    k = starts[np.argmin(order[starts])]
    return int(order[k]), int(order[k + 1])


def _resolve_rng(seed: int | None, rng: np.random.Generator | None) -> np.random.Generator:
    if seed is not None and rng is not None:
        raise InvalidParameterError("give `seed` or `rng`, not both")
    if rng is not None:
        if not isinstance(rng, np.random.Generator):
            raise InvalidParameterError(f"`rng` must be a numpy Generator, got {show_value(rng)}")
        return rng
    return np.random.default_rng(integer("seed", seed, or_none=True))


def random_state(
    n: int,
    *,
    seed: int | None = None,
    rng: np.random.Generator | None = None,
    radius: float = 5.0,
    beacon: npt.ArrayLike = (0.0, 0.0),
    min_separation: float = 0.1,
    max_tries: int = 1000,
) -> FloatArray:
    """Positions uniform in a disc about the beacon, headings uniform in [-pi, pi).

    Agents are placed one by one; a draw closer than ``min_separation`` to an agent already
    placed, or to the beacon, is drawn again. The same ``seed`` gives the same state. Each
    draw takes two uniforms from the generator (radius, then angle) and the headings follow,
    so a generator passed as ``rng`` is left just after the draws that were used. The cost
    is O(n) for a disc that is not crowded (a grid of cells of the separation's size finds
    the agents that a draw must keep away from).

    Parameters
    ----------
    n : int
        Number of agents, >= 2.
    seed : int or None
        Seed of a fresh :func:`numpy.random.default_rng`; ``None`` draws fresh entropy.
    rng : numpy.random.Generator or None
        A generator to draw from instead of ``seed`` (not both).
    radius : float
        Radius of the disc, > 0.
    beacon : array_like, shape (2,)
        Centre of the disc.
    min_separation : float
        Smallest allowed agent-agent and agent-beacon distance, >= 0.
    max_tries : int
        Draws allowed per agent before giving up.

    Returns
    -------
    ndarray, shape (n, 3)

    Raises
    ------
    InvalidParameterError
        For a bad argument, or when an agent cannot be placed in ``max_tries`` draws (the disc
        is too small for ``n`` agents at ``min_separation``).

    Examples
    --------
    >>> a = random_state(4, seed=1)
    >>> bool(np.array_equal(a, random_state(4, seed=1)))
    True
    >>> a.shape
    (4, 3)
    """
    n = integer("n", n, 2)
    radius = positive("radius", radius)
    sep = real("min_separation", min_separation, at_least=0.0)
    b = point("beacon", beacon)
    gen = _resolve_rng(seed, rng)
    pos = _place(gen, n, radius, b, sep, int(max_tries))
    headings = gen.uniform(-np.pi, np.pi, size=n)
    return np.column_stack([pos, headings])


_BAND = 1e-9
"""Relative half-width of the band about ``min_separation`` where a squared distance cannot
decide and the distance itself is computed (as ``np.hypot``, the rule's reference)."""


def _place(
    gen: np.random.Generator, n: int, radius: float, b: FloatArray, sep: float, tries: int
) -> FloatArray:
    """Positions (n, 2) by sequential rejection, the draws taken in blocks.

    A block of draws is made at once (``gen.random(size=k)`` gives the same numbers as k
    calls of ``gen.random()``, and numpy's elementwise functions give the same values on an
    array as on each number); the walk through the block accepts or rejects each draw in
    order. Where the walk stops inside a block, the generator is set back and moved on by the
    draws used, so that it ends where drawing one by one would have left it.

    The agents placed so far are bucketed in square cells at least ``2 sep`` wide, so that
    the agents within ``sep`` of a draw lie in the 2 x 2 block of cells nearest to it. The
    cells are no smaller than the disc's diameter over ``2 sqrt(n)`` (at most about 4n
    cells); a dict maps each occupied cell to its last agent, and ``nxt`` links each agent
    to the one placed before it in the same cell.
    """
    out_x: list[float] = []
    out_y: list[float] = []
    floor_b = max(sep, 1e-12)
    x0 = float(b[0]) - radius
    y0 = float(b[1]) - radius
    h = max(2.0 * sep * (1.0 + 1e-6), radius / math.sqrt(n))
    lo2 = (sep * (1.0 - _BAND)) ** 2
    hi2 = (sep * (1.0 + _BAND)) ** 2
    stride = math.ceil(2.0 * radius / h) + 5
    head: dict[int, int] = {}
    nxt: list[int] = []
    hypot = np.hypot
    floor = math.floor
    placed = 0
    misses = 0
    while placed < n:
        if misses >= tries:
            raise InvalidParameterError(
                f"could not place agent {placed + 1} of n={n} in a disc of `radius`={radius:g} at "
                f"`min_separation`={sep:g} in `max_tries`={tries} draws"
            )
        k = min(n - placed + (n - placed) // 4 + 16, 1 << 18)
        before = gen.bit_generator.state
        u = gen.random(2 * k)
        r = radius * np.sqrt(u[0::2])
        phi = 2.0 * np.pi * u[1::2]
        px = b[0] + r * np.cos(phi)
        py = b[1] + r * np.sin(phi)
        clear = (np.hypot(px - b[0], py - b[1]) >= floor_b).tolist()
        used = k
        for j, (x, y) in enumerate(zip(px.tolist(), py.tolist(), strict=True)):
            ok = clear[j]
            if ok and sep > 0:
                fx = (x - x0) / h
                fy = (y - y0) / h
                ix = floor(fx)
                iy = floor(fy)
                sx = 1 if fx - ix >= 0.5 else -1
                sy = 1 if fy - iy >= 0.5 else -1
                c = ix * stride + iy
                for key in (c, c + sx * stride, c + sy, c + sx * stride + sy):
                    q = head.get(key, -1)
                    while q >= 0:
                        dx = out_x[q] - x
                        dy = out_y[q] - y
                        d2 = dx * dx + dy * dy
                        if d2 < lo2 or (d2 <= hi2 and hypot(dx, dy) < sep):
                            ok = False
                            break
                        q = nxt[q]
                    if not ok:
                        break
                if ok:
                    nxt.append(head.get(c, -1))
                    head[c] = placed
            if ok:
                out_x.append(x)
                out_y.append(y)
                placed += 1
                misses = 0
                if placed == n:
                    used = j + 1
                    break
            else:
                misses += 1
                if misses == tries:
                    used = j + 1
                    break
        if used < k:
            gen.bit_generator.state = before
            gen.random(2 * used)
    return np.column_stack([out_x, out_y])


def ring_state(
    n: int,
    radius: float,
    *,
    beacon: npt.ArrayLike = (0.0, 0.0),
    phase: float = 0.0,
    direction: int = +1,
    heading_offset: float = 0.0,
    jitter: float = 0.0,
    seed: int | None = None,
) -> FloatArray:
    """Agents evenly spaced on a circle about the beacon, heading along it.

    Agent k sits at angle ``phase + direction * 2 pi k / n``, so each agent's successor (the
    agent it pursues) is the next one in the direction of motion; the heading is the tangent
    ``angle + direction * pi/2`` plus ``heading_offset`` (radians). Direction +1 circles
    counter-clockwise (kappa_ib = +pi/2), -1 clockwise.

    Parameters
    ----------
    n : int
    radius : float
        > 0.
    beacon : array_like, shape (2,)
    phase : float
        Angle of agent 0 about the beacon (radians).
    direction : {+1, -1}
    heading_offset : float
        Added to every heading (radians).
    jitter : float
        Standard deviation of Gaussian noise added to positions and headings, >= 0.
    seed : int or None
        Seed of the jitter.

    Returns
    -------
    ndarray, shape (n, 3)

    Examples
    --------
    >>> np.round(ring_state(2, 1.0), 12).tolist()
    [[1.0, 0.0, 1.570796326795], [-1.0, 0.0, -1.570796326795]]
    """
    n = integer("n", n, 2)
    radius = positive("radius", radius)
    jitter = real("jitter", jitter, at_least=0.0)
    if direction not in (1, -1):
        raise InvalidParameterError(f"`direction` must be +1 or -1, got {show_value(direction)}")
    b = point("beacon", beacon)
    offset = real("heading_offset", heading_offset)
    ang = real("phase", phase) + direction * 2.0 * np.pi * np.arange(n) / n
    pos = b + radius * np.column_stack([np.cos(ang), np.sin(ang)])
    heading = np.mod(ang + direction * np.pi / 2 + offset + np.pi, 2 * np.pi)
    state = np.column_stack([pos, heading - np.pi])
    if jitter > 0:
        state = state + _resolve_rng(seed, None).normal(0.0, jitter, size=state.shape)
    return state


def _explicit(n: int, *, state: npt.ArrayLike, beacon: npt.ArrayLike = (0.0, 0.0)) -> FloatArray:
    return as_initial(state, n, beacon=beacon)


INITIAL_KINDS: dict[str, Callable[..., FloatArray]] = {
    "random": random_state,
    "ring": ring_state,
    "explicit": _explicit,
}
"""Kinds of initial condition: name -> function ``(n, **kwargs) -> state (n, 3)``."""

_SEEDED = frozenset({"random", "ring"})


def initial_from_spec(kind: str, n: int, **kwargs: Any) -> InitialCondition:
    """Build an initial condition by kind name, keeping its provenance.

    For the seeded kinds ("random", "ring" with jitter) a missing ``seed`` is drawn from fresh
    entropy and recorded, so the result can always be reproduced.

    Parameters
    ----------
    kind : {"random", "ring", "explicit"}
        Key of :data:`INITIAL_KINDS`.
    n : int
    **kwargs
        Keyword arguments of that kind's function (e.g. ``state=`` for "explicit").

    Raises
    ------
    InvalidParameterError
        For an unknown kind or keyword, or a bad value.

    Examples
    --------
    >>> ic = initial_from_spec("random", 3, seed=7, radius=2.0)
    >>> ic.kind, ic.seed, ic.state.shape
    ('random', 7, (3, 3))
    """
    fn = INITIAL_KINDS[choice("kind", kind, sorted(INITIAL_KINDS))]
    params = inspect.signature(fn).parameters
    for key in kwargs:
        if key not in params or key == "n":
            allowed = sorted(k for k in params if k not in ("n", "rng"))
            raise InvalidParameterError(
                f"unknown argument `{key}` for initial kind {show_value(kind)}; allowed: {allowed}"
            )
    if "rng" in kwargs:
        raise InvalidParameterError("`rng` cannot be recorded; give `seed` to initial_from_spec")
    seed = kwargs.pop("seed", None)
    jitter = kwargs.get("jitter", 0.0) if kind == "ring" else 0.0
    seeded = kind == "random" or real("jitter", jitter, at_least=0.0) > 0
    if seeded and seed is None:
        seed = int(np.random.default_rng().integers(2**63 - 1))
    if kind in _SEEDED:
        kwargs["seed"] = seed
    try:
        state = fn(n, **kwargs)
    except TypeError as exc:
        raise InvalidParameterError(f"initial kind {show_value(kind)}: {exc}") from None
    args = {k: v for k, v in kwargs.items() if k not in ("seed", "state")}
    beacon = kwargs.get("beacon", (0.0, 0.0))
    return InitialCondition(kind, as_initial(state, integer("n", n, 2), beacon=beacon), seed, args)
