r"""The core of Theorem `prop:existenceProp`: one (direction, sigma, m), its values and checks.

Private: import these names from :mod:`beaconpursuit.theory.equilibria`, whose docstring states
the theorem and the canonical naming used here. This module holds what concerns one candidate:
the A1-A3 context and the argument checks, the period of m (:func:`m_period`), the bearing
offset (:func:`alpha_star`, `alpha_star_soln`), the values of
`eqn:equilibriumValuesFromTheorem` (:func:`equilibrium_values`), the strict conditions of
`Proposition_4` / `CoNd__2` (:class:`ExistenceCheck`, :func:`existence_conditions`), and the
result objects :class:`Equilibrium` and :class:`RejectedCandidate` with
:func:`evaluate_candidate`, which names a candidate canonically and builds one or the other.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from ..._types import KAPPA, KAPPA_B, RHO, RHO_B, FloatArray, wrap_angle
from ...checks import instance, integer, point, readonly, real
from ...errors import InvalidParameterError, show_value
from ...params import PursuitParams
from ..assumptions import open_lambda

#: Margin for the strict inequalities: a value within DEFAULT_ATOL of 0 is on the boundary
#: (rho_i = 0, rho_ib -> infinity, agents coincide), not an equilibrium. The margins compared
#: are dimensionless: rho_i / (2 rho_b), lambda / (mu rho_b), angle gaps about the beacon.
DEFAULT_ATOL = 1e-9

#: Smallest distance an equilibrium may have between an agent and the beacon (rho_b) or its
#: successor (rho_i): the collision distance of ``simulate`` (its ``collision_distance``
#: default). A run started closer stops at once with a collision, so the listing functions leave
#: such a candidate out (code ``too_close``) unless they are given ``min_distance=0``.
DEFAULT_MIN_DISTANCE = 1e-3

#: Largest n for which ``branch="all"`` runs without a ``limit`` (2^(n-1) sign patterns).
MAX_FULL_ENUMERATION_N = 20

TWO_PI = 2.0 * math.pi
DIRECTION_NAME = {1: "ccw", -1: "cw", 0: "none"}
_BOUNDARY_CODES = frozenset({"rho_b_infinite", "rho_zero", "coincident"})


class Context(NamedTuple):
    n: int
    lam: float
    mu: float
    alpha0: float
    nu: float
    alpha: FloatArray
    total: float  # sum of alpha_i


def equilibrium_context(params: PursuitParams) -> Context:
    instance("params", params, PursuitParams)
    open_lambda("Theorem 1", params.lam)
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
            "`params` must satisfy A1-A3 for Theorem 1; fails " + ", ".join(failed)
        )
    return Context(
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
            f"`sigma` must be a sequence of {n} entries in {{-1, 1}}, got {show_value(sigma)}"
        ) from None
    if len(values) != n or any(
        isinstance(v, bool) or not isinstance(v, numbers.Real) or v not in (-1, 1) for v in values
    ):
        raise InvalidParameterError(
            f"`sigma` must be a sequence of {n} entries in {{-1, 1}}, got {show_value(sigma)}"
        )
    return tuple(int(v) for v in values)


def _as_direction(value: Any) -> int:
    if isinstance(value, bool) or value not in (1, -1):
        raise InvalidParameterError(
            f"`direction` must be +1 (counter-clockwise) or -1 (clockwise), got {show_value(value)}"
        )
    return int(value)


def sigma_text(sigma: tuple[int, ...] | None) -> str:
    return "-" if sigma is None else "(" + ",".join("+" if s > 0 else "-" for s in sigma) + ")"


def full_range(ctx: Context, limit: int | None) -> range:
    if limit is None and ctx.n > MAX_FULL_ENUMERATION_N:
        raise InvalidParameterError(
            f"full enumeration of every branch for n = {ctx.n} > {MAX_FULL_ENUMERATION_N} agents "
            f"ranges over 2^{ctx.n - 1} sign patterns; use leftmost_equilibria(params) "
            "(branch='leftmost') or pass limit=N"
        )
    return range(ctx.n, ctx.n // 2, -1)


def m_period(n: int, M: int) -> int:
    """Period of m: (sigma, m) and (sigma, m + 2 abs(2M - n)) name the same equilibrium.

    Shifting m by abs(2M - n) moves alpha* by pi, which turns the equilibrium into its
    reversed-heading twin of the other direction; shifting by 2 abs(2M - n) moves alpha* by
    2 pi.

    Examples
    --------
    >>> m_period(10, 10), m_period(3, 2)
    (20, 2)
    """
    q = 2 * M - n
    if q == 0:
        raise InvalidParameterError(
            f"`M` = n/2 = {M} gives 2M - n = 0 (condition (23) of Theorem 1 fails): m does not "
            "fix alpha*"
        )
    return 2 * abs(q)


def alpha_star_at(ctx: Context, M: int, m: int) -> float:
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
    ctx = equilibrium_context(params)
    sig = _as_sigma(sigma, ctx.n)
    M = sig.count(1)
    m_period(ctx.n, M)  # raises for 2M - n = 0
    return alpha_star_at(ctx, M, integer("m", m))


def _kappa(ctx: Context, sigma: FloatArray, a: float) -> FloatArray:
    # kappa_i = pi (1 - sigma_i) / 2 + alpha_i + sigma_i alpha*, unwrapped (sum = m pi).
    return 0.5 * math.pi * (1.0 - sigma) + ctx.alpha + sigma * a


def orbit_radius_margin(ctx: Context, a: float, s: int) -> float:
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
    ctx = equilibrium_context(params)
    sig = _as_sigma(sigma, ctx.n)
    s = _as_direction(direction)
    a = alpha_star(params, sig, m)
    kappa = _kappa(ctx, np.array(sig, dtype=float), a)
    rho_b = ctx.lam / (ctx.mu * orbit_radius_margin(ctx, a, s))
    return kappa, rho_b, 2.0 * s * rho_b * np.sin(kappa)


# -- result objects ----------------------------------------------------------------------------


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


def check_candidate(ctx: Context, sigma: FloatArray, M: int, m: int, a: float, s: int, atol: float):
    radius = orbit_radius_margin(ctx, a, s)
    spacing = s * np.sin(a + sigma * ctx.alpha)
    failures: list[tuple[str, str]] = []
    # `Proposition_4` (s = +1) and `CoNd__2` (s = -1): equations (24) and (31) of the paper
    where = "(equation (24), counter-clockwise)" if s > 0 else "(equation (31), clockwise)"
    first = f"the first condition of Theorem 1 {where}, lam cos(alpha_0) + s(1-lam) sin(alpha*)"
    first += " > 0,"
    if radius < -atol:
        failures.append(
            (
                "rho_b_negative",
                f"{first} fails: it is {radius:.6g}, so the orbit radius rho_b would be negative",
            )
        )
    elif radius <= atol:
        failures.append(
            (
                "rho_b_infinite",
                f"{first} fails: it is {radius:.3g}, zero within atol, so the orbit radius rho_b "
                "would be infinite",
            )
        )
    neg = np.flatnonzero(spacing < -atol)
    zero = np.flatnonzero(np.abs(spacing) <= atol)
    second = f"the second condition of Theorem 1 {where}, s sin(alpha* + sigma_i alpha_i) > 0,"
    if neg.size:
        who = ", ".join(str(i + 1) for i in neg)
        failures.append(
            (
                "rho_negative",
                f"{second} fails for agents {who}: the distance rho_i to the agent pursued "
                "would be negative",
            )
        )
    if zero.size:
        pairs = ", ".join(f"{i + 1} and {(i + 1) % ctx.n + 1}" for i in zero)
        failures.append(
            (
                "rho_zero",
                f"{second} fails: it is 0, so each agent would sit on the agent it pursues "
                f"(rho_i = 0 for agents {pairs})",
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
    ctx = equilibrium_context(params)
    sig = _as_sigma(sigma, ctx.n)
    s = _as_direction(direction)
    a = alpha_star(params, sig, m)
    M = sig.count(1)
    radius, spacing, code, reason = check_candidate(
        ctx, np.array(sig, float), M, int(m), a, s, atol
    )
    return ExistenceCheck(s, sig, int(m), M, a, radius, readonly(spacing), not code, code, reason)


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
        Canonical m, in [0, 2 abs(2M - n)) (`Closure_Bye_Product_1`).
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
        return f"{DIRECTION_NAME[self.direction]} sigma={sigma_text(self.sigma)} m={self.m}"

    def positions_angles(self, phase: float = 0.0) -> FloatArray:
        """Angles phi_i of the agents about the beacon, shape (n,), agent 0 at ``phase``.

        phi_{i+1} = phi_i + 2 kappa_i: the chord from agent i to i+1 makes the angle kappa_i
        with the tangent heading.
        """
        steps = 2.0 * self.kappa[:-1]
        return wrap_angle(phase + np.concatenate([[0.0], np.cumsum(steps)]))

    def coincident_pairs(self, atol: float = DEFAULT_ATOL) -> tuple[tuple[int, int], ...]:
        """The pairs of agents (i, j), i < j, that sit at one point of the orbit.

        Two agents coincide when their angles about the beacon (:meth:`positions_angles`)
        differ by at most ``atol`` radians modulo 2 pi (the chord over rho_b, dimensionless).
        Such an equilibrium is listed only with ``allow_coincident=True``: it is a collision
        in the plane, though the shape dynamics, blind to non-neighbours, have a fixed point
        there. Empty for every other equilibrium.
        """
        phi = self.positions_angles()
        gap = np.abs(wrap_angle(phi[:, None] - phi[None, :]))
        i, j = np.nonzero(np.triu(gap <= atol, k=1))
        return tuple((int(a), int(b)) for a, b in zip(i, j, strict=True))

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
        >>> from beaconpursuit.theory.equilibria import leftmost_equilibria
        >>> p = PursuitParams.from_common(2, lam=0.5, mu=1.0, alpha0=0.0, alpha=0.0)
        >>> eq = leftmost_equilibria(p)[0]
        >>> (np.round(eq.place(), 6) + 0.0).tolist()
        [[0.5, 0.0, 1.570796], [-0.5, 0.0, -1.570796]]
        """
        b = point("beacon", beacon)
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

    Codes: ``rho_b_negative``, ``rho_negative``, ``rho_b_infinite``, ``rho_zero`` (see
    :class:`ExistenceCheck`), ``coincident`` (two agents at one point of the orbit),
    ``too_close`` (an equilibrium of Theorem 1 whose rho_b or some rho_i is below
    ``min_distance``: the agents would start within the collision distance of the beacon or of
    each other), ``family_empty`` and ``no_closure`` (2M = n).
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
    phi = np.mod(np.concatenate([[0.0], np.cumsum(2.0 * kappa[:-1])]), TWO_PI)
    order = np.argsort(phi)
    gaps = np.diff(np.concatenate([phi[order], [phi[order[0]] + TWO_PI]]))
    k = int(np.argmin(gaps))
    # gap in radians ~ chord / rho_b: the dimensionless distance between the two agents.
    if gaps[k] <= atol:
        i, j = sorted((int(order[k]), int(order[(k + 1) % len(order)])))
        return i, j
    return None


def _make(ctx: Context, sigma: tuple[int, ...], M: int, m: int, a: float, s: int, family=False):
    kappa = _kappa(ctx, np.array(sigma, dtype=float), a)
    rho_b = ctx.lam / (ctx.mu * orbit_radius_margin(ctx, a, s))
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
        shape=readonly(shape),
        rho_b=float(rho_b),
        rho=readonly(rho),
        angular_speed=s * ctx.nu / rho_b,
        in_family=family,
    )


def canonical_name(ctx: Context, sigma: tuple[int, ...], m: int, atol: float):
    """Canonical (sigma, M, m, alpha*) naming the same shape (see ``equilibria``'s docstring)."""
    n = ctx.n
    M = sigma.count(1)
    if n > 2 * M:  # (sigma, m) ~ (-sigma, m): alpha* -> pi - alpha*
        sigma = tuple(-v for v in sigma)
        M = n - M
    m = m % m_period(n, M)
    a = alpha_star_at(ctx, M, m)
    if n > M and abs(math.cos(a)) <= atol:
        # kappa_i - alpha_i = alpha* = pi - alpha* for every agent: the leftmost branch's shape.
        m = round((n * a + ctx.total) / math.pi) % (2 * n)
        sigma, M = (1,) * n, n
        a = alpha_star_at(ctx, M, m)
    return sigma, M, m, a


def _too_close(eq: Equilibrium, min_distance: float) -> str:
    """Why ``eq`` lies within ``min_distance`` of the beacon or of a successor ("" if not)."""
    if not eq.rho_b >= min_distance:
        return (
            f"rho_b = {eq.rho_b:.3g} < min_distance = {min_distance:g}: every agent would sit "
            "within the collision distance of the beacon"
        )
    rho = np.abs(eq.rho)
    i = int(np.argmin(rho))
    if not rho[i] >= min_distance:
        return (
            f"rho_{i + 1} = {rho[i]:.3g} < min_distance = {min_distance:g}: agents {i + 1} and "
            f"{(i + 1) % eq.n + 1} would sit within the collision distance of each other"
        )
    return ""


def assess(ctx, sigma, M, m, a, s, atol, allow_coincident, family=False, min_distance=0.0):
    """Equilibrium or RejectedCandidate for one fully named candidate."""
    _, _, code, reason = check_candidate(ctx, np.array(sigma, float), M, m, a, s, atol)
    if not code:
        eq = _make(ctx, sigma, M, m, a, s, family)
        pair = None if allow_coincident else _coincident_pair(eq.shape[:, KAPPA], atol)
        if pair is not None:
            code = "coincident"
            reason = (
                f"agents {pair[0] + 1} and {pair[1] + 1} sit at one point of the orbit "
                "(a collision; the shape dynamics, blind to non-neighbours, still have a fixed "
                "point there)"
            )
        else:
            reason = _too_close(eq, min_distance)
            if not reason:
                return eq
            code = "too_close"
    return RejectedCandidate(s, sigma, M, m, a, code, reason)


def evaluate_candidate(
    params: PursuitParams,
    sigma: npt.ArrayLike,
    m: int,
    *,
    direction: int | None = None,
    atol: float = DEFAULT_ATOL,
    allow_coincident: bool = False,
    min_distance: float = DEFAULT_MIN_DISTANCE,
    include_coincident: bool | None = None,
) -> Equilibrium | RejectedCandidate:
    """The equilibrium named (direction, sigma, m), or the reason it does not exist.

    :func:`named_equilibrium` is the same function under a plain name.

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
    min_distance : float
        Smallest rho_b and rho_i accepted, >= 0 (default :data:`DEFAULT_MIN_DISTANCE`, the
        collision distance of ``simulate``); a closer equilibrium is rejected with the code
        ``too_close``. 0 accepts every equilibrium of Theorem 1.
    include_coincident : bool or None
        ``allow_coincident`` by the name of the command line's ``--include-coincident``
        (None: ``allow_coincident`` decides; give one of the two).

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
    allow_coincident = coincident_choice(allow_coincident, include_coincident)
    ctx = equilibrium_context(params)
    sig = _as_sigma(sigma, ctx.n)
    m = integer("m", m)
    min_distance = real("min_distance", min_distance, at_least=0.0)
    sig, M, m, a = canonical_name(ctx, sig, m, atol)
    dirs = (1, -1) if direction is None else (_as_direction(direction),)
    results = [
        assess(ctx, sig, M, m, a, s, atol, allow_coincident, min_distance=min_distance)
        for s in dirs
    ]
    for r in results:
        if isinstance(r, Equilibrium):
            return r
    if len(results) == 1:
        return results[0]
    near = [r for r in results if isinstance(r, RejectedCandidate) and r.boundary]
    code = near[0].code if near else results[0].code
    reason = "; ".join(f"{DIRECTION_NAME[r.direction]}: {r.reason}" for r in results)
    return RejectedCandidate(0, sig, M, m, a, code, reason)


named_equilibrium = evaluate_candidate
"""The equilibrium named (direction, sigma, m): :func:`evaluate_candidate` by a plain name."""


def coincident_choice(allow_coincident: Any, include_coincident: Any) -> bool:
    """``allow_coincident``, or its alias ``include_coincident`` when that is given.

    Raises
    ------
    InvalidParameterError
        When both are given and differ, or one is not a bool.
    """
    for name, value in (("allow_coincident", allow_coincident),
                        ("include_coincident", include_coincident)):  # fmt: skip
        if not isinstance(value, bool | np.bool_ | None):
            raise InvalidParameterError(f"`{name}` must be True or False, got {value!r}")
    if include_coincident is None:
        return bool(allow_coincident)
    if allow_coincident and not include_coincident:
        raise InvalidParameterError(
            "`include_coincident` is an alias of `allow_coincident`: give one of them, got "
            f"allow_coincident={allow_coincident!r}, include_coincident={include_coincident!r}"
        )
    return bool(include_coincident)
