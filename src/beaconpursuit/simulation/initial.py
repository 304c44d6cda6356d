"""Initial conditions: states (n, 3) = (x, y, heading) to start an integration from.

* :func:`random_state` - seeded uniform draws in a disc about the beacon, with a minimum
  separation;
* :func:`ring_state` - agents evenly spaced on a circle about the beacon, tangent to it;
* :func:`as_initial` - validation of an explicit array.

A scenario loader uses :func:`initial_from_spec` with the registry :data:`INITIAL_KINDS`; it
returns an :class:`InitialCondition`, which keeps the state with its provenance (kind, seed,
arguments), so a run can be repeated.
"""

from __future__ import annotations

import dataclasses
import inspect
import types
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from .._types import FloatArray
from ..errors import CoincidentAgentsError, InvalidParameterError, ShapeError

__all__ = [
    "INITIAL_KINDS",
    "InitialCondition",
    "as_initial",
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


def _check_positive(name: str, value: Any, *, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"`{name}` must be a real number, got {value!r}") from None
    ok = v >= 0 if allow_zero else v > 0
    if not (np.isfinite(v) and ok):
        rule = ">= 0" if allow_zero else "> 0"
        raise InvalidParameterError(f"`{name}` must be finite and {rule}, got {value!r}")
    return v


def _check_n(n: Any) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
        raise InvalidParameterError(f"`n` must be an integer >= 2, got {n!r}")
    return int(n)


def _check_beacon(beacon: npt.ArrayLike) -> FloatArray:
    b = np.asarray(beacon, dtype=float)
    if b.shape != (2,) or not np.isfinite(b).all():
        raise InvalidParameterError(f"`beacon` must be a finite point (x, y), got {beacon!r}")
    return b


def as_initial(initial: Any, n: int, *, beacon: npt.ArrayLike = (0.0, 0.0)) -> FloatArray:
    """Validate an initial state and return a float copy, shape (n, 3).

    Parameters
    ----------
    initial : array_like, shape (n, 3), or InitialCondition
    n : int
        Expected number of agents.
    beacon : array_like, shape (2,)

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
        s = np.array(initial, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"`initial` must be an array of shape ({n}, 3), got {initial!r}") from None
    if s.shape != (n, 3):
        raise ShapeError(f"`initial` must have shape ({n}, 3) = (x, y, heading), got {s.shape}")
    if not np.isfinite(s).all():
        raise ShapeError("`initial` must be finite, got NaN or inf")
    r = s[:, :2]
    i, j = np.triu_indices(n, k=1)
    same = np.all(r[i] == r[j], axis=-1)
    if same.any():
        k = int(np.argmax(same))
        raise CoincidentAgentsError(
            f"`initial`: agents {i[k]} and {j[k]} coincide at {r[i[k]].tolist()}"
        )
    on_beacon = np.all(r == _check_beacon(beacon), axis=-1)
    if on_beacon.any():
        raise CoincidentAgentsError(
            f"`initial`: agent {int(np.argmax(on_beacon))} sits on the beacon "
            "(kappa_ib is undefined)"
        )
    return s


def _resolve_rng(seed: int | None, rng: np.random.Generator | None) -> np.random.Generator:
    if seed is not None and rng is not None:
        raise InvalidParameterError("give `seed` or `rng`, not both")
    if rng is not None:
        if not isinstance(rng, np.random.Generator):
            raise InvalidParameterError(f"`rng` must be a numpy Generator, got {rng!r}")
        return rng
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)):
        raise InvalidParameterError(f"`seed` must be an integer or None, got {seed!r}")
    return np.random.default_rng(seed)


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
    placed, or to the beacon, is drawn again. The same ``seed`` gives the same state.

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
    n = _check_n(n)
    radius = _check_positive("radius", radius)
    sep = _check_positive("min_separation", min_separation, allow_zero=True)
    b = _check_beacon(beacon)
    gen = _resolve_rng(seed, rng)
    pos = np.empty((n, 2))
    for i in range(n):
        for _ in range(int(max_tries)):
            r = radius * np.sqrt(gen.random())
            phi = 2.0 * np.pi * gen.random()
            p = b + r * np.array([np.cos(phi), np.sin(phi)])
            d_agents = np.hypot(*(pos[:i] - p).T) if i else np.array([np.inf])
            if d_agents.min() >= sep and np.hypot(*(p - b)) >= max(sep, 1e-12):
                pos[i] = p
                break
        else:
            raise InvalidParameterError(
                f"could not place agent {i} of n={n} in a disc of `radius`={radius:g} at "
                f"`min_separation`={sep:g} in `max_tries`={max_tries} draws"
            )
    headings = gen.uniform(-np.pi, np.pi, size=n)
    return np.column_stack([pos, headings])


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
    n = _check_n(n)
    radius = _check_positive("radius", radius)
    jitter = _check_positive("jitter", jitter, allow_zero=True)
    if direction not in (1, -1):
        raise InvalidParameterError(f"`direction` must be +1 or -1, got {direction!r}")
    b = _check_beacon(beacon)
    ang = float(phase) + direction * 2.0 * np.pi * np.arange(n) / n
    pos = b + radius * np.column_stack([np.cos(ang), np.sin(ang)])
    heading = np.mod(ang + direction * np.pi / 2 + float(heading_offset) + np.pi, 2 * np.pi)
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
    try:
        fn = INITIAL_KINDS[kind]
    except (KeyError, TypeError):
        raise InvalidParameterError(
            f"`kind` must be one of {sorted(INITIAL_KINDS)}, got {kind!r}"
        ) from None
    params = inspect.signature(fn).parameters
    for key in kwargs:
        if key not in params or key == "n":
            allowed = sorted(k for k in params if k not in ("n", "rng"))
            raise InvalidParameterError(
                f"unknown argument `{key}` for initial kind {kind!r}; allowed: {allowed}"
            )
    if "rng" in kwargs:
        raise InvalidParameterError("`rng` cannot be recorded; give `seed` to initial_from_spec")
    seed = kwargs.pop("seed", None)
    jitter = kwargs.get("jitter", 0.0) if kind == "ring" else 0.0
    seeded = kind == "random" or _check_positive("jitter", jitter, allow_zero=True) > 0
    if seeded and seed is None:
        seed = int(np.random.default_rng().integers(2**63 - 1))
    if kind in _SEEDED:
        kwargs["seed"] = seed
    try:
        state = fn(n, **kwargs)
    except TypeError as exc:
        raise InvalidParameterError(f"initial kind {kind!r}: {exc}") from None
    args = {k: v for k, v in kwargs.items() if k not in ("seed", "state")}
    beacon = kwargs.get("beacon", (0.0, 0.0))
    return InitialCondition(kind, as_initial(state, _check_n(n), beacon=beacon), seed, args)
