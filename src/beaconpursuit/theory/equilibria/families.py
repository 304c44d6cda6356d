r"""The continua of circling equilibria with 2M - n = 0 (remark after `prop:existenceProp`).

Private: import these names from :mod:`beaconpursuit.theory.equilibria`. For even n and M = n/2
the closure `cond_on_alpha_star` fixes no alpha*; when sum alpha_i is a multiple of pi every
alpha* on an open arc where the strict conditions hold gives an equilibrium
(:class:`EquilibriumFamily`, :func:`equilibrium_families`), otherwise there is none.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Iterator
from typing import Any

import numpy as np

from ..._types import FloatArray, wrap_angle
from ...checks import integer
from ...errors import InvalidParameterError
from ...params import PursuitParams
from .existence import (
    DEFAULT_ATOL,
    DIRECTION_NAME,
    TWO_PI,
    Context,
    Equilibrium,
    assess,
    equilibrium_context,
    full_range,
    orbit_radius_margin,
    sigma_text,
)


def _arcs(ctx: Context, sigma: FloatArray, s: int) -> list[tuple[float, float]]:
    """Open arcs of alpha* where the strict conditions hold for direction s (2M = n)."""
    cuts = [-c for c in sigma * ctx.alpha] + [math.pi - c for c in sigma * ctx.alpha]
    v = -s * ctx.lam * math.cos(ctx.alpha0) / (1.0 - ctx.lam)  # radius margin 0 <=> sin a = v
    if abs(v) <= 1.0:
        cuts += [math.asin(v), math.pi - math.asin(v)]
    pts = np.unique(wrap_angle(np.array(cuts)))
    ends = np.append(pts[1:], pts[0] + TWO_PI)
    arcs = []
    for lo, hi in zip(pts, ends, strict=True):
        mid = 0.5 * (lo + hi)
        if orbit_radius_margin(ctx, mid, s) > 0 and (s * np.sin(mid + sigma * ctx.alpha) > 0).all():
            arcs.append((float(lo), float(hi)))
    return arcs


@dataclasses.dataclass(frozen=True, eq=False)
class EquilibriumFamily:
    """A continuum of circling equilibria for 2M = n (remark after Theorem `prop:existenceProp`).

    With n even, M = n/2 and sum alpha_i = k pi, `cond_on_alpha_star` holds for every alpha*:
    each alpha* in an open arc of :attr:`arcs` gives an equilibrium. (sigma, alpha*) and
    (-sigma, pi - alpha*) are the same, so sigma_0 = +1 here.

    Attributes
    ----------
    params : PursuitParams
    sigma : tuple of int, shape (n,)
    m : int
        n/2 + k, since sum kappa_i = (n/2 + k) pi for every member.
    arcs : tuple of (float, float, int)
        (lo, hi, direction): alpha* in the open interval (lo, hi) (radians, lo in [-pi, pi),
        hi <= lo + 2 pi) gives an equilibrium of that direction.
    atol : float
    """

    params: PursuitParams
    sigma: tuple[int, ...]
    m: int
    arcs: tuple[tuple[float, float, int], ...]
    atol: float = DEFAULT_ATOL

    @property
    def M(self) -> int:
        """n / 2."""
        return self.sigma.count(1)

    def direction_at(self, alpha_star: float) -> int:
        """Direction of the member at ``alpha_star``, or 0 if there is none."""
        for lo, hi, s in self.arcs:
            if 0.0 < (alpha_star - lo) % TWO_PI < hi - lo:
                return s
        return 0

    def member(self, alpha_star: float) -> Equilibrium:
        """The member at ``alpha_star`` (radians).

        Raises
        ------
        InvalidParameterError
            If no equilibrium has this alpha* (the reason names the failing condition).
        """
        ctx = equilibrium_context(self.params)
        a = float(alpha_star)
        dirs = [self.direction_at(a)] if self.direction_at(a) else [1, -1]
        results = [
            assess(ctx, self.sigma, self.M, self.m, a, s, self.atol, False, True) for s in dirs
        ]
        for r in results:
            if isinstance(r, Equilibrium):
                return r
        raise InvalidParameterError(
            f"`alpha_star` = {a:.6g} gives no member of the family sigma={sigma_text(self.sigma)}: "
            + "; ".join(f"{DIRECTION_NAME[r.direction]}: {r.reason}" for r in results)
        )

    def members(self, per_arc: int = 3) -> tuple[Equilibrium, ...]:
        """``per_arc`` members evenly spaced inside each arc (coincident ones skipped)."""
        out = []
        for lo, hi, _ in self.arcs:
            for j in range(per_arc):
                try:
                    out.append(self.member(lo + (j + 1) * (hi - lo) / (per_arc + 1)))
                except InvalidParameterError:
                    continue
        return tuple(out)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "sigma": list(self.sigma),
            "M": self.M,
            "m": self.m,
            "arcs": [[lo, hi, s] for lo, hi, s in self.arcs],
        }


def family_m(ctx: Context, atol: float) -> int | None:
    k = round(ctx.total / math.pi)
    return ctx.n // 2 + k if abs(ctx.total - k * math.pi) <= atol else None


def equilibrium_families(
    params: PursuitParams, *, limit: int | None = None, atol: float = DEFAULT_ATOL
) -> Iterator[EquilibriumFamily]:
    """The continua of equilibria with 2M - n = 0 (even n, sum alpha_i a multiple of pi).

    Yields one :class:`EquilibriumFamily` per sign pattern with M = n/2 and sigma_0 = +1 whose
    arcs are not empty; nothing for odd n or when sum alpha_i is not a multiple of pi.

    Parameters
    ----------
    params : PursuitParams
        Must satisfy A1-A3.
    limit : int or None
        Stop after this many. Required for n > :data:`MAX_FULL_ENUMERATION_N`.
    atol : float

    Examples
    --------
    >>> p = PursuitParams.from_common(2, lam=0.5, mu=1.0, alpha0=0.0, alpha=[0.3, -0.3])
    >>> fam = next(equilibrium_families(p))
    >>> fam.sigma, fam.m, len(fam.arcs)
    ((1, -1), 1, 2)
    """
    ctx = equilibrium_context(params)
    limit = integer("limit", limit, 0, or_none=True)
    full_range(ctx, limit)
    m = family_m(ctx, atol)
    if ctx.n % 2 or m is None:
        return
    count = 0
    half = ctx.n // 2
    for rest in itertools.combinations(range(1, ctx.n), half - 1):
        if limit is not None and count >= limit:
            return
        sig = np.full(ctx.n, -1)
        sig[[0, *rest]] = 1
        sigma = tuple(int(v) for v in sig)
        arcs = [(lo, hi, s) for s in (1, -1) for lo, hi in _arcs(ctx, sig.astype(float), s)]
        if arcs:
            count += 1
            yield EquilibriumFamily(params, sigma, m, tuple(sorted(arcs)), atol)
