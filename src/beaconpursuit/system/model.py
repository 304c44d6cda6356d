r"""The generative model `Explicit_MODEL` and the attention graph (Sec. `sec:Model`).

Each agent is a unit-mass self-steering particle in the plane:

.. math:: \dot{\mathbf r}_i = \nu_i \mathbf x_i, \quad \dot{\mathbf x}_i = \nu_i u_i \mathbf y_i,
          \quad \dot{\mathbf y}_i = -\nu_i u_i \mathbf x_i,

so with ``x_i = (cos h_i, sin h_i)`` the heading obeys ``dh_i/dt = nu_i u_i``. The attention graph
has arcs (i, i+1) and (i, b): agent i pursues its successor i+1 (mod n) and watches the beacon b.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .._types import FloatArray
from ..errors import ShapeError
from ..params import PursuitParams

__all__ = [
    "as_state",
    "attention_arcs",
    "heading_frames",
    "model_rhs",
    "predecessor",
    "successor",
]


def successor(i: npt.ArrayLike, n: int) -> npt.NDArray[np.int64]:
    """The agent that agent i pursues: i + 1 mod n (0-based)."""
    return np.mod(np.asarray(i, dtype=np.int64) + 1, n)


def predecessor(i: npt.ArrayLike, n: int) -> npt.NDArray[np.int64]:
    """The agent that pursues agent i: i - 1 mod n (0-based)."""
    return np.mod(np.asarray(i, dtype=np.int64) - 1, n)


def attention_arcs(n: int) -> list[tuple[int, int | str]]:
    """Arc set of the attention graph: (i, i+1) and (i, 'b') for every agent, 0-based."""
    return [(i, (i + 1) % n) for i in range(n)] + [(i, "b") for i in range(n)]


def as_state(state: npt.ArrayLike, n: int | None = None) -> FloatArray:
    """Validate a physical state array, shape (..., n, 3), and return it as float64.

    Raises
    ------
    ShapeError
        If the last axis is not 3, n does not match, or a value is not finite.
    """
    arr = np.asarray(state, dtype=float)
    if arr.ndim < 2 or arr.shape[-1] != 3:
        raise ShapeError(f"`state` must have shape (..., n, 3) = (x, y, heading), got {arr.shape}")
    if n is not None and arr.shape[-2] != n:
        raise ShapeError(f"`state` must hold n={n} agents on axis -2, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ShapeError("`state` must be finite, got NaN or inf")
    return arr


def heading_frames(state: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """The Frenet frame (x_i, y_i) of every agent, each of shape (..., n, 2).

    ``y_i`` is ``x_i`` rotated counter-clockwise by pi/2, as in `Explicit_MODEL`.
    """
    h = np.asarray(state, dtype=float)[..., 2]
    x = np.stack([np.cos(h), np.sin(h)], axis=-1)
    y = np.stack([-np.sin(h), np.cos(h)], axis=-1)
    return x, y


def model_rhs(state: npt.ArrayLike, u: npt.ArrayLike, params: PursuitParams) -> FloatArray:
    """Time derivative of the state under `Explicit_MODEL` for given curvatures u.

    Parameters
    ----------
    state : array_like, shape (..., n, 3)
        Positions and headings.
    u : array_like, shape (..., n)
        Natural curvatures (steering controls).
    params : PursuitParams
        Supplies the speeds nu_i.

    Returns
    -------
    ndarray, shape (..., n, 3)
        ``(nu_i cos h_i, nu_i sin h_i, nu_i u_i)``.
    """
    s = as_state(state, params.n)
    nu = params.speed
    h = s[..., 2]
    return np.stack([nu * np.cos(h), nu * np.sin(h), nu * np.asarray(u, dtype=float)], axis=-1)
