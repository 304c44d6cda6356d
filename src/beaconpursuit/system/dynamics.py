r"""Closed-loop vector fields: the full space and the shape space (Sec. `sec:CL_Dyna`).

Every vector field follows one convention, ``rhs(t, y, params)``.

* :func:`full_rhs` - `Explicit_MODEL` closed with `u_i_top_level`, state (..., n, 3). It runs a
  compiled numba kernel (:func:`member_field`) that the integrators reuse; the independent
  plain-numpy version lives only in ``tests/reference.py``.
* :func:`shape_rhs_simplified` - `CL_dynamics_n_simplified`, valid under A1-A3.
* :func:`shape_rhs` - the shape dynamics without A1-A3 (heterogeneous speeds, gains and beacon
  offsets), derived in ``docs/shape_dynamics.md``; it reduces to the simplified form under A1-A3.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import numpy.typing as npt

from .._types import KAPPA, KAPPA_B, RHO, RHO_B, THETA, FloatArray
from ..errors import InvalidParameterError
from ..params import PursuitParams, PursuitParamsBatch
from .model import as_state
from .shape import as_shape

__all__ = [
    "N_COEF",
    "field_batch",
    "full_rhs",
    "kernel_coefficients",
    "member_field",
    "shape_rhs",
    "shape_rhs_simplified",
]

#: Columns of the per-agent coefficient table consumed by the compiled kernels.
#: (nu_i, nu_{i+1}/nu_i, lam mu_b_i, cos alpha_ib, sin alpha_ib, (1-lam) mu_i, cos alpha_i,
#: sin alpha_i, 1 - lam). Precomputing the trigonometry keeps it out of the inner loop.
N_COEF = 9


def kernel_coefficients(
    params: PursuitParams | PursuitParamsBatch,
    *,
    broadcast: bool = False,
    successor: npt.ArrayLike | None = None,
) -> FloatArray:
    """The per-agent coefficient table of the compiled kernels, shape (n, 9), or (B, n, 9) for
    a :class:`~beaconpursuit.params.PursuitParamsBatch`.

    See :data:`N_COEF` for the column order. Every member of a batch gets the bits of its own
    table: ``kernel_coefficients(batch)[b]`` equals ``kernel_coefficients(batch[b])``.

    With ``broadcast=True``, a table whose rows are all one (every agent, and every member,
    shares its parameters, as from ``from_common`` with a scalar ``alpha``) comes as that row
    broadcast, a read-only view with stride 0 on the agent (and member) axis: the same values
    without the table in memory. The engine (``rk4_batch``, ``dopri5_batch``) reads such a
    table in O(1) and builds a full one only for the kernels that read every row. Other tables
    come whole, as without it.

    With ``successor`` (shape (n,), a pursuit graph's map,
    :meth:`~beaconpursuit.system.model.PursuitGraph.array`), column 1 is nu_{s(i)}/nu_i, and an
    agent without a target (-1) gets the row of lambda = 1 (the beacon term alone; its column 1
    is 1). The paper's ring (i + 1) gives the same bits as without it.

    Examples
    --------
    >>> p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.2)
    >>> row = kernel_coefficients(p, broadcast=True)
    >>> row.shape, row.strides, bool((row == kernel_coefficients(p)).all())
    ((4, 9), (0, 8), True)
    """
    if successor is not None:
        return _graph_table(params, np.asarray(successor, dtype=np.int64))
    if isinstance(params, PursuitParamsBatch):
        return _table(
            params.lam, params.mu, params.mu_b, params.alpha, params.alpha_b, params.speed,
            broadcast,
        )  # fmt: skip
    p = params
    one = _table(
        np.array([p.lam]), p.mu[None], p.mu_b[None], p.alpha[None], p.alpha_b[None], p.speed[None],
        broadcast,
    )  # fmt: skip
    return one[0]


def _graph_table(
    params: PursuitParams | PursuitParamsBatch, succ: npt.NDArray[np.int64]
) -> FloatArray:
    """The table of :func:`kernel_coefficients` for the successor map ``succ`` (n,)."""
    n = params.n
    if succ.shape != (n,):
        raise InvalidParameterError(f"`successor` must have shape ({n},), got {succ.shape}")
    ring = np.arange(1, n + 1) % n
    out = np.array(kernel_coefficients(params))  # (n, 9) or (B, n, 9), writable
    if np.array_equal(succ, ring):
        return out
    nu = np.broadcast_to(params.speed, out.shape[:-1])
    mu_b = np.broadcast_to(params.mu_b, out.shape[:-1])
    has = succ >= 0
    target = np.where(has, succ, np.arange(n))
    out[..., 1] = np.where(has, nu[..., target] / nu, 1.0)
    head = ~has
    out[..., head, 2] = mu_b[..., head]
    out[..., head, 5] = 0.0
    out[..., head, 8] = 0.0
    return out


_TABLE_ROWS = 4096
"""Rows of the table written at a time: the nine columns of a chunk stay in the cache (a column
written into the whole table at once would stream all of it from memory, nine times)."""


def _common(a: FloatArray) -> FloatArray:
    """``a`` (B, n) or (B,), or its first value alone, shape (1,), where every value has its bits
    (the column is then computed once, by the same numpy function on one value)."""
    flat = a.reshape(-1)
    bits = flat.view(np.int64)
    return flat[:1] if (bits == bits[0]).all() else a


def _table(
    lam: FloatArray,
    mu: FloatArray,
    mu_b: FloatArray,
    alpha: FloatArray,
    alpha_b: FloatArray,
    speed: FloatArray,
    broadcast: bool = False,
) -> FloatArray:
    """The table (B, n, 9) of B members: ``lam`` (B,), the per-agent fields (B, n).

    The columns are those of one member's formulas, value by value (the same numpy functions
    on the same values, so the same bits); a field whose values are all one is computed once.
    ``broadcast``: one row for all comes as that row, broadcast (read-only).
    """
    B, n = speed.shape
    lam = _common(lam)
    lam = lam[:, None] if lam.size > 1 else lam
    rest = 1.0 - lam
    nu = _common(speed)
    ratio = np.roll(nu, -1, axis=-1) / nu
    ab, a = _common(alpha_b), _common(alpha)
    columns = (
        nu,
        ratio,
        lam * _common(mu_b),
        np.cos(ab),
        np.sin(ab),
        rest * _common(mu),
        np.cos(a),
        np.sin(a),
        rest,
    )
    if all(c.size == 1 for c in columns):  # one row for all: copied whole rows at a time
        row = np.concatenate(columns)
        if broadcast:
            return np.broadcast_to(row, (B, n, N_COEF))
        return np.repeat(row[None], B * n, axis=0).reshape(B, n, N_COEF)
    out = np.empty((B, n, N_COEF))
    rows = out.reshape(-1, N_COEF)
    flat = [c if c.size == 1 else np.broadcast_to(c, (B, n)).reshape(-1) for c in columns]
    for r0 in range(0, B * n, _TABLE_ROWS):
        chunk = rows[r0 : r0 + _TABLE_ROWS]
        for k, c in enumerate(flat):
            chunk[:, k] = c if c.size == 1 else c[r0 : r0 + _TABLE_ROWS]
    return out


@nb.njit(cache=True, fastmath=False, nogil=True)
def member_field(state, coef, bx, by, trig, out):  # pragma: no cover - compiled
    """Full-space field of one member: state (n, 3) -> out (n, 3); trig (n, 2) is scratch.

    Uses u_i in the form `u_i_shape`, written with the unnormalised pursuit vector
    d = r_{i+1} - r_i so that one square root and one division serve each pair:
    sin(kappa_i) = (x_i x d)/rho_i, sin(theta_{i+1}) = -(x_{i+1} x d)/rho_i.
    """
    n = state.shape[0]
    for i in range(n):
        trig[i, 0] = math.cos(state[i, 2])
        trig[i, 1] = math.sin(state[i, 2])
    for i in range(n):
        j = i + 1
        if j == n:
            j = 0
        ci = trig[i, 0]
        si = trig[i, 1]
        dx = state[j, 0] - state[i, 0]
        dy = state[j, 1] - state[i, 1]
        inv = 1.0 / math.sqrt(dx * dx + dy * dy)
        ck = (ci * dx + si * dy) * inv
        sk = (ci * dy - si * dx) * inv
        sth = -(trig[j, 0] * dy - trig[j, 1] * dx) * inv
        ex = bx - state[i, 0]
        ey = by - state[i, 1]
        invb = 1.0 / math.sqrt(ex * ex + ey * ey)
        ckb = (ci * ex + si * ey) * invb
        skb = (ci * ey - si * ex) * invb
        u = (
            coef[i, 2] * (skb * coef[i, 3] - ckb * coef[i, 4])
            + coef[i, 5] * (sk * coef[i, 6] - ck * coef[i, 7])
            + coef[i, 8] * inv * (sk + coef[i, 1] * sth)
        )
        nu = coef[i, 0]
        out[i, 0] = nu * ci
        out[i, 1] = nu * si
        out[i, 2] = nu * u


@nb.njit(cache=True, nogil=True)
def field_batch(states, coef, beacon, out):  # pragma: no cover - compiled
    """Full-space field of B members: states (B, n, 3), coef (B, n, 9), beacon (B, 2)."""
    B, n = states.shape[0], states.shape[1]
    trig = np.empty((n, 2))
    for b in range(B):
        member_field(states[b], coef[b], beacon[b, 0], beacon[b, 1], trig, out[b])


def full_rhs(t: float, state: npt.ArrayLike, params: PursuitParams) -> FloatArray:
    """Closed-loop full-space vector field: `Explicit_MODEL` with `u_i_top_level`.

    Parameters
    ----------
    t : float
        Time (unused: the system is autonomous; kept for the ``rhs(t, y, params)`` convention).
    state : array_like, shape (..., n, 3)
        Positions and headings.
    params : PursuitParams

    Returns
    -------
    ndarray, shape (..., n, 3)

    Notes
    -----
    Coincident agents give non-finite values here, as the law is singular there; the
    integrators guard against them (see :mod:`beaconpursuit.simulation.integrate`).
    """
    s = as_state(state, params.n)
    flat = np.ascontiguousarray(s.reshape(-1, params.n, 3))
    B = flat.shape[0]
    coef = np.broadcast_to(kernel_coefficients(params), (B, params.n, N_COEF))
    beacon = np.broadcast_to(params.beacon, (B, 2))
    out = np.empty_like(flat)
    field_batch(flat, coef, beacon, out)
    return out.reshape(s.shape)


def shape_rhs_simplified(t: float, shape: npt.ArrayLike, params: PursuitParams) -> FloatArray:
    r"""`CL_dynamics_n_simplified`: the closed-loop shape dynamics under A1-A3.

    .. math::
        \dot\rho_i &= -(\cos\kappa_i + \cos\theta_{i+1}) \\
        \dot\kappa_i &= -\mu[(1-\lambda)\sin(\kappa_i-\alpha_i) + \lambda\sin(\kappa_{ib}-\alpha_0)]
                        + \tfrac{\lambda}{\rho_i}[\sin\kappa_i + \sin\theta_{i+1}] \\
        \dot\theta_i &= \dot\kappa_i - \tfrac{1}{\rho_i}[\sin\kappa_i + \sin\theta_{i+1}]
                        + \tfrac{1}{\rho_{i-1}}[\sin\kappa_{i-1} + \sin\theta_i] \\
        \dot\rho_{ib} &= -\cos\kappa_{ib} \\
        \dot\kappa_{ib} &= \dot\kappa_i - \tfrac{1}{\rho_i}[\sin\kappa_i + \sin\theta_{i+1}]
                           + \tfrac{1}{\rho_{ib}}\sin\kappa_{ib}

    The paper takes nu = 1 (A1); a common speed nu != 1 only rescales time, so the result is
    multiplied by nu.

    Parameters
    ----------
    shape : array_like, shape (..., n, 5)
    params : PursuitParams
        Must satisfy A1-A3.

    Returns
    -------
    ndarray, shape (..., n, 5)

    Raises
    ------
    InvalidParameterError
        If A1, A2 or A3 fails.
    """
    if not params.satisfies_a1_a3():
        raise InvalidParameterError(
            "`params` must satisfy A1-A3 (common speed, mu_i = mu_i^b = mu, common alpha_0) "
            "for the shape dynamics (9); use shape_rhs for the general form"
        )
    sh = as_shape(shape, params.n)
    mu, lam, a0, nu = params.mu_common, params.lam, params.alpha0, params.speed_common
    rho, kappa, theta = sh[..., RHO], sh[..., KAPPA], sh[..., THETA]
    rho_b, kappa_b = sh[..., RHO_B], sh[..., KAPPA_B]
    theta_next = np.roll(theta, -1, axis=-1)
    gamma = (np.sin(kappa) + np.sin(theta_next)) / rho
    gamma_prev = np.roll(gamma, 1, axis=-1)
    d_rho = -(np.cos(kappa) + np.cos(theta_next))
    d_kappa = -mu * ((1 - lam) * np.sin(kappa - params.alpha) + lam * np.sin(kappa_b - a0))
    d_kappa = d_kappa + lam * gamma
    d_theta = d_kappa - gamma + gamma_prev
    d_rho_b = -np.cos(kappa_b)
    d_kappa_b = d_kappa - gamma + np.sin(kappa_b) / rho_b
    return nu * np.stack([d_rho, d_kappa, d_theta, d_rho_b, d_kappa_b], axis=-1)


def shape_rhs(t: float, shape: npt.ArrayLike, params: PursuitParams) -> FloatArray:
    r"""Closed-loop shape dynamics for heterogeneous parameters (no A1-A3).

    With :math:`\omega_i = (\nu_i\sin\kappa_i + \nu_{i+1}\sin\theta_{i+1})/\rho_i` (the rate at
    which r_{i+1,i} turns) and the heading rate
    :math:`w_i = \nu_i u_i = \nu_i[\lambda\mu_i^b\sin(\kappa_{ib}-\alpha_{ib})
    + (1-\lambda)\mu_i\sin(\kappa_i-\alpha_i)] + (1-\lambda)\omega_i`:

    .. math::
        \dot\rho_i = -(\nu_i\cos\kappa_i + \nu_{i+1}\cos\theta_{i+1}), \quad
        \dot\kappa_i = \omega_i - w_i, \quad \dot\theta_i = \omega_{i-1} - w_i, \\
        \dot\rho_{ib} = -\nu_i\cos\kappa_{ib}, \quad
        \dot\kappa_{ib} = \nu_i\sin\kappa_{ib}/\rho_{ib} - w_i.

    Derivation in ``docs/shape_dynamics.md``. Under A1-A3 it equals
    :func:`shape_rhs_simplified`.

    Parameters
    ----------
    shape : array_like, shape (..., n, 5)
    params : PursuitParams

    Returns
    -------
    ndarray, shape (..., n, 5)
    """
    sh = as_shape(shape, params.n)
    lam, nu = params.lam, params.speed
    nu_next = np.roll(nu, -1)
    rho, kappa, theta = sh[..., RHO], sh[..., KAPPA], sh[..., THETA]
    rho_b, kappa_b = sh[..., RHO_B], sh[..., KAPPA_B]
    theta_next = np.roll(theta, -1, axis=-1)
    omega = (nu * np.sin(kappa) + nu_next * np.sin(theta_next)) / rho
    w = (
        nu
        * (
            lam * params.mu_b * np.sin(kappa_b - params.alpha_b)
            + (1 - lam) * params.mu * np.sin(kappa - params.alpha)
        )
        + (1 - lam) * omega
    )
    d_rho = -(nu * np.cos(kappa) + nu_next * np.cos(theta_next))
    d_kappa = omega - w
    d_theta = np.roll(omega, 1, axis=-1) - w
    d_rho_b = -nu * np.cos(kappa_b)
    d_kappa_b = nu * np.sin(kappa_b) / rho_b - w
    return np.stack([d_rho, d_kappa, d_theta, d_rho_b, d_kappa_b], axis=-1)
