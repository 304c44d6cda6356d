r"""Transverse attractivity of the pure-shape manifolds M_k (beyond the paper). Private: the
public names are listed in :mod:`beaconpursuit.theory.pure_shape`.

The paper leaves the attractivity of M_k to future work (remark after Figure 5). This module
linearises the full shape dynamics `CL_dynamics_n_simplified` transversally to M_k along a
trajectory on it and measures finite-time transverse exponents.

Method
------
On M_k every agent has the same shape variables xi_i = xi (see ``docs/pure_shape.md``), so the
Jacobian of `CL_dynamics_n_simplified` there is the block circulant circ(A_0, A_1, 0, ..., A_{-1})
of Sec. `sec:Local_Stability`, now at any point (kappa_1, rho_1) of M_k, not only at an
equilibrium (:func:`synchronous_blocks`). Fourier modes zeta_i = v omega^{ij},
omega = exp(2 pi i/n), decouple it into the 5x5 blocks

.. math:: D_j = A_0 + \omega^j A_1 + \omega^{-j} A_{-1}, \qquad j = 0, \dots, n-1,

(`D_i_defn`). Mode 0 holds the tangent of M_k; modes j = 1..n-1 are transverse. Two more steps
make the transverse problem honest:

* **Scale.** rho_1 grows without bound along spirals, so distances are measured relative to it:
  eta = S^{-1} delta xi with S = diag(rho_1, 1, 1, rho_1, 1) per agent, whose field is
  :math:`\hat D_j = S^{-1} D_j S - (\dot\rho_1/\rho_1)\,\mathrm{diag}(1,0,0,1,0)`. A relative
  deviation of the pure shape is what "approaching M_k" means for a formation that keeps growing.
* **Constraints.** The linearised consistency conditions `FINAL_Constraint_2` of mode j,
  :math:`\hat G_j = (G_0 + \omega^j G_1) S/\rho_1` (2x5), are constant on M_k; their kernel
  (3-dimensional, orthonormal basis N_j) is invariant under :math:`\hat D_j`, and the closure
  `FINAL_Constraint_1` only touches mode 0. The transverse field of mode j is the 3x3 matrix
  :math:`B_j = N_j^H \hat D_j N_j` (:func:`transverse_matrices`), 3(n-1) = 3n-3 transverse
  directions in all: the codimension of M_k in the (3n-1)-dimensional shape space.

The exponents are computed by the QR method (:func:`transverse_exponents`), integrating with a
fixed-step RK4 in the clock :math:`s = \nu\mu t + \nu\tau`, :math:`\tau = \int dt/\rho_1`,
under which every rate stays bounded both for rho_1 -> 0 and rho_1 -> infinity. They are reported
per unit time t and per unit of tau (time in units of the formation's size; for spirals, where
rho_1 ~ t, the natural clock) and per unit log rho_1 (deviations then scale like rho_1^exponent).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import numpy.typing as npt

from ..._types import FloatArray
from ...checks import positive, readonly
from ...errors import InvalidParameterError, show_value
from ...params import PursuitParams
from .flow import reduced_outcomes
from .manifold import manifold_values
from .reduced import asymptote, invariance_margin, reduced_equilibria, reduced_field
from .variables import PHI_B, PSI, RHO_TILDE_B, check_manifold_index, homogeneous

__all__ = [
    "TransverseExponents",
    "attractivity_map",
    "constraint_blocks",
    "spiral_exponents",
    "synchronous_blocks",
    "transverse_basis",
    "transverse_exponents",
    "transverse_matrices",
    "transverse_spectrum",
]


# Per-agent shape indices (rho, kappa, theta, rho_b, kappa_b).
_R, _K, _T, _RB, _KB = range(5)

#: A largest finite-time transverse exponent (per unit tau) below -_ATTRACT_TOL counts as
#: attractive and above +_ATTRACT_TOL as repelling; in between the horizon cannot tell.
_ATTRACT_TOL = 1e-3


def _coefficients(params: PursuitParams) -> tuple[float, float, float, float, float]:
    return homogeneous(params, "the transverse linearisation of M_k")


def _blocks(
    n: int, k: int, coef: tuple[float, ...], kappa1: FloatArray, rho1: FloatArray
) -> FloatArray:
    """(A_0, A_1, A_{-1}) of `CL_dynamics_n_simplified` on M_k, shape (..., 3, 5, 5)."""
    mu, lam, alpha, alpha0, nu = coef
    vals = manifold_values(n, k)
    kappa = kappa1
    theta = kappa1 + vals[PSI]
    kappa_b = kappa1 + vals[PHI_B]
    rho = rho1
    rho_b = rho1 * vals[RHO_TILDE_B]
    gamma = (np.sin(kappa) + np.sin(theta)) / rho
    ck, ct = np.cos(kappa) / rho, np.cos(theta) / rho
    out = np.zeros((*np.shape(kappa1), 3, 5, 5))
    A0, A1, Am = out[..., 0, :, :], out[..., 1, :, :], out[..., 2, :, :]
    # kappa_i' = -mu[(1-lam) sin(kappa_i - alpha) + lam sin(kappa_ib - alpha0)] + lam gamma_i
    dk_dk = -mu * (1 - lam) * np.cos(kappa - alpha)
    dk_dkb = -mu * lam * np.cos(kappa_b - alpha0)
    A0[..., _R, _K] = np.sin(kappa)
    A1[..., _R, _T] = np.sin(theta)
    A0[..., _K, _R] = -lam * gamma / rho
    A0[..., _K, _K] = dk_dk + lam * ck
    A0[..., _K, _KB] = dk_dkb
    A1[..., _K, _T] = lam * ct
    # theta_i' = kappa_i' - gamma_i + gamma_{i-1}
    A0[..., _T, _R] = (1 - lam) * gamma / rho
    A0[..., _T, _K] = dk_dk - (1 - lam) * ck
    A0[..., _T, _T] = ct
    A0[..., _T, _KB] = dk_dkb
    A1[..., _T, _T] = -(1 - lam) * ct
    Am[..., _T, _R] = -gamma / rho
    Am[..., _T, _K] = ck
    # rho_ib' = -cos kappa_ib
    A0[..., _RB, _KB] = np.sin(kappa_b)
    # kappa_ib' = kappa_i' - gamma_i + sin(kappa_ib) / rho_ib
    A0[..., _KB, _R] = (1 - lam) * gamma / rho
    A0[..., _KB, _K] = dk_dk - (1 - lam) * ck
    A0[..., _KB, _RB] = -np.sin(kappa_b) / rho_b**2
    A0[..., _KB, _KB] = dk_dkb + np.cos(kappa_b) / rho_b
    A1[..., _KB, _T] = -(1 - lam) * ct
    return np.asarray(nu)[..., None, None, None] * out


def synchronous_blocks(
    params: PursuitParams, k: int, kappa1: npt.ArrayLike, rho1: npt.ArrayLike
) -> FloatArray:
    r"""The Jacobian blocks of `CL_dynamics_n_simplified` at the point (kappa1, rho1) of M_k.

    The Jacobian is circ(A_0, A_1, 0, ..., A_{-1}): agent i's rate depends on xi_i (A_0),
    xi_{i+1} (A_1) and xi_{i-1} (A_{-1}). At a circling equilibrium these are the paper's
    matrices of Sec. `sec:Local_Stability` (with its q_1, ..., q_5).

    Parameters
    ----------
    params : PursuitParams
        A1-A4.
    k : int
    kappa1, rho1 : array_like, shape (...)

    Returns
    -------
    ndarray, shape (..., 3, 5, 5)
        (A_0, A_1, A_{-1}), rows and columns in the order (rho, kappa, theta, rho_b, kappa_b).
    """
    n, k = check_manifold_index(params.n, k)
    k1, r1 = np.broadcast_arrays(np.asarray(kappa1, float), np.asarray(rho1, float))
    return _blocks(n, k, _coefficients(params), k1, r1)


def constraint_blocks(n: int, k: int) -> FloatArray:
    r"""Linearised consistency conditions `FINAL_Constraint_2` on M_k, scaled by rho_1.

    g^i = (g_1^i, g_2^i) / rho_1 depends on xi_i (block G_0) and xi_{i+1} (block G_1); in the
    scaled variables eta (distances over rho_1) both are constant on M_k.

    Returns
    -------
    ndarray, shape (2, 2, 5)
        (G_0, G_1).
    """
    vals = manifold_values(n, k)
    rb = vals[RHO_TILDE_B]
    a = vals[PHI_B]  # kappa_ib - kappa_i
    c = vals[PHI_B] - vals[PSI]  # kappa_{i+1,b} - theta_{i+1}
    G0 = np.array(
        [
            [1.0, -rb * math.sin(a), 0.0, -math.cos(a), rb * math.sin(a)],
            [0.0, -rb * math.cos(a), 0.0, math.sin(a), rb * math.cos(a)],
        ]
    )
    G1 = np.array(
        [
            [0.0, 0.0, -rb * math.sin(c), -math.cos(c), rb * math.sin(c)],
            [0.0, 0.0, -rb * math.cos(c), math.sin(c), rb * math.cos(c)],
        ]
    )
    return np.stack([G0, G1])


def _omega(n: int) -> npt.NDArray[np.complex128]:
    return np.exp(2j * np.pi * np.arange(1, n) / n)


def transverse_basis(n: int, k: int) -> npt.NDArray[np.complex128]:
    """Orthonormal bases N_j of the physical (constraint-respecting) directions of modes 1..n-1.

    Returns
    -------
    ndarray, shape (n-1, 5, 3), complex
        ``N[j-1]`` spans the kernel of (G_0 + omega^j G_1) in the scaled variables.
    """
    n, k = check_manifold_index(n, k)
    G0, G1 = constraint_blocks(n, k)
    out = np.empty((n - 1, 5, 3), dtype=complex)
    for idx, w in enumerate(_omega(n)):
        _, sv, vh = np.linalg.svd(G0 + w * G1)
        if sv[-1] < 1e-10 * sv[0]:  # pragma: no cover - rank 2 for every k in 1..n-1
            raise InvalidParameterError(f"constraints of mode {idx + 1} are degenerate")
        out[idx] = vh[2:].conj().T
    return out


def _scaled_modes(
    n: int, k: int, coef: tuple[float, ...], kappa1: FloatArray, rho1: FloatArray
) -> npt.NDArray[np.complex128]:
    """hat D_j for j = 1..n-1, shape (..., n-1, 5, 5)."""
    A = _blocks(n, k, coef, kappa1, rho1)
    s = np.ones((*np.shape(rho1), 5))
    s[..., _R] = rho1
    s[..., _RB] = rho1
    # S^{-1} A S: row scaled by 1/s, column by s.
    A = A * s[..., None, None, :] / s[..., None, :, None]
    w = _omega(n)[:, None, None]
    D = A[..., None, 0, :, :] + w * A[..., None, 1, :, :] + np.conj(w) * A[..., None, 2, :, :]
    nu = coef[4]
    c = k * math.pi / n
    rate = nu * 2 * np.sin(kappa1 - c) * math.sin(c) / rho1  # rho_1' / rho_1
    D[..., _R, _R] -= rate[..., None]
    D[..., _RB, _RB] -= rate[..., None]
    return D


def _project(D: npt.NDArray[np.complex128], N: npt.NDArray[np.complex128]) -> Any:
    return np.conj(np.swapaxes(N, -1, -2)) @ D @ N


def transverse_matrices(
    params: PursuitParams, k: int, kappa1: npt.ArrayLike, rho1: npt.ArrayLike
) -> npt.NDArray[np.complex128]:
    r"""The transverse fields B_j = N_j^H hat D_j N_j of modes j = 1..n-1 at (kappa1, rho1).

    The linearised dynamics of a small relative deviation from M_k in mode j is
    c' = B_j(kappa_1(t), rho_1(t)) c, with kappa_1, rho_1 following the reduced flow.

    Returns
    -------
    ndarray, shape (..., n-1, 3, 3), complex
        Modes j and n - j are complex conjugates.
    """
    n, k = check_manifold_index(params.n, k)
    k1, r1 = np.broadcast_arrays(np.asarray(kappa1, float), np.asarray(rho1, float))
    return _project(_scaled_modes(n, k, _coefficients(params), k1, r1), transverse_basis(n, k))


def transverse_spectrum(
    params: PursuitParams, k: int, kappa1: float, rho1: float
) -> npt.NDArray[np.complex128]:
    """Eigenvalues of the frozen transverse fields B_j at one point of M_k.

    At a circling equilibrium these are exact: with the two eigenvalues of the reduced
    Jacobian they make up the 3n - 1 eigenvalues of `CL_dynamics_n_simplified` on the shape
    space, so M_k attracts near a stable equilibrium iff all have negative real part.

    Returns
    -------
    ndarray, shape (n-1, 3), complex
        Per mode j = 1..n-1, sorted by decreasing real part.

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    >>> from beaconpursuit.theory.pure_shape import reduced_equilibria
    >>> e = reduced_equilibria(p, 1)[0]
    >>> bool(transverse_spectrum(p, 1, e.kappa1, e.rho1).real.max() < 0)
    True
    """
    B = transverse_matrices(params, k, float(kappa1), float(rho1))
    ev = np.linalg.eigvals(B)
    order = np.argsort(-ev.real, axis=-1)
    return np.take_along_axis(ev, order, axis=-1)


def spiral_exponents(params: PursuitParams, k: int) -> npt.NDArray[np.complex128]:
    r"""Transverse exponents of the limiting spiral (kappa_1 = kappa_inf, rho_1 -> infinity).

    On M_k the transverse field is exactly affine in 1/rho_1, B_j = P_j + Q_j/rho_1 (the
    mu-terms of `CL_dynamics_n_simplified` do not scale; every other term carries 1/rho_1).
    Per unit tau = int nu dt / rho_1, dc/dtau = (rho_1 P_j + Q_j) c / nu: as rho_1 -> infinity
    P_j (rank 1, eigenvalue -nu mu abs(Z) < 0 on the common rotation of an agent's three angles)
    slaves one direction, and the two slow exponents of mode j tend to the eigenvalues of
    W_j^H Q_j U_j / nu, U_j and W_j the right and left kernels of P_j (first-order
    perturbation of a semisimple zero eigenvalue). Since d log rho_1 = (v / nu) dtau on the
    spiral, v = :attr:`Asymptote.rho1_rate`, a slow deviation scales like
    rho_1^(nu Re(exponent) / v) (``docs/pure_shape.md``).

    Returns
    -------
    ndarray, shape (n-1, 2), complex
        Slow exponents per unit tau for modes j = 1..n-1, sorted by decreasing real part.

    Raises
    ------
    InvalidParameterError
        In the degenerate case Z = 0 of :func:`asymptote`.
    """
    n, k = check_manifold_index(params.n, k)
    coef = _coefficients(params)
    asym = asymptote(params, k)
    if asym.rate == 0.0:
        raise InvalidParameterError(
            f"`params` give Z = 0 on M_{k} (see asymptote): no fast direction, the spiral's "
            "transverse exponents are not of this form"
        )
    kinf = asym.kappa1
    N = transverse_basis(n, k)
    B1 = _project(_scaled_modes(n, k, coef, np.array(kinf), np.array(1.0)), N)
    B2 = _project(_scaled_modes(n, k, coef, np.array(kinf), np.array(2.0)), N)
    Q = 2.0 * (B1 - B2)
    P = 2.0 * B2 - B1
    nu = coef[4]
    out = np.empty((n - 1, 2), dtype=complex)
    for j in range(n - 1):
        u, _sv, vh = np.linalg.svd(P[j])
        right = vh[1:].conj().T  # kernel of P_j (rank 1)
        left = u[:, 1:]  # left kernel
        M = np.linalg.solve(left.conj().T @ right, left.conj().T @ Q[j] @ right) / nu
        ev = np.linalg.eigvals(M)
        out[j] = ev[np.argsort(-ev.real)]
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class TransverseExponents:
    """Finite-time transverse exponents of M_k along one trajectory of the reduced flow.

    Attributes
    ----------
    k : int
    kappa1_start, rho1_start : float
        The trajectory's start on M_k.
    kappa1_final, rho1_final : float
        Where it ended.
    t_final, tau_final : float
        Time, and tau = int nu dt / rho_1, at the end.
    status : str
        "horizon" (ran the whole clock) or "collapse" (rho_1 fell below ``rho1_min``).
    exponents_t : ndarray, shape (n-1, 3)
        Per mode j = 1..n-1 (rows), the three finite-time exponents per unit time.
    exponents_tau : ndarray, shape (n-1, 3)
        The same per unit tau.
    exponents_tau_late : ndarray, shape (n-1, 3)
        Per unit tau over the second half of the clock only (transients dropped); NaN if the
        run ended before.
    exponents_log_rho : ndarray, shape (n-1, 3)
        Per unit log(rho_1): deviations scale like rho_1^exponent; NaN when rho_1 changed by
        less than 10 %.
    max_exponent : float
        Largest of ``exponents_tau_late`` (of ``exponents_tau`` if that is NaN).
    verdict : str
        "attractive" (max_exponent < -tol), "repelling" (> tol) or "undecided"; tol = 1e-3.
    """

    k: int
    kappa1_start: float
    rho1_start: float
    kappa1_final: float
    rho1_final: float
    t_final: float
    tau_final: float
    status: str
    exponents_t: FloatArray
    exponents_tau: FloatArray
    exponents_tau_late: FloatArray
    exponents_log_rho: FloatArray
    max_exponent: float
    verdict: str

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form, for JSON (NaN stays NaN)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = v.tolist() if isinstance(v, np.ndarray) else v
        return out


def _verdict(x: FloatArray) -> npt.NDArray[np.str_]:
    return np.where(
        x < -_ATTRACT_TOL, "attractive", np.where(x > _ATTRACT_TOL, "repelling", "undecided")
    )


def _ftle_batch(
    n: int,
    k: int,
    coef: tuple[Any, ...],
    kappa0: FloatArray,
    rho0: FloatArray,
    *,
    s_final: float,
    ds: float,
    rho1_min: float,
    qr_every: int = 5,
) -> dict[str, Any]:
    """QR-method transverse exponents for a batch of G trajectories on M_k (fixed-step RK4).

    The clock is s with ds/dt = nu (mu + 1/rho_1): every rate is then O(1) whether rho_1 is
    small or large. ``coef`` entries are scalars or arrays of shape (G,).
    """
    N = transverse_basis(n, k)
    NH = np.conj(np.swapaxes(N, -1, -2))
    mu = np.asarray(coef[0], dtype=float)
    nu = np.asarray(coef[4], dtype=float)
    G = kappa0.shape[0]
    y = np.stack([kappa0, rho0, np.zeros(G), np.zeros(G)], axis=-1)
    Q = np.broadcast_to(np.eye(3, dtype=complex), (G, n - 1, 3, 3)).copy()
    L = np.zeros((G, n - 1, 3))
    alive = np.ones(G, dtype=bool)
    steps = max(2, math.ceil(s_final / ds))
    mid = steps // 2
    L_mid = np.full_like(L, np.nan)
    y_mid = np.full_like(y, np.nan)

    def field(y: FloatArray, Q: Any) -> tuple[FloatArray, Any]:
        kap, rho = y[:, 0], y[:, 1]
        dk, dr = reduced_field(n, k, coef, kap, rho)
        h = rho / (nu * (mu * rho + 1.0)) * alive  # dt/ds; frozen once stopped
        B = NH @ _scaled_modes(n, k, coef, kap, rho) @ N
        dy = np.stack([dk * h, dr * h, h, nu * h / rho], axis=-1)
        return dy, h[:, None, None, None] * (B @ Q)

    for step in range(1, steps + 1):
        k1y, k1q = field(y, Q)
        k2y, k2q = field(y + 0.5 * ds * k1y, Q + 0.5 * ds * k1q)
        k3y, k3q = field(y + 0.5 * ds * k2y, Q + 0.5 * ds * k2q)
        k4y, k4q = field(y + ds * k3y, Q + ds * k3q)
        y = y + ds / 6 * (k1y + 2 * k2y + 2 * k3y + k4y)
        Q = Q + ds / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        if step % qr_every == 0 or step in (steps, mid):
            q, r = np.linalg.qr(Q)
            L += np.log(np.abs(np.diagonal(r, axis1=-2, axis2=-1)))
            Q = q
        alive &= y[:, 1] > rho1_min
        if step == mid:
            L_mid = np.where(alive[:, None, None], L, np.nan)
            y_mid = np.where(alive[:, None], y, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        t, tau = y[:, 2][:, None, None], y[:, 3][:, None, None]
        late = (L - L_mid) / (tau - y_mid[:, 3][:, None, None])
        log_rho = np.log(y[:, 1] / rho0)[:, None, None]
        per_log_rho = np.where(np.abs(log_rho) > math.log(1.1), L / log_rho, np.nan)
        out = {
            "kappa1": y[:, 0],
            "rho1": y[:, 1],
            "t": y[:, 2],
            "tau": y[:, 3],
            "collapsed": ~alive,
            "exponents_t": L / t,
            "exponents_tau": L / tau,
            "exponents_tau_late": late,
            "exponents_log_rho": per_log_rho,
        }
    best = np.nanmax(np.where(np.isnan(late), L / tau, late).reshape(G, -1), axis=-1)
    out["max_exponent"] = best
    return out


def transverse_exponents(
    params: PursuitParams,
    k: int,
    kappa1: float,
    rho1: float,
    *,
    s_final: float = 200.0,
    ds: float = 0.02,
    rho1_min: float = 1e-3,
) -> TransverseExponents:
    r"""Finite-time transverse exponents of M_k along the reduced trajectory from (kappa1, rho1).

    Integrates the reduced flow `eqn:dynamics_on_manifold` together with the transverse
    variational equations c' = B_j c of every mode (:func:`transverse_matrices`), by RK4 with
    a fixed step ``ds`` of the clock s = nu mu t + tau, re-orthonormalising (QR) as it goes.

    Parameters
    ----------
    params : PursuitParams
        A1-A4.
    k : int
    kappa1, rho1 : float
        Start on M_k.
    s_final : float
        Length of the clock; about nu mu t for large rho_1.
    ds : float
        RK4 step of the clock.
    rho1_min : float
        Stop (status "collapse") when rho_1 falls below this: the agents collide.

    Returns
    -------
    TransverseExponents

    Notes
    -----
    Along a trajectory that settles on a circling equilibrium the late exponents tend to the
    real parts of :func:`transverse_spectrum` there (times rho_1*/nu per unit tau). Along a
    spiral (rho_1 -> infinity) the tau clock runs only like log t, so a finite horizon sees
    little of the slow modes: :func:`spiral_exponents` gives their limit.

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    >>> r = transverse_exponents(p, 1, 1.2, 1.0, s_final=40.0, ds=0.05)
    >>> r.verdict
    'attractive'
    """
    n, k = check_manifold_index(params.n, k)
    coef = _coefficients(params)
    _check_clock(s_final, ds, rho1_min)
    if not (math.isfinite(rho1) and rho1 > rho1_min and math.isfinite(kappa1)):
        raise InvalidParameterError(
            f"`rho1` must be finite and > rho1_min = {rho1_min}, `kappa1` finite; got "
            f"rho1={rho1}, kappa1={kappa1}"
        )
    res = _ftle_batch(
        n,
        k,
        coef,
        np.array([float(kappa1)]),
        np.array([float(rho1)]),
        s_final=s_final,
        ds=ds,
        rho1_min=rho1_min,
    )

    def arr(name: str) -> FloatArray:
        return readonly(res[name][0])

    best = float(res["max_exponent"][0])
    return TransverseExponents(
        k=k,
        kappa1_start=float(kappa1),
        rho1_start=float(rho1),
        kappa1_final=float(res["kappa1"][0]),
        rho1_final=float(res["rho1"][0]),
        t_final=float(res["t"][0]),
        tau_final=float(res["tau"][0]),
        status="collapse" if res["collapsed"][0] else "horizon",
        exponents_t=arr("exponents_t"),
        exponents_tau=arr("exponents_tau"),
        exponents_tau_late=arr("exponents_tau_late"),
        exponents_log_rho=arr("exponents_log_rho"),
        max_exponent=best,
        verdict=str(_verdict(np.array(best))),
    )


def _check_clock(s_final: float, ds: float, rho1_min: float) -> None:
    for name, value in (("s_final", s_final), ("ds", ds), ("rho1_min", rho1_min)):
        positive(name, value)
    if ds > s_final:
        raise InvalidParameterError(f"`ds` must be <= `s_final` = {s_final}, got {ds}")


def _limit_exponent(
    params: PursuitParams, k: int, outcome: str, kappa1: float, rho1: float
) -> float:
    """Largest transverse real part at the limit of a reduced trajectory.

    Per unit time at the circling equilibrium reached (:func:`transverse_spectrum`): the
    stable one, or the one the trajectory starts on at (kappa1, rho1); per unit tau on the
    asymptotic spiral (:func:`spiral_exponents`); NaN for a collapse or an undetermined outcome.
    """
    if outcome == "circling":
        eq = min(
            reduced_equilibria(params, k),
            key=lambda e: (
                not e.stable,
                abs(math.remainder(kappa1 - e.kappa1, 2 * math.pi)) + abs(rho1 / e.rho1 - 1),
            ),
        )
        return float(transverse_spectrum(params, k, eq.kappa1, eq.rho1).real.max())
    if outcome in ("spiral-out", "spiral-in-then-out"):
        try:
            return float(spiral_exponents(params, k).real.max())
        except InvalidParameterError:
            return math.nan
    return math.nan


def attractivity_map(
    n: int,
    k: int,
    alpha0: npt.ArrayLike,
    alpha: npt.ArrayLike,
    *,
    lam: npt.ArrayLike = 0.5,
    mu: float = 2.0,
    start: tuple[float, float] | None = None,
    s_final: float = 100.0,
    ds: float = 0.05,
    rho1_min: float = 1e-3,
    s_long: float = 4000.0,
) -> Any:
    r"""Where M_k attracts: transverse exponents over a grid of (lam, alpha0, alpha).

    For every grid point (A1-A4 with the given mu, speed 1) the reduced trajectory from
    ``start`` is integrated with its transverse variational equations
    (:func:`transverse_exponents`, all points in one vectorised RK4), and its limit is
    examined with :func:`reduced_outcomes`: a stable circling equilibrium (exact transverse
    spectrum there), the asymptotic spiral (:func:`spiral_exponents`), a collapse, or an
    undetermined outcome (only the finite-time estimate is then available).

    Parameters
    ----------
    n, k : int
    alpha0, alpha : array_like, shape (A,) and (B,)
        Grid of the bearing offsets (radians).
    lam : float or array_like, shape (L,)
    mu : float
        Only scales space and time (``docs/pure_shape.md``): exponents per unit tau and all
        verdicts do not depend on it.
    start : (float, float) or None
        (kappa1, rho1) on M_k; default (k pi/n + pi/2, 1/mu), the middle of Delta.
    s_final, ds, rho1_min : float
        Clock, step and collapse threshold of :func:`transverse_exponents`.
    s_long : float
        Clock of the (compiled) reduced integration that decides the outcome
        (:func:`reduced_outcomes`), about mu t.

    Returns
    -------
    xarray.Dataset
        Dimensions ("lam", "alpha0", "alpha") (plus "mode", "exponent" for the spectra), with
        variables

        * ``margin`` - D_k of `eqn:invarianceCondition` (> 0: circling equilibria on M_k),
        * ``outcome`` - of the reduced trajectory, one of :data:`OUTCOMES`,
        * ``limit_exponent`` - largest transverse real part at the limit: per unit time at a
          circling equilibrium, per unit tau on the spiral; NaN otherwise,
        * ``ftle`` - largest finite-time exponent per unit tau (late half of the run),
        * ``exponents_tau`` - all finite-time exponents per unit tau, (..., mode, exponent),
        * ``attractive`` - the limit exponent < 0 where there is one, else ``ftle`` < -1e-3,
        * ``kappa1_final``, ``rho1_final`` - where the reduced trajectory ended.

    Examples
    --------
    >>> ds = attractivity_map(3, 1, [np.pi / 4], [np.pi / 6], lam=0.5, mu=1.0, s_final=20.0)
    >>> str(ds.outcome.item()), bool(ds.attractive.item())
    ('circling', True)
    """
    import xarray as xr

    n, k = check_manifold_index(n, k)
    a0 = np.atleast_1d(np.asarray(alpha0, dtype=float))
    al = np.atleast_1d(np.asarray(alpha, dtype=float))
    lm = np.atleast_1d(np.asarray(lam, dtype=float))
    for name, arr in (("alpha0", a0), ("alpha", al), ("lam", lm)):
        if arr.ndim != 1 or not np.isfinite(arr).all():
            raise InvalidParameterError(
                f"`{name}` must be a finite 1-D grid, got {show_value(arr)}"
            )
    LL, AA, BB = np.meshgrid(lm, a0, al, indexing="ij")
    grid = [
        PursuitParams.from_common(n, lam=float(x), mu=float(mu), alpha0=float(y), alpha=float(z))
        for x, y, z in zip(LL.ravel(), AA.ravel(), BB.ravel(), strict=True)
    ]
    kappa0, rho0 = start if start is not None else (k * math.pi / n + math.pi / 2, 1.0 / mu)
    G = len(grid)
    _check_clock(s_final, ds, rho1_min)
    coef = (float(mu), LL.ravel(), BB.ravel(), AA.ravel(), 1.0)
    res = _ftle_batch(
        n,
        k,
        coef,
        np.full(G, float(kappa0)),
        np.full(G, float(rho0)),
        s_final=s_final,
        ds=ds,
        rho1_min=rho1_min,
    )
    outcomes = reduced_outcomes(grid, k, (float(kappa0), float(rho0)), s_final=s_long)
    outcome = [o for o, _ in outcomes]
    limit = [
        _limit_exponent(p, k, o, float(kappa0), float(rho0))
        for p, o in zip(grid, outcome, strict=True)
    ]
    shape = LL.shape
    lim = np.array(limit).reshape(shape)
    ftle = res["max_exponent"].reshape(shape)
    attractive = np.where(np.isnan(lim), ftle < -_ATTRACT_TOL, lim < 0)
    dims = ("lam", "alpha0", "alpha")
    return xr.Dataset(
        {
            "margin": (dims, np.array([invariance_margin(p, k) for p in grid]).reshape(shape)),
            "outcome": (dims, np.array(outcome).reshape(shape)),
            "limit_exponent": (dims, lim),
            "ftle": (dims, ftle),
            "exponents_tau": (
                (*dims, "mode", "exponent"),
                res["exponents_tau"].reshape((*shape, n - 1, 3)),
            ),
            "attractive": (dims, attractive),
            "kappa1_final": (dims, res["kappa1"].reshape(shape)),
            "rho1_final": (dims, res["rho1"].reshape(shape)),
        },
        coords={
            "lam": lm,
            "alpha0": a0,
            "alpha": al,
            "mode": np.arange(1, n),
            "exponent": [0, 1, 2],
        },
        attrs={
            "n": n,
            "k": k,
            "mu": float(mu),
            "kappa1_start": float(kappa0),
            "rho1_start": float(rho0),
            "s_final": float(s_final),
            "ds": float(ds),
            "method": "QR transverse exponents, scaled variables, RK4 in s = mu t + tau",
        },
    )
