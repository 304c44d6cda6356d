r"""Scalar shape variables `Scalar_Shape_DEFN`, their inverse, and the constraints.

For agent i (successor i+1, predecessor i-1, beacon b), with r_{i,j} = r_i - r_j:

.. math::
    \rho_i = |\mathbf r_{i+1,i}|, \quad R(\kappa_i)\mathbf x_i = \mathbf r_{i+1,i}/\rho_i, \quad
    R(\theta_i)\mathbf x_i = -\mathbf r_{i,i-1}/\rho_{i-1}, \\
    \rho_{ib} = |\mathbf r_{b,i}|, \quad R(\kappa_{ib})\mathbf x_i = \mathbf r_{b,i}/\rho_{ib}.

The 5n variables over-parametrise the (3n-1)-dimensional shape space; the cycle closure
`FINAL_Constraint_1` and the consistency conditions `FINAL_Constraint_2` cut it down.
Angles are wrapped to [-pi, pi). Shape arrays are (..., n, 5) in the order of
:data:`beaconpursuit._types.SHAPE_NAMES`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .._types import KAPPA, KAPPA_B, RHO, RHO_B, THETA, FloatArray, wrap_angle
from ..errors import CoincidentAgentsError, ShapeError
from .model import as_state

__all__ = [
    "as_shape",
    "check_apart",
    "closure_residual",
    "consistency_residual",
    "constraint_residuals",
    "separations",
    "shape_from_state",
    "state_from_shape",
]


def separations(state: npt.ArrayLike, beacon: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Pursuit vectors r_{i+1,i} and beacon vectors r_{b,i}, each of shape (..., n, 2)."""
    s = np.asarray(state, dtype=float)
    r = s[..., :2]
    return np.roll(r, -1, axis=-2) - r, np.asarray(beacon, dtype=float) - r


def check_apart(rho: FloatArray, rho_b: FloatArray) -> None:
    """Raise unless every distance to the pursued agent (``rho``) and to the beacon
    (``rho_b``) is > 0: where one is 0 the shape variables and the CB law are undefined.

    Raises
    ------
    CoincidentAgentsError
        Naming the first agents that coincide, or the agent on the beacon.
    """
    if (rho <= 0).any():
        idx = np.unravel_index(int(np.argmin(rho)), rho.shape)
        i = int(idx[-1])
        n = rho.shape[-1]
        raise CoincidentAgentsError(
            f"agents {i + 1} and {(i + 1) % n + 1} coincide (rho_{i + 1} = 0): the shape variables "
            "of equation (2) and the CB law are undefined"
        )
    if (rho_b <= 0).any():
        i = int(np.unravel_index(int(np.argmin(rho_b)), rho_b.shape)[-1])
        raise CoincidentAgentsError(
            f"agent {i + 1} sits on the beacon (rho_{i + 1}b = 0): kappa_{i + 1}b is undefined"
        )


def shape_from_state(state: npt.ArrayLike, beacon: npt.ArrayLike = (0.0, 0.0)) -> FloatArray:
    """Shape variables of a physical state, `Scalar_Shape_DEFN`.

    Parameters
    ----------
    state : array_like, shape (..., n, 3)
        Positions and headings (radians).
    beacon : array_like, shape (2,) or (..., 2)
        Beacon position r_b.

    Returns
    -------
    ndarray, shape (..., n, 5)
        (rho, kappa, theta, rho_b, kappa_b) per agent, angles in [-pi, pi).

    Raises
    ------
    CoincidentAgentsError
        If some rho_i = 0 or rho_ib = 0.

    Examples
    --------
    Two agents on the unit circle about the beacon, heading counter-clockwise:

    >>> s = np.array([[1.0, 0.0, np.pi / 2], [-1.0, 0.0, -np.pi / 2]])
    >>> np.round(shape_from_state(s)[0], 6).tolist()
    [2.0, 1.570796, 1.570796, 1.0, 1.570796]
    """
    s = as_state(state)
    b = np.asarray(beacon, dtype=float)[..., None, :]
    d, db = separations(s, b)
    rho = np.hypot(d[..., 0], d[..., 1])
    rho_b = np.hypot(db[..., 0], db[..., 1])
    check_apart(rho, rho_b)
    h = s[..., 2]
    ang_d = np.arctan2(d[..., 1], d[..., 0])  # direction of r_{i+1,i}
    ang_b = np.arctan2(db[..., 1], db[..., 0])
    kappa = wrap_angle(ang_d - h)
    # -r_{i,i-1} = r_{i-1,i}: direction from agent i back to its predecessor.
    theta = wrap_angle(np.roll(ang_d, 1, axis=-1) + np.pi - h)
    kappa_b = wrap_angle(ang_b - h)
    return np.stack([rho, kappa, theta, rho_b, kappa_b], axis=-1)


def as_shape(shape: npt.ArrayLike, n: int | None = None) -> FloatArray:
    """Validate a shape array, shape (..., n, 5), positive distances, finite values."""
    arr = np.asarray(shape, dtype=float)
    if arr.ndim < 2 or arr.shape[-1] != 5:
        raise ShapeError(
            f"`shape` must have shape (..., n, 5) = (rho, kappa, theta, rho_b, kappa_b), "
            f"got {arr.shape}"
        )
    if n is not None and arr.shape[-2] != n:
        raise ShapeError(f"`shape` must hold n={n} agents on axis -2, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ShapeError("`shape` must be finite, got NaN or inf")
    check_apart(arr[..., RHO], arr[..., RHO_B])
    return arr


def state_from_shape(
    shape: npt.ArrayLike,
    beacon: npt.ArrayLike = (0.0, 0.0),
    *,
    heading0: float = 0.0,
    rtol: float | None = 1e-6,
) -> FloatArray:
    """A physical state with the given shape: the inverse of :func:`shape_from_state`.

    The shape fixes the formation relative to the beacon up to a rotation about the beacon;
    ``heading0`` (the heading of agent 0) fixes that rotation.

    Agent 0 is placed from (rho_0b, kappa_0b); each next agent from (rho_i, kappa_i) and the
    heading relation x_{i+1} = R(pi + kappa_i - theta_{i+1}) x_i read off `FINAL_Constraint_1`.

    Parameters
    ----------
    shape : array_like, shape (..., n, 5)
        A consistent shape (constraints satisfied).
    beacon : array_like, shape (2,)
        Where to put the beacon.
    heading0 : float
        Heading of agent 0 (radians).
    rtol : float or None
        Check that the result reproduces ``shape`` to this relative tolerance (scaled by the
        largest distance); ``None`` skips the check.

    Returns
    -------
    ndarray, shape (..., n, 3)

    Raises
    ------
    ShapeError
        If the shape violates the constraints so that no state reproduces it.
    """
    sh = as_shape(shape)
    n = sh.shape[-2]
    b = np.asarray(beacon, dtype=float)
    rho, kappa, theta = sh[..., RHO], sh[..., KAPPA], sh[..., THETA]
    # Heading increments: h_{i+1} = h_i + pi + kappa_i - theta_{i+1}.
    inc = np.pi + kappa - np.roll(theta, -1, axis=-1)
    h = heading0 + np.concatenate(
        [np.zeros((*sh.shape[:-2], 1)), np.cumsum(inc[..., :-1], axis=-1)], axis=-1
    )
    step_ang = h + kappa
    steps = rho[..., None] * np.stack([np.cos(step_ang), np.sin(step_ang)], axis=-1)
    a0 = h[..., 0] + sh[..., 0, KAPPA_B]
    r0 = b - sh[..., 0, RHO_B][..., None] * np.stack([np.cos(a0), np.sin(a0)], axis=-1)
    offsets = np.concatenate(
        [np.zeros((*sh.shape[:-2], 1, 2)), np.cumsum(steps[..., :-1, :], axis=-2)], axis=-2
    )
    r = r0[..., None, :] + offsets
    state = np.concatenate([r, wrap_angle(h)[..., None]], axis=-1)
    if rtol is not None:
        back = shape_from_state(state, b)
        scale = max(1.0, float(np.max(np.abs(sh[..., [RHO, RHO_B]]))))
        err = np.abs(back - sh)
        err[..., [KAPPA, THETA, KAPPA_B]] = np.abs(wrap_angle(err[..., [KAPPA, THETA, KAPPA_B]]))
        worst = float(np.max(err)) / scale
        if worst > rtol:
            raise ShapeError(
                "`shape` is not consistent (the constraints (3)-(4) are violated): the rebuilt "
                "state "
                f"differs by {worst:.3g} relative, more than rtol={rtol:g} (n={n})"
            )
    return state


def closure_residual(shape: npt.ArrayLike) -> FloatArray:
    r"""Residual of the cycle closure `FINAL_Constraint_1`, shape (...).

    .. math:: R\Big(\sum_i (\pi + \kappa_i - \theta_{i+1})\Big) = I_2

    returned as the total angle wrapped to [-pi, pi), which is 0 on the shape space.
    """
    sh = np.asarray(shape, dtype=float)
    total = np.sum(np.pi + sh[..., KAPPA] - np.roll(sh[..., THETA], -1, axis=-1), axis=-1)
    return wrap_angle(total)


def consistency_residual(shape: npt.ArrayLike) -> FloatArray:
    r"""Residuals (g_1^i, g_2^i) of the consistency conditions `FINAL_Constraint_2`.

    .. math:: \rho_i I_2 = \rho_{ib} R(\kappa_{ib}-\kappa_i)
              + \rho_{i+1,b} R(\kappa_{i+1,b}-\theta_{i+1})

    Both sides have the form [[c, -s], [s, c]], so the residual is two numbers per agent,
    g_1^i (the c part) and g_2^i (the s part) of Sec. `sec:Local_Stability`.

    Returns
    -------
    ndarray, shape (..., n, 2)
    """
    sh = np.asarray(shape, dtype=float)
    rho, kappa, rho_b, kappa_b = sh[..., RHO], sh[..., KAPPA], sh[..., RHO_B], sh[..., KAPPA_B]
    theta_next = np.roll(sh[..., THETA], -1, axis=-1)
    rho_b_next = np.roll(rho_b, -1, axis=-1)
    kappa_b_next = np.roll(kappa_b, -1, axis=-1)
    g1 = rho - rho_b * np.cos(kappa_b - kappa) - rho_b_next * np.cos(kappa_b_next - theta_next)
    g2 = rho_b * np.sin(kappa_b - kappa) + rho_b_next * np.sin(kappa_b_next - theta_next)
    return np.stack([g1, g2], axis=-1)


def constraint_residuals(shape: npt.ArrayLike) -> FloatArray:
    """All constraint residuals g_0, g_1^i, g_2^i stacked, shape (..., 2n + 1).

    Zero (to rounding) exactly on the shape space M of Sec. `sec:Local_Stability`.
    """
    sh = np.asarray(shape, dtype=float)
    g0 = closure_residual(sh)[..., None]
    g12 = consistency_residual(sh).reshape((*sh.shape[:-2], -1))
    return np.concatenate([g0, g12], axis=-1)
