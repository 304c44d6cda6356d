r"""The beacon-referenced CB pursuit law (Sec. `sec:CL_Dyna`), in vector and in shape form.

.. math:: u_i = (1-\lambda)\,u_{CB}^i + \lambda\,u_B^i                  \quad (`u_i_top_level`)

The vector forms (`u_CB_i`, `u_Beacon_i`) use positions and headings directly; the shape form
`u_i_shape` uses the scalar shape variables. They agree wherever the shape is defined.
All functions accept any leading batch axes and heterogeneous parameters.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .._types import KAPPA, KAPPA_B, RHO, THETA, FloatArray
from ..params import PursuitParams
from .model import as_state, heading_frames
from .shape import as_shape, check_apart, separations

__all__ = ["u_beacon", "u_cb", "u_shape", "u_top_level"]


def _rot(v: FloatArray, angle: npt.ArrayLike) -> FloatArray:
    """Rotate vectors v (..., 2) counter-clockwise by angle (...)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.einsum("...k,...k->...", a, b)


def u_cb(state: npt.ArrayLike, params: PursuitParams) -> FloatArray:
    r"""The CB pursuit term `u_CB_i` of every agent towards its successor, shape (..., n).

    .. math:: u_{CB}^i = -\mu_i\Big(R(\alpha_i)\mathbf y_i\cdot
       \frac{\mathbf r_{i,i+1}}{|\mathbf r_{i,i+1}|}\Big)
       - \frac{1}{\nu_i|\mathbf r_{i,i+1}|}\Big(\frac{\mathbf r_{i,i+1}}{|\mathbf r_{i,i+1}|}
       \cdot R(\pi/2)\,\dot{\mathbf r}_{i,i+1}\Big)

    with :math:`\dot{\mathbf r}_{i,i+1} = \nu_i\mathbf x_i - \nu_{i+1}\mathbf x_{i+1}`.

    Raises
    ------
    CoincidentAgentsError
        If an agent coincides with its successor.
    """
    s = as_state(state, params.n)
    x, y = heading_frames(s)
    d, db = separations(s, params.beacon)
    r_i_next = -d  # r_{i,i+1} = r_i - r_{i+1}
    dist = np.hypot(r_i_next[..., 0], r_i_next[..., 1])
    check_apart(dist, np.hypot(db[..., 0], db[..., 1]))
    w = r_i_next / dist[..., None]
    nu = params.speed
    v = nu[:, None] * x
    rdot = v - np.roll(v, -1, axis=-2)
    bearing = -params.mu * _dot(_rot(y, params.alpha), w)
    rotation = -_dot(w, _rot(rdot, np.pi / 2)) / (nu * dist)
    return bearing + rotation


def u_beacon(state: npt.ArrayLike, params: PursuitParams) -> FloatArray:
    r"""The beacon-tracking term `u_Beacon_i`, shape (..., n).

    .. math:: u_B^i = -\mu_i^b\Big(R(\alpha_{ib})\mathbf y_i\cdot
              \frac{\mathbf r_{i,b}}{|\mathbf r_{i,b}|}\Big)
    """
    s = as_state(state, params.n)
    _, y = heading_frames(s)
    d, db = separations(s, params.beacon)
    dist_b = np.hypot(db[..., 0], db[..., 1])
    check_apart(np.hypot(d[..., 0], d[..., 1]), dist_b)
    w = -db / dist_b[..., None]  # r_{i,b} / |r_{i,b}|
    return -params.mu_b * _dot(_rot(y, params.alpha_b), w)


def u_top_level(state: npt.ArrayLike, params: PursuitParams) -> FloatArray:
    """The full law `u_i_top_level`, (1 - lam) u_CB + lam u_B, shape (..., n).

    Examples
    --------
    >>> p = PursuitParams.from_common(2, lam=0.5, mu=1.0, alpha0=0.0, alpha=0.0)
    >>> s = np.array([[1.0, 0.0, np.pi / 2], [-1.0, 0.0, -np.pi / 2]])
    >>> np.round(u_top_level(s, p), 12).tolist()
    [1.5, 1.5]
    """
    lam = params.lam
    return (1.0 - lam) * u_cb(state, params) + lam * u_beacon(state, params)


def u_shape(shape: npt.ArrayLike, params: PursuitParams) -> FloatArray:
    r"""The law in shape variables, `u_i_shape`, shape (..., n).

    .. math:: u_i = \lambda\mu_i^b\sin(\kappa_{ib}-\alpha_{ib}) + (1-\lambda)\mu_i
              \sin(\kappa_i-\alpha_i) + \frac{1-\lambda}{\rho_i}\Big(\sin\kappa_i
              + \frac{\nu_{i+1}}{\nu_i}\sin\theta_{i+1}\Big)
    """
    sh = as_shape(shape, params.n)
    lam, nu = params.lam, params.speed
    rho, kappa, kappa_b = sh[..., RHO], sh[..., KAPPA], sh[..., KAPPA_B]
    theta_next = np.roll(sh[..., THETA], -1, axis=-1)
    nu_ratio = np.roll(nu, -1) / nu
    return (
        lam * params.mu_b * np.sin(kappa_b - params.alpha_b)
        + (1.0 - lam) * params.mu * np.sin(kappa - params.alpha)
        + (1.0 - lam) / rho * (np.sin(kappa) + nu_ratio * np.sin(theta_next))
    )
