r"""The reduced flow on M_k (Sec. `sec:reducedDynamics`): equilibria, Delta, A6, asymptote.

Private: the public names are listed in :mod:`beaconpursuit.theory.pure_shape`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import numpy.typing as npt

from ..._types import FloatArray, wrap_angle
from ...errors import InvalidParameterError, ShapeError
from ...params import PursuitParams
from .variables import check_manifold_index, homogeneous

__all__ = [
    "MARGIN_ATOL",
    "Asymptote",
    "DeltaRegion",
    "ReducedEquilibrium",
    "a6_angles",
    "asymptote",
    "classify_fixed_point",
    "delta_region",
    "invariance_margin",
    "reduced_equilibria",
    "reduced_jacobian",
    "reduced_rhs",
    "reduced_rhs_a6",
]


#: Relative tolerance of the fixed-point classification (:func:`classify_fixed_point`): a
#: trace or discriminant within this fraction of the Jacobian's scale counts as zero.
_CLASSIFY_RTOL = 1e-10

#: abs(D_k) at or below this counts as D_k = 0 (`eqn:invarianceCondition` holds with equality):
#: no equilibria (they would sit at rho_1* ~ 1/D_k, beyond any meaningful scale) and Delta
#: positively invariant. Grids through symmetric angles hit D_k = +-1e-17 exactly.
MARGIN_ATOL = 1e-12


# -- the reduced flow on M_k -------------------------------------------------------------------


def reduced_coefficients(
    params: PursuitParams, k: int, what: str
) -> tuple[int, float, float, float, float, float]:
    mu, lam, alpha, alpha0, nu = homogeneous(params, what)
    _, k = check_manifold_index(params.n, k)
    return k, mu, lam, alpha, alpha0, nu


def reduced_rhs(t: float, y: npt.ArrayLike, params: PursuitParams, k: int) -> FloatArray:
    r"""`eqn:dynamics_on_manifold`: the 2-D flow of (kappa_1, rho_1) on M_k.

    .. math::
        \dot\kappa_1 &= -\mu\big[(1-\lambda)\sin(\kappa_1-\alpha)
            + \lambda\cos(\kappa_1 - \tfrac{k\pi}{n} - \alpha_0)\big]
            + \tfrac{2\lambda}{\rho_1}\cos(\kappa_1-\tfrac{k\pi}{n})\sin\tfrac{k\pi}{n} \\
        \dot\rho_1 &= -\cos\kappa_1 + \cos(\kappa_1 - \tfrac{2k\pi}{n})
            = 2\sin(\kappa_1 - \tfrac{k\pi}{n})\sin\tfrac{k\pi}{n}

    (the second form is `eqn:rho_dynamics_on_manifold_reformulated`).

    Parameters
    ----------
    t : float
        Unused (autonomous).
    y : array_like, shape (..., 2)
        (kappa_1, rho_1).
    params : PursuitParams
        A1-A4.
    k : int
        In 1..n-1.

    Returns
    -------
    ndarray, shape (..., 2)

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=2.0, alpha0=11 * np.pi / 12,
    ...                               alpha=7 * np.pi / 12)
    >>> np.round(reduced_rhs(0.0, [5 * np.pi / 6, 1e9], p, 2), 6).tolist()
    [0.0, 0.866025]
    """
    k, mu, lam, alpha, alpha0, nu = reduced_coefficients(params, k, "the reduced flow (80)")
    arr = np.asarray(y, dtype=float)
    if arr.shape[-1:] != (2,):
        raise ShapeError(f"`y` must have shape (..., 2) = (kappa_1, rho_1), got {arr.shape}")
    d_kappa, d_rho = reduced_field(
        params.n, k, (mu, lam, alpha, alpha0, nu), arr[..., 0], arr[..., 1]
    )
    return np.stack([d_kappa, d_rho], axis=-1)


def reduced_field(n: int, k: int, coef: tuple[Any, ...], kappa: Any, rho: Any) -> tuple[Any, Any]:
    """`eqn:dynamics_on_manifold` with coefficients (mu, lam, alpha, alpha0, nu) that may be
    arrays broadcasting against kappa and rho (parameter sweeps)."""
    mu, lam, alpha, alpha0, nu = coef
    c = k * math.pi / n
    d_kappa = -mu * ((1 - lam) * np.sin(kappa - alpha) + lam * np.cos(kappa - c - alpha0))
    d_kappa = d_kappa + 2 * lam * np.cos(kappa - c) * math.sin(c) / rho
    d_rho = -np.cos(kappa) + np.cos(kappa - 2 * c)
    return nu * d_kappa, nu * d_rho


def a6_angles(params: PursuitParams, k: int) -> tuple[float, float, float]:
    r"""`eqn:gammaAlphaDefns`: (gamma_{k,n}, alpha_0^+, alpha_0^-).

    .. math:: \gamma_{k,n} = \frac{2k-n}{4n}, \quad \alpha_0^\pm = \frac{\alpha_0\pm\alpha}{2}

    gamma_{k,n} is a pure number (the paper multiplies it by pi). Defined for any parameters;
    the A6 forms that use them need lambda = 1/2, mu = 2.

    Returns
    -------
    (float, float, float)

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=2.0, alpha0=11 * np.pi / 12,
    ...                               alpha=7 * np.pi / 12)
    >>> g, ap, am = a6_angles(p, 2)
    >>> round(g * 12, 12), round(ap / np.pi, 12), round(am / np.pi, 12)
    (1.0, 0.75, 0.166666666667)
    """
    k, _, _, alpha, alpha0, _ = reduced_coefficients(params, k, "equation (87)")
    n = params.n
    return (2 * k - n) / (4 * n), (alpha0 + alpha) / 2, (alpha0 - alpha) / 2


def _check_a6(params: PursuitParams) -> None:
    if (
        abs(params.lam - 0.5) > 1e-12
        or not params.satisfies_a2()
        or abs(params.mu_common - 2) > 1e-12
    ):
        raise InvalidParameterError(
            f"`params` must satisfy A6 (lam = 1/2, mu = 2) for the A6 forms, got "
            f"lam={params.lam}, mu={params.mu.tolist()}"
        )


def reduced_rhs_a6(t: float, y: npt.ArrayLike, params: PursuitParams, k: int) -> FloatArray:
    r"""The reduced flow in the A6 form `eqn:kappa1_dynamics_on_manifold_reformulated`.

    .. math::
        \dot\kappa_1 = -2\sin(\kappa_1 - \gamma_{k,n}\pi - \alpha_0^+)
            \cos(\gamma_{k,n}\pi + \alpha_0^-)
            + \tfrac{1}{\rho_1}\cos(\kappa_1 - \tfrac{k\pi}{n})\sin\tfrac{k\pi}{n}, \qquad
        \dot\rho_1 = 2\sin(\kappa_1 - \tfrac{k\pi}{n})\sin\tfrac{k\pi}{n}

    Equal to :func:`reduced_rhs` under A6 (lambda = 1/2, mu = 2).

    Parameters
    ----------
    t : float
    y : array_like, shape (..., 2)
    params : PursuitParams
        A1-A4 and A6.
    k : int

    Returns
    -------
    ndarray, shape (..., 2)

    Raises
    ------
    InvalidParameterError
        If A6 fails.
    """
    _check_a6(params)
    g, ap, am = a6_angles(params, k)
    nu = params.speed_common
    arr = np.asarray(y, dtype=float)
    if arr.shape[-1:] != (2,):
        raise ShapeError(f"`y` must have shape (..., 2) = (kappa_1, rho_1), got {arr.shape}")
    kappa, rho = arr[..., 0], arr[..., 1]
    c = k * math.pi / params.n
    d_kappa = -2 * np.sin(kappa - g * math.pi - ap) * math.cos(g * math.pi + am)
    d_kappa = d_kappa + np.cos(kappa - c) * math.sin(c) / rho
    d_rho = 2 * np.sin(kappa - c) * math.sin(c)
    return nu * np.stack([d_kappa, d_rho], axis=-1)


def invariance_margin(params: PursuitParams, k: int) -> float:
    r"""D_k, the left side of `eqn:invarianceCondition`: the bracket of `eqn:rho1_equilibrium`,
    without its factor mu.

    .. math:: D_k = (1-\lambda)\sin(\tfrac{k\pi}{n} - \alpha) + \lambda\cos\alpha_0

    It is dimensionless. The paper's denominator of `eqn:rho1_equilibrium` is mu D_k, so the
    equilibrium radius is ``rho_1 = 2 lam sin(k pi / n) / (mu * invariance_margin(p, k))``; as
    mu > 0, both have the same sign. D_k > 0: the two circling equilibria of
    :func:`reduced_equilibria` exist. D_k <= 0: Delta is positively invariant
    (`prop:invariantRegionReducedDynamics`). Values within :data:`MARGIN_ATOL` of 0 count as 0.
    The name says how far the parameters are from the invariance condition D_k <= 0; it is not
    a stability margin.

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=2.0, alpha0=11 * np.pi / 12,
    ...                               alpha=7 * np.pi / 12)
    >>> round(invariance_margin(p, 2), 6)
    -0.353553
    """
    k, _, lam, alpha, alpha0, _ = reduced_coefficients(params, k, "equation (83)")
    return (1 - lam) * math.sin(k * math.pi / params.n - alpha) + lam * math.cos(alpha0)


def reduced_jacobian(
    params: PursuitParams, k: int, kappa1: npt.ArrayLike, rho1: npt.ArrayLike
) -> FloatArray:
    """The Jacobian of :func:`reduced_rhs` with respect to (kappa_1, rho_1), analytic.

    Returns
    -------
    ndarray, shape (..., 2, 2)
        ``[[d kappa1'/d kappa1, d kappa1'/d rho1], [d rho1'/d kappa1, d rho1'/d rho1]]``.
    """
    k, mu, lam, alpha, alpha0, nu = reduced_coefficients(params, k, "the reduced Jacobian")
    kappa = np.asarray(kappa1, dtype=float)
    rho = np.asarray(rho1, dtype=float)
    c = k * math.pi / params.n
    s = math.sin(c)
    j11 = -mu * ((1 - lam) * np.cos(kappa - alpha) - lam * np.sin(kappa - c - alpha0))
    j11 = j11 - 2 * lam * np.sin(kappa - c) * s / rho
    j12 = -2 * lam * np.cos(kappa - c) * s / rho**2
    j21 = 2 * np.cos(kappa - c) * s
    j11, j12, j21 = np.broadcast_arrays(j11, j12, j21)
    row1 = np.stack([j11, j12], axis=-1)
    row2 = np.stack([j21, np.zeros_like(j21)], axis=-1)
    return nu * np.stack([row1, row2], axis=-2)


def classify_fixed_point(jacobian: npt.ArrayLike) -> str:
    """Type of a planar fixed point from its 2x2 Jacobian.

    Returns
    -------
    str
        "saddle", "stable node", "unstable node", "stable focus", "unstable focus", "center"
        (linearly: trace 0, determinant > 0) or "degenerate" (determinant 0).

    Examples
    --------
    >>> classify_fixed_point([[-1.0, -4.0], [1.0, 0.0]])
    'stable focus'
    >>> classify_fixed_point([[0.0, 1.0], [1.0, 0.0]])
    'saddle'
    """
    J = np.asarray(jacobian, dtype=float)
    if J.shape != (2, 2):
        raise ShapeError(f"`jacobian` must have shape (2, 2), got {J.shape}")
    tr, det = float(np.trace(J)), float(np.linalg.det(J))
    scale = max(float(np.abs(J).max()), np.finfo(float).tiny)
    if abs(det) <= _CLASSIFY_RTOL * scale**2:
        return "degenerate"
    if det < 0:
        return "saddle"
    if abs(tr) <= _CLASSIFY_RTOL * scale:
        return "center"
    side = "stable" if tr < 0 else "unstable"
    disc = tr * tr - 4 * det
    return f"{side} {'node' if disc >= -_CLASSIFY_RTOL * scale**2 else 'focus'}"


@dataclasses.dataclass(frozen=True, eq=False)
class ReducedEquilibrium:
    r"""A circling equilibrium of the reduced flow on M_k (`eqn:rho1_equilibrium`).

    Attributes
    ----------
    k : int
    kappa1 : float
        k pi/n (``direction`` +1, counter-clockwise, kappa_ib = pi/2) or k pi/n + pi
        (``direction`` -1, clockwise, kappa_ib = -pi/2), wrapped to [-pi, pi).
    rho1 : float
        rho_1* = 2 lambda sin(k pi/n) / (mu D_k): the inter-agent distance, equal to rho_i of
        Theorem `prop:existenceProp` with sigma = (1, ..., 1) and m = ``m``.
    rho_b : float
        Orbit radius rho_1* / (2 sin(k pi/n)), Theorem 1's rho_ib.
    direction : int
    m : int
        k (counter-clockwise) or k + n (clockwise): sum of kappa_i = m pi.
    jacobian : ndarray, shape (2, 2)
    eigenvalues : ndarray, shape (2,), complex
    kind : str
        From :func:`classify_fixed_point`.
    stable : bool
        Both eigenvalues in the open left half plane (on M_k; transversally see
        :func:`transverse_spectrum`).
    coincident_agents : bool
        gcd(n, k) > 1: the orbit is covered gcd(n, k) times, agents i and i + n/gcd(n, k)
        sitting on top of each other (a collision for real robots; the shape dynamics, blind to
        non-neighbours, still have this fixed point).
    """

    k: int
    kappa1: float
    rho1: float
    rho_b: float
    direction: int
    m: int
    jacobian: FloatArray
    eigenvalues: npt.NDArray[np.complex128]
    kind: str
    stable: bool
    coincident_agents: bool

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form, for JSON."""
        return {
            "k": self.k,
            "kappa1": self.kappa1,
            "rho1": self.rho1,
            "rho_b": self.rho_b,
            "direction": self.direction,
            "m": self.m,
            "jacobian": self.jacobian.tolist(),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "kind": self.kind,
            "stable": self.stable,
            "coincident_agents": self.coincident_agents,
        }


def reduced_equilibria(params: PursuitParams, k: int) -> tuple[ReducedEquilibrium, ...]:
    r"""The equilibria of the reduced flow on M_k, `eqn:rho1_equilibrium`, with stability.

    Both sit at rho_1* = 2 lambda sin(k pi/n) / (mu D_k) and exist iff D_k > 0
    (:func:`invariance_margin`). The Jacobian there is

    .. math::
        J = \epsilon\begin{pmatrix} -\mu b_k & -2\lambda\sin(k\pi/n)/\rho_1^{*2} \\
        2\sin(k\pi/n) & 0 \end{pmatrix}, \qquad
        b_k = \lambda\sin\alpha_0 + (1-\lambda)\cos(\tfrac{k\pi}{n} - \alpha),

    epsilon = +1 at k pi/n and -1 at k pi/n + pi: det J = 4 lambda sin^2(k pi/n)/rho_1*^2 > 0
    (never a saddle) and trace -epsilon mu b_k, so the counter-clockwise one is stable iff
    b_k > 0 and the clockwise one iff b_k < 0. Under A6 b_k > 0 is the paper's
    sin(gamma pi - alpha_0^+) cos(gamma pi + alpha_0^-) < 0.

    Returns
    -------
    tuple of ReducedEquilibrium
        Empty if D_k <= 0; else (counter-clockwise, clockwise).

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    >>> eq = reduced_equilibria(p, 1)
    >>> [(e.direction, e.kind) for e in eq]
    [(1, 'stable focus'), (-1, 'unstable focus')]
    """
    k, mu, lam, _, _, _ = reduced_coefficients(params, k, "equation (82)")
    n = params.n
    margin = invariance_margin(params, k)
    if margin <= MARGIN_ATOL:
        return ()
    c = k * math.pi / n
    rho1 = 2 * lam * math.sin(c) / (mu * margin)
    out = []
    for direction, kappa, m in ((1, c, k), (-1, c + math.pi, k + n)):
        J = reduced_jacobian(params, k, kappa, rho1)
        J.setflags(write=False)
        ev = np.linalg.eigvals(J).astype(complex)
        ev.setflags(write=False)
        out.append(
            ReducedEquilibrium(
                k=k,
                kappa1=float(wrap_angle(kappa)),
                rho1=rho1,
                rho_b=rho1 / (2 * math.sin(c)),
                direction=direction,
                m=m,
                jacobian=J,
                eigenvalues=ev,
                kind=classify_fixed_point(J),
                stable=bool(np.all(ev.real < 0)),
                coincident_agents=math.gcd(n, k) > 1,
            )
        )
    return tuple(out)


@dataclasses.dataclass(frozen=True, eq=False)
class DeltaRegion:
    r"""The region Delta of `prop:invariantRegionReducedDynamics` on M_k.

    Delta = {kappa_1 in (k pi/n, k pi/n + pi), rho_1 > 0}: where rho_1 grows (the agents head
    away from the beacon). Positively invariant when D_k <= 0 (`eqn:invarianceCondition`).

    Attributes
    ----------
    k : int
    kappa1_low, kappa1_high : float
        k pi/n and k pi/n + pi (unwrapped).
    margin : float
        D_k of :func:`invariance_margin`.
    positively_invariant : bool
        ``margin <= MARGIN_ATOL``.
    """

    k: int
    kappa1_low: float
    kappa1_high: float
    margin: float
    positively_invariant: bool

    def contains(self, kappa1: npt.ArrayLike, rho1: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """Whether (kappa1, rho1) lies in Delta (kappa1 taken modulo 2 pi), shape (...)."""
        offset = np.mod(np.asarray(kappa1, dtype=float) - self.kappa1_low, 2 * math.pi)
        return (offset > 0) & (offset < math.pi) & (np.asarray(rho1, dtype=float) > 0)

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form, for JSON."""
        return dataclasses.asdict(self)


def delta_region(params: PursuitParams, k: int) -> DeltaRegion:
    """The region Delta on M_k and whether `eqn:invarianceCondition` makes it invariant.

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=2.0, alpha0=11 * np.pi / 12,
    ...                               alpha=7 * np.pi / 12)
    >>> d = delta_region(p, 2)
    >>> d.positively_invariant, bool(d.contains(np.pi, 1.0)), bool(d.contains(0.0, 1.0))
    (True, True, False)
    """
    k, _, _, _, _, _ = reduced_coefficients(params, k, "Theorem 4")
    c = k * math.pi / params.n
    margin = invariance_margin(params, k)
    return DeltaRegion(
        k=k,
        kappa1_low=c,
        kappa1_high=c + math.pi,
        margin=margin,
        positively_invariant=margin <= MARGIN_ATOL,
    )


@dataclasses.dataclass(frozen=True, eq=False)
class Asymptote:
    r"""The large-rho_1 limit of kappa_1 on M_k and the limiting spiral.

    For rho_1 -> infinity the kappa_1 equation of `eqn:dynamics_on_manifold` loses its 1/rho_1
    term and becomes :math:`\dot\kappa_1 = -\mu|Z|\sin(\kappa_1 - \kappa_\infty)` with

    .. math:: Z = (1-\lambda)e^{-i\alpha} + \lambda e^{i(\pi/2 - k\pi/n - \alpha_0)}, \qquad
              \kappa_\infty = -\arg Z.

    Under A6 this is the paper's gamma_{k,n} pi + alpha_0^+ (plus pi when
    cos(gamma_{k,n} pi + alpha_0^-) < 0).

    Attributes
    ----------
    k : int
    kappa1 : float
        kappa_infinity, wrapped to [-pi, pi).
    rate : float
        nu mu abs(Z): the rate at which kappa_1 locks onto kappa_infinity for large rho_1 (0 when
        Z = 0: then only algebraically).
    rho1_rate : float
        The limiting spiral speed: rho_1' = 2 nu sin(kappa_inf - k pi/n) sin(k pi/n) there.
    radial_speed : float
        rho_ib' = nu sin(kappa_inf - k pi/n): the beacon distance grows at this speed.
    pitch : float
        kappa_inf - k pi/n wrapped: the constant angle between the velocities and the
        counter-clockwise tangents, so the agents trace logarithmic spirals
        R ~ exp(tan(pitch) * polar angle).
    in_delta : bool
        kappa_inf lies in Delta (rho_1 grows there).
    escapes : bool
        Delta is positively invariant (D_k <= 0) and contains kappa_inf, so trajectories in
        Delta spiral out along this asymptote (Sec. `sec:reducedDynamics`). D_k < 0 implies
        it: the large-rho_1 kappa_1 field is -mu D_k > 0 at k pi/n and mu D_k < 0 at
        k pi/n + pi, so its stable zero lies inside Delta.
    """

    k: int
    kappa1: float
    rate: float
    rho1_rate: float
    radial_speed: float
    pitch: float
    in_delta: bool
    escapes: bool

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form, for JSON."""
        return dataclasses.asdict(self)


def asymptote(params: PursuitParams, k: int) -> Asymptote:
    """The asymptote kappa_1 -> kappa_infinity on M_k and the limiting spiral speed.

    When Z = 0 (abs(Z) <= :data:`MARGIN_ATOL`; e.g. lambda = 1/2 and alpha = alpha_0 + k pi/n
    + pi/2 mod 2 pi) the O(1) part of the kappa_1 equation vanishes identically and only its
    1/rho_1 term is left: kappa_1 -> k pi/n + pi/2 algebraically (kappa_1 - k pi/n - pi/2 ~
    rho_1^(-lambda)), ``rate`` = 0.

    Examples
    --------
    Figure 5 of the paper: the asymptote 5 pi/6 and rho_1' -> sqrt(3)/2:

    >>> p = PursuitParams.from_common(3, lam=0.5, mu=2.0, alpha0=11 * np.pi / 12,
    ...                               alpha=7 * np.pi / 12)
    >>> a = asymptote(p, 2)
    >>> round(a.kappa1 / np.pi, 12), round(a.rho1_rate, 6), a.escapes
    (0.833333333333, 0.866025, True)
    """
    k, mu, lam, alpha, alpha0, nu = reduced_coefficients(params, k, "the asymptote")
    c = k * math.pi / params.n
    Z = (1 - lam) * np.exp(-1j * alpha) + lam * np.exp(1j * (math.pi / 2 - c - alpha0))
    degenerate = abs(Z) <= MARGIN_ATOL
    kinf = float(wrap_angle(c + math.pi / 2 if degenerate else -np.angle(Z)))
    pitch = float(wrap_angle(kinf - c))
    in_delta = bool(math.sin(pitch) > MARGIN_ATOL)
    return Asymptote(
        k=k,
        kappa1=kinf,
        rate=0.0 if degenerate else nu * mu * float(abs(Z)),
        rho1_rate=2 * nu * math.sin(pitch) * math.sin(c),
        radial_speed=nu * math.sin(pitch),
        pitch=pitch,
        in_delta=in_delta,
        escapes=bool(in_delta and invariance_margin(params, k) <= MARGIN_ATOL),
    )
