"""Closed forms of Sec. `sec:Local_Stability` (private; the public table is
:mod:`beaconpursuit.theory.stability`).

The leftmost-branch circling equilibrium under A1-A4 (`remark:leftbranch`): the blocks A0, A1,
A_{-1}, `D_i_defn`, `P_k_Char_Poly`, `abcd_DEFN`, `Char_Poly_k_Factor`, `poly_CoEff_Defn`, the
conditions `NeCeSSaRy_CONDn_MAIN` and the corollaries, vectorised over numpy broadcasting, and the
spectrum by modes. ``m`` is the label of Theorem `prop:existenceProp` (kappa_i = m pi / n); a
clockwise m is handled through its mirror image (see :mod:`beaconpursuit.theory.stability`).
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from ..._types import FloatArray
from ...checks import integers, readonly, reals
from ...errors import InvalidParameterError, ShapeError, show_value
from ..assumptions import open_lambda
from . import kernels as _kern

# Mirror of the shape variables: (rho, kappa, theta, rho_b, kappa_b) -> (rho, -kappa, ...).
_MIRROR = np.array([1.0, -1.0, -1.0, 1.0, -1.0])


class _Frame(NamedTuple):
    """The leftmost equilibrium in its counter-clockwise frame, broadcast, with safe values."""

    s: npt.NDArray[np.int64]  # direction, 0 where no equilibrium (m = 0 or n mod 2n)
    lam: FloatArray
    beta: FloatArray  # m' pi / n in (0, pi); pi/2 where s = 0
    alpha_star: FloatArray  # beta - alpha' (counter-clockwise frame)
    alpha0: FloatArray  # alpha0' (counter-clockwise frame)
    a: FloatArray
    exists: npt.NDArray[np.bool_]


def broadcast_frame(lam: Any, alpha: Any, alpha0: Any, m: Any, n: Any) -> _Frame:
    lam_ = open_lambda("Theorem 2", lam)
    al = reals("alpha", alpha, note=" (radians)")
    a0 = reals("alpha0", alpha0, note=" (radians)")
    m_ = integers("m", m)
    n_ = integers("n", n, 2)
    lam_, al, a0, m_, n_ = np.broadcast_arrays(lam_, al, a0, m_, n_)
    mm = np.mod(m_, 2 * n_)
    s = np.where((mm == 0) | (mm == n_), 0, np.where(mm < n_, 1, -1))
    mp = np.where(s < 0, 2 * n_ - mm, mm)
    beta = np.where(s == 0, 0.5 * np.pi, mp * np.pi / n_)
    al = np.where(s < 0, -al, al)
    a0 = np.where(s < 0, -a0, a0)
    ast = beta - al
    a = np.cos(a0) + (1.0 / lam_ - 1.0) * np.sin(ast)
    exists = (s != 0) & (a > 0.0)
    return _Frame(s, lam_, beta, ast, a0, a, exists)


def _nan_where(mask: npt.NDArray[np.bool_], value: Any) -> Any:
    """NaN (or NaN + NaN j) where ``mask`` is False, broadcasting mask over trailing axes."""
    value = np.asarray(value)
    extra = value.ndim - mask.ndim
    keep = mask.reshape(mask.shape + (1,) * extra)
    return np.where(keep, value, np.nan)


class ABD(NamedTuple):
    """a, b, d of `abcd_DEFN` (arrays, broadcast shape)."""

    a: FloatArray
    b: FloatArray
    d: FloatArray


class QCoefficients(NamedTuple):
    """q1..q5 of the linearisation blocks (arrays, broadcast shape)."""

    q1: FloatArray
    q2: FloatArray
    q3: FloatArray
    q4: FloatArray
    q5: FloatArray


class Blocks(NamedTuple):
    """A0, A1, A_{-1}, each of shape (..., 5, 5): zeta_i' = A0 z_i + A1 z_{i+1} + A_{-1} z_{i-1}."""

    A0: FloatArray
    A1: FloatArray
    Am1: FloatArray


class CubicCoefficients(NamedTuple):
    """c~, c^, d~, d^, e~, e^ of `poly_CoEff_Defn` (arrays, broadcast shape)."""

    c_tilde: FloatArray
    c_hat: FloatArray
    d_tilde: FloatArray
    d_hat: FloatArray
    e_tilde: FloatArray
    e_hat: FloatArray


class Factorisation(NamedTuple):
    """`Char_Poly_k_Factor`: P_k = quadratic * cubic, coefficients highest power first."""

    quadratic: npt.NDArray[np.complex128]  # (..., 3): x^2 + mu^2 a^2
    cubic: npt.NDArray[np.complex128]  # (..., 4)


class Margin(NamedTuple):
    """Output of :func:`spectral_abscissa` (arrays, broadcast shape).

    spectral_abscissa is the largest real part of the 3n - 1 shape-space eigenvalues (NaN where
    there is no equilibrium; < 0: stable); mode the k <= n/2 that carries it (k and n - k have
    conjugate roots; -1 where none); frequency its imaginary part (>= 0); holds the corrected
    Theorem `THM:MAIN_Stability`; exists the existence of the equilibrium (Theorem
    `prop:existenceProp`). ``margin`` is an alias of ``spectral_abscissa`` (the name it had; not
    a gain or phase margin).
    """

    spectral_abscissa: FloatArray
    mode: npt.NDArray[np.int64]
    frequency: FloatArray
    holds: npt.NDArray[np.bool_]
    exists: npt.NDArray[np.bool_]

    @property
    def margin(self) -> FloatArray:
        """Alias of :attr:`spectral_abscissa`."""
        return self.spectral_abscissa


# -- closed forms --------------------------------------------------------------------------------


def equilibrium_exists(
    lam: npt.ArrayLike, alpha: npt.ArrayLike, alpha0: npt.ArrayLike, m: npt.ArrayLike,
    n: npt.ArrayLike,
) -> npt.NDArray[np.bool_]:  # fmt: skip
    r"""Whether the leftmost-branch equilibrium (A4) exists, `Proposition_4` / `CoNd__2`.

    .. math:: \sin(m\pi/n) \ne 0, \qquad
              \lambda\cos\alpha_0 + s(1-\lambda)\sin\alpha^* > 0, \quad s = \mathrm{sign}
              \sin(m\pi/n).

    Agents that share a point of the orbit (gcd(m, n) > 1) are not excluded here: the shape
    dynamics have a fixed point there, though two non-neighbours collide in the plane.

    Returns
    -------
    ndarray of bool, broadcast shape of the inputs

    Examples
    --------
    >>> equilibrium_exists(0.5, 0.1, [0.0, 3.0], 1, 3).tolist()
    [True, False]
    """
    return broadcast_frame(lam, alpha, alpha0, m, n).exists


def abd_coefficients(
    lam: npt.ArrayLike, alpha: npt.ArrayLike, alpha0: npt.ArrayLike, m: npt.ArrayLike,
    n: npt.ArrayLike,
) -> ABD:  # fmt: skip
    r"""a, b, d of `abcd_DEFN` (NaN where there is no equilibrium).

    .. math::
        a = \cos\alpha_0 + (\tfrac1\lambda - 1)\sin\alpha^*, \quad
        b = \lambda\sin\alpha_0 + (1-\lambda)\cos\alpha^*, \quad
        d = a + (1-\lambda)\cos\alpha^*\cot(\tfrac{m\pi}{n}),

    with alpha* = m pi / n - alpha, in the counter-clockwise frame (for a clockwise m the mirror
    image's values). a > 0 is the existence condition; rho_b = 1 / (mu a).

    Parameters
    ----------
    lam, alpha, alpha0 : array_like
        lambda in (0, 1); bearing offsets (radians).
    m, n : array_like of int
        Leftmost-branch label and number of agents (>= 2).

    Returns
    -------
    ABD
        Arrays of the broadcast shape.

    Examples
    --------
    >>> c = abd_coefficients(0.5, 0.0, 0.0, 1, 4)
    >>> [round(float(v), 6) for v in c]
    [1.707107, 0.353553, 2.06066]
    """
    f = broadcast_frame(lam, alpha, alpha0, m, n)
    b = f.lam * np.sin(f.alpha0) + (1.0 - f.lam) * np.cos(f.alpha_star)
    d = f.a + (1.0 - f.lam) * np.cos(f.alpha_star) / np.tan(f.beta)
    return ABD(*(_nan_where(f.exists, v) for v in (f.a, b, d)))


def q_coefficients(
    lam: npt.ArrayLike, mu: npt.ArrayLike, alpha: npt.ArrayLike, alpha0: npt.ArrayLike,
    m: npt.ArrayLike, n: npt.ArrayLike,
) -> QCoefficients:  # fmt: skip
    r"""q1..q5 of the linearisation blocks (Sec. `sec:Local_Stability`).

    .. math::
        q_1 = \tfrac{\mu^2}{2} a^2 \csc\tfrac{m\pi}{n}, \quad
        q_2 = \tfrac{\mu}{2} a \cot\tfrac{m\pi}{n}, \quad
        q_3 = \mu(1-\lambda)\cos\alpha^*, \quad
        q_4 = -2 q_1 \sin\tfrac{m\pi}{n} = -\mu^2 a^2, \quad
        q_5 = -\mu\lambda\sin\alpha_0.

    Checked against a finite-difference Jacobian: all five are right as printed. In terms of
    the orbit, q1 = gamma / rho_i, q2 = cos(kappa_i) / rho_i with gamma = 1 / rho_b.

    Returns
    -------
    QCoefficients
        Arrays of the broadcast shape (counter-clockwise frame; NaN where no equilibrium).
    """
    f = broadcast_frame(lam, alpha, alpha0, m, n)
    mu_ = reals("mu", mu, above=0.0)
    sb = np.sin(f.beta)
    q1 = 0.5 * mu_**2 * f.a**2 / sb
    q2 = 0.5 * mu_ * f.a / np.tan(f.beta)
    q3 = mu_ * (1.0 - f.lam) * np.cos(f.alpha_star)
    q4 = -2.0 * q1 * sb
    q5 = -mu_ * f.lam * np.sin(f.alpha0)
    return QCoefficients(*(_nan_where(f.exists, v) for v in (q1, q2, q3, q4, q5)))


def linearization_blocks(
    lam: npt.ArrayLike, mu: npt.ArrayLike, alpha: npt.ArrayLike, alpha0: npt.ArrayLike,
    m: npt.ArrayLike, n: npt.ArrayLike,
) -> Blocks:  # fmt: skip
    r"""The blocks A0, A1, A_{-1} of the linearisation at the leftmost equilibrium.

    .. math:: \dot\zeta_i = A_0\zeta_i + A_1\zeta_{i+1} + A_{-1}\zeta_{i-1}

    A1 is printed as a 5 x 5 matrix whose only non-zero *row* is
    (sin(m pi/n), -lam q2, (1-lam) q2, 0, (1-lam) q2), then transposed: that row is the third
    *column* of A1, the derivatives of agent i's equations with respect to theta_{i+1}
    (``docs/errata.md``). A_{-1} is not transposed: its third row (-q1, q2, 0, 0, 0) holds the
    derivatives of theta_i' with respect to rho_{i-1} and kappa_{i-1}.

    For a clockwise label m the blocks are S A S, S = diag(1, -1, -1, 1, -1), those of the
    mirror image, so that they are the Jacobian blocks of the clockwise equilibrium itself.

    Returns
    -------
    Blocks
        A0, A1, Am1 of shape (..., 5, 5) (NaN where there is no equilibrium).

    Examples
    --------
    >>> B = linearization_blocks(0.5, 1.0, 0.1, 0.2, 1, 3)
    >>> B.A1.shape, bool(B.A1[0, 2] == np.sin(np.pi / 3)), bool(np.all(B.A1[:, [0, 1, 3, 4]] == 0))
    ((5, 5), True, True)
    """
    f = broadcast_frame(lam, alpha, alpha0, m, n)
    q1, q2, q3, q4, q5 = q_coefficients(lam, mu, alpha, alpha0, m, n)
    L = f.lam
    shape = np.broadcast(q1, L).shape
    A0 = np.zeros((*shape, 5, 5))
    A1 = np.zeros_like(A0)
    Am = np.zeros_like(A0)
    sb = np.sin(f.beta)
    A0[..., 0, 1] = sb
    A0[..., 1, 0] = -L * q1
    A0[..., 1, 1] = L * q2 - q3
    A0[..., 1, 4] = q5
    A0[..., 2, 0] = (1 - L) * q1
    A0[..., 2, 1] = -(1 - L) * q2 - q3
    A0[..., 2, 2] = -q2
    A0[..., 2, 4] = q5
    A0[..., 3, 4] = 1.0
    A0[..., 4, 0] = (1 - L) * q1
    A0[..., 4, 1] = -(1 - L) * q2 - q3
    A0[..., 4, 3] = q4
    A0[..., 4, 4] = q5
    A1[..., 0, 2] = sb
    A1[..., 1, 2] = -L * q2
    A1[..., 2, 2] = (1 - L) * q2
    A1[..., 4, 2] = (1 - L) * q2
    Am[..., 2, 0] = -q1
    Am[..., 2, 1] = q2
    out = []
    cw = (f.s < 0)[..., None, None]
    flip = _MIRROR[:, None] * _MIRROR[None, :]
    for A in (A0, A1, Am):
        A = np.where(cw, A * flip, A)
        out.append(_nan_where(f.exists, A))
    return Blocks(*out)


def block_circulant(blocks: Blocks, n: int) -> FloatArray:
    r"""The Jacobian :math:`\hat A = \mathrm{circ}(A_0, A_1, 0, \dots, 0, A_{-1})`, (5n, 5n).

    Row block i holds A0 at column block i, A1 at i+1 and A_{-1} at i-1 (mod n), in the
    agent-major order of the shape vector (index 5 i + j). For n = 2 the two off-diagonal blocks
    add up (agent i+1 = agent i-1).

    Parameters
    ----------
    blocks : Blocks
        With A0, A1, Am1 of shape (5, 5).
    n : int
        Number of agents, >= 2.

    Returns
    -------
    ndarray, shape (5n, 5n)
    """
    n = int(integers("n", n, 2))
    A0, A1, Am = (np.asarray(b, dtype=float) for b in blocks)
    if A0.shape != (5, 5) or A1.shape != (5, 5) or Am.shape != (5, 5):
        raise ShapeError(f"`blocks` must hold three (5, 5) matrices, got {A0.shape}")
    eye = np.eye(n)
    return (
        np.kron(eye, A0)
        + np.kron(np.roll(eye, 1, axis=1), A1)
        + np.kron(np.roll(eye, -1, axis=1), Am)
    )


def d_blocks(blocks: Blocks, n: npt.ArrayLike, k: npt.ArrayLike | None = None) -> Any:
    r"""The diagonal blocks of the Fourier-transformed Jacobian, `D_i_defn`.

    .. math:: D_k = A_0 + \omega^k A_1 + \omega^{-k} A_{-1}, \qquad \omega = e^{2\pi j/n}

    Parameters
    ----------
    blocks : Blocks
        A0, A1, Am1 of shape (..., 5, 5).
    n : int or array_like of int
    k : array_like of int or None
        Modes; None gives every k = 0..n-1 on a new axis -3 (then n must be a scalar).

    Returns
    -------
    ndarray of complex, shape (..., 5, 5), or (..., n, 5, 5) for ``k=None``
    """
    A0, A1, Am = (np.asarray(b, dtype=float) for b in blocks)
    if k is None:
        nn = int(integers("n", n, 2))
        kk = np.arange(nn)
        w = np.exp(2j * np.pi * kk / nn)[:, None, None]
        return A0[..., None, :, :] + w * A1[..., None, :, :] + Am[..., None, :, :] / w
    nn = integers("n", n, 2)
    w = np.exp(2j * np.pi * integers("k", k) / nn)[..., None, None]
    return A0 + w * A1 + Am / w


def characteristic_polynomials(
    lam: npt.ArrayLike, mu: npt.ArrayLike, alpha: npt.ArrayLike, alpha0: npt.ArrayLike,
    m: npt.ArrayLike, n: npt.ArrayLike, k: npt.ArrayLike,
) -> npt.NDArray[np.complex128]:  # fmt: skip
    r"""The characteristic polynomial P_k(x) of D_k as printed, `P_k_Char_Poly`.

    .. math::
        P_k(x) = x^5 + \mu[b + \tfrac a2(1-\lambda)(1-\omega^k)\cot\tfrac{m\pi}{n}]x^4
        + \tfrac{\mu^2 a}{2}[2a + (1-\omega^k)d + \lambda a(1+\omega^k)]x^3 \\
        + \{\tfrac{\mu^3a^2}{2}(1-\lambda)(1-\omega^k)(\cos\alpha^* + a\cot\tfrac{m\pi}{n})
        + \mu^3a^2b\}x^2
        + \tfrac{\mu^4a^3}{2}[(1-\omega^k)d + \lambda a(1+\omega^k)]x
        + \tfrac{\mu^5a^4}{2}(1-\omega^k)(1-\lambda)\cos\alpha^*

    Checked against ``np.poly(D_k)``: right as printed.

    Returns
    -------
    ndarray of complex, shape (..., 6)
        Coefficients, highest power first (``np.roots`` order).
    """
    f = broadcast_frame(lam, alpha, alpha0, m, n)
    mu_ = reals("mu", mu, above=0.0)
    a, b, d = abd_coefficients(lam, alpha, alpha0, m, n)
    n_ = integers("n", n, 2)
    w = np.exp(2j * np.pi * integers("k", k) / n_)
    L = f.lam
    cot = 1.0 / np.tan(f.beta)
    ca = np.cos(f.alpha_star)
    c4 = mu_ * (b + 0.5 * a * (1 - L) * (1 - w) * cot)
    c3 = 0.5 * mu_**2 * a * (2 * a + (1 - w) * d + L * a * (1 + w))
    c2 = 0.5 * mu_**3 * a**2 * (1 - L) * (1 - w) * (ca + a * cot) + mu_**3 * a**2 * b
    c1 = 0.5 * mu_**4 * a**3 * ((1 - w) * d + L * a * (1 + w))
    c0 = 0.5 * mu_**5 * a**4 * (1 - w) * (1 - L) * ca
    c5 = np.ones_like(c4)
    return np.stack(np.broadcast_arrays(c5, c4, c3, c2, c1, c0), axis=-1)


def cubic_coefficients(
    lam: npt.ArrayLike, alpha: npt.ArrayLike, alpha0: npt.ArrayLike, m: npt.ArrayLike,
    n: npt.ArrayLike, k: npt.ArrayLike,
) -> CubicCoefficients:  # fmt: skip
    r"""c~_k, c^_k, d~_k, d^_k, e~_k, e^_k of `poly_CoEff_Defn` (right as printed).

    .. math::
        \tilde c_k = b + a(1-\lambda)s_k^2\cot\tfrac{m\pi}{n}, \quad
        \hat c_k = a(1-\lambda)s_kc_k\cot\tfrac{m\pi}{n}, \quad
        \tilde d_k = d s_k^2 + \lambda a c_k^2, \\
        \hat d_k = (\lambda a - d)s_kc_k, \quad
        \tilde e_k = (1-\lambda)\cos\alpha^* s_k^2, \quad
        \hat e_k = (1-\lambda)\cos\alpha^* s_kc_k,

    with s_k = sin(k pi / n), c_k = cos(k pi / n).

    Returns
    -------
    CubicCoefficients
        Arrays of the broadcast shape.
    """
    f = broadcast_frame(lam, alpha, alpha0, m, n)
    a, b, d = abd_coefficients(lam, alpha, alpha0, m, n)
    t = integers("k", k) * np.pi / integers("n", n, 2)
    sk, ck = np.sin(t), np.cos(t)
    one = 1.0 - f.lam
    cot = 1.0 / np.tan(f.beta)
    ca = np.cos(f.alpha_star)
    return CubicCoefficients(
        b + a * one * sk**2 * cot,
        a * one * sk * ck * cot,
        d * sk**2 + f.lam * a * ck**2,
        (f.lam * a - d) * sk * ck,
        one * ca * sk**2,
        one * ca * sk * ck,
    )


def factor_polynomials(
    lam: npt.ArrayLike, mu: npt.ArrayLike, alpha: npt.ArrayLike, alpha0: npt.ArrayLike,
    m: npt.ArrayLike, n: npt.ArrayLike, k: npt.ArrayLike,
) -> Factorisation:  # fmt: skip
    r"""The factorisation `Char_Poly_k_Factor` of P_k (right as printed).

    .. math::
        P_k(x) = (x^2 + \mu^2a^2)\,[x^3 + \mu(\tilde c_k - j\hat c_k)x^2
        + \mu^2a(\tilde d_k + j\hat d_k)x + \mu^3a^2(\tilde e_k - j\hat e_k)]

    The quadratic's roots +-j mu a are constraint eigenvalues for every k; at k = 0 the cubic is
    x (x^2 + mu b x + lam mu^2 a^2), and its root 0 is the constraint eigenvalue of the cycle
    closure.

    Returns
    -------
    Factorisation
        quadratic (..., 3) and cubic (..., 4) complex coefficients, highest power first.
    """
    mu_ = reals("mu", mu, above=0.0)
    a = abd_coefficients(lam, alpha, alpha0, m, n).a
    c = cubic_coefficients(lam, alpha, alpha0, m, n, k)
    one = np.ones(np.broadcast(mu_, c.c_tilde).shape)
    quad = np.stack([one, 0 * one, mu_**2 * a**2 * one], axis=-1).astype(complex)
    cubic = np.stack(
        np.broadcast_arrays(
            one,
            mu_ * (c.c_tilde - 1j * c.c_hat),
            mu_**2 * a * (c.d_tilde + 1j * c.d_hat),
            mu_**3 * a**2 * (c.e_tilde - 1j * c.e_hat),
        ),
        axis=-1,
    )
    return Factorisation(quad, cubic.astype(complex))


def theorem_conditions(
    lam: npt.ArrayLike, alpha: npt.ArrayLike, alpha0: npt.ArrayLike, m: npt.ArrayLike,
    n: npt.ArrayLike, k: npt.ArrayLike,
) -> FloatArray:  # fmt: skip
    r"""The three values of `NeCeSSaRy_CONDn_MAIN` for mode k, as printed.

    .. math::
        \tilde c_k, \quad
        \tilde c_k(\tilde c_k\tilde d_k - a\tilde e_k) - \hat d_k(\tilde c_k\hat c_k + a\hat d_k),
        \quad \Gamma_k^2\tilde e_k + \Gamma_k\Lambda_k\hat d_k - \Lambda_k^2\tilde c_k,

    with Gamma_k, Lambda_k of Theorem `THM:MAIN_Stability`. For k != 0 the cubic factor has all
    roots in the open left half plane if and only if all three are > 0. At k = 0 the third is
    identically 0 (e~_0 = e^_0 = 0, so Lambda_0 = 0): the theorem as printed can never hold. Use
    :func:`mode_conditions_hold`, which applies the corrected rule (``docs/errata.md``).

    Returns
    -------
    ndarray, shape (..., 3)
    """
    a = abd_coefficients(lam, alpha, alpha0, m, n).a
    ct, ch, dt, dh, et, eh = cubic_coefficients(lam, alpha, alpha0, m, n, k)
    gam = ct * (ct * dt - ch * dh) - a * (dh * dh + ct * et)
    lmb = ct * (ch * et - ct * eh) + a * dh * et
    c2 = ct * (ct * dt - a * et) - dh * (ct * ch + a * dh)
    c3 = gam * gam * et + gam * lmb * dh - lmb * lmb * ct
    return np.stack(np.broadcast_arrays(ct, c2, c3), axis=-1)


def mode_conditions_hold(
    lam: npt.ArrayLike, alpha: npt.ArrayLike, alpha0: npt.ArrayLike, m: npt.ArrayLike,
    n: npt.ArrayLike, k: npt.ArrayLike,
) -> npt.NDArray[np.bool_]:  # fmt: skip
    r"""The corrected condition of Theorem `THM:MAIN_Stability` for mode k.

    k = 0 (mod n): b > 0 (Corollary 1; the zero root of the k = 0 cubic is a constraint
    eigenvalue, so the third printed inequality does not apply). k != 0: the three printed
    inequalities. False where there is no equilibrium.

    Returns
    -------
    ndarray of bool, broadcast shape
    """
    values = theorem_conditions(lam, alpha, alpha0, m, n, k)
    zero = np.mod(integers("k", k), integers("n", n, 2)) == 0
    b = abd_coefficients(lam, alpha, alpha0, m, n).b
    out = np.where(zero, b > 0, np.all(values > 0, axis=-1))
    return out & broadcast_frame(lam, alpha, alpha0, m, n).exists


def corollary_one(
    lam: npt.ArrayLike, alpha: npt.ArrayLike, alpha0: npt.ArrayLike, m: npt.ArrayLike,
    n: npt.ArrayLike,
) -> FloatArray:  # fmt: skip
    r"""The value of Corollary 1, which must be > 0: b (mode k = 0).

    .. math:: \lambda\sin\alpha_0 + (1-\lambda)\cos(\tfrac{m\pi}{n} - \alpha) > 0

    Right as printed; with the zero root removed it is the whole k = 0 condition, necessary and
    sufficient for that mode.

    Examples
    --------
    >>> round(float(corollary_one(0.5, 0.0, 0.0, 1, 4)), 6)
    0.353553
    """
    return abd_coefficients(lam, alpha, alpha0, m, n).b


def corollary_two(
    lam: npt.ArrayLike, alpha: npt.ArrayLike, alpha0: npt.ArrayLike, m: npt.ArrayLike,
    n: npt.ArrayLike,
) -> FloatArray:  # fmt: skip
    r"""The three values of Corollary 2 (mode k = n/2, even n), each of which must be > 0.

    .. math::
        \cos\alpha^*, \quad
        \lambda\sin\alpha_0 + (1-\lambda)(\cos\alpha^* + a\cot\tfrac{m\pi}{n}), \quad
        bd + a(1-\lambda)[d\cot\tfrac{m\pi}{n} - \cos\alpha^*]

    Right as printed: they are e~, c~ and c~ d - a e~ of the real cubic at k = n/2, whose Routh
    conditions they are (necessary and sufficient for that mode). NaN for odd n.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    f = broadcast_frame(lam, alpha, alpha0, m, n)
    a, b, d = abd_coefficients(lam, alpha, alpha0, m, n)
    cot = 1.0 / np.tan(f.beta)
    ca = np.cos(f.alpha_star)
    one = 1.0 - f.lam
    vals = np.stack(
        np.broadcast_arrays(
            ca, f.lam * np.sin(f.alpha0) + one * (ca + a * cot), b * d + a * one * (d * cot - ca)
        ),
        axis=-1,
    )
    even = np.broadcast_to(integers("n", n, 2) % 2 == 0, f.exists.shape)
    return _nan_where(f.exists & even, vals)


def kernel_inputs(lam: Any, alpha: Any, alpha0: Any, m: Any, n: Any) -> tuple[Any, ...]:
    lam_ = open_lambda("Theorem 2", lam)
    arrays = np.broadcast_arrays(
        lam_, reals("alpha", alpha, note=" (radians)"), reals("alpha0", alpha0, note=" (radians)"),
        integers("m", m), integers("n", n, 2),
    )  # fmt: skip
    shape = arrays[0].shape
    # Copies: a broadcast view handed to numba warns (it may not stay writeable).
    flat = [np.array(a.ravel()) for a in arrays]
    return shape, flat


def spectral_abscissa(
    lam: npt.ArrayLike, mu: npt.ArrayLike, alpha: npt.ArrayLike, alpha0: npt.ArrayLike,
    m: npt.ArrayLike, n: npt.ArrayLike,
) -> Margin:  # fmt: skip
    r"""Spectral abscissa of the leftmost equilibrium: the largest real part of its 3n - 1
    shape-space eigenvalues (< 0: locally exponentially stable).

    :func:`stability_margin` is the same function under the name it had.

    The k = 0 quadratic :math:`x^2 + \mu b x + \lambda\mu^2a^2` and the cubic factors of
    `Char_Poly_k_Factor` for k = 1..floor(n/2) are solved in closed form by a compiled (numba,
    parallel) kernel; the constraint eigenvalues are left out. Vectorised over broadcast inputs.

    Parameters
    ----------
    lam, mu, alpha, alpha0 : array_like
    m, n : array_like of int

    Returns
    -------
    Margin
        spectral_abscissa (NaN where there is no equilibrium; alias ``margin``), mode,
        frequency, holds, exists.

    Examples
    --------
    >>> r = spectral_abscissa(0.5, 1.0, [0.0, 2.0], 0.3, 1, 4)
    >>> r.holds.tolist(), bool(r.spectral_abscissa[0] < 0 < r.spectral_abscissa[1])
    ([True, False], True)
    """
    mu_ = reals("mu", mu, above=0.0)
    shape, (L, al, a0, m_, n_) = kernel_inputs(lam, alpha, alpha0, m, n)
    P = L.size
    margin = np.empty(P)
    mode = np.empty(P, dtype=np.int64)
    freq = np.empty(P)
    holds = np.empty(P, dtype=np.bool_)
    kernel = _kern.margin_kernel if P >= _kern.PARALLEL_MIN else _kern.margin_serial
    kernel(L, al, a0, m_, n_, margin, mode, freq, holds)
    out = np.broadcast_shapes(shape, mu_.shape)
    if out == tuple(shape):  # the common case: no copies, scale in place
        margin, freq = margin.reshape(shape), freq.reshape(shape)
        margin *= mu_
        freq *= mu_
        mode, holds = mode.reshape(shape), holds.reshape(shape)
    else:
        margin = np.broadcast_to(margin.reshape(shape), out) * mu_
        freq = np.broadcast_to(freq.reshape(shape), out) * mu_
        mode = np.broadcast_to(mode.reshape(shape), out).copy()
        holds = np.broadcast_to(holds.reshape(shape), out).copy()
    return Margin(margin, mode, freq, holds, ~np.isnan(margin))


stability_margin = spectral_abscissa
"""Alias of :func:`spectral_abscissa` (the largest real part of the shape-space eigenvalues,
not a gain or phase margin)."""


def theorem_holds(
    lam: npt.ArrayLike, alpha: npt.ArrayLike, alpha0: npt.ArrayLike, m: npt.ArrayLike,
    n: npt.ArrayLike,
) -> npt.NDArray[np.bool_]:  # fmt: skip
    r"""The corrected Theorem `THM:MAIN_Stability` over every mode (compiled, no roots).

    b > 0 at k = 0, and the three inequalities of `NeCeSSaRy_CONDn_MAIN` at every k >= 1 (by the
    symmetry k <-> n - k, k = 1..floor(n/2) suffice). Necessary and sufficient for the
    leftmost equilibrium to be locally exponentially stable in the shape space; False where
    there is no equilibrium.

    Examples
    --------
    >>> theorem_holds(0.5, [0.0, 2.0], 0.3, 1, 4).tolist()
    [True, False]
    """
    shape, (L, al, a0, m_, n_) = kernel_inputs(lam, alpha, alpha0, m, n)
    exists = np.empty(L.size, dtype=np.bool_)
    holds = np.empty(L.size, dtype=np.bool_)
    kernel = _kern.conditions_kernel if L.size >= _kern.PARALLEL_MIN else _kern.conditions_serial
    kernel(L, al, a0, m_, n_, exists, holds)
    return holds.reshape(shape)


# -- spectra ---------------------------------------------------------------------------------------


def mode_eigenvalues(
    lam: npt.ArrayLike, mu: npt.ArrayLike, alpha: npt.ArrayLike, alpha0: npt.ArrayLike,
    m: npt.ArrayLike, n: npt.ArrayLike, k: npt.ArrayLike,
) -> tuple[npt.NDArray[np.complex128], npt.NDArray[np.bool_]]:  # fmt: skip
    r"""The five roots of P_k from the factorisation, with the constraint ones flagged.

    Returns
    -------
    values : ndarray of complex, shape (..., 5)
        Three roots of the cubic factor, then +j mu a, -j mu a.
    constraint : ndarray of bool, shape (..., 5)
        True for +-j mu a, and at k = 0 for the cubic's root 0 (the closure constraint).
    """
    fac = factor_polynomials(lam, mu, alpha, alpha0, m, n, k)
    cub = fac.cubic
    flat = cub.reshape(-1, 4)
    roots = np.empty((flat.shape[0], 3), dtype=complex)
    for i, c in enumerate(flat):
        roots[i] = np.roots(c) if np.isfinite(c).all() else np.nan
    roots = roots.reshape((*cub.shape[:-1], 3))
    wa = np.sqrt(-fac.quadratic[..., 2] + 0j)  # j mu a
    values = np.concatenate([roots, wa[..., None], -wa[..., None]], axis=-1)
    constraint = np.zeros(values.shape, dtype=bool)
    constraint[..., 3:] = True
    zero = np.broadcast_to(np.mod(integers("k", k), integers("n", n, 2)) == 0, roots.shape[:-1])
    nearest = np.argmin(np.abs(np.nan_to_num(roots, nan=np.inf)), axis=-1)
    np.put_along_axis(constraint[..., :3], nearest[..., None], zero[..., None], axis=-1)
    return values, constraint


@dataclasses.dataclass(frozen=True, eq=False)
class BlockSpectrum:
    """The 5n eigenvalues of the block-circulant Jacobian, by mode, from the D_k blocks.

    Attributes
    ----------
    eigenvalues : ndarray of complex, shape (n, 5)
        Row k: the eigenvalues of D_k (Proposition `Lemma_A_hat_SPECTRUM`).
    constraint : ndarray of bool, shape (n, 5)
        The 2n + 1 constraint eigenvalues: +-j mu a in every row, 0 in row 0.
    method : str
        "eig" (eigenvalues of each D_k) or "factor" (roots of `Char_Poly_k_Factor`).
    """

    eigenvalues: npt.NDArray[np.complex128]
    constraint: npt.NDArray[np.bool_]
    method: str

    @property
    def shape_space(self) -> npt.NDArray[np.complex128]:
        """The 3n - 1 eigenvalues of the motion on the shape space, shape (3n - 1,)."""
        return self.eigenvalues[~self.constraint]

    @property
    def modes(self) -> npt.NDArray[np.int64]:
        """The mode k of each of :attr:`shape_space`, shape (3n - 1,)."""
        k = np.broadcast_to(np.arange(self.eigenvalues.shape[0])[:, None], self.constraint.shape)
        return k[~self.constraint]

    @property
    def constraint_values(self) -> npt.NDArray[np.complex128]:
        """The 2n + 1 constraint eigenvalues, shape (2n + 1,)."""
        return self.eigenvalues[self.constraint]

    @property
    def spectral_abscissa(self) -> float:
        """Largest real part of :attr:`shape_space` (< 0: stable)."""
        return float(np.max(self.shape_space.real))

    @property
    def margin(self) -> float:
        """Alias of :attr:`spectral_abscissa`."""
        return self.spectral_abscissa


def _scalar_frame(lam: Any, alpha: Any, alpha0: Any, m: Any, n: Any) -> _Frame:
    f = broadcast_frame(lam, alpha, alpha0, m, n)
    if f.exists.shape != ():
        raise InvalidParameterError("`lam`, `alpha`, `alpha0`, `m`, `n` must be scalars here")
    if not f.exists:
        raise InvalidParameterError(
            f"no leftmost-branch circling equilibrium for m={int(m)}, n={int(n)}: "
            f"the conditions (24)/(31) of Theorem 1 fail (a = {float(f.a):.6g}, "
            f"sin(m pi/n) sign {int(f.s)})"
        )
    return f


def block_spectrum(
    lam: float, mu: float, alpha: float, alpha0: float, m: int, n: int, *, method: str = "eig"
) -> BlockSpectrum:
    r"""The spectrum of :math:`\hat A` in O(n): the eigenvalues of the n blocks D_k.

    Parameters
    ----------
    lam, mu, alpha, alpha0 : float
    m, n : int
    method : {"eig", "factor"}
        "eig": batched eigenvalues of the 5 x 5 blocks D_k (`D_i_defn`); the constraint ones
        are those nearest +-j mu a (and 0 at k = 0). "factor": the cubic of
        `Char_Poly_k_Factor` solved in closed form (compiled) and the constraint roots exactly.

    Returns
    -------
    BlockSpectrum

    Raises
    ------
    InvalidParameterError
        If the equilibrium does not exist, or for an unknown method.

    Examples
    --------
    >>> sp = block_spectrum(0.5, 1.0, 0.1, 0.3, 1, 6)
    >>> sp.shape_space.shape, sp.constraint_values.shape, sp.margin < 0
    ((17,), (13,), True)
    """
    f = _scalar_frame(lam, alpha, alpha0, m, n)
    n = int(n)
    mu = float(reals("mu", mu, above=0.0))
    wa = 1j * mu * float(f.a)
    if method == "eig":
        # The blocks are real, so D_{n-k} = conj(D_k): half the eigenvalue problems suffice.
        B = linearization_blocks(lam, mu, alpha, alpha0, m, n)
        half = np.arange(n // 2 + 1)
        ev_half = np.linalg.eigvals(d_blocks(B, n, half))
        ev = np.concatenate([ev_half, np.conj(ev_half[1 : (n + 1) // 2][::-1])])
        constraint = np.zeros(ev.shape, dtype=bool)
        rows = np.arange(n)
        for target in (wa, -wa):
            dist = np.where(constraint, np.inf, np.abs(ev - target))
            constraint[rows, np.argmin(dist, axis=1)] = True
        dist0 = np.where(constraint[0], np.inf, np.abs(ev[0]))
        constraint[0, np.argmin(dist0)] = True
    elif method == "factor":
        c = cubic_coefficients(lam, alpha, alpha0, m, n, np.arange(n))
        a = float(f.a)
        A = mu * (c.c_tilde - 1j * c.c_hat)
        B = mu**2 * a * (c.d_tilde + 1j * c.d_hat)
        C = mu**3 * a**2 * (c.e_tilde - 1j * c.e_hat)
        ev = np.empty((n, 5), dtype=complex)
        ev[:, 0], ev[:, 1], ev[:, 2] = _cubic_roots_batch(A, B, C)
        ev[:, 3], ev[:, 4] = wa, -wa
        constraint = np.zeros(ev.shape, dtype=bool)
        constraint[:, 3:] = True
        constraint[0, int(np.argmin(np.abs(ev[0, :3])))] = True
    else:
        raise InvalidParameterError(f"`method` must be 'eig' or 'factor', got {show_value(method)}")
    return BlockSpectrum(readonly(ev, None), readonly(constraint, None), method)


def _cubic_roots_batch(A: Any, B: Any, C: Any) -> tuple[Any, Any, Any]:
    A, B, C = (np.ascontiguousarray(v, dtype=complex) for v in np.broadcast_arrays(A, B, C))
    out = np.empty((3, A.size), dtype=complex)
    _kern.cubic_roots_batch(A.ravel(), B.ravel(), C.ravel(), out)
    return out[0].reshape(A.shape), out[1].reshape(A.shape), out[2].reshape(A.shape)
