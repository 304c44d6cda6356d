r"""The symmetries of the closed loop with one fixed beacon, acting on physical states.

The law `u_i_top_level` sees the beacon and the neighbours only through bearings and
distances, so rotating the whole formation about the beacon maps trajectories to trajectories.
Where the parameters do not change when the agents are relabelled i -> i + k (under A1-A4 with
one beacon, every k), the relabelling is a symmetry too. A state moves under the pair
(rotation by ``angle`` about the beacon, shift ``k``) as

.. math::
    (g \cdot x)_i = R(\text{angle})\,x_{i+k}:\quad
    \mathbf r_i \mapsto \mathbf r_b + R(\text{angle})(\mathbf r_{i+k} - \mathbf r_b), \quad
    h_i \mapsto h_{i+k} + \text{angle},

indices modulo n. A relative periodic orbit returns to ``g . x(0)`` after one period.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..._types import FloatArray, wrap_angle
from ...checks import integer
from ...errors import InvalidParameterError
from ...params import PursuitParams
from ...system.model import as_state

__all__ = [
    "act",
    "act_inverse",
    "check_index_shift",
    "rotation_generator",
    "shift_allowed",
    "tangent_act_inverse",
    "wrapped_difference",
]


def _rotate(state: FloatArray, angle: float, beacon: FloatArray) -> FloatArray:
    c, s = np.cos(angle), np.sin(angle)
    rel = state[..., :2] - beacon
    out = np.empty_like(state)
    out[..., 0] = beacon[0] + c * rel[..., 0] - s * rel[..., 1]
    out[..., 1] = beacon[1] + s * rel[..., 0] + c * rel[..., 1]
    out[..., 2] = state[..., 2] + angle
    return out


def act(state: npt.ArrayLike, angle: float, index_shift: int, beacon: npt.ArrayLike) -> FloatArray:
    """The state rotated by ``angle`` about the beacon and relabelled by ``index_shift``.

    Parameters
    ----------
    state : array_like, shape (..., n, 3)
    angle : float
        Rotation angle (radians, counter-clockwise); headings gain it, unwrapped.
    index_shift : int
        k: agent i of the result is agent i + k of ``state`` (mod n).
    beacon : array_like, shape (2,)

    Returns
    -------
    ndarray, shape (..., n, 3)

    Examples
    --------
    >>> x = np.array([[1.0, 0.0, 0.0], [0.0, 2.0, 1.0]])
    >>> np.round(act(x, np.pi / 2, 1, (0.0, 0.0)), 12).tolist()
    [[-2.0, 0.0, 2.570796326795], [0.0, 1.0, 1.570796326795]]
    """
    s = as_state(state)
    return np.roll(_rotate(s, float(angle), np.asarray(beacon, float)), -int(index_shift), axis=-2)


def act_inverse(
    state: npt.ArrayLike, angle: float, index_shift: int, beacon: npt.ArrayLike
) -> FloatArray:
    """The inverse of :func:`act`: ``act_inverse(act(x, a, k, b), a, k, b) == x``."""
    s = as_state(state)
    back = np.roll(s, int(index_shift), axis=-2)
    return _rotate(back, -float(angle), np.asarray(beacon, float))


def tangent_act_inverse(v: npt.ArrayLike, angle: float, index_shift: int) -> FloatArray:
    """The linear part of :func:`act_inverse` on tangent vectors, v of shape (n, 3, ...):
    positions rotated by -``angle``, headings unchanged, agents relabelled back."""
    c, s = np.cos(angle), np.sin(angle)
    back = np.roll(np.asarray(v, float), int(index_shift), axis=0)
    out = back.copy()
    out[:, 0] = c * back[:, 0] + s * back[:, 1]
    out[:, 1] = -s * back[:, 0] + c * back[:, 1]
    return out


def rotation_generator(state: npt.ArrayLike, beacon: npt.ArrayLike) -> FloatArray:
    """The tangent of the rotation about the beacon at ``state``, shape (..., n, 3).

    (-(y_i - y_b), x_i - x_b, 1) per agent: d/d(angle) of :func:`act` at angle 0.
    """
    s = as_state(state)
    b = np.asarray(beacon, float)
    out = np.ones_like(s)
    out[..., 0] = -(s[..., 1] - b[1])
    out[..., 1] = s[..., 0] - b[0]
    return out


def shift_allowed(params: PursuitParams, index_shift: int) -> bool:
    """Whether relabelling the agents by ``index_shift`` leaves every per-agent parameter
    (speed, mu, mu_b, alpha, alpha_b) unchanged, so that it is a symmetry of the law."""
    k = int(index_shift) % params.n
    fields = (params.speed, params.mu, params.mu_b, params.alpha, params.alpha_b)
    return all(np.array_equal(np.roll(f, -k), f) for f in fields)


def check_index_shift(params: PursuitParams, index_shift: int) -> int:
    """``index_shift`` reduced to 0..n-1, checked to be a symmetry of ``params``.

    Raises
    ------
    InvalidParameterError
        If it is not an integer, or the parameters change under the relabelling.
    """
    k = integer("index_shift", index_shift) % params.n
    if not shift_allowed(params, k):
        raise InvalidParameterError(
            f"`index_shift` must relabel the agents onto agents with the same parameters, got "
            f"{int(index_shift)}: the speeds, gains or offsets differ between agent i and agent "
            f"i + {k} (a shift needs them all equal, as under A1-A4)"
        )
    return k


def wrapped_difference(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a - b`` for states (..., n, 3), the heading column wrapped to [-pi, pi)."""
    d = np.asarray(a, float) - np.asarray(b, float)
    d[..., 2] = wrap_angle(d[..., 2])
    return d
