r"""Circling equilibria: Theorem `prop:existenceProp` (Sec. `sec:Rel_EQ_exist`), executable.

Under A1-A3 every relative equilibrium of `CL_dynamics_n_simplified` is a circling equilibrium
about the beacon, named here by (direction, sigma, m): direction +1 is counter-clockwise
(kappa_ib = +pi/2), -1 clockwise (kappa_ib = -pi/2); sigma in {-1, 1}^n picks the branch of
`angle_condition_n` per agent; m is the integer of `Closure_Bye_Product_1`,
:math:`\sum_i \kappa_i = m\pi`. With M = #{sigma_i = +1} and q = 2M - n != 0
(`Prop_4_cond_on_M`),

.. math::
    \alpha^* = \frac{(m + M - n)\pi - \sum_i\alpha_i}{2M - n}, \quad
    \kappa_i = \tfrac{\pi}{2}(1 - \sigma_i) + \alpha_i + \sigma_i\alpha^*, \quad
    \theta_{i+1} = \pi - \kappa_i, \\
    \rho_{ib} = \frac{\lambda}{\mu[\lambda\cos\alpha_0 + s(1-\lambda)\sin\alpha^*]}, \quad
    \rho_i = 2 s \rho_{ib}\sin\kappa_i, \qquad s = \sin\kappa_{ib} = \pm 1,

(`alpha_star_soln`, `eqn:equilibriumValuesFromTheorem`), an equilibrium iff both denominators
and both distances are strictly positive (`Proposition_4` for s = +1, `CoNd__2` for s = -1).

Naming is canonical, so no equilibrium is listed twice (see ``docs/errata.md``):

* (sigma, m) and (-sigma, m) give the same shape; the canonical name has 2M - n > 0.
* m matters modulo its period ``2|2M - n|``; the canonical m lies in [0, 2|2M - n|).
* When cos(alpha*) = 0 every sigma with the same m gives the same shape; it is named by the
  leftmost branch sigma = (1, ..., 1).

Each equilibrium (s, sigma, m) has a twin (-s, sigma, m - (2M - n)): the same positions with every
heading reversed, the same radius. For even n and 2M = n the closure fixes no alpha*; if
sum alpha_i is a multiple of pi there is a continuum (:class:`EquilibriumFamily`), otherwise none.

The paper takes nu = 1; under a common speed nu the shapes are the same (time rescales) and the
orbit's angular speed is s nu / rho_b.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Iterator
from typing import Any

import numpy as np

from ..._types import html_summary, text_summary
from ...checks import choice, integer, real
from ...params import PursuitParams
from .existence import (
    DEFAULT_ATOL,
    DEFAULT_MIN_DISTANCE,
    DIRECTION_NAME,
    Context,
    Equilibrium,
    RejectedCandidate,
    alpha_star_at,
    assess,
    check_candidate,
    coincident_choice,
    equilibrium_context,
    full_range,
    m_period,
    orbit_radius_margin,
    sigma_text,
)
from .families import EquilibriumFamily, equilibrium_families, family_m

__all__ = [
    "EquilibriumSet",
    "find_equilibria",
    "iter_equilibria",
    "leftmost_equilibria",
]


# -- enumeration -------------------------------------------------------------------------------


def _pick(plus: np.ndarray, free: np.ndarray, M: int, n: int) -> tuple[int, ...] | None:
    need = M - int(plus.sum())
    idx = np.flatnonzero(free)
    if not 0 <= need <= idx.size:
        return None
    sig = np.where(plus, 1, -1)
    sig[idx[:need]] = 1
    return tuple(int(v) for v in sig)


def _group(ctx: Context, M: int, m: int, s: int, atol: float, allow_coincident: bool, floor: float):
    """Every canonical equilibrium with this (M, m, direction), then rejections, lazily.

    With alpha* fixed by (M, m), agent i may take sigma_i = +1 iff s sin(alpha* + alpha_i) > 0
    and -1 iff s sin(alpha* - alpha_i) > 0, so the admissible sign patterns are those with
    exactly M plus signs among the per-agent choices: no scan over 2^n patterns.
    """
    n = ctx.n
    a = alpha_star_at(ctx, M, m)
    leftmost = (1,) * n if n == M else None
    if n > M and abs(math.cos(a)) <= atol:
        return  # every pattern repeats the leftmost branch's shape (see canonical_name)
    radius = orbit_radius_margin(ctx, a, s)
    if radius <= atol:
        _, _, code, reason = check_candidate(ctx, np.ones(n), M, m, a, s, atol)
        code = "rho_b_infinite" if radius >= -atol else "rho_b_negative"
        reason = reason.split("; ")[0] if leftmost is None else reason
        yield RejectedCandidate(s, leftmost, M, m, a, code, reason)
        return
    vp = s * np.sin(a + ctx.alpha)
    vm = s * np.sin(a - ctx.alpha)
    strict_p, strict_m = vp > atol, vm > atol
    loose_p, loose_m = vp >= -atol, vm >= -atol
    n_strict = _count(strict_p, strict_m, M)
    n_boundary = _count(loose_p, loose_m, M) - n_strict
    if n_strict:
        plus = strict_p & ~strict_m
        free = np.flatnonzero(strict_p & strict_m)
        need = M - int(plus.sum())
        for chosen in itertools.combinations(free.tolist(), need):
            sig = np.where(plus, 1, -1)
            sig[list(chosen)] = 1
            sigma = tuple(int(v) for v in sig)
            yield assess(ctx, sigma, M, m, a, s, atol, allow_coincident, min_distance=floor)
    if n_boundary:
        example = None
        for j in np.flatnonzero((np.abs(vp) <= atol) | (np.abs(vm) <= atol)):
            bp = loose_p & ~loose_m
            fr = loose_p & loose_m
            bp[j], fr[j] = abs(vp[j]) <= atol, False
            if not bp[j] and abs(vm[j]) > atol:
                continue
            example = _pick(bp, fr, M, n)
            if example is not None:
                break
        _, _, code, reason = check_candidate(
            ctx, np.array(example or (1,) * n, float), M, m, a, s, atol
        )
        yield RejectedCandidate(
            s,
            example,
            M,
            m,
            a,
            "rho_zero",
            f"{n_boundary} sign pattern(s) on the boundary, e.g. sigma={sigma_text(example)}: "
            + reason,
        )
    if not n_strict and not n_boundary:
        if leftmost is not None:
            _, _, code, reason = check_candidate(ctx, np.ones(n), M, m, a, s, atol)
        else:
            code = "rho_negative"
            bad = ", ".join(str(i + 1) for i in np.flatnonzero(~strict_p & ~strict_m))
            reason = (
                "the second condition of Theorem 1, s sin(alpha* + sigma_i alpha_i) > 0, fails "
                f"for both signs sigma_i at agents {bad}"
                if bad
                else "the second condition of Theorem 1, s sin(alpha* + sigma_i alpha_i) > 0, "
                f"allows {int((strict_p & ~strict_m).sum())} forced and "
                f"{int((strict_p & strict_m).sum())} free plus signs, not M = {M}"
            )
        yield RejectedCandidate(s, leftmost, M, m, a, code, reason)


def _count(ok_p: np.ndarray, ok_m: np.ndarray, M: int) -> int:
    if not (ok_p | ok_m).all():
        return 0
    need = M - int((ok_p & ~ok_m).sum())
    free = int((ok_p & ok_m).sum())
    return math.comb(free, need) if 0 <= need <= free else 0


def _candidates(ctx: Context, Ms: range, atol: float, allow_coincident: bool, floor: float):
    for M in Ms:
        for m in range(m_period(ctx.n, M)):
            for s in (1, -1):
                yield from _group(ctx, M, m, s, atol, allow_coincident, floor)


def iter_equilibria(
    params: PursuitParams,
    *,
    limit: int | None = None,
    atol: float = DEFAULT_ATOL,
    allow_coincident: bool = False,
    min_distance: float = DEFAULT_MIN_DISTANCE,
) -> Iterator[Equilibrium]:
    """Every isolated circling equilibrium, lazily, grouped by M from n (leftmost) down.

    Within M, m runs over [0, 2(2M - n)) and, for each m, counter-clockwise comes first. The
    names are canonical and no shape repeats. The continua with 2M = n are
    :func:`equilibrium_families`.

    Parameters
    ----------
    params : PursuitParams
        Must satisfy A1-A3.
    limit : int or None
        Stop after this many. Required for n > :data:`MAX_FULL_ENUMERATION_N`.
    atol : float
        Margin for the strict inequalities.
    allow_coincident : bool
        See :func:`evaluate_candidate`.
    min_distance : float
        Leave out an equilibrium whose rho_b or some rho_i is below this, >= 0 (default: the
        collision distance of ``simulate``); see :func:`evaluate_candidate`.

    Yields
    ------
    Equilibrium

    Raises
    ------
    InvalidParameterError
        If A1-A3 fail, or n > :data:`MAX_FULL_ENUMERATION_N` without a limit (raised on the
        first ``next``).

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=0.0)
    >>> [eq.label for eq in iter_equilibria(p, limit=3)]
    ['ccw sigma=(+,+,+) m=1', 'ccw sigma=(+,+,+) m=2', 'cw sigma=(+,+,+) m=4']
    """
    ctx = equilibrium_context(params)
    limit = integer("limit", limit, 0, or_none=True)
    floor = real("min_distance", min_distance, at_least=0.0)
    Ms = full_range(ctx, limit)
    if limit == 0:
        return
    count = 0
    for item in _candidates(ctx, Ms, atol, allow_coincident, floor):
        if isinstance(item, Equilibrium):
            yield item
            count += 1
            if limit is not None and count >= limit:
                return


def leftmost_equilibria(
    params: PursuitParams,
    *,
    atol: float = DEFAULT_ATOL,
    allow_coincident: bool = False,
    min_distance: float = DEFAULT_MIN_DISTANCE,
) -> tuple[Equilibrium, ...]:
    r"""The equilibria of the leftmost branch (sigma = (1, ..., 1)), `remark:leftbranch`.

    .. math:: \alpha^* = m\frac{\pi}{n} - \sum_i\frac{\alpha_i}{n}, \quad
              \kappa_i = \alpha_i + \alpha^*, \quad m = 0, \dots, 2n - 1

    (`alpha_soln_special_case`); O(n^2) work for any n. Counter-clockwise ones have
    sin(kappa_i) > 0; under A4, kappa_i = m pi / n with m in 1..n-1 (ccw) or n+1..2n-1 (cw).

    Parameters
    ----------
    params : PursuitParams
        Must satisfy A1-A3.
    atol : float
    allow_coincident : bool
        See :func:`evaluate_candidate`.
    min_distance : float
        Leave out an equilibrium whose rho_b or some rho_i is below this, >= 0 (default: the
        collision distance of ``simulate``); see :func:`evaluate_candidate`.

    Returns
    -------
    tuple of Equilibrium

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=0.0)
    >>> [(eq.direction, eq.m) for eq in leftmost_equilibria(p)]
    [(1, 1), (1, 2), (-1, 4), (-1, 5)]
    """
    ctx = equilibrium_context(params)
    floor = real("min_distance", min_distance, at_least=0.0)
    items = _candidates(ctx, range(ctx.n, ctx.n - 1, -1), atol, allow_coincident, floor)
    return tuple(x for x in items if isinstance(x, Equilibrium))


_HTML_ROWS = 30  # equilibria listed by EquilibriumSet._repr_html_ (the rest counted)


@dataclasses.dataclass(frozen=True, eq=False)
class EquilibriumSet:
    """The outcome of :func:`find_equilibria`.

    Attributes
    ----------
    equilibria : tuple of Equilibrium
        Isolated circling equilibria, canonical and distinct.
    rejected : tuple of RejectedCandidate
        Candidates that fail, with the reason (boundary cases included).
    families : tuple of EquilibriumFamily
        Continua (2M = n).
    branch : str
        "leftmost" or "all".
    complete : bool
        False when ``limit`` stopped the search early.
    reason : str
        Why there is no equilibrium ("" when there is one).
    min_distance : float
        The smallest rho_b and rho_i accepted.
    left_out : str
        How many equilibria of Theorem 1 were left out for a distance below ``min_distance``
        (:attr:`too_close`), and why; "" when none was.
    """

    equilibria: tuple[Equilibrium, ...]
    rejected: tuple[RejectedCandidate, ...]
    families: tuple[EquilibriumFamily, ...]
    branch: str
    complete: bool
    reason: str
    min_distance: float = 0.0
    left_out: str = ""

    def __len__(self) -> int:
        return len(self.equilibria)

    def _summary(self) -> list[tuple[str, str]]:
        ccw = sum(eq.direction > 0 for eq in self.equilibria)
        rows = [
            ("equilibria", str(len(self.equilibria))),
            ("ccw", str(ccw)),
            ("cw", str(len(self.equilibria) - ccw)),
            ("branch", repr(self.branch)),
            ("complete", str(self.complete)),
            ("families", str(len(self.families))),
            ("too_close", str(len(self.too_close))),
        ]
        if self.equilibria:
            radii = [eq.rho_b for eq in self.equilibria]
            rows.append(("rho_b", f"{min(radii):.6g} to {max(radii):.6g}"))
        if self.reason:
            rows.append(("reason", self.reason))
        return rows

    def __repr__(self) -> str:
        return text_summary("EquilibriumSet", self._summary())

    def _repr_html_(self) -> str:
        """A small table for Jupyter: how many equilibria (per direction), the branch, whether
        the search finished, the families, those left out, the radii, and the equilibria's
        labels and radii."""
        shown = self.equilibria[:_HTML_ROWS]
        rows = [*self._summary(), *((eq.label, f"rho_b = {eq.rho_b:.9g}") for eq in shown)]
        if len(self.equilibria) > len(shown):
            rows.append(("...", f"{len(self.equilibria) - len(shown)} more"))
        return html_summary("EquilibriumSet", rows)

    def __iter__(self) -> Iterator[Equilibrium]:
        return iter(self.equilibria)

    @property
    def too_close(self) -> tuple[RejectedCandidate, ...]:
        """The rejected candidates that are equilibria closer than ``min_distance``."""
        return tuple(r for r in self.rejected if r.code == "too_close")

    def to_dicts(self) -> list[dict[str, Any]]:
        """The equilibria in JSON-ready form (:meth:`Equilibrium.to_dict`)."""
        return [eq.to_dict() for eq in self.equilibria]

    def to_dict(self) -> dict[str, Any]:
        """Everything in JSON-ready form."""
        return {
            "branch": self.branch,
            "complete": self.complete,
            "reason": self.reason,
            "min_distance": self.min_distance,
            "too_close": len(self.too_close),
            "left_out": self.left_out,
            "equilibria": self.to_dicts(),
            "families": [f.to_dict() for f in self.families],
            "rejected": [r.to_dict() for r in self.rejected],
        }


def _left_out(rejected: list[RejectedCandidate], min_distance: float) -> str:
    close = [r for r in rejected if r.code == "too_close"]
    if not close:
        return ""
    r = close[0]
    return (
        f"left out {len(close)} equilibri{'um' if len(close) == 1 else 'a'} closer than "
        f"min_distance = {min_distance:g} (the collision distance), e.g. "
        f"{DIRECTION_NAME[r.direction]} sigma={sigma_text(r.sigma)} m={r.m}: {r.reason}"
    )


def _why_empty(rejected: list[RejectedCandidate], branch: str, min_distance: float) -> str:
    if any(r.code == "too_close" for r in rejected):
        where = "any branch" if branch == "all" else "the leftmost branch"
        return f"no circling equilibrium on {where} that a run can reach: " + _left_out(
            rejected, min_distance
        )
    boundary = [r for r in rejected if r.boundary]
    text = (
        "no circling equilibrium on "
        + ("any branch" if branch == "all" else "the leftmost branch")
        + f": all {len(rejected)} candidate groups fail the strict conditions of Theorem 1 "
        "((24) counter-clockwise, (31) clockwise)"
    )
    if boundary:
        r = boundary[0]
        text += (
            f"; {len(boundary)} lie on their boundary (an orbit of infinite radius, or agents "
            f"on the agent they pursue), e.g. {DIRECTION_NAME[r.direction]} M={r.M} m={r.m}: "
            f"{r.reason}"
        )
    return text


_BRANCHES = ("leftmost", "all")


def find_equilibria(
    params: PursuitParams,
    *,
    branch: str = "leftmost",
    limit: int | None = None,
    atol: float = DEFAULT_ATOL,
    allow_coincident: bool = False,
    min_distance: float = DEFAULT_MIN_DISTANCE,
    include_coincident: bool | None = None,
) -> EquilibriumSet:
    """Circling equilibria of ``params`` with the rejected candidates and any families.

    Parameters
    ----------
    params : PursuitParams
        Must satisfy A1-A3.
    branch : {"leftmost", "all"}
        "leftmost": sigma = (1, ..., 1) only (`remark:leftbranch`), any n. "all": every
        branch of Fig. `fig:tree_1` (and the 2M = n families).
    limit : int or None
        Most equilibria (and, separately, families) to collect; needed for "all" with
        n > :data:`MAX_FULL_ENUMERATION_N`.
    atol : float
        Margin for the strict inequalities.
    allow_coincident : bool
        See :func:`evaluate_candidate`.
    min_distance : float
        Leave out an equilibrium whose rho_b or some rho_i is below this, >= 0 (default: the
        collision distance of ``simulate``). What was left out is counted in
        :attr:`EquilibriumSet.left_out` and listed with the code ``too_close`` among the
        rejected candidates.
    include_coincident : bool or None
        Alias of ``allow_coincident`` (the command line's ``--include-coincident``).

    Returns
    -------
    EquilibriumSet

    Examples
    --------
    The parameters of Figure 4 lie on the boundary (rho_b -> infinity), so there is none:

    >>> p = PursuitParams.from_common(3, lam=0.5, mu=2.0, alpha0=11 * np.pi / 12,
    ...                               alpha=7 * np.pi / 12)
    >>> res = find_equilibria(p, branch="all")
    >>> len(res), res.reason.startswith("no circling equilibrium")
    (0, True)

    With lambda = 1e-300 the orbits of Theorem 1 have rho_b of about 1e-300: the agents would
    sit on the beacon, so they are left out:

    >>> p = PursuitParams.from_common(3, lam=1e-300, mu=1.0, alpha0=0.5, alpha=0.2)
    >>> res = find_equilibria(p)
    >>> len(res), len(res.too_close), res.left_out.startswith("left out 4 equilibria")
    (0, 4, True)
    >>> len(find_equilibria(p, min_distance=0.0))
    4
    """
    choice("branch", branch, _BRANCHES)
    allow_coincident = coincident_choice(allow_coincident, include_coincident)
    ctx = equilibrium_context(params)
    limit = integer("limit", limit, 0, or_none=True)
    floor = real("min_distance", min_distance, at_least=0.0)
    Ms = full_range(ctx, limit) if branch == "all" else range(ctx.n, ctx.n - 1, -1)
    equilibria: list[Equilibrium] = []
    rejected: list[RejectedCandidate] = []
    complete = True
    for item in _candidates(ctx, Ms, atol, allow_coincident, floor):
        if isinstance(item, Equilibrium):
            if limit is not None and len(equilibria) >= limit:
                complete = False
                break
            equilibria.append(item)
        else:
            rejected.append(item)
    families: tuple[EquilibriumFamily, ...] = ()
    if branch == "all" and ctx.n % 2 == 0:
        fams = list(
            equilibrium_families(params, limit=None if limit is None else limit + 1, atol=atol)
        )
        if limit is not None and len(fams) > limit:
            fams, complete = fams[:limit], False
        families = tuple(fams)
        m_fam = family_m(ctx, atol)
        if m_fam is not None and not families:
            rejected.append(
                RejectedCandidate(
                    0,
                    None,
                    ctx.n // 2,
                    m_fam,
                    None,
                    "family_empty",
                    f"2M - n = 0 and sum alpha_i = {ctx.total:.6g} is a multiple of pi, but for "
                    "no sign pattern does any alpha* meet the strict conditions",
                )
            )
        if m_fam is None:
            rejected.append(
                RejectedCandidate(
                    0,
                    None,
                    ctx.n // 2,
                    None,
                    None,
                    "no_closure",
                    f"2M - n = 0 and sum alpha_i = {ctx.total:.6g} is not a multiple of pi: "
                    "equation (30) has no solution",
                )
            )
    reason = ""
    if not equilibria and not families:
        reason = _why_empty(rejected, branch, floor)
    return EquilibriumSet(
        tuple(equilibria),
        tuple(rejected),
        families,
        branch,
        complete,
        reason,
        floor,
        _left_out(rejected, floor),
    )
