r"""The invariant manifolds M_k of `prop:invariantManifold`: values, points, states, membership.

Private: the public names are listed in :mod:`beaconpursuit.theory.pure_shape`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import numpy.typing as npt

from ..._types import KAPPA, RHO, FloatArray, wrap_angle
from ...checks import point
from ...errors import InvalidParameterError, ShapeError
from ...system.shape import as_shape
from .variables import (
    check_manifold_index,
    join_pure_shape,
    pure_shape_from_shape,
    shape_from_pure_shape,
    split_pure_shape,
)

__all__ = [
    "ManifoldMembership",
    "manifold_distance",
    "manifold_membership",
    "manifold_pure_shape",
    "manifold_shape",
    "manifold_state",
    "manifold_values",
]


# -- the manifolds M_k -------------------------------------------------------------------------


def manifold_values(n: int, k: int) -> FloatArray:
    r"""The per-agent pure-shape values that define M_k, `eqn:invariantManifoldDefn`.

    .. math::
        \tilde\kappa_i = 0, \quad \psi_i = \frac{n-2k}{n}\pi, \quad
        \phi_{ib} = \frac{n-2k}{2n}\pi, \quad \tilde\rho_i = 1, \quad
        \tilde\rho_{ib} = \frac{1}{2\sin(k\pi/n)}

    Returns
    -------
    ndarray, shape (5,)
        In the order of :data:`PURE_SHAPE_NAMES` (the same for every agent).

    Examples
    --------
    >>> np.round(manifold_values(3, 1), 6).tolist()
    [0.0, 1.047198, 0.523599, 1.0, 0.57735]
    """
    n, k = check_manifold_index(n, k)
    out = np.array(
        [
            0.0,
            (n - 2 * k) * math.pi / n,
            (n - 2 * k) * math.pi / (2 * n),
            1.0,
            1.0 / (2.0 * math.sin(k * math.pi / n)),
        ]
    )
    out.setflags(write=False)
    return out


def manifold_pure_shape(n: int, k: int, kappa1: npt.ArrayLike, rho1: npt.ArrayLike) -> FloatArray:
    """The point (kappa1, rho1) of M_k as a pure-shape vector.

    Parameters
    ----------
    n, k : int
        Number of agents and manifold index, k in 1..n-1.
    kappa1 : array_like, shape (...)
        Radians.
    rho1 : array_like, shape (...)
        Inter-agent distance, > 0.

    Returns
    -------
    ndarray, shape (..., 5n + 2)
    """
    vals = manifold_values(n, k)
    k1 = np.asarray(kappa1, dtype=float)
    r1 = np.asarray(rho1, dtype=float)
    if (r1 <= 0).any() or not (np.isfinite(k1).all() and np.isfinite(r1).all()):
        raise InvalidParameterError(
            f"`rho1` must be finite and > 0 and `kappa1` finite, got rho1={r1}, kappa1={k1}"
        )
    return join_pure_shape(k1, r1, np.broadcast_to(vals, (n, 5)))


def manifold_shape(n: int, k: int, kappa1: npt.ArrayLike, rho1: npt.ArrayLike) -> FloatArray:
    r"""The point (kappa1, rho1) of M_k as shape variables.

    Every agent has the same shape variables: rho_i = rho_1, kappa_i = kappa_1,
    theta_i = kappa_1 + (n-2k)pi/n, rho_ib = rho_1 / (2 sin(k pi/n)),
    kappa_ib = kappa_1 + (n-2k)pi/(2n).

    Returns
    -------
    ndarray, shape (..., n, 5)

    Examples
    --------
    >>> np.round(manifold_shape(4, 1, 0.0, 1.0)[0], 6).tolist()
    [1.0, 0.0, 1.570796, 0.707107, 0.785398]
    """
    return shape_from_pure_shape(manifold_pure_shape(n, k, kappa1, rho1))


def manifold_state(
    n: int,
    k: int,
    kappa1: npt.ArrayLike,
    rho1: npt.ArrayLike,
    *,
    beacon: npt.ArrayLike = (0.0, 0.0),
    angle0: float = 0.0,
) -> FloatArray:
    r"""A physical configuration on M_k: a regular star polygon {n/k} about the beacon.

    Agent i sits on the circle of radius R = rho_1 / (2 sin(k pi/n)) about the beacon at polar
    angle :math:`\beta_i = \beta_0 + 2\pi k i/n` (so each agent's successor is 2 pi k/n further
    counter-clockwise), and heads at :math:`\beta_i + \pi/2 + k\pi/n - \kappa_1`: the
    counter-clockwise tangent turned clockwise by kappa_1 - k pi/n. Its velocity has radial part
    sin(kappa_1 - k pi/n) (outward exactly on Delta) and tangential part cos(kappa_1 - k pi/n).
    When g = gcd(n, k) > 1 the polygon is g-fold covered: agents i and i + n/g coincide (they do
    not interact, so the shape variables stay defined).

    Parameters
    ----------
    n, k : int
        k in 1..n-1.
    kappa1, rho1 : array_like, shape (...)
    beacon : array_like, shape (2,)
    angle0 : float
        Polar angle beta_0 of agent 0 about the beacon (radians): the free rotation.

    Returns
    -------
    ndarray, shape (..., n, 3)
        (x, y, heading), heading wrapped to [-pi, pi).

    Examples
    --------
    >>> s = manifold_state(3, 1, np.pi / 3, np.sqrt(3.0))
    >>> np.round(s[:, :2], 6).tolist()  # unit circle, counter-clockwise every 120 degrees
    [[1.0, 0.0], [-0.5, 0.866025], [-0.5, -0.866025]]
    >>> np.round(s[:, 2], 6).tolist()  # circling counter-clockwise
    [1.570796, -2.617994, -0.523599]
    """
    n, k = check_manifold_index(n, k)
    k1 = np.asarray(kappa1, dtype=float)
    r1 = np.asarray(rho1, dtype=float)
    if (r1 <= 0).any() or not (np.isfinite(k1).all() and np.isfinite(r1).all()):
        raise InvalidParameterError(
            f"`rho1` must be finite and > 0 and `kappa1` finite, got rho1={r1}, kappa1={k1}"
        )
    b = point("beacon", beacon)
    k1, r1 = np.broadcast_arrays(k1, r1)
    radius = r1 / (2.0 * math.sin(k * math.pi / n))
    beta = float(angle0) + 2.0 * math.pi * k * np.arange(n) / n
    x = b[0] + radius[..., None] * np.cos(beta)
    y = b[1] + radius[..., None] * np.sin(beta)
    heading = beta + math.pi / 2 + k * math.pi / n - k1[..., None]
    return np.stack([x, y, wrap_angle(heading)], axis=-1)


def _agent_deviation(z: FloatArray, k: int) -> FloatArray:
    n = (z.shape[-1] - 2) // 5
    _, _, a = split_pure_shape(z)
    dev = a - manifold_values(n, k)
    dev[..., :3] = wrap_angle(dev[..., :3])
    return dev


def manifold_distance(shape: npt.ArrayLike, k: int) -> FloatArray:
    r"""Distance of a shape from M_k, measured in the pure-shape variables.

    .. math::
        d_k = \Big(\sum_i \big[\tilde\kappa_i^2 + (\psi_i-\psi^*)^2 + (\phi_{ib}-\phi^*)^2
              + (\tilde\rho_i-1)^2 + (\tilde\rho_{ib}-\tilde\rho_b^*)^2\big]\Big)^{1/2}

    with angle differences wrapped to [-pi, pi). It is scale-free (the formation's size
    rho_1 drops out) and does not depend on kappa_1, rho_1: M_k fixes everything else.

    Parameters
    ----------
    shape : array_like, shape (..., n, 5)
    k : int
        In 1..n-1.

    Returns
    -------
    ndarray, shape (...)

    Examples
    --------
    >>> float(manifold_distance(manifold_shape(5, 2, 0.4, 3.0), 2)) < 1e-14
    True
    """
    sh = as_shape(shape)
    check_manifold_index(sh.shape[-2], k)
    dev = _agent_deviation(pure_shape_from_shape(sh), int(k))
    return np.sqrt(np.sum(dev**2, axis=(-2, -1)))


@dataclasses.dataclass(frozen=True, eq=False)
class ManifoldMembership:
    """Which M_k a shape is on, or nearest to.

    Attributes
    ----------
    k : int
        The nearest manifold, in 1..n-1.
    distance : float
        :func:`manifold_distance` to M_k.
    distances : ndarray, shape (n-1,)
        Distances to M_1, ..., M_{n-1}.
    on_manifold : bool
        ``distance <= atol``.
    atol : float
    kappa1, rho1 : float
        The shape's kappa_1 (wrapped) and rho_1: its coordinates on M_k when on it.
    """

    k: int
    distance: float
    distances: FloatArray
    on_manifold: bool
    atol: float
    kappa1: float
    rho1: float

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form, for JSON."""
        return {
            "k": self.k,
            "distance": self.distance,
            "distances": [float(d) for d in self.distances],
            "on_manifold": self.on_manifold,
            "atol": self.atol,
            "kappa1": self.kappa1,
            "rho1": self.rho1,
        }


def manifold_membership(shape: npt.ArrayLike, *, atol: float = 1e-8) -> ManifoldMembership:
    """Is a shape on some M_k, which k, and how far.

    Parameters
    ----------
    shape : array_like, shape (n, 5)
        One shape (no batch axes).
    atol : float
        Distance (:func:`manifold_distance`) below which the shape counts as on M_k.

    Returns
    -------
    ManifoldMembership

    Examples
    --------
    >>> m = manifold_membership(manifold_shape(5, 2, 0.4, 3.0))
    >>> m.k, m.on_manifold
    (2, True)
    """
    sh = as_shape(shape)
    if sh.ndim != 2:
        raise ShapeError(f"`shape` must be one shape of shape (n, 5), got {sh.shape}")
    atol = float(atol)
    if not atol >= 0:
        raise InvalidParameterError(f"`atol` must be >= 0, got {atol}")
    n = sh.shape[0]
    dist = np.array([float(manifold_distance(sh, k)) for k in range(1, n)])
    best = int(np.argmin(dist))
    dist.setflags(write=False)
    return ManifoldMembership(
        k=best + 1,
        distance=float(dist[best]),
        distances=dist,
        on_manifold=bool(dist[best] <= atol),
        atol=atol,
        kappa1=float(wrap_angle(sh[0, KAPPA])),
        rho1=float(sh[0, RHO]),
    )
