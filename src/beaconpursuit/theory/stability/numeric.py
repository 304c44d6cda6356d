"""Numeric linearisation of any circling equilibrium (private; the public table is
:mod:`beaconpursuit.theory.stability`).

Two routes that need neither A4 nor the leftmost branch nor the circulant structure:

* the shape dynamics' finite-difference Jacobian restricted to the tangent space of the
  constraint manifold (:func:`tangent_spectrum`), which also yields the 2n + 1 constraint
  eigenvalues;
* the full dynamics :func:`~beaconpursuit.system.dynamics.full_rhs` in minimal coordinates
  (polar coordinates about the beacon, agent 0's angle removed: 3n - 1 numbers), where a
  circling equilibrium is a fixed point (:func:`minimal_jacobian`; several equilibria in one
  evaluation of the closed loop: :func:`minimal_jacobians`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from ..._types import KAPPA, KAPPA_B, RHO, RHO_B, THETA, FloatArray
from ...checks import readonly
from ...errors import InvalidParameterError, ShapeError
from ...params import PursuitParams
from ...system.dynamics import full_rhs, shape_rhs, shape_rhs_simplified
from ...system.shape import as_shape, shape_from_state, state_from_shape
from ..equilibria import Equilibrium

DEFAULT_STEP = 1e-6


# -- numerics for any circling equilibrium -------------------------------------------------------


def _shape_field(params: PursuitParams) -> Any:
    return shape_rhs_simplified if params.satisfies_a1_a3() else shape_rhs


def shape_jacobian(
    params: PursuitParams, shape: npt.ArrayLike, *, step: float = DEFAULT_STEP
) -> FloatArray:
    """Central finite-difference Jacobian of the shape dynamics at ``shape``, (5n, 5n).

    Uses `CL_dynamics_n_simplified` (:func:`shape_rhs_simplified`) under A1-A3 and the general
    :func:`shape_rhs` otherwise; columns in the flat order 5 i + j. One batched call.

    Parameters
    ----------
    params : PursuitParams
    shape : array_like, shape (n, 5)
    step : float
        Relative step; the step of variable x is ``step * max(1, |x|)``.

    Returns
    -------
    ndarray, shape (5n, 5n)
    """
    sh = as_shape(shape, params.n)
    if sh.shape != (params.n, 5):
        raise ShapeError(f"`shape` must have shape ({params.n}, 5), got {sh.shape}")
    x = sh.ravel()
    N = x.size
    h = float(step) * np.maximum(1.0, np.abs(x))
    X = np.concatenate([x + np.diag(h), x - np.diag(h)]).reshape(2 * N, params.n, 5)
    F = _shape_field(params)(0.0, X, params).reshape(2 * N, N)
    return ((F[:N] - F[N:]) / (2.0 * h[:, None])).T


def constraint_jacobian(shape: npt.ArrayLike) -> FloatArray:
    r"""Analytic Jacobian of the constraint functions g_0, g_1^i, g_2^i, shape (2n + 1, 5n).

    Rows in the order of :func:`~beaconpursuit.system.shape.constraint_residuals`: g_0, then
    (g_1^i, g_2^i) for i = 0..n-1 (Sec. `sec:Local_Stability`):

    .. math::
        g_0 = \sum_i(\pi + \kappa_i - \theta_{i+1}), \quad
        g_1^i = \rho_i - \rho_{ib}\cos(\kappa_{ib}-\kappa_i)
                - \rho_{i+1,b}\cos(\kappa_{i+1,b}-\theta_{i+1}), \\
        g_2^i = \rho_{ib}\sin(\kappa_{ib}-\kappa_i) + \rho_{i+1,b}\sin(\kappa_{i+1,b}-\theta_{i+1}).
    """
    sh = as_shape(shape)
    n = sh.shape[0]
    G = np.zeros((2 * n + 1, 5 * n))
    G[0, 5 * np.arange(n) + KAPPA] = 1.0
    G[0, 5 * np.arange(n) + THETA] = -1.0
    for i in range(n):
        j = (i + 1) % n
        rb, kb, kap = sh[i, RHO_B], sh[i, KAPPA_B], sh[i, KAPPA]
        rb1, kb1, th1 = sh[j, RHO_B], sh[j, KAPPA_B], sh[j, THETA]
        c0, s0 = math.cos(kb - kap), math.sin(kb - kap)
        c1, s1 = math.cos(kb1 - th1), math.sin(kb1 - th1)
        r1, r2 = 1 + 2 * i, 2 + 2 * i
        G[r1, 5 * i + RHO] += 1.0
        G[r1, 5 * i + RHO_B] += -c0
        G[r1, 5 * i + KAPPA_B] += rb * s0
        G[r1, 5 * i + KAPPA] += -rb * s0
        G[r1, 5 * j + RHO_B] += -c1
        G[r1, 5 * j + KAPPA_B] += rb1 * s1
        G[r1, 5 * j + THETA] += -rb1 * s1
        G[r2, 5 * i + RHO_B] += s0
        G[r2, 5 * i + KAPPA_B] += rb * c0
        G[r2, 5 * i + KAPPA] += -rb * c0
        G[r2, 5 * j + RHO_B] += s1
        G[r2, 5 * j + KAPPA_B] += rb1 * c1
        G[r2, 5 * j + THETA] += -rb1 * c1
    return G


@dataclasses.dataclass(frozen=True, eq=False)
class TangentSpectrum:
    """Eigenvalues of the shape-space Jacobian split by the constraint manifold.

    Attributes
    ----------
    shape_space : ndarray of complex, shape (3n - 1,)
        Of the Jacobian restricted to the tangent space ker Dg (the motion on the manifold).
    constraint : ndarray of complex, shape (2n + 1,)
        Of the map induced on the constraint values: Dg J = G Dg.
    invariance_residual : float
        norm(Dg J Q) / norm(J) for an orthonormal basis Q of ker Dg; ~0 because the manifold is
        invariant (`FINAL_Constraint_1`-`FINAL_Constraint_2` are preserved).
    """

    shape_space: npt.NDArray[np.complex128]
    constraint: npt.NDArray[np.complex128]
    invariance_residual: float


def tangent_spectrum(
    params: PursuitParams, shape: npt.ArrayLike, *, step: float = DEFAULT_STEP
) -> TangentSpectrum:
    """Spectrum of a circling equilibrium on the constraint manifold, from the shape Jacobian.

    With J = :func:`shape_jacobian` and Q an orthonormal basis of ker Dg
    (:func:`constraint_jacobian`), the shape-space eigenvalues are those of Q^T J Q and the
    constraint eigenvalues those of G = Dg J Dg^+. Any branch, either direction, heterogeneous
    alpha_i.

    Parameters
    ----------
    params : PursuitParams
    shape : array_like, shape (n, 5)
        An equilibrium shape (e.g. ``Equilibrium.shape``).
    step : float

    Returns
    -------
    TangentSpectrum
    """
    sh = as_shape(shape, params.n)
    J = shape_jacobian(params, sh, step=step)
    G = constraint_jacobian(sh)
    vt = np.linalg.svd(G)[2]
    rank = 2 * params.n + 1
    Q = vt[rank:].T
    inner = Q.T @ J @ Q
    outer = G @ J @ np.linalg.pinv(G)
    resid = float(np.linalg.norm(G @ J @ Q) / max(np.linalg.norm(J), 1e-300))
    return TangentSpectrum(
        readonly(sorted_eigenvalues(np.linalg.eigvals(inner)), None),
        readonly(sorted_eigenvalues(np.linalg.eigvals(outer)), None),
        resid,
    )


def sorted_eigenvalues(ev: Any) -> Any:
    ev = np.asarray(ev, dtype=complex)
    return ev[np.lexsort((-ev.imag, -ev.real))]


def minimal_coordinates(state: npt.ArrayLike, beacon: npt.ArrayLike = (0.0, 0.0)) -> FloatArray:
    r"""Minimal coordinates of a state: 3n - 1 numbers invariant under rotation about the beacon.

    .. math:: z = (r_0, \dots, r_{n-1},\; \varphi_1 - \varphi_0, \dots,
              \varphi_{n-1} - \varphi_0,\; h_0 - \varphi_0, \dots, h_{n-1} - \varphi_{n-1})

    with (r_i, phi_i) the polar coordinates of agent i about the beacon and h_i its heading. The
    angle differences are wrapped to [-pi, pi).

    Parameters
    ----------
    state : array_like, shape (n, 3)
    beacon : array_like, shape (2,)

    Returns
    -------
    ndarray, shape (3n - 1,)

    Examples
    --------
    >>> s = np.array([[1.0, 0.0, np.pi / 2], [-1.0, 0.0, -np.pi / 2]])
    >>> np.round(minimal_coordinates(s), 6).tolist()
    [1.0, 1.0, -3.141593, 1.570796, 1.570796]
    """
    s = np.asarray(state, dtype=float)
    rel = s[:, :2] - np.asarray(beacon, dtype=float)
    r = np.hypot(rel[:, 0], rel[:, 1])
    if (r <= 0).any():
        raise ShapeError("an agent sits on the beacon: its polar angle is undefined")
    phi = np.arctan2(rel[:, 1], rel[:, 0])
    wrap = _wrap
    return np.concatenate([r, wrap(phi[1:] - phi[0]), wrap(s[:, 2] - phi)])


def _wrap(a: Any) -> Any:
    return np.mod(np.asarray(a) + np.pi, 2 * np.pi) - np.pi


def state_from_minimal(
    z: npt.ArrayLike, beacon: npt.ArrayLike = (0.0, 0.0), *, phase: float = 0.0
) -> FloatArray:
    """Inverse of :func:`minimal_coordinates`, with agent 0 at angle ``phase`` about the beacon.

    Parameters
    ----------
    z : array_like, shape (..., 3n - 1)
    beacon : array_like, shape (2,)
    phase : float

    Returns
    -------
    ndarray, shape (..., n, 3)
        Headings wrapped to [-pi, pi).
    """
    z = np.asarray(z, dtype=float)
    if (z.shape[-1] + 1) % 3:
        raise ShapeError(f"`z` must have 3n - 1 entries on its last axis, got {z.shape[-1]}")
    n = (z.shape[-1] + 1) // 3
    r = z[..., :n]
    zero = np.zeros((*z.shape[:-1], 1))
    phi = phase + np.concatenate([zero, z[..., n : 2 * n - 1]], axis=-1)
    h = _wrap(phi + z[..., 2 * n - 1 :])
    b = np.asarray(beacon, dtype=float)
    return np.stack([b[0] + r * np.cos(phi), b[1] + r * np.sin(phi), h], axis=-1)


def _minimal_field(Z: FloatArray, params: PursuitParams) -> FloatArray:
    """dz/dt for a batch Z (..., 3n - 1), from one call of :func:`full_rhs`."""
    S = state_from_minimal(Z, params.beacon)
    F = full_rhs(0.0, S.reshape(-1, params.n, 3), params).reshape(S.shape)
    # dz/dt as in minimal coordinates: the radial speeds, the angular speeds about the beacon
    # relative to agent 0's, the headings' rates relative to the polar angles'
    rel = S[..., :2] - params.beacon
    r2 = np.sum(rel**2, axis=-1)
    rdot = np.sum(rel * F[..., :2], axis=-1) / np.sqrt(r2)
    phidot = (rel[..., 0] * F[..., 1] - rel[..., 1] * F[..., 0]) / r2
    return np.concatenate([rdot, phidot[..., 1:] - phidot[..., :1], F[..., 2] - phidot], axis=-1)


def minimal_jacobian(
    params: PursuitParams, equilibrium: Any, *, step: float = DEFAULT_STEP
) -> FloatArray:
    """Finite-difference Jacobian of the full dynamics in minimal coordinates, (3n-1, 3n-1).

    The closed loop :func:`full_rhs` is written in :func:`minimal_coordinates` (rotation about
    the beacon removed), where a circling equilibrium is a fixed point; the central differences
    are one batched call of the compiled field. Independent of the shape variables.

    Parameters
    ----------
    params : PursuitParams
        Any (A1-A4 not needed).
    equilibrium : Equilibrium or array_like, shape (n, 3) or (n, 5)
        The equilibrium, as an :class:`~beaconpursuit.theory.equilibria.Equilibrium`, a
        physical state or a shape.
    step : float
        Relative step.

    Returns
    -------
    ndarray, shape (3n - 1, 3n - 1)

    Raises
    ------
    InvalidParameterError
        If the point is not an equilibrium of the minimal dynamics (residual > 1e-6).
    """
    state = _as_state(params, equilibrium)
    z = minimal_coordinates(state, params.beacon)
    resid = float(np.max(np.abs(_minimal_field(z[None], params))))
    scale = float(np.max(params.speed)) / float(np.max(z[: params.n]))
    if resid > 1e-6 * max(1.0, scale):
        raise InvalidParameterError(
            f"`equilibrium` is not a circling equilibrium of these params: |dz/dt| = {resid:.3g}"
        )
    return _central_differences(params, z[None], step)[0]


def minimal_jacobians(
    params: PursuitParams, equilibria: Sequence[Any], *, step: float = DEFAULT_STEP
) -> FloatArray:
    """:func:`minimal_jacobian` of several equilibria at once, shape (E, 3n - 1, 3n - 1).

    The same central differences (the same points, steps and formulas), with the closed loop
    evaluated once for every perturbed state of every equilibrium instead of once per
    equilibrium. Unlike :func:`minimal_jacobian` it does not check that the points are
    equilibria: pass ones that are, such as those
    :func:`~beaconpursuit.theory.equilibria.find_equilibria` gives.

    Parameters
    ----------
    params : PursuitParams
        Any (A1-A4 not needed).
    equilibria : sequence of Equilibrium or array_like, length E
        Each as :func:`minimal_jacobian` takes it: an Equilibrium, a state (n, 3) or a shape
        (n, 5).
    step : float
        Relative step.

    Returns
    -------
    ndarray, shape (E, 3n - 1, 3n - 1)
        ``[e]`` is the Jacobian at ``equilibria[e]``; shape (0, 3n - 1, 3n - 1) for none.

    Raises
    ------
    ShapeError
        For a point that is neither an Equilibrium, a state nor a shape of n agents.
    """
    z = [minimal_coordinates(_as_state(params, e), params.beacon) for e in equilibria]
    if not z:
        size = 3 * params.n - 1
        return np.empty((0, size, size))
    return _central_differences(params, np.stack(z), step)


def _central_differences(params: PursuitParams, z: FloatArray, step: float) -> FloatArray:
    """Jacobians (E, N, N) of the minimal dynamics at the rows of z (E, N), N = 3n - 1.

    Coordinate j of point e moves by h = ``step * max(1, |z|)`` both ways; every perturbed
    point of every e goes through one evaluation of :func:`_minimal_field`.
    """
    size = z.shape[-1]
    h = float(step) * np.maximum(1.0, np.abs(z))
    shift = h[:, None, :] * np.eye(size)  # (E, N, N): row j perturbs coordinate j
    Z = np.concatenate([z[:, None, :] + shift, z[:, None, :] - shift], axis=1)  # (E, 2N, N)
    F = _minimal_field(Z, params)
    return np.swapaxes((F[:, :size] - F[:, size:]) / (2.0 * h[:, :, None]), 1, 2)


def _as_state(params: PursuitParams, equilibrium: Any) -> FloatArray:
    if isinstance(equilibrium, Equilibrium):
        return equilibrium.place(params.beacon)
    arr = np.asarray(equilibrium, dtype=float)
    if arr.shape == (params.n, 3):
        return arr
    if arr.shape == (params.n, 5):
        return state_from_shape(arr, params.beacon)
    raise ShapeError(
        f"`equilibrium` must be an Equilibrium, a state ({params.n}, 3) or a shape "
        f"({params.n}, 5), got {arr.shape}"
    )


def equilibrium_shape(params: PursuitParams, equilibrium: Any) -> FloatArray:
    if isinstance(equilibrium, Equilibrium):
        return np.asarray(equilibrium.shape)
    arr = np.asarray(equilibrium, dtype=float)
    if arr.shape == (params.n, 5):
        return arr
    return shape_from_state(_as_state(params, arr), params.beacon)
