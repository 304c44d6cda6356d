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
import numbers
from collections.abc import Iterator
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from .._types import KAPPA, KAPPA_B, RHO, RHO_B, FloatArray, wrap_angle
from ..errors import BeaconPursuitError, InvalidParameterError
from ..params import PursuitParams
from ..system.shape import shape_from_state

__all__ = [
    "DEFAULT_ATOL",
    "MAX_FULL_ENUMERATION_N",
    "Equilibrium",
    "EquilibriumFamily",
    "EquilibriumMatch",
    "EquilibriumSet",
    "ExistenceCheck",
    "RejectedCandidate",
    "alpha_star",
    "equilibrium_families",
    "equilibrium_values",
    "evaluate_candidate",
    "existence_conditions",
    "find_equilibria",
    "identify_equilibrium",
    "iter_equilibria",
    "leftmost_equilibria",
    "m_period",
]

#: Margin for the strict inequalities: a value within DEFAULT_ATOL of 0 is on the boundary
#: (rho_i = 0, rho_ib -> infinity, agents coincide), not an equilibrium. The margins compared
#: are dimensionless: rho_i / (2 rho_b), lambda / (mu rho_b), angle gaps about the beacon.
DEFAULT_ATOL = 1e-9

#: Largest n for which ``branch="all"`` runs without a ``limit`` (2^(n-1) sign patterns).
MAX_FULL_ENUMERATION_N = 20

_TWO_PI = 2.0 * math.pi
_DIRECTION_NAME = {1: "ccw", -1: "cw", 0: "none"}
_BOUNDARY_CODES = frozenset({"rho_b_infinite", "rho_zero", "coincident"})


class _Ctx(NamedTuple):
    n: int
    lam: float
    mu: float
    alpha0: float
    nu: float
    alpha: FloatArray
    total: float  # sum of alpha_i


def _context(params: PursuitParams) -> _Ctx:
    if not isinstance(params, PursuitParams):
        raise InvalidParameterError(f"`params` must be a PursuitParams, got {type(params)!r}")
    failed = [
        name
        for name, ok in (
            ("A1 (common speed)", params.satisfies_a1()),
            ("A2 (mu_i = mu_i^b = mu)", params.satisfies_a2()),
            ("A3 (common alpha_0)", params.satisfies_a3()),
        )
        if not ok
    ]
    if failed:
        raise InvalidParameterError(
            "`params` must satisfy A1-A3 for Theorem prop:existenceProp; fails " + ", ".join(failed)
        )
    return _Ctx(
        params.n,
        params.lam,
        params.mu_common,
        params.alpha0,
        params.speed_common,
        np.asarray(params.alpha, dtype=float),
        float(np.sum(params.alpha)),
    )


def _as_sigma(sigma: Any, n: int) -> tuple[int, ...]:
    try:
        values = tuple(sigma)
    except TypeError:
        raise InvalidParameterError(
            f"`sigma` must be a sequence of {n} entries in {{-1, 1}}, got {sigma!r}"
        ) from None
    if len(values) != n or any(
        isinstance(v, bool) or not isinstance(v, numbers.Real) or v not in (-1, 1) for v in values
    ):
        raise InvalidParameterError(
            f"`sigma` must be a sequence of {n} entries in {{-1, 1}}, got {sigma!r}"
        )
    return tuple(int(v) for v in values)


def _as_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InvalidParameterError(f"`{name}` must be an integer, got {value!r}")
    return int(value)


def _as_direction(value: Any) -> int:
    if isinstance(value, bool) or value not in (1, -1):
        raise InvalidParameterError(
            f"`direction` must be +1 (counter-clockwise) or -1 (clockwise), got {value!r}"
        )
    return int(value)


def _sigma_str(sigma: tuple[int, ...] | None) -> str:
    return "-" if sigma is None else "(" + ",".join("+" if s > 0 else "-" for s in sigma) + ")"


def m_period(n: int, M: int) -> int:
    """Period of m: (sigma, m) and (sigma, m + 2|2M - n|) name the same equilibrium.

    Shifting m by |2M - n| moves alpha* by pi, which turns the equilibrium into its
    reversed-heading twin of the other direction; shifting by 2|2M - n| moves alpha* by 2 pi.

    Examples
    --------
    >>> m_period(10, 10), m_period(3, 2)
    (20, 2)
    """
    q = 2 * M - n
    if q == 0:
        raise InvalidParameterError(
            f"`M` = n/2 = {M} gives 2M - n = 0 (Prop_4_cond_on_M fails): m does not fix alpha*"
        )
    return 2 * abs(q)


def _alpha_star(ctx: _Ctx, M: int, m: int) -> float:
    return ((m + M - ctx.n) * math.pi - ctx.total) / (2 * M - ctx.n)


def alpha_star(params: PursuitParams, sigma: npt.ArrayLike, m: int) -> float:
    r"""The bearing offset alpha* of a branch, `alpha_star_soln`.

    .. math:: \alpha^* = \frac{m + M - n}{2M - n}\pi - \sum_{i=1}^n \frac{\alpha_i}{2M - n}

    Parameters
    ----------
    params : PursuitParams
        Must satisfy A1-A3.
    sigma : sequence of int, shape (n,)
        Branch signs in {-1, 1}; M is the number of +1 entries.
    m : int
        The integer of `Closure_Bye_Product_1`.

    Returns
    -------
    float
        alpha* in radians (not wrapped).

    Raises
    ------
    InvalidParameterError
        If A1-A3 fail, sigma is malformed, or 2M - n = 0 (`Prop_4_cond_on_M`).

    Examples
    --------
    On the leftmost branch with a common alpha, alpha* = m pi / n - alpha
    (`alpha_soln_special_case`):

    >>> p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.0, alpha=0.1)
    >>> round(alpha_star(p, (1, 1, 1, 1), 1), 12) == round(np.pi / 4 - 0.1, 12)
    True
    """
    ctx = _context(params)
    sig = _as_sigma(sigma, ctx.n)
    M = sig.count(1)
    m_period(ctx.n, M)  # raises for 2M - n = 0
    return _alpha_star(ctx, M, _as_int("m", m))


def _kappa(ctx: _Ctx, sigma: FloatArray, a: float) -> FloatArray:
    # kappa_i = pi (1 - sigma_i) / 2 + alpha_i + sigma_i alpha*, unwrapped (sum = m pi).
    return 0.5 * math.pi * (1.0 - sigma) + ctx.alpha + sigma * a


def _radius_margin(ctx: _Ctx, a: float, s: int) -> float:
    # Denominator of eq_rho_ib_equidistant over mu: positive_1.
    return ctx.lam * math.cos(ctx.alpha0) + s * (1.0 - ctx.lam) * math.sin(a)


def equilibrium_values(
    params: PursuitParams, sigma: npt.ArrayLike, m: int, *, direction: int = 1
) -> tuple[FloatArray, float, FloatArray]:
    r"""The equilibrium values `eqn:equilibriumValuesFromTheorem`, unchecked.

    .. math::
        \kappa_i = \tfrac{\pi}{2}(1-\sigma_i) + \sigma_i\alpha^* + \alpha_i, \quad
        \rho_{ib} = \frac{\lambda}{\mu\lambda\cos\alpha_0
            + \mu(1-\lambda)\sin\kappa_{ib}\sin\alpha^*}, \quad
        \rho_i = 2\rho_{ib}\sin\kappa_{ib}\sin\kappa_i

    with sin kappa_ib = ``direction``. For a clockwise equilibrium use its own m (where `CoNd__2`
    holds), not the m_hat = m + 2M - n at which `Proposition_4` holds (``docs/errata.md``).
    No sign is checked: see :func:`existence_conditions` and :func:`evaluate_candidate`.

    Parameters
    ----------
    params : PursuitParams
    sigma : sequence of int, shape (n,)
    m : int
    direction : {1, -1}
        +1 counter-clockwise (kappa_ib = pi/2), -1 clockwise (kappa_ib = -pi/2).

    Returns
    -------
    kappa : ndarray, shape (n,)
        Unwrapped, summing to m pi.
    rho_b : float
    rho : ndarray, shape (n,)

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=0.0)
    >>> kappa, rho_b, rho = equilibrium_values(p, (1, 1, 1), 1)
    >>> np.allclose(kappa, np.pi / 3), np.allclose(rho, 2 * rho_b * np.sin(np.pi / 3))
    (True, True)
    """
    ctx = _context(params)
    sig = _as_sigma(sigma, ctx.n)
    s = _as_direction(direction)
    a = alpha_star(params, sig, m)
    kappa = _kappa(ctx, np.array(sig, dtype=float), a)
    rho_b = ctx.lam / (ctx.mu * _radius_margin(ctx, a, s))
    return kappa, rho_b, 2.0 * s * rho_b * np.sin(kappa)


# -- result objects ----------------------------------------------------------------------------


def _readonly(a: npt.ArrayLike) -> FloatArray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class ExistenceCheck:
    """The strict conditions of `Proposition_4` (s = +1) or `CoNd__2` (s = -1) for one (sigma, m).

    Attributes
    ----------
    direction : int
        s = sin kappa_ib, +1 or -1.
    sigma : tuple of int, shape (n,)
    m, M : int
    alpha_star : float
        `alpha_star_soln`, radians.
    radius_margin : float
        positive_1: lambda cos alpha_0 + s (1 - lambda) sin alpha* (= lambda / (mu rho_b)).
    spacing_margin : ndarray, shape (n,)
        positive_2: s sin(alpha* + sigma_i alpha_i) (= rho_i / (2 rho_b)).
    holds : bool
        Every margin exceeds ``atol``.
    code, reason : str
        Why not ("" when it holds). Codes: ``rho_b_negative``, ``rho_negative`` (a strict
        inequality fails), ``rho_b_infinite``, ``rho_zero`` (on the boundary).
    """

    direction: int
    sigma: tuple[int, ...]
    m: int
    M: int
    alpha_star: float
    radius_margin: float
    spacing_margin: FloatArray
    holds: bool
    code: str
    reason: str


def _check(ctx: _Ctx, sigma: FloatArray, M: int, m: int, a: float, s: int, atol: float):
    radius = _radius_margin(ctx, a, s)
    spacing = s * np.sin(a + sigma * ctx.alpha)
    failures: list[tuple[str, str]] = []
    tag = "positive_1" if s > 0 else "CoNd__2 (first)"
    if radius < -atol:
        failures.append(
            (
                "rho_b_negative",
                f"{tag}: lam cos(alpha_0) + s(1-lam) sin(alpha*) = {radius:.6g} < 0 (rho_b < 0)",
            )
        )
    elif radius <= atol:
        failures.append(
            (
                "rho_b_infinite",
                f"{tag}: lam cos(alpha_0) + s(1-lam) sin(alpha*) = "
                f"{radius:.3g}, zero within atol (rho_b -> infinity)",
            )
        )
    neg = np.flatnonzero(spacing < -atol)
    zero = np.flatnonzero(np.abs(spacing) <= atol)
    tag = "positive_2" if s > 0 else "CoNd__2 (second)"
    if neg.size:
        failures.append(
            (
                "rho_negative",
                f"{tag}: s sin(alpha* + sigma_i alpha_i) < 0 (rho_i < 0) for agents {neg.tolist()}",
            )
        )
    if zero.size:
        pairs = ", ".join(f"{i}-{(i + 1) % ctx.n}" for i in zero)
        failures.append(
            (
                "rho_zero",
                f"{tag}: s sin(alpha* + sigma_i alpha_i) = 0: agents {pairs} coincide (rho_i = 0)",
            )
        )
    order = ("rho_b_negative", "rho_negative", "rho_b_infinite", "rho_zero")
    code = min((c for c, _ in failures), key=order.index, default="")
    reason = "; ".join(r for _, r in failures)
    return radius, spacing, code, reason


def existence_conditions(
    params: PursuitParams,
    sigma: npt.ArrayLike,
    m: int,
    *,
    direction: int = 1,
    atol: float = DEFAULT_ATOL,
) -> ExistenceCheck:
    r"""Check `Prop_4_cond_on_M` and the strict inequalities `Proposition_4` / `CoNd__2`.

    .. math::
        \lambda\cos\alpha_0 + s(1-\lambda)\sin\alpha^* > 0, \qquad
        s\sin(\alpha^* + \sigma_i\alpha_i) > 0, \quad i = 1, \dots, n,

    with s = +1 (`Proposition_4`, counter-clockwise) or s = -1 (`CoNd__2`, clockwise), read off
    `positive_1` and `positive_2`. A margin within ``atol`` of 0 is a boundary point, not an
    equilibrium.

    Parameters
    ----------
    params : PursuitParams
        Must satisfy A1-A3.
    sigma : sequence of int, shape (n,)
    m : int
    direction : {1, -1}
    atol : float
        Margin for the strict inequalities.

    Returns
    -------
    ExistenceCheck

    Raises
    ------
    InvalidParameterError
        If A1-A3 fail, or 2M - n = 0 (use :func:`equilibrium_families`).

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=0.0)
    >>> existence_conditions(p, (1, 1, 1), 1).holds
    True
    >>> existence_conditions(p, (1, 1, 1), 3).code
    'rho_zero'
    """
    ctx = _context(params)
    sig = _as_sigma(sigma, ctx.n)
    s = _as_direction(direction)
    a = alpha_star(params, sig, m)
    M = sig.count(1)
    radius, spacing, code, reason = _check(ctx, np.array(sig, float), M, int(m), a, s, atol)
    return ExistenceCheck(s, sig, int(m), M, a, radius, _readonly(spacing), not code, code, reason)


@dataclasses.dataclass(frozen=True, eq=False)
class Equilibrium:
    """One circling equilibrium, named by (direction, sigma, m).

    Attributes
    ----------
    direction : int
        +1 counter-clockwise (kappa_ib = pi/2), -1 clockwise (kappa_ib = -pi/2).
    sigma : tuple of int, shape (n,)
        Canonical branch signs (2M - n > 0, or 2M = n for a family member).
    m : int
        Canonical m, in [0, 2|2M - n|) (`Closure_Bye_Product_1`).
    M : int
        Number of +1 in sigma.
    alpha_star : float
        `alpha_star_soln` (radians), so that kappa_i - alpha_i is alpha* or pi - alpha*.
    shape : ndarray, shape (n, 5)
        (rho, kappa, theta, rho_b, kappa_b), angles wrapped to [-pi, pi).
    rho_b : float
        Orbit radius (every agent's distance to the beacon).
    rho : ndarray, shape (n,)
        Distances rho_i from agent i to agent i+1.
    angular_speed : float
        Signed angular speed of the orbit about the beacon, counter-clockwise positive:
        direction * nu / rho_b.
    in_family : bool
        True for a member of a continuum (2M = n, see :class:`EquilibriumFamily`).
    """

    direction: int
    sigma: tuple[int, ...]
    m: int
    M: int
    alpha_star: float
    shape: FloatArray
    rho_b: float
    rho: FloatArray
    angular_speed: float
    in_family: bool = False

    @property
    def n(self) -> int:
        """Number of agents."""
        return len(self.sigma)

    @property
    def kappa(self) -> FloatArray:
        """Bearing angles kappa_i, shape (n,), wrapped to [-pi, pi)."""
        return self.shape[:, KAPPA]

    @property
    def key(self) -> tuple[int, tuple[int, ...], int]:
        """(direction, sigma, m): the name of this equilibrium."""
        return (self.direction, self.sigma, self.m)

    @property
    def label(self) -> str:
        """A short printable name, e.g. ``ccw sigma=(+,+,+) m=1``."""
        return f"{_DIRECTION_NAME[self.direction]} sigma={_sigma_str(self.sigma)} m={self.m}"

    def positions_angles(self, phase: float = 0.0) -> FloatArray:
        """Angles phi_i of the agents about the beacon, shape (n,), agent 0 at ``phase``.

        phi_{i+1} = phi_i + 2 kappa_i: the chord from agent i to i+1 makes the angle kappa_i
        with the tangent heading.
        """
        steps = 2.0 * self.kappa[:-1]
        return wrap_angle(phase + np.concatenate([[0.0], np.cumsum(steps)]))

    def place(self, beacon: npt.ArrayLike = (0.0, 0.0), phase: float = 0.0) -> FloatArray:
        """A physical state on this equilibrium.

        Parameters
        ----------
        beacon : array_like, shape (2,)
            Beacon position (pass ``params.beacon`` to simulate with those parameters).
        phase : float
            Angle of agent 0 about the beacon (radians).

        Returns
        -------
        ndarray, shape (n, 3)
            (x, y, heading): agents on the circle of radius rho_b, heading tangentially
            (phi_i + direction pi/2).

        Examples
        --------
        >>> p = PursuitParams.from_common(2, lam=0.5, mu=1.0, alpha0=0.0, alpha=0.0)
        >>> eq = leftmost_equilibria(p)[0]
        >>> (np.round(eq.place(), 6) + 0.0).tolist()
        [[0.5, 0.0, 1.570796], [-0.5, 0.0, -1.570796]]
        """
        b = np.asarray(beacon, dtype=float)
        if b.shape != (2,) or not np.isfinite(b).all():
            raise InvalidParameterError(f"`beacon` must be a finite point (x, y), got {beacon!r}")
        phi = self.positions_angles(float(phase))
        xy = b + self.rho_b * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
        heading = wrap_angle(phi + self.direction * 0.5 * math.pi)
        return np.concatenate([xy, heading[:, None]], axis=-1)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: direction, sigma, m, M, alpha_star, rho_b, rho, kappa, angular_speed."""
        return {
            "direction": self.direction,
            "sigma": list(self.sigma),
            "m": self.m,
            "M": self.M,
            "alpha_star": float(self.alpha_star),
            "rho_b": float(self.rho_b),
            "rho": [float(v) for v in self.rho],
            "kappa": [float(v) for v in self.kappa],
            "angular_speed": float(self.angular_speed),
            "in_family": self.in_family,
        }


@dataclasses.dataclass(frozen=True)
class RejectedCandidate:
    """A candidate (direction, sigma, m) that is not an equilibrium, and why.

    ``sigma`` is None when the record covers every sign pattern with this (M, m, direction);
    ``direction`` is 0 when both directions fail; ``m``/``alpha_star`` are None for a record
    about 2M = n. ``boundary`` is True when the candidate fails only by equality (rho_i = 0,
    rho_b -> infinity, or two agents at one point): the limit of equilibria, never one.
    """

    direction: int
    sigma: tuple[int, ...] | None
    M: int
    m: int | None
    alpha_star: float | None
    code: str
    reason: str

    @property
    def boundary(self) -> bool:
        """True when the candidate lies on the boundary of the existence conditions."""
        return self.code in _BOUNDARY_CODES

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        out = dataclasses.asdict(self)
        out["sigma"] = None if self.sigma is None else list(self.sigma)
        out["boundary"] = self.boundary
        return out


def _coincident_pair(kappa: FloatArray, atol: float) -> tuple[int, int] | None:
    """Two agents at (nearly) one point of the orbit, by their angles about the beacon."""
    phi = np.mod(np.concatenate([[0.0], np.cumsum(2.0 * kappa[:-1])]), _TWO_PI)
    order = np.argsort(phi)
    gaps = np.diff(np.concatenate([phi[order], [phi[order[0]] + _TWO_PI]]))
    k = int(np.argmin(gaps))
    # gap in radians ~ chord / rho_b: the dimensionless distance between the two agents.
    if gaps[k] <= atol:
        i, j = sorted((int(order[k]), int(order[(k + 1) % len(order)])))
        return i, j
    return None


def _make(ctx: _Ctx, sigma: tuple[int, ...], M: int, m: int, a: float, s: int, family=False):
    kappa = _kappa(ctx, np.array(sigma, dtype=float), a)
    rho_b = ctx.lam / (ctx.mu * _radius_margin(ctx, a, s))
    rho = 2.0 * s * rho_b * np.sin(kappa)
    n = ctx.n
    shape = np.empty((n, 5))
    shape[:, RHO] = rho
    shape[:, KAPPA] = wrap_angle(kappa)
    shape[:, 2] = wrap_angle(math.pi - np.roll(kappa, 1))  # theta_{i+1} = pi - kappa_i
    shape[:, RHO_B] = rho_b
    shape[:, KAPPA_B] = wrap_angle(s * 0.5 * math.pi)
    return Equilibrium(
        direction=s,
        sigma=sigma,
        m=m,
        M=M,
        alpha_star=float(a),
        shape=_readonly(shape),
        rho_b=float(rho_b),
        rho=_readonly(rho),
        angular_speed=s * ctx.nu / rho_b,
        in_family=family,
    )


def _canonical(ctx: _Ctx, sigma: tuple[int, ...], m: int, atol: float):
    """Canonical (sigma, M, m, alpha*) naming the same shape (module docstring)."""
    n = ctx.n
    M = sigma.count(1)
    if n > 2 * M:  # (sigma, m) ~ (-sigma, m): alpha* -> pi - alpha*
        sigma = tuple(-v for v in sigma)
        M = n - M
    m = m % m_period(n, M)
    a = _alpha_star(ctx, M, m)
    if n > M and abs(math.cos(a)) <= atol:
        # kappa_i - alpha_i = alpha* = pi - alpha* for every agent: the leftmost branch's shape.
        m = round((n * a + ctx.total) / math.pi) % (2 * n)
        sigma, M = (1,) * n, n
        a = _alpha_star(ctx, M, m)
    return sigma, M, m, a


def _assess(ctx, sigma, M, m, a, s, atol, allow_coincident, family=False):
    """Equilibrium or RejectedCandidate for one fully named candidate."""
    _, _, code, reason = _check(ctx, np.array(sigma, float), M, m, a, s, atol)
    if not code:
        eq = _make(ctx, sigma, M, m, a, s, family)
        pair = None if allow_coincident else _coincident_pair(eq.shape[:, KAPPA], atol)
        if pair is None:
            return eq
        code = "coincident"
        reason = (
            f"agents {pair[0]} and {pair[1]} sit at one point of the orbit (a collision; "
            "the shape dynamics, blind to non-neighbours, still have a fixed point there)"
        )
    return RejectedCandidate(s, sigma, M, m, a, code, reason)


def evaluate_candidate(
    params: PursuitParams,
    sigma: npt.ArrayLike,
    m: int,
    *,
    direction: int | None = None,
    atol: float = DEFAULT_ATOL,
    allow_coincident: bool = False,
) -> Equilibrium | RejectedCandidate:
    """The equilibrium named (direction, sigma, m), or the reason it does not exist.

    The name is canonicalised first (flip sigma so that 2M - n > 0, reduce m modulo
    :func:`m_period`, leftmost branch when cos alpha* = 0), so the result carries the name
    under which :func:`iter_equilibria` lists it.

    Parameters
    ----------
    params : PursuitParams
        Must satisfy A1-A3.
    sigma : sequence of int, shape (n,)
        With 2M - n != 0 (for 2M = n see :func:`equilibrium_families`).
    m : int
    direction : {1, -1} or None
        None tries both (at most one can hold for a given (sigma, m)).
    atol : float
        Margin for the strict inequalities.
    allow_coincident : bool
        Accept an orbit on which two non-neighbouring agents share a point (a collision in the
        plane, though the shape dynamics have a fixed point there).

    Returns
    -------
    Equilibrium or RejectedCandidate

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=0.0)
    >>> evaluate_candidate(p, (1, 1, 1), 4).label
    'cw sigma=(+,+,+) m=4'
    >>> evaluate_candidate(p, (-1, -1, -1), 1).label  # the same as (+,+,+), m = 1
    'ccw sigma=(+,+,+) m=1'
    """
    ctx = _context(params)
    sig = _as_sigma(sigma, ctx.n)
    m = _as_int("m", m)
    sig, M, m, a = _canonical(ctx, sig, m, atol)
    dirs = (1, -1) if direction is None else (_as_direction(direction),)
    results = [_assess(ctx, sig, M, m, a, s, atol, allow_coincident) for s in dirs]
    for r in results:
        if isinstance(r, Equilibrium):
            return r
    if len(results) == 1:
        return results[0]
    near = [r for r in results if isinstance(r, RejectedCandidate) and r.boundary]
    code = near[0].code if near else results[0].code
    reason = "; ".join(f"{_DIRECTION_NAME[r.direction]}: {r.reason}" for r in results)
    return RejectedCandidate(0, sig, M, m, a, code, reason)


# -- enumeration -------------------------------------------------------------------------------


def _pick(plus: np.ndarray, free: np.ndarray, M: int, n: int) -> tuple[int, ...] | None:
    need = M - int(plus.sum())
    idx = np.flatnonzero(free)
    if not 0 <= need <= idx.size:
        return None
    sig = np.where(plus, 1, -1)
    sig[idx[:need]] = 1
    return tuple(int(v) for v in sig)


def _group(ctx: _Ctx, M: int, m: int, s: int, atol: float, allow_coincident: bool):
    """Every canonical equilibrium with this (M, m, direction), then rejections, lazily.

    With alpha* fixed by (M, m), agent i may take sigma_i = +1 iff s sin(alpha* + alpha_i) > 0
    and -1 iff s sin(alpha* - alpha_i) > 0, so the admissible sign patterns are those with
    exactly M plus signs among the per-agent choices: no scan over 2^n patterns.
    """
    n = ctx.n
    a = _alpha_star(ctx, M, m)
    leftmost = (1,) * n if n == M else None
    if n > M and abs(math.cos(a)) <= atol:
        return  # every pattern repeats the leftmost branch's shape (see _canonical)
    radius = _radius_margin(ctx, a, s)
    if radius <= atol:
        _, _, code, reason = _check(ctx, np.ones(n), M, m, a, s, atol)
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
            yield _assess(ctx, tuple(int(v) for v in sig), M, m, a, s, atol, allow_coincident)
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
        _, _, code, reason = _check(ctx, np.array(example or (1,) * n, float), M, m, a, s, atol)
        yield RejectedCandidate(
            s,
            example,
            M,
            m,
            a,
            "rho_zero",
            f"{n_boundary} sign pattern(s) on the boundary, e.g. sigma={_sigma_str(example)}: "
            + reason,
        )
    if not n_strict and not n_boundary:
        if leftmost is not None:
            _, _, code, reason = _check(ctx, np.ones(n), M, m, a, s, atol)
        else:
            code = "rho_negative"
            bad = np.flatnonzero(~strict_p & ~strict_m).tolist()
            reason = (
                f"positive_2: s sin(alpha* + sigma_i alpha_i) <= 0 for both signs at agents {bad}"
                if bad
                else f"positive_2 allows {int((strict_p & ~strict_m).sum())} forced and "
                f"{int((strict_p & strict_m).sum())} free plus signs, not M = {M}"
            )
        yield RejectedCandidate(s, leftmost, M, m, a, code, reason)


def _count(ok_p: np.ndarray, ok_m: np.ndarray, M: int) -> int:
    if not (ok_p | ok_m).all():
        return 0
    need = M - int((ok_p & ~ok_m).sum())
    free = int((ok_p & ok_m).sum())
    return math.comb(free, need) if 0 <= need <= free else 0


def _candidates(ctx: _Ctx, Ms: range, atol: float, allow_coincident: bool):
    for M in Ms:
        for m in range(m_period(ctx.n, M)):
            for s in (1, -1):
                yield from _group(ctx, M, m, s, atol, allow_coincident)


def _check_limit(name: str, limit: int | None) -> int | None:
    if limit is None:
        return None
    if isinstance(limit, bool) or not isinstance(limit, numbers.Integral) or limit < 0:
        raise InvalidParameterError(
            f"`{name}` must be a non-negative integer or None, got {limit!r}"
        )
    return int(limit)


def _full_range(ctx: _Ctx, limit: int | None) -> range:
    if limit is None and ctx.n > MAX_FULL_ENUMERATION_N:
        raise InvalidParameterError(
            f"full enumeration of every branch for n = {ctx.n} > {MAX_FULL_ENUMERATION_N} agents "
            f"ranges over 2^{ctx.n - 1} sign patterns; use leftmost_equilibria(params) "
            "(branch='leftmost') or pass limit=N"
        )
    return range(ctx.n, ctx.n // 2, -1)


def iter_equilibria(
    params: PursuitParams,
    *,
    limit: int | None = None,
    atol: float = DEFAULT_ATOL,
    allow_coincident: bool = False,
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
    ctx = _context(params)
    limit = _check_limit("limit", limit)
    Ms = _full_range(ctx, limit)
    if limit == 0:
        return
    count = 0
    for item in _candidates(ctx, Ms, atol, allow_coincident):
        if isinstance(item, Equilibrium):
            yield item
            count += 1
            if limit is not None and count >= limit:
                return


def leftmost_equilibria(
    params: PursuitParams, *, atol: float = DEFAULT_ATOL, allow_coincident: bool = False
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

    Returns
    -------
    tuple of Equilibrium

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=0.0)
    >>> [(eq.direction, eq.m) for eq in leftmost_equilibria(p)]
    [(1, 1), (1, 2), (-1, 4), (-1, 5)]
    """
    ctx = _context(params)
    items = _candidates(ctx, range(ctx.n, ctx.n - 1, -1), atol, allow_coincident)
    return tuple(x for x in items if isinstance(x, Equilibrium))


def _arcs(ctx: _Ctx, sigma: FloatArray, s: int) -> list[tuple[float, float]]:
    """Open arcs of alpha* where the strict conditions hold for direction s (2M = n)."""
    cuts = [-c for c in sigma * ctx.alpha] + [math.pi - c for c in sigma * ctx.alpha]
    v = -s * ctx.lam * math.cos(ctx.alpha0) / (1.0 - ctx.lam)  # radius margin 0 <=> sin a = v
    if abs(v) <= 1.0:
        cuts += [math.asin(v), math.pi - math.asin(v)]
    pts = np.unique(wrap_angle(np.array(cuts)))
    ends = np.append(pts[1:], pts[0] + _TWO_PI)
    arcs = []
    for lo, hi in zip(pts, ends, strict=True):
        mid = 0.5 * (lo + hi)
        if _radius_margin(ctx, mid, s) > 0 and (s * np.sin(mid + sigma * ctx.alpha) > 0).all():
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
            if 0.0 < (alpha_star - lo) % _TWO_PI < hi - lo:
                return s
        return 0

    def member(self, alpha_star: float) -> Equilibrium:
        """The member at ``alpha_star`` (radians).

        Raises
        ------
        InvalidParameterError
            If no equilibrium has this alpha* (the reason names the failing condition).
        """
        ctx = _context(self.params)
        a = float(alpha_star)
        dirs = [self.direction_at(a)] if self.direction_at(a) else [1, -1]
        results = [
            _assess(ctx, self.sigma, self.M, self.m, a, s, self.atol, False, True) for s in dirs
        ]
        for r in results:
            if isinstance(r, Equilibrium):
                return r
        raise InvalidParameterError(
            f"`alpha_star` = {a:.6g} gives no member of the family sigma={_sigma_str(self.sigma)}: "
            + "; ".join(f"{_DIRECTION_NAME[r.direction]}: {r.reason}" for r in results)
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


def _family_m(ctx: _Ctx, atol: float) -> int | None:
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
    ctx = _context(params)
    limit = _check_limit("limit", limit)
    _full_range(ctx, limit)
    m = _family_m(ctx, atol)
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
    """

    equilibria: tuple[Equilibrium, ...]
    rejected: tuple[RejectedCandidate, ...]
    families: tuple[EquilibriumFamily, ...]
    branch: str
    complete: bool
    reason: str

    def __len__(self) -> int:
        return len(self.equilibria)

    def __iter__(self) -> Iterator[Equilibrium]:
        return iter(self.equilibria)

    def to_dicts(self) -> list[dict[str, Any]]:
        """The equilibria in JSON-ready form (:meth:`Equilibrium.to_dict`)."""
        return [eq.to_dict() for eq in self.equilibria]

    def to_dict(self) -> dict[str, Any]:
        """Everything in JSON-ready form."""
        return {
            "branch": self.branch,
            "complete": self.complete,
            "reason": self.reason,
            "equilibria": self.to_dicts(),
            "families": [f.to_dict() for f in self.families],
            "rejected": [r.to_dict() for r in self.rejected],
        }


def _why_empty(rejected: list[RejectedCandidate], branch: str) -> str:
    boundary = [r for r in rejected if r.boundary]
    text = (
        "no circling equilibrium on "
        + ("any branch" if branch == "all" else "the leftmost branch")
        + f": all {len(rejected)} candidate groups fail the strict conditions of "
        "Proposition_4 (ccw) / CoNd__2 (cw)"
    )
    if boundary:
        r = boundary[0]
        text += (
            f"; {len(boundary)} lie on the boundary (rho_b -> infinity, rho_i = 0 or agents "
            f"coinciding), e.g. {_DIRECTION_NAME[r.direction]} M={r.M} m={r.m}: {r.reason}"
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
    """
    if branch not in _BRANCHES:
        raise InvalidParameterError(f"`branch` must be one of {_BRANCHES}, got {branch!r}")
    ctx = _context(params)
    limit = _check_limit("limit", limit)
    Ms = _full_range(ctx, limit) if branch == "all" else range(ctx.n, ctx.n - 1, -1)
    equilibria: list[Equilibrium] = []
    rejected: list[RejectedCandidate] = []
    complete = True
    for item in _candidates(ctx, Ms, atol, allow_coincident):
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
        m_fam = _family_m(ctx, atol)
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
                    "cond_on_alpha_star has no solution",
                )
            )
    reason = ""
    if not equilibria and not families:
        reason = _why_empty(rejected, branch)
    return EquilibriumSet(tuple(equilibria), tuple(rejected), families, branch, complete, reason)


# -- which equilibrium is this state? ------------------------------------------------------------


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

    Returns
    -------
    EquilibriumMatch

    Examples
    --------
    >>> p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.3, alpha=[0.1, 0.2, 0.0, 0.3])
    >>> eq = leftmost_equilibria(p)[0]
    >>> match = identify_equilibrium(eq.place(p.beacon, phase=1.0), p)
    >>> match.matched, match.equilibrium.key == eq.key
    (True, True)
    """
    ctx = _context(params)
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
            m_fam = _family_m(ctx, atol)
            if sigma[0] < 0:  # the family's name has sigma_0 = +1: (sigma, a) ~ (-sigma, pi - a)
                sigma, a_est = tuple(-v for v in sigma), math.pi - a_est
            if m_fam is not None:
                tried[(sigma, "family")] = _assess(
                    ctx, sigma, M, m_fam, a_est, s, atol, allow_coincident, True
                )
            continue
        m0 = round(((2 * M - n) * a_est + ctx.total) / math.pi) - M + n
        for m in (m0, m0 - 1, m0 + 1):
            csig, cM, cm, a = _canonical(ctx, sigma, m, atol)
            if (csig, cm) not in tried:
                tried[(csig, cm)] = _assess(ctx, csig, cM, cm, a, s, atol, allow_coincident)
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
    reason = "" if ok else f"nearest equilibrium {best.label} is {dist:.3g} away (> tol={tol:g})"
    return EquilibriumMatch(ok, best, dist, tol, reason)
