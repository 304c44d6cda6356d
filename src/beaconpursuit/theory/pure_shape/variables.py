r"""The change of variables of Sec. `sec:Pure_Shape`, its constraints and `CL_dynamics_n_shape3`.

Private: the public names are listed in :mod:`beaconpursuit.theory.pure_shape`, whose docstring
describes the pure-shape layout (..., 5n + 2).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from ..._types import KAPPA, KAPPA_B, RHO, RHO_B, THETA, FloatArray, wrap_angle
from ...checks import instance, integer
from ...errors import CoincidentAgentsError, InvalidParameterError, ShapeError
from ...params import PursuitParams
from ...system.shape import as_shape
from ..assumptions import open_lambda

__all__ = [
    "KAPPA_TILDE",
    "PHI_B",
    "PSI",
    "PURE_SHAPE_NAMES",
    "RHO_TILDE",
    "RHO_TILDE_B",
    "check_manifold_index",
    "join_pure_shape",
    "kappa_from_kappa_tilde",
    "kappa_plus",
    "kappa_tilde_residual",
    "phi_psi_angles",
    "pure_shape_closure_residual",
    "pure_shape_consistency_residual",
    "pure_shape_constraint_residuals",
    "pure_shape_from_shape",
    "pure_shape_rhs",
    "shape_from_pure_shape",
    "split_pure_shape",
]


PURE_SHAPE_NAMES: tuple[str, ...] = ("kappa_tilde", "psi", "phi_b", "rho_tilde", "rho_tilde_b")
"""Per-agent pure-shape variables, in the order of the last axis of ``agents``."""
KAPPA_TILDE, PSI, PHI_B, RHO_TILDE, RHO_TILDE_B = range(5)


# -- validation --------------------------------------------------------------------------------


def check_manifold_index(n: Any, k: Any) -> tuple[int, int]:
    """Validate (n, k): integers with n >= 2 and k in 1..n-1 (`prop:invariantManifold`).

    Returns
    -------
    (int, int)

    Raises
    ------
    InvalidParameterError
        Naming the argument, the rule and the value.

    Examples
    --------
    >>> check_manifold_index(3, 2)
    (3, 2)
    """
    n, k = integer("n", n, 2), integer("k", k)
    if not 1 <= k <= n - 1:
        raise InvalidParameterError(
            f"`k` must be an integer in 1..n-1 = 1..{n - 1} (Theorem 3), got {k}"
        )
    return n, k


def homogeneous(
    params: PursuitParams, what: str, *, interior: bool = True
) -> tuple[float, float, float, float, float]:
    """(mu, lam, alpha, alpha0, nu) under A1-A4 and, with ``interior``, lambda in (0, 1), or
    raise naming the assumption."""
    instance("params", params, PursuitParams)
    if interior:
        open_lambda(what[:1].upper() + what[1:], params.lam)
    if not params.is_homogeneous():
        failed = [
            name
            for name, holds in (
                ("A1 (one speed)", params.satisfies_a1()),
                ("A2 (mu_i = mu_i^b = mu)", params.satisfies_a2()),
                ("A3 (one alpha_0)", params.satisfies_a3()),
                ("A4 (one alpha)", params.satisfies_a4()),
            )
            if not holds
        ]
        raise InvalidParameterError(
            f"`params` must satisfy A1-A4 for {what}; fails {', '.join(failed)}"
        )
    return (
        params.mu_common,
        params.lam,
        float(params.alpha[0]),
        params.alpha0,
        params.speed_common,
    )


def _as_pure_shape(z: npt.ArrayLike, n: int | None = None) -> FloatArray:
    arr = np.asarray(z, dtype=float)
    if arr.ndim < 1 or arr.shape[-1] < 7 or (arr.shape[-1] - 2) % 5:
        raise ShapeError(
            f"`z` must have shape (..., 5n + 2) with n >= 1 (kappa_1, rho_1, then 5 per agent), "
            f"got {arr.shape}"
        )
    if n is not None and arr.shape[-1] != 5 * n + 2:
        raise ShapeError(f"`z` must have last axis 5n + 2 = {5 * n + 2} for n={n}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ShapeError("`z` must be finite, got NaN or inf")
    return arr


def _check_positive_lengths(rho1: FloatArray, agents: FloatArray) -> None:
    if (rho1 <= 0).any():
        raise CoincidentAgentsError(
            f"`rho_1` must be > 0 (agents 0 and 1 apart), got {float(np.min(rho1))}"
        )
    for j, name in ((RHO_TILDE, "rho_tilde"), (RHO_TILDE_B, "rho_tilde_b")):
        bad = agents[..., j] <= 0
        if bad.any():
            i = int(np.unravel_index(int(np.argmax(bad)), bad.shape)[-1])
            raise CoincidentAgentsError(
                f"`{name}[{i}]` must be > 0, got {float(agents[..., j].min())}"
            )


# -- layout ------------------------------------------------------------------------------------


def split_pure_shape(z: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Split a pure-shape vector into (kappa1, rho1, agents).

    Parameters
    ----------
    z : array_like, shape (..., 5n + 2)

    Returns
    -------
    kappa1 : ndarray, shape (...)
    rho1 : ndarray, shape (...)
    agents : ndarray, shape (..., n, 5)
        (kappa_tilde, psi, phi_b, rho_tilde, rho_tilde_b) per agent.

    Examples
    --------
    >>> k1, r1, a = split_pure_shape(np.arange(12.0))
    >>> float(k1), float(r1), a.shape
    (0.0, 1.0, (2, 5))
    """
    arr = _as_pure_shape(z)
    n = (arr.shape[-1] - 2) // 5
    return arr[..., 0], arr[..., 1], arr[..., 2:].reshape((*arr.shape[:-1], n, 5))


def join_pure_shape(
    kappa1: npt.ArrayLike, rho1: npt.ArrayLike, agents: npt.ArrayLike
) -> FloatArray:
    """Inverse of :func:`split_pure_shape`: (kappa1 (...), rho1 (...), agents (..., n, 5)) -> z.

    Returns
    -------
    ndarray, shape (..., 5n + 2)
    """
    a = np.asarray(agents, dtype=float)
    if a.ndim < 2 or a.shape[-1] != 5:
        raise ShapeError(f"`agents` must have shape (..., n, 5), got {a.shape}")
    k1 = np.asarray(kappa1, dtype=float)
    r1 = np.asarray(rho1, dtype=float)
    batch = np.broadcast_shapes(k1.shape, r1.shape, a.shape[:-2])
    a = np.broadcast_to(a, (*batch, *a.shape[-2:]))
    head = np.stack([np.broadcast_to(k1, batch), np.broadcast_to(r1, batch)], axis=-1)
    return np.concatenate([head, a.reshape((*batch, -1))], axis=-1)


# -- the change of variables -------------------------------------------------------------------


def _suffix_sums(kappa_tilde: Any) -> tuple[Any, Any]:
    """(S_i, S_{i+1}) with S_i = sum_{j>=i} kappa_tilde_j (0-based) and S_n = 0 (empty sum)."""
    s = np.cumsum(kappa_tilde[..., ::-1], axis=-1)[..., ::-1]
    s_next = np.concatenate([s[..., 1:], np.zeros_like(s[..., :1])], axis=-1)
    return s, s_next


def kappa_from_kappa_tilde(kappa1: npt.ArrayLike, kappa_tilde: npt.ArrayLike) -> FloatArray:
    r"""`eqn:Kappa_Tilde_to_Kappa`: :math:`\kappa_i = \kappa_1 + \sum_{j=i}^n \tilde\kappa_j`.

    In 0-based code: ``kappa[i] = kappa1 + kappa_tilde[i:].sum()``; for i = 0 the sum is the
    whole constraint `eqn:kappaTildeConstraint`, 0 up to a multiple of 2 pi.

    Parameters
    ----------
    kappa1 : array_like, shape (...)
    kappa_tilde : array_like, shape (..., n)

    Returns
    -------
    ndarray, shape (..., n), unwrapped.

    Examples
    --------
    >>> kappa_from_kappa_tilde(0.5, [0.1, -0.3, 0.2]).round(12).tolist()
    [0.5, 0.4, 0.7]
    """
    kt = np.asarray(kappa_tilde, dtype=float)
    s, _ = _suffix_sums(kt)
    return np.asarray(kappa1, dtype=float)[..., None] + s


def kappa_plus(kappa1: npt.ArrayLike, kappa_tilde: npt.ArrayLike) -> FloatArray:
    r"""`eqn:kappaPlusInTermsOfKappaTilde`: :math:`\kappa_i^+ = \kappa_i + \kappa_{i+1}`.

    .. math:: \kappa_i^+ = 2\kappa_1 + \tilde\kappa_i + 2\sum_{j=i+1}^{n}\tilde\kappa_j

    Parameters
    ----------
    kappa1 : array_like, shape (...)
    kappa_tilde : array_like, shape (..., n)

    Returns
    -------
    ndarray, shape (..., n)

    Examples
    --------
    >>> kappa_plus(0.5, [0.1, -0.3, 0.2]).round(12).tolist()
    [0.9, 1.1, 1.2]
    """
    kt = np.asarray(kappa_tilde, dtype=float)
    _, s_next = _suffix_sums(kt)
    return 2.0 * np.asarray(kappa1, dtype=float)[..., None] + kt + 2.0 * s_next


def pure_shape_from_shape(shape: npt.ArrayLike) -> FloatArray:
    """The pure-shape variables of a shape (the change of variables of Sec. `sec:Pure_Shape`).

    Parameters
    ----------
    shape : array_like, shape (..., n, 5)
        (rho, kappa, theta, rho_b, kappa_b) per agent.

    Returns
    -------
    ndarray, shape (..., 5n + 2)
        See the module's layout. Angles wrapped to [-pi, pi); so `eqn:kappaTildeConstraint`
        holds modulo 2 pi (:func:`kappa_tilde_residual` wraps).

    Examples
    --------
    >>> from beaconpursuit.theory.pure_shape import manifold_pure_shape, manifold_shape
    >>> sh = manifold_shape(3, 1, kappa1=1.0, rho1=2.0)
    >>> z = pure_shape_from_shape(sh)
    >>> np.allclose(z, manifold_pure_shape(3, 1, 1.0, 2.0))
    True
    """
    sh = as_shape(shape)
    rho, kappa, theta = sh[..., RHO], sh[..., KAPPA], sh[..., THETA]
    rho_b, kappa_b = sh[..., RHO_B], sh[..., KAPPA_B]
    rho1 = rho[..., 0]
    agents = np.stack(
        [
            wrap_angle(kappa - np.roll(kappa, -1, axis=-1)),
            wrap_angle(theta - kappa),
            wrap_angle(kappa_b - kappa),
            rho / rho1[..., None],
            rho_b / rho1[..., None],
        ],
        axis=-1,
    )
    return join_pure_shape(wrap_angle(kappa[..., 0]), rho1, agents)


def shape_from_pure_shape(z: npt.ArrayLike) -> FloatArray:
    """The shape variables of a pure-shape vector: the inverse change of variables.

    Uses `eqn:Kappa_Tilde_to_Kappa` for kappa_i, then theta_i = psi_i + kappa_i,
    kappa_ib = phi_ib + kappa_i, rho_i = rho_tilde_i rho_1, rho_ib = rho_tilde_ib rho_1.

    Parameters
    ----------
    z : array_like, shape (..., 5n + 2)

    Returns
    -------
    ndarray, shape (..., n, 5), angles wrapped to [-pi, pi).

    Raises
    ------
    ShapeError, CoincidentAgentsError
        Bad layout, or a non-positive length.
    """
    kappa1, rho1, a = split_pure_shape(z)
    _check_positive_lengths(rho1, a)
    kappa = kappa_from_kappa_tilde(kappa1, a[..., KAPPA_TILDE])
    r1 = rho1[..., None]
    return np.stack(
        [
            a[..., RHO_TILDE] * r1,
            wrap_angle(kappa),
            wrap_angle(a[..., PSI] + kappa),
            a[..., RHO_TILDE_B] * r1,
            wrap_angle(a[..., PHI_B] + kappa),
        ],
        axis=-1,
    )


def phi_psi_angles(z: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    r"""`eqn:PhiPsiDefn`: :math:`\Phi_i = \kappa_i^+ + \psi_{i+1}`, :math:`\Psi_i =
    \tilde\kappa_i - \psi_{i+1}`.

    They are kappa_i + theta_{i+1} and kappa_i - theta_{i+1}, so that
    sin kappa_i + sin theta_{i+1} = 2 sin(Phi_i/2) cos(Psi_i/2) and
    cos kappa_i + cos theta_{i+1} = 2 cos(Phi_i/2) cos(Psi_i/2).

    Parameters
    ----------
    z : array_like, shape (..., 5n + 2)

    Returns
    -------
    Phi, Psi : ndarray, shape (..., n) each, unwrapped (the half angles matter).
    """
    kappa1, _, a = split_pure_shape(z)
    psi_next = np.roll(a[..., PSI], -1, axis=-1)
    kt = a[..., KAPPA_TILDE]
    return kappa_plus(kappa1, kt) + psi_next, kt - psi_next


# -- constraints -------------------------------------------------------------------------------


def pure_shape_closure_residual(z: npt.ArrayLike) -> FloatArray:
    r"""Residual of `FINAL_Constraint_NewVars_1`, :math:`R(\sum_i(\pi - \psi_i)) = I_2`.

    Returns
    -------
    ndarray, shape (...)
        The total angle wrapped to [-pi, pi); 0 on the shape space.
    """
    _, _, a = split_pure_shape(z)
    return wrap_angle(np.sum(np.pi - a[..., PSI], axis=-1))


def pure_shape_consistency_residual(z: npt.ArrayLike) -> FloatArray:
    r"""Residuals of `FINAL_Constraint_NewVars_2`.

    .. math:: \tilde\rho_i I_2 = \tilde\rho_{ib} R(\phi_{ib})
              + \tilde\rho_{i+1,b} R(\phi_{i+1,b} - \psi_{i+1})

    Returns
    -------
    ndarray, shape (..., n, 2)
        The cosine part and the sine part per agent (g_1^i / rho_1 and g_2^i / rho_1).
    """
    _, _, a = split_pure_shape(z)
    rt, rtb, phib = a[..., RHO_TILDE], a[..., RHO_TILDE_B], a[..., PHI_B]
    rtb_next = np.roll(rtb, -1, axis=-1)
    ang_next = np.roll(phib, -1, axis=-1) - np.roll(a[..., PSI], -1, axis=-1)
    g1 = rt - rtb * np.cos(phib) - rtb_next * np.cos(ang_next)
    g2 = rtb * np.sin(phib) + rtb_next * np.sin(ang_next)
    return np.stack([g1, g2], axis=-1)


def kappa_tilde_residual(z: npt.ArrayLike) -> FloatArray:
    r"""Residual of `eqn:kappaTildeConstraint`, :math:`\sum_i \tilde\kappa_i = 0` (mod 2 pi).

    Returns
    -------
    ndarray, shape (...)
    """
    _, _, a = split_pure_shape(z)
    return wrap_angle(np.sum(a[..., KAPPA_TILDE], axis=-1))


def pure_shape_constraint_residuals(z: npt.ArrayLike) -> FloatArray:
    """All constraints of the pure-shape variables, shape (..., 2n + 3).

    Stacked as: `FINAL_Constraint_NewVars_1` (1), `FINAL_Constraint_NewVars_2` (2n, agent by
    agent, cosine then sine part), `eqn:kappaTildeConstraint` (1) and rho_tilde_1 - 1 (1, the
    paper's identity rho_tilde_1 = 1). With 5n + 2 variables this leaves the 3n - 1 dimensions
    of the shape space.

    Examples
    --------
    >>> from beaconpursuit.theory.pure_shape import manifold_pure_shape
    >>> z = manifold_pure_shape(4, 1, kappa1=0.3, rho1=1.5)
    >>> bool(np.abs(pure_shape_constraint_residuals(z)).max() < 1e-14)
    True
    """
    arr = _as_pure_shape(z)
    _, _, a = split_pure_shape(arr)
    g12 = pure_shape_consistency_residual(arr)
    return np.concatenate(
        [
            pure_shape_closure_residual(arr)[..., None],
            g12.reshape((*g12.shape[:-2], -1)),
            kappa_tilde_residual(arr)[..., None],
            (a[..., 0, RHO_TILDE] - 1.0)[..., None],
        ],
        axis=-1,
    )


# -- the transformed field ---------------------------------------------------------------------


def _shape3_field(z: Any, n: int, mu: float, lam: float, alpha: float, alpha0: float) -> Any:
    """`CL_dynamics_n_shape3` on arrays (..., 5n + 2), real or complex (complex-step safe)."""
    kappa1, rho1 = z[..., 0], z[..., 1]
    a = z[..., 2:].reshape((*z.shape[:-1], n, 5))
    kt, psi, phib = a[..., KAPPA_TILDE], a[..., PSI], a[..., PHI_B]
    rt, rtb = a[..., RHO_TILDE], a[..., RHO_TILDE_B]
    s, s_next = _suffix_sums(kt)
    kp = 2.0 * kappa1[..., None] + kt + 2.0 * s_next  # eqn:kappaPlusInTermsOfKappaTilde
    psi_next = np.roll(psi, -1, axis=-1)
    Phi = kp + psi_next  # eqn:PhiPsiDefn
    Psi = kt - psi_next
    sP, cP, cQ = np.sin(Phi / 2), np.cos(Phi / 2), np.cos(Psi / 2)
    G = sP * cQ / rt  # sin(Phi_i/2) cos(Psi_i/2) / rho_tilde_i
    C = cP * cQ  # cos(Phi_i/2) cos(Psi_i/2)
    inv = 1.0 / rho1[..., None]
    phib_next = np.roll(phib, -1, axis=-1)
    beacon_angle = phib + kappa1[..., None] + s  # kappa_ib by eqn:Kappa_Tilde_to_Kappa
    d_kappa1 = (
        -mu * ((1 - lam) * np.sin(kappa1 - alpha) + lam * np.sin(phib[..., 0] + kappa1 - alpha0))
        + 2 * lam * sP[..., 0] * cQ[..., 0] / rho1
    )
    d_rho1 = -2 * cP[..., 0] * cQ[..., 0]
    d_kt = -2 * mu * (
        (1 - lam) * np.sin(kt / 2) * np.cos((kp - 2 * alpha) / 2)
        + lam
        * np.sin((phib - phib_next + kt) / 2)
        * np.cos((phib + phib_next + kp - 2 * alpha0) / 2)
    ) + 2 * lam * inv * (G - np.roll(G, -1, axis=-1))
    d_rt = 2 * inv * (rt * C[..., :1] - C)
    d_psi = 2 * inv * (np.roll(G, 1, axis=-1) - G)
    d_rtb = inv * (2 * rtb * C[..., :1] - np.cos(beacon_angle))
    d_phib = inv * (np.sin(beacon_angle) / rtb - 2 * G)
    agents = np.stack([d_kt, d_psi, d_phib, d_rt, d_rtb], axis=-1)
    head = np.stack([d_kappa1, d_rho1], axis=-1)
    return np.concatenate([head, agents.reshape((*agents.shape[:-2], 5 * n))], axis=-1)


def pure_shape_rhs(t: float, z: npt.ArrayLike, params: PursuitParams) -> FloatArray:
    r"""`CL_dynamics_n_shape3`: the shape dynamics in the pure-shape variables, literally.

    With :math:`G_i = \sin(\Phi_i/2)\cos(\Psi_i/2)/\tilde\rho_i`,
    :math:`C_i = \cos(\Phi_i/2)\cos(\Psi_i/2)` (`eqn:PhiPsiDefn`) and
    :math:`\beta_i = \phi_{ib} + \kappa_1 + \sum_{j\ge i}\tilde\kappa_j` (= kappa_ib):

    .. math::
        \dot\kappa_1 &= -\mu[(1-\lambda)\sin(\kappa_1-\alpha) + \lambda\sin(\phi_{1b}
            + \kappa_1 - \alpha_0)] + 2\lambda G_1/\rho_1, \qquad
        \dot\rho_1 = -2C_1, \\
        \dot{\tilde\kappa}_i &= -2\mu\Big[(1-\lambda)\sin\tfrac{\tilde\kappa_i}{2}
            \cos\tfrac{\kappa_i^+ - 2\alpha}{2} + \lambda
            \sin\tfrac{\phi_{ib}-\phi_{i+1,b}+\tilde\kappa_i}{2}
            \cos\tfrac{\phi_{ib}+\phi_{i+1,b}+\kappa_i^+-2\alpha_0}{2}\Big]
            + \tfrac{2\lambda}{\rho_1}(G_i - G_{i+1}), \\
        \dot{\tilde\rho}_i &= \tfrac{2}{\rho_1}(\tilde\rho_i C_1 - C_i), \qquad
        \dot\psi_i = \tfrac{2}{\rho_1}(G_{i-1} - G_i), \\
        \dot{\tilde\rho}_{ib} &= \tfrac{1}{\rho_1}(2\tilde\rho_{ib}C_1 - \cos\beta_i), \qquad
        \dot\phi_{ib} = \tfrac{1}{\rho_1}(\sin\beta_i/\tilde\rho_{ib} - 2G_i).

    As in the paper the kappa_1 equation uses rho_tilde_1 = 1 (its G_1 has no division);
    off the constraints the two forms differ.

    Parameters
    ----------
    t : float
        Unused (autonomous); kept for the ``rhs(t, y, params)`` convention.
    z : array_like, shape (..., 5n + 2)
    params : PursuitParams
        Must satisfy A1-A4; any lambda in [0, 1] (the field is the shape dynamics written in
        the new variables, so it holds at the endpoints too).

    Returns
    -------
    ndarray, shape (..., 5n + 2)

    Raises
    ------
    InvalidParameterError
        If A1-A4 fail.
    ShapeError, CoincidentAgentsError
        Bad layout or non-positive lengths.

    Examples
    --------
    On M_k only kappa_1 and rho_1 move (`prop:invariantManifold`):

    >>> from beaconpursuit.theory.pure_shape import manifold_pure_shape
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=2.0, alpha0=0.3, alpha=0.2)
    >>> rate = pure_shape_rhs(0.0, manifold_pure_shape(3, 1, 0.7, 1.2), p)
    >>> bool(np.abs(rate[2:]).max() < 1e-14)
    True
    """
    # A change of variables of the shape dynamics: valid for every lambda in [0, 1].
    mu, lam, alpha, alpha0, nu = homogeneous(params, "the shape dynamics (51)", interior=False)
    arr = _as_pure_shape(z, params.n)
    _, rho1, a = split_pure_shape(arr)
    _check_positive_lengths(rho1, a)
    return nu * _shape3_field(arr, params.n, mu, lam, alpha, alpha0)
