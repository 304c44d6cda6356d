r"""The closed-loop laws, each one definition: the compiled field of one agent and its
coefficient table.

A :class:`Law` holds the field of one agent i pursuing agent j, compiled by numba with the
signature

.. code-block:: text

    field(xi, yi, si, ci, xj, yj, sj, cj, bx, by, p0, p1, p2, p3, p4, p5, p6)
        -> (dx_i/dt, dy_i/dt, dh_i/dt)

(positions, sine and cosine of the headings of i and j, the beacon, agent i's row of
coefficients), and the numpy function that builds the coefficient rows. Every kernel of the
engine (``simulation.engine``: "lanes", "member", "blocks", "dopri5") is generated from a
law's field and coefficient function; :data:`PAPER_LAW` goes through the same generation, its
kernels compiled when the package is built (the wheel ships them), another law's on its
first use.

A field reads the headings only through their sine and cosine, the heading vectors x_i =
(cos h_i, sin h_i): the engine's RK4 turns the vectors within a step (the lifted RK4 of
``simulation.engine.arith.turn``). Column 0 of a table is the agent's speed: Dormand-Prince's
guard bounds how fast a pair can close by it. Written with :func:`~.arith.fma` and
:func:`~.arith.select`, straight-line and without libm, a field vectorises in the kernels.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numba as nb
import numpy as np
import numpy.typing as npt

from .._types import FloatArray
from ..checks import instance, integers
from ..errors import InvalidParameterError
from ..params import PursuitParams, PursuitParamsBatch
from .arith import fma
from .beacons import BeaconMotion, Encoded, Fixed, as_beacons, encode, path_of
from .dynamics import kernel_coefficients
from .model import PursuitGraph, as_graph

__all__ = [
    "COEF_SLOTS",
    "PAPER_LAW",
    "Law",
    "LawSetup",
    "Resolved",
    "folded_coefficients",
    "paper_field",
]

COEF_SLOTS = 7
"""Coefficients per agent that the kernels pass to a field (p0 .. p6)."""
_FOLD_ROWS = 4096  # rows that folded_coefficients computes at once


@dataclasses.dataclass(frozen=True)
class Law:
    """A closed-loop law: the compiled field of one agent and its coefficient table.

    Parameters
    ----------
    name : str
        What the law is called.
    field : numba dispatcher
        The field of one agent, with the signature of the module notes (``numba.njit``;
        ``inline="always"`` lets the kernels vectorise it).
    n_coef : int
        Coefficients per agent that the field reads, 1 .. :data:`COEF_SLOTS`.
    fold : callable
        ``fold(coef)``: the table (..., n, COEF_SLOTS) of the field's coefficients from
        ``kernel_coefficients`` tables (..., n, 9); columns from ``n_coef`` on are unused.
        Column 0 is the agent's speed. It works row by row (each row of the result from the
        same row of ``coef``): the engine folds the one row of a ring whose rows are all the
        same, or of a table broadcast over its agents or members.

    Raises
    ------
    InvalidParameterError
        If ``field`` is not a numba-compiled function, ``n_coef`` is not an integer in
        1 .. COEF_SLOTS, or ``fold`` is not callable.
    """

    name: str
    field: Any
    n_coef: int
    fold: Callable[[FloatArray], FloatArray]

    def __post_init__(self) -> None:
        if not callable(getattr(self.field, "py_func", None)):
            got = type(self.field).__name__
            raise InvalidParameterError(
                f"`field` must be a numba-compiled function (numba.njit), got {got}"
            )
        if isinstance(self.n_coef, bool) or not isinstance(self.n_coef, int | np.integer):
            raise InvalidParameterError(f"`n_coef` must be an integer, got {self.n_coef!r}")
        if not 1 <= self.n_coef <= COEF_SLOTS:
            raise InvalidParameterError(
                f"`n_coef` must lie in 1 .. {COEF_SLOTS}, got {self.n_coef}"
            )
        if not callable(self.fold):
            raise InvalidParameterError(f"`fold` must be callable, got {self.fold!r}")

    def table(self, params: PursuitParams) -> FloatArray:
        """The law's coefficient table (n, COEF_SLOTS) of one member."""
        return self.fold(kernel_coefficients(params))


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def paper_field(
    xi, yi, si, ci, xj, yj, sj, cj, bx, by, p0, p1, p2, p3, p4, p5, p6
):  # pragma: no cover - compiled
    r"""Rates (dx/dt, dy/dt, dh/dt) of agent i that pursues j = i + 1.

    With d = r_j - r_i, e = r_b - r_i and x_i = (c_i, s_i), y_i = (-s_i, c_i), `u_i_shape`
    reads, for :math:`\rho_i = |d|`,

    .. math::
        \nu_i u_i = \frac{P_3 (y_i\cdot d) - P_4 (x_i\cdot d)}{\rho_i}
          + \frac{P_5}{\rho_i^2}\big(y_i\cdot d + P_6 (d\times x_j)\big)
          + \frac{P_1 (y_i\cdot e) - P_2 (x_i\cdot e)}{|e|}

    (sin kappa_i = y_i.d/rho_i, cos kappa_i = x_i.d/rho_i, sin theta_{i+1} = (d x x_j)/rho_i),
    with P as in :func:`folded_coefficients`. 44 flops (an :func:`fma` is two), 2 square
    roots, 1 division.
    """
    dx = xj - xi
    dy = yj - yi
    ex = bx - xi
    ey = by - yi
    # One division for both reciprocals: a division costs several multiplications.
    rho = math.sqrt(fma(dx, dx, dy * dy))
    rho_b = math.sqrt(fma(ex, ex, ey * ey))
    both = 1.0 / (rho * rho_b)
    inv = both * rho_b
    invb = both * rho
    # a - b c as fma(-b, c, a): the negation folds into the instruction (x86 vfnmadd)
    a = fma(-si, dx, ci * dy)
    bk = fma(ci, dx, si * dy)
    cth = fma(-cj, dy, sj * dx)
    ab = fma(-si, ex, ci * ey)
    bb = fma(ci, ex, si * ey)
    pursuit = inv * fma(p5 * inv, fma(p6, cth, a), fma(-p4, bk, p3 * a))
    return p0 * ci, p0 * si, fma(invb, fma(-p2, bb, p1 * ab), pursuit)


def folded_coefficients(coef: FloatArray) -> FloatArray:
    r"""The kernels' table P (..., n, 7) from ``kernel_coefficients`` (..., n, 9).

    P_0 = nu_i, P_1 + i P_2 = nu_i lam mu_ib e^{i alpha_ib}, P_3 + i P_4 = nu_i (1-lam) mu_i
    e^{i alpha_i}, P_5 = nu_i (1 - lam), P_6 = nu_{i+1}/nu_i: the products that the law
    multiplies are formed once, outside the time loop.
    """
    c = np.asarray(coef, dtype=np.float64)
    rows = c.reshape(-1, c.shape[-1])
    out = np.empty((rows.shape[0], COEF_SLOTS))
    # Rows a chunk at a time, so that the column operations stay in the cache (on the whole
    # table each one would stream it from memory).
    for a in range(0, rows.shape[0], _FOLD_ROWS):
        r, o = rows[a : a + _FOLD_ROWS], out[a : a + _FOLD_ROWS]
        o[:, 0] = r[:, 0]
        for k, (u, v) in enumerate(((2, 3), (2, 4), (5, 6), (5, 7)), start=1):
            np.multiply(r[:, 0], r[:, u], out=o[:, k])
            o[:, k] *= r[:, v]
        np.multiply(r[:, 0], r[:, 8], out=o[:, 5])
        o[:, 6] = r[:, 1]
    return out.reshape((*c.shape[:-1], COEF_SLOTS))


PAPER_LAW = Law(name="paper", field=paper_field, n_coef=COEF_SLOTS, fold=folded_coefficients)
"""The paper's law, `u_i_top_level` on `Explicit_MODEL` (:func:`paper_field`,
:func:`folded_coefficients`)."""


@dataclasses.dataclass(frozen=True, eq=False)
class Resolved:
    """A :class:`LawSetup` made concrete for n agents: what the kernels read.

    Attributes
    ----------
    setup : LawSetup
    n : int
    successor : ndarray of int64, shape (n,)
        The pursuit graph (-1: no target).
    beacon_of : ndarray of int64, shape (n,)
        The beacon of each agent, 0 .. K-1.
    beacons : tuple of BeaconMotion, length K
    encoded : Encoded
        The beacons for the compiled kernels.
    fixed_beacon : ndarray, shape (2,), or None
        The one fixed beacon when the run is the paper's configuration (the ring i + 1 and
        one beacon at rest), so that the paper's kernels apply; else None.
    """

    setup: LawSetup
    n: int
    successor: npt.NDArray[np.int64]
    beacon_of: npt.NDArray[np.int64]
    beacons: tuple[BeaconMotion, ...]
    encoded: Encoded
    fixed_beacon: FloatArray | None

    @property
    def law(self) -> Law:
        """The law's field and table."""
        return self.setup.law

    def coefficients(self, params: PursuitParams | PursuitParamsBatch) -> FloatArray:
        """``kernel_coefficients`` (n, 9) or (B, n, 9) for this graph."""
        if self.fixed_beacon is not None:
            return kernel_coefficients(params)
        return kernel_coefficients(params, successor=self.successor)

    def beacon_path(self, times: npt.ArrayLike) -> FloatArray:
        """Every beacon's position at ``times``, shape (T, K, 2)."""
        return path_of(self.beacons, times)

    def agent_beacons(self, times: npt.ArrayLike) -> FloatArray:
        """The beacon of every agent at ``times``, shape (T, n, 2)."""
        return self.beacon_path(times)[:, self.beacon_of]


@dataclasses.dataclass(frozen=True)
class LawSetup:
    """The closed loop beyond the parameters: the law, the pursuit graph and the beacons.

    The default (every field None, the law :data:`PAPER_LAW`) is the paper's system: the ring
    i -> i + 1 and one beacon at rest at ``params.beacon``.

    Parameters
    ----------
    law : Law
        The field of one agent (:data:`PAPER_LAW`, `u_i_top_level`; or a user law).
    graph : PursuitGraph, sequence of int, or None
        The successor map (None: i + 1 mod n).
    beacons : BeaconMotion, point, sequence of them, or None
        The beacons and their motions (:mod:`~beaconpursuit.system.beacons`); None: one fixed
        beacon at ``params.beacon``. When given, ``params.beacon`` must be left at (0, 0).
    beacon_of : sequence of int, shape (n,), or None
        The beacon (0-based) that each agent references; None: all beacon 0 (with one beacon
        only).

    Raises
    ------
    InvalidParameterError
        If a field has the wrong type, ``beacon_of`` names a beacon that is not there, or
        several beacons are given without ``beacon_of``.

    Examples
    --------
    >>> from beaconpursuit.system.beacons import Circle
    >>> setup = LawSetup(graph=PursuitGraph.cyclic(4, 3), beacons=Circle(radius=2.0, omega=0.1))
    >>> p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.2)
    >>> r = setup.resolve(p)
    >>> r.fixed_beacon is None, r.beacon_path([0.0]).shape
    (True, (1, 1, 2))
    """

    law: Law = PAPER_LAW
    graph: PursuitGraph | None = None
    beacons: tuple[BeaconMotion, ...] | None = None
    beacon_of: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        instance("law", self.law, Law)
        if self.graph is not None and not isinstance(self.graph, PursuitGraph):
            object.__setattr__(self, "graph", PursuitGraph(self.graph))
        if self.beacons is not None:
            object.__setattr__(self, "beacons", as_beacons(self.beacons))
        if self.beacon_of is not None:
            of = integers("beacon_of", self.beacon_of, 0)
            if of.ndim != 1:
                raise InvalidParameterError(
                    f"`beacon_of` must be a list of beacon indices, got shape {of.shape}"
                )
            k = 1 if self.beacons is None else len(self.beacons)
            if of.size and of.max() >= k:
                raise InvalidParameterError(
                    f"`beacon_of` names beacon {int(of.max())} (0-based) but there are only {k}"
                )
            object.__setattr__(self, "beacon_of", tuple(int(v) for v in of))
        elif self.beacons is not None and len(self.beacons) > 1:
            raise InvalidParameterError(
                f"with {len(self.beacons)} beacons give `beacon_of`, the beacon of each agent"
            )

    @classmethod
    def of(
        cls,
        law: Law | None = None,
        graph: Any = None,
        beacons: Any = None,
        beacon_of: Any = None,
    ) -> LawSetup:
        """The setup from the keyword arguments of ``simulate`` (None: the default of each)."""
        return cls(PAPER_LAW if law is None else law, graph, beacons, beacon_of)

    def is_default(self) -> bool:
        """True for the paper's system (any n)."""
        return (
            self.law is PAPER_LAW
            and (self.graph is None or self.graph.is_ring())
            and self.beacons is None
        )

    def resolve(self, params: PursuitParams | PursuitParamsBatch) -> Resolved:
        """This setup for the n agents of ``params``.

        Raises
        ------
        InvalidParameterError
            If the graph or ``beacon_of`` is not for n agents, or ``beacons`` is given while
            ``params.beacon`` is not (0, 0).
        """
        n = params.n
        graph = as_graph(self.graph, n)
        lead = np.asarray(params.beacon).reshape(-1, 2)
        if self.beacons is not None and np.any(lead != 0.0):
            raise InvalidParameterError(
                "give the beacon either in `params.beacon` or in `beacons`, not both "
                f"(params.beacon = {tuple(lead[0].tolist())})"
            )
        beacons = self.beacons
        if beacons is None:
            beacons = (Fixed(lead[0]),)
        of = np.zeros(n, dtype=np.int64) if self.beacon_of is None else np.array(self.beacon_of)
        if of.shape != (n,):
            raise InvalidParameterError(f"`beacon_of` must list n = {n} agents, got {of.size}")
        fixed = None
        if graph.is_ring() and len(beacons) == 1 and isinstance(beacons[0], Fixed):
            fixed = beacons[0].at
        of.setflags(write=False)
        return Resolved(self, n, graph.array(), of, beacons, encode(beacons), fixed)

    def closed_forms_apply(self, params: PursuitParams) -> str | None:
        """Why the paper's closed forms (Theorems 1 and 2, the pure-shape manifolds) do not
        hold for this setup and ``params``, in one line; None when they do.

        They hold for the paper's law with lambda in (0, 1), one beacon at rest, and a graph
        that is one cycle through all n agents (the ring i + 1, or any other single cycle,
        which is the ring with the agents relabelled in pursuit order).
        """
        if self.law is not PAPER_LAW:
            return f"the law is {self.law.name!r}, not the paper's"
        if not 0.0 < params.lam < 1.0:
            return f"lambda = {params.lam:g} lies outside the open interval (0, 1)"
        if self.beacons is not None and len(self.beacons) > 1:
            return f"there are {len(self.beacons)} beacons"
        if self.beacons is not None and not isinstance(self.beacons[0], Fixed):
            return f"the beacon moves ({self.beacons[0].kind})"
        graph = as_graph(self.graph, params.n)
        if graph.ring_order() is None:
            return f"the pursuit graph ({graph.describe()}) is not one cycle through all agents"
        return None
