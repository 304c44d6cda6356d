r"""The closed-loop field of any system of the law family, for numpy callers.

:func:`closed_loop_rhs` is `Explicit_MODEL` closed by a law (:class:`~.laws.Law`) on a pursuit
graph with moving or several beacons (:class:`~.laws.LawSetup`): the rates of every agent at
time t, each from the law's compiled field of one agent, its target s(i) and its beacon at t.
It serves the scipy integrators and the numeric theory (relative equilibria, Jacobians) of the
systems where the paper's closed forms do not apply. An agent without a target (-1) is given
a virtual target one unit ahead on its own heading; its coefficient row is that of lambda = 1
(``kernel_coefficients``), so the paper's law steers it by the beacon term alone.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numba as nb
import numpy as np
import numpy.typing as npt

from .._types import FloatArray
from ..params import PursuitParams
from .laws import PAPER_LAW, Law, LawSetup, paper_field
from .model import as_state

__all__ = ["closed_loop_rhs", "member_rates"]


@nb.njit(cache=True, nogil=True)
def _paper_rates(state, P, succ, of, bxy, out):  # pragma: no cover - compiled
    """:func:`member_rates` of the paper's law (cached in the package)."""
    n = state.shape[0]
    for i in range(n):
        si = math.sin(state[i, 2])
        ci = math.cos(state[i, 2])
        j = succ[i]
        if j < 0:  # no target: a virtual one ahead, which the row's zero pursuit weights ignore
            xj, yj, sj, cj = state[i, 0] + ci, state[i, 1] + si, si, ci
        else:
            xj, yj = state[j, 0], state[j, 1]
            sj, cj = math.sin(state[j, 2]), math.cos(state[j, 2])
        k = of[i]
        out[i, 0], out[i, 1], out[i, 2] = paper_field(
            state[i, 0], state[i, 1], si, ci, xj, yj, sj, cj, bxy[k, 0], bxy[k, 1],
            P[i, 0], P[i, 1], P[i, 2], P[i, 3], P[i, 4], P[i, 5], P[i, 6],
        )  # fmt: skip


def _make_rates(field: Any) -> Any:
    """:func:`member_rates` of another law's field, compiled on first use (no file cache)."""

    @nb.njit(nogil=True)
    def rates(state, P, succ, of, bxy, out):  # pragma: no cover - compiled
        n = state.shape[0]
        for i in range(n):
            si = math.sin(state[i, 2])
            ci = math.cos(state[i, 2])
            j = succ[i]
            if j < 0:
                xj, yj, sj, cj = state[i, 0] + ci, state[i, 1] + si, si, ci
            else:
                xj, yj = state[j, 0], state[j, 1]
                sj, cj = math.sin(state[j, 2]), math.cos(state[j, 2])
            k = of[i]
            out[i, 0], out[i, 1], out[i, 2] = field(
                state[i, 0], state[i, 1], si, ci, xj, yj, sj, cj, bxy[k, 0], bxy[k, 1],
                P[i, 0], P[i, 1], P[i, 2], P[i, 3], P[i, 4], P[i, 5], P[i, 6],
            )  # fmt: skip

    return rates


@functools.cache
def member_rates(law: Law = PAPER_LAW) -> Any:
    """The compiled rates of one member under ``law``:

    ``rates(state (n, 3), P (n, 7), successor (n,) int64, beacon_of (n,) int64,
    beacons (K, 2), out (n, 3))`` with P the law's folded table and ``beacons`` the beacons'
    positions at the time of evaluation.
    """
    return _paper_rates if law is PAPER_LAW else _make_rates(law.field)


def closed_loop_rhs(
    t: float, state: npt.ArrayLike, params: PursuitParams, setup: LawSetup | None = None
) -> FloatArray:
    """The closed-loop field of ``setup`` (None: the paper's system) at time t.

    Parameters
    ----------
    t : float
        Time: where the beacons are (a system with beacons at rest does not depend on it).
    state : array_like, shape (..., n, 3)
        Positions and headings.
    params : PursuitParams
    setup : LawSetup or None

    Returns
    -------
    ndarray, shape (..., n, 3)
        (dx_i/dt, dy_i/dt, dh_i/dt).

    Raises
    ------
    ShapeError
        If ``state`` is not (..., n, 3) or not finite.
    InvalidParameterError
        If ``setup`` does not fit ``params`` (:meth:`LawSetup.resolve`).
    """
    r = (setup or LawSetup()).resolve(params)
    s = as_state(state, params.n)
    flat = np.ascontiguousarray(s.reshape(-1, params.n, 3))
    P = np.ascontiguousarray(r.law.fold(r.coefficients(params)))
    bxy = np.ascontiguousarray(r.beacon_path([float(t)])[0])
    rates = member_rates(r.law)
    out = np.empty_like(flat)
    for b in range(flat.shape[0]):
        rates(flat[b], P, r.successor, r.beacon_of, bxy, out[b])
    return out.reshape(s.shape)
