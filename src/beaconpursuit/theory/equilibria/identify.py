"""Which circling equilibrium a state is at: the inverse of :meth:`Equilibrium.place`.

The candidate (direction, sigma, m) is read off the state's shape, not searched for among the
2^n branches of Theorem 1 (`prop:existenceProp`); it is then checked with the conditions of
:mod:`.existence`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import numpy.typing as npt

from ..._types import KAPPA, KAPPA_B, RHO, RHO_B, FloatArray, wrap_angle
from ...checks import real
from ...errors import BeaconPursuitError, InvalidParameterError
from ...params import PursuitParams
from ...system.shape import shape_from_state
from .existence import (
    DEFAULT_ATOL,
    DEFAULT_MIN_DISTANCE,
    Equilibrium,
    RejectedCandidate,
    assess,
    canonical_name,
    equilibrium_context,
)
from .families import family_m

__all__ = ["EquilibriumMatch", "identify_equilibrium"]


@dataclasses.dataclass(frozen=True, eq=False)
class EquilibriumMatch:
    """The outcome of :func:`identify_equilibrium`.

    Attributes
    ----------
    matched : bool
        The state is within ``tol`` of :attr:`equilibrium`.
    equilibrium : Equilibrium or None
        The nearest equilibrium among the candidates read off the state (None if none exists).
    distance : float
        Shape-space distance to it (inf if none): the largest of the wrapped angle differences
        (radians) and of the distance differences divided by rho_b.
    tol : float
    reason : str
        Why there is no match ("" when matched).
    """

    matched: bool
    equilibrium: Equilibrium | None
    distance: float
    tol: float
    reason: str

    def __bool__(self) -> bool:
        return self.matched


def _shape_distance(shape: FloatArray, eq: Equilibrium) -> float:
    diff = shape - eq.shape
    ang = np.abs(wrap_angle(diff[:, [KAPPA, 2, KAPPA_B]]))
    lengths = np.abs(diff[:, [RHO, RHO_B]]) / eq.rho_b
    return float(max(ang.max(), lengths.max()))


def _circular_mean(angles: FloatArray) -> float:
    return math.atan2(float(np.mean(np.sin(angles))), float(np.mean(np.cos(angles))))


def identify_equilibrium(
    state: npt.ArrayLike,
    params: PursuitParams,
    *,
    tol: float = 1e-6,
    atol: float = DEFAULT_ATOL,
    allow_coincident: bool = False,
    min_distance: float = DEFAULT_MIN_DISTANCE,
) -> EquilibriumMatch:
    """Which circling equilibrium, if any, a physical state is (close to).

    The candidate is read off the state, without enumerating 2^n branches: the direction from
    the sign of sin kappa_ib, sigma_i from the sign of cos(kappa_i - alpha_i) (the branch
    alpha* or pi - alpha* of `angle_condition_n`), alpha* as the circular mean, and m from
    `cond_on_alpha_star`. The leftmost-branch candidate and the neighbouring m are tried as
    well; the nearest valid one is returned.

    Parameters
    ----------
    state : array_like, shape (n, 3)
        Positions and headings; the beacon is ``params.beacon``.
    params : PursuitParams
        Must satisfy A1-A3.
    tol : float
        Largest shape-space distance (see :class:`EquilibriumMatch`) counted as a match.
    atol : float
        Margin for the strict inequalities.
    allow_coincident : bool
        See :func:`evaluate_candidate`.
    min_distance : float
        See :func:`evaluate_candidate`: a candidate closer than this is no match.

    Returns
    -------
    EquilibriumMatch

    Examples
    --------
    >>> p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.3, alpha=[0.1, 0.2, 0.0, 0.3])
    >>> from beaconpursuit.theory.equilibria import leftmost_equilibria
    >>> eq = leftmost_equilibria(p)[0]
    >>> match = identify_equilibrium(eq.place(p.beacon, phase=1.0), p)
    >>> match.matched, match.equilibrium.key == eq.key
    (True, True)
    """
    ctx = equilibrium_context(params)
    floor = real("min_distance", min_distance, at_least=0.0)
    s0 = np.asarray(state, dtype=float)
    if s0.shape != (ctx.n, 3):
        raise InvalidParameterError(
            f"`state` must have shape ({ctx.n}, 3) = (x, y, heading), got {s0.shape}"
        )
    try:
        shape = shape_from_state(s0, params.beacon)
    except BeaconPursuitError as err:
        return EquilibriumMatch(False, None, math.inf, tol, f"no shape: {err}")
    n = ctx.n
    s = 1 if float(np.mean(np.sin(shape[:, KAPPA_B]))) >= 0 else -1
    beta = shape[:, KAPPA] - ctx.alpha
    sig = np.where(np.cos(beta) >= 0, 1, -1)
    if 2 * int((sig == 1).sum()) < n:
        sig = -sig
    names: list[tuple[tuple[int, ...], float]] = [
        (tuple(int(v) for v in sig), _circular_mean(np.where(sig > 0, beta, math.pi - beta))),
        ((1,) * n, _circular_mean(beta)),
    ]
    tried: dict[Any, Equilibrium | RejectedCandidate] = {}
    for sigma, a_est in names:
        M = sigma.count(1)
        if n == 2 * M:
            m_fam = family_m(ctx, atol)
            if sigma[0] < 0:  # the family's name has sigma_0 = +1: (sigma, a) ~ (-sigma, pi - a)
                sigma, a_est = tuple(-v for v in sigma), math.pi - a_est
            if m_fam is not None:
                tried[(sigma, "family")] = assess(
                    ctx, sigma, M, m_fam, a_est, s, atol, allow_coincident, True, floor
                )
            continue
        m0 = round(((2 * M - n) * a_est + ctx.total) / math.pi) - M + n
        for m in (m0, m0 - 1, m0 + 1):
            csig, cM, cm, a = canonical_name(ctx, sigma, m, atol)
            if (csig, cm) not in tried:
                tried[(csig, cm)] = assess(
                    ctx, csig, cM, cm, a, s, atol, allow_coincident, min_distance=floor
                )
    valid = [r for r in tried.values() if isinstance(r, Equilibrium)]
    if not valid:
        first = next(iter(tried.values()), None)
        why = first.reason if isinstance(first, RejectedCandidate) else "no candidate"
        return EquilibriumMatch(
            False, None, math.inf, tol, f"the state's candidate is not an equilibrium: {why}"
        )
    best = min(valid, key=lambda e: _shape_distance(shape, e))
    dist = _shape_distance(shape, best)
    ok = dist <= tol
    reason = (
        ""
        if ok
        else f"the nearest equilibrium, {best.label}, is {dist:.3g} away in shape (more than "
        f"the tolerance {tol:g})"
    )
    own = next(iter(tried.values()))
    if not ok and isinstance(own, RejectedCandidate) and own.code == "too_close":
        reason += f"; the state's own candidate m={own.m} is left out: {own.reason}"
    return EquilibriumMatch(ok, best, dist, tol, reason)
