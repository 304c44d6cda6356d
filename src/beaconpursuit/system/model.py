r"""The generative model `Explicit_MODEL` and the attention graph (Sec. `sec:Model`).

Each agent is a unit-mass self-steering particle in the plane:

.. math:: \dot{\mathbf r}_i = \nu_i \mathbf x_i, \quad \dot{\mathbf x}_i = \nu_i u_i \mathbf y_i,
          \quad \dot{\mathbf y}_i = -\nu_i u_i \mathbf x_i,

so with ``x_i = (cos h_i, sin h_i)`` the heading obeys ``dh_i/dt = nu_i u_i``. The attention graph
has arcs (i, i+1) and (i, b): agent i pursues its successor i+1 (mod n) and watches the beacon b.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from .._types import FloatArray
from ..checks import integer
from ..errors import InvalidParameterError, ShapeError, show_value
from ..params import PursuitParams

NO_TARGET = -1
"""The successor of an agent that pursues nobody (the head of an open chain): it steers by
the beacon term alone, as with lambda = 1."""

__all__ = [
    "NO_TARGET",
    "PursuitGraph",
    "as_graph",
    "as_state",
    "attention_arcs",
    "heading_frames",
    "model_rhs",
    "predecessor",
    "successor",
]


def successor(i: npt.ArrayLike, n: int) -> npt.NDArray[np.int64]:
    """The agent that agent i pursues: i + 1 mod n (0-based)."""
    return np.mod(np.asarray(i, dtype=np.int64) + 1, n)


def predecessor(i: npt.ArrayLike, n: int) -> npt.NDArray[np.int64]:
    """The agent that pursues agent i: i - 1 mod n (0-based)."""
    return np.mod(np.asarray(i, dtype=np.int64) - 1, n)


@dataclasses.dataclass(frozen=True)
class PursuitGraph:
    """The pursuit graph: the successor map i -> s(i) that each agent pursues (0-based).

    The paper's graph is the cycle s(i) = i + 1 mod n (:meth:`cyclic` with ``step=1``, the
    default everywhere). Any map is allowed in which no agent pursues itself: ``s(i) = i + 2``,
    several cycles (:meth:`cycles`), or an open chain whose head has no target
    (:data:`NO_TARGET`, :meth:`chain`). The collision guard of a run follows the graph: it
    watches the pairs (i, s(i)).

    Parameters
    ----------
    successor : sequence of int, shape (n,)
        ``successor[i]`` is the agent that agent i pursues, in 0 .. n-1 and not i, or -1 for
        none.

    Raises
    ------
    InvalidParameterError
        If ``successor`` is not a sequence of at least 2 integers, an entry lies outside
        -1 .. n-1, or an agent pursues itself (the message numbers agents 1..n).

    Examples
    --------
    >>> PursuitGraph.cyclic(5, step=2).successor
    (2, 3, 4, 0, 1)
    >>> PursuitGraph.chain(3).successor
    (1, 2, -1)
    >>> PursuitGraph.cycles([2, 3]).successor
    (1, 0, 3, 4, 2)
    """

    successor: tuple[int, ...]

    def __post_init__(self) -> None:
        raw = self.successor
        if isinstance(raw, str | bytes) or not isinstance(raw, Sequence | np.ndarray):
            raise InvalidParameterError(
                f"`successor` must be a sequence of agent indices, got {show_value(raw)}"
            )
        try:
            arr = np.asarray(raw)
        except (TypeError, ValueError):  # ragged
            arr = np.asarray(raw, dtype=object)
        plain = arr.ndim == 1 and arr.dtype.kind in "iu"
        if plain and not isinstance(raw, np.ndarray):  # numpy reads True as 1
            plain = not any(isinstance(v, bool | np.bool_) for v in raw)
        if not plain:  # the first entry that is not an integer names itself
            arr = np.array([integer(f"successor[{i}]", v) for i, v in enumerate(raw)],
                           dtype=np.int64)  # fmt: skip
        arr = arr.astype(np.int64)
        n = arr.size
        if n < 2:
            raise InvalidParameterError(f"`successor` must list at least 2 agents, got {n}")
        bad = np.flatnonzero((arr < -1) | (arr >= n))
        if bad.size:
            i = int(bad[0])
            raise InvalidParameterError(
                f"`successor[{i}]` must be an agent index in 0 .. {n - 1} or -1 (no target), "
                f"got {int(arr[i])}"
            )
        loops = np.flatnonzero(arr == np.arange(n))
        if loops.size:
            i = int(loops[0])
            raise InvalidParameterError(
                f"agent {i + 1} cannot pursue itself (successor[{i}] = {i})"
            )
        succ = tuple(arr.tolist())
        object.__setattr__(self, "successor", succ)

    @classmethod
    def cyclic(cls, n: int, step: int = 1) -> PursuitGraph:
        """s(i) = i + step mod n; ``step`` not a multiple of n."""
        n = integer("n", n, 2)
        step = integer("step", step)
        if step % n == 0:
            raise InvalidParameterError(f"`step` must not be a multiple of n = {n}, got {step}")
        return cls(np.mod(np.arange(n) + step, n))

    @classmethod
    def chain(cls, n: int) -> PursuitGraph:
        """The open chain 1 -> 2 -> ... -> n: agent i pursues i + 1, and agent n, the head,
        tracks the beacon alone."""
        n = integer("n", n, 2)
        return cls((*range(1, n), NO_TARGET))

    @classmethod
    def cycles(cls, sizes: Sequence[int]) -> PursuitGraph:
        """Disjoint cycles of consecutive agents, of the given sizes (each >= 2)."""
        succ: list[int] = []
        for k, m in enumerate(sizes):
            m = integer(f"sizes[{k}]", m, 2)
            a = len(succ)
            succ += [a + (i + 1) % m for i in range(m)]
        return cls(tuple(succ))

    @property
    def n(self) -> int:
        """Number of agents."""
        return len(self.successor)

    def array(self) -> npt.NDArray[np.int64]:
        """The successor map as a read-only int64 array, shape (n,)."""
        out = np.array(self.successor, dtype=np.int64)
        out.setflags(write=False)
        return out

    def is_ring(self) -> bool:
        """True for the paper's graph s(i) = i + 1 mod n."""
        return self.successor == tuple((i + 1) % self.n for i in range(self.n))

    def ring_order(self) -> tuple[int, ...] | None:
        """The agents in pursuit order when the graph is one cycle through all n agents (the
        paper's ring up to a relabelling: agent order[k] pursues order[k + 1]), else None."""
        order = [0]
        for _ in range(self.n - 1):
            nxt = self.successor[order[-1]]
            if nxt == NO_TARGET or nxt == 0:
                return None
            order.append(nxt)
        return tuple(order) if self.successor[order[-1]] == 0 else None

    def pairs(self) -> npt.NDArray[np.int64]:
        """The pursuit pairs (i, s(i)) that have a target, shape (P, 2)."""
        out = [(i, s) for i, s in enumerate(self.successor) if s != NO_TARGET]
        return np.array(out, dtype=np.int64).reshape(-1, 2)

    def describe(self) -> str:
        """The graph in words: "the ring i -> i + 1", "the cycle i -> i + 2", or its arcs,
        "1->2, 2->beacon only" (agents numbered 1..n)."""
        if self.is_ring():
            return "the ring i -> i + 1"
        for step in range(2, self.n):
            if self.successor == tuple((i + step) % self.n for i in range(self.n)):
                return f"the cycle i -> i + {step}"
        arcs = (
            f"{i + 1}->{s + 1}" if s != NO_TARGET else f"{i + 1}->beacon only"
            for i, s in enumerate(self.successor)
        )
        return "the successor map " + ", ".join(arcs)

    def to_list(self) -> list[int]:
        """The successor map as a list (0-based, -1 for no target), for files."""
        return list(self.successor)


def as_graph(graph: Any, n: int) -> PursuitGraph:
    """``graph`` (None, a :class:`PursuitGraph` or a successor sequence) as a graph of n agents.

    Raises
    ------
    InvalidParameterError
        If it is not one, or its number of agents is not n.
    """
    if graph is None:
        return PursuitGraph.cyclic(n)
    g = graph if isinstance(graph, PursuitGraph) else PursuitGraph(graph)
    if g.n != n:
        raise InvalidParameterError(f"`graph` must map n = {n} agents, got {g.n}")
    return g


def attention_arcs(n: int) -> list[tuple[int, int | str]]:
    """Arc set of the attention graph: (i, i+1) and (i, 'b') for every agent, 0-based."""
    return [(i, (i + 1) % n) for i in range(n)] + [(i, "b") for i in range(n)]


def as_state(state: npt.ArrayLike, n: int | None = None) -> FloatArray:
    """Validate a physical state array, shape (..., n, 3), and return it as float64.

    Raises
    ------
    ShapeError
        If the last axis is not 3, n does not match, or a value is not finite.
    """
    arr = np.asarray(state, dtype=float)
    if arr.ndim < 2 or arr.shape[-1] != 3:
        raise ShapeError(f"`state` must have shape (..., n, 3) = (x, y, heading), got {arr.shape}")
    if n is not None and arr.shape[-2] != n:
        raise ShapeError(f"`state` must hold n={n} agents on axis -2, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ShapeError("`state` must be finite, got NaN or inf")
    return arr


def heading_frames(state: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """The Frenet frame (x_i, y_i) of every agent, each of shape (..., n, 2).

    ``y_i`` is ``x_i`` rotated counter-clockwise by pi/2, as in `Explicit_MODEL`.
    """
    h = np.asarray(state, dtype=float)[..., 2]
    x = np.stack([np.cos(h), np.sin(h)], axis=-1)
    y = np.stack([-np.sin(h), np.cos(h)], axis=-1)
    return x, y


def model_rhs(state: npt.ArrayLike, u: npt.ArrayLike, params: PursuitParams) -> FloatArray:
    """Time derivative of the state under `Explicit_MODEL` for given curvatures u.

    Parameters
    ----------
    state : array_like, shape (..., n, 3)
        Positions and headings.
    u : array_like, shape (..., n)
        Natural curvatures (steering controls).
    params : PursuitParams
        Supplies the speeds nu_i.

    Returns
    -------
    ndarray, shape (..., n, 3)
        ``(nu_i cos h_i, nu_i sin h_i, nu_i u_i)``.
    """
    s = as_state(state, params.n)
    nu = params.speed
    h = s[..., 2]
    return np.stack([nu * np.cos(h), nu * np.sin(h), nu * np.asarray(u, dtype=float)], axis=-1)
