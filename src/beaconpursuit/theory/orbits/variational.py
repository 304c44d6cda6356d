r"""The flow of the closed loop and its variational equations, integrated with scipy's DOP853.

The full-space field `Explicit_MODEL` closed with `u_i_top_level` (one fixed beacon, the ring
i -> i + 1) and its Jacobian are compiled here, so that the theory integrates without the
simulation engine (DESIGN.md, rule 2). Agent i's field depends on agent i, its successor
i + 1 and the beacon only, so the Jacobian J (3n, 3n) is block bidiagonal (cyclic): a 3 x 3
block D_i on the diagonal and O_i for agent i + 1. The variational equation

.. math:: \dot\Phi = J(x(t))\,\Phi, \quad \Phi(0) = I_{3n}

is integrated beside the state; Phi(T) is the monodromy of the flow over [0, T].
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np
import numpy.typing as npt
from scipy.integrate import solve_ivp

from ..._types import FloatArray
from ...errors import IntegrationError
from ...params import PursuitParams
from ...system.dynamics import kernel_coefficients
from ...system.model import as_state

__all__ = ["field_jacobian", "flow", "flow_with_monodromy", "sample_flow", "solve_flow"]


@nb.njit(cache=True, nogil=True)
def _field_blocks(x, coef, bx, by, f, diag, off):  # pragma: no cover - compiled
    """Field f (n, 3) and Jacobian blocks diag, off (n, 3, 3) at the state x (n, 3).

    u_i = A sin(kb - ab) + B sin(k - a) + C (sin k + r sin th_{i+1}) / rho, with k the bearing
    of agent i + 1, kb that of the beacon, th_{i+1} the bearing of agent i seen by i + 1;
    its partial derivatives are taken through the angles phi_d (direction of r_{i+1,i}) and
    phi_e (direction of r_{b,i}) and the distance rho.
    """
    n = x.shape[0]
    for i in range(n):
        j = i + 1
        if j == n:
            j = 0
        c = math.cos(x[i, 2])
        s = math.sin(x[i, 2])
        cj = math.cos(x[j, 2])
        sj = math.sin(x[j, 2])
        dx = x[j, 0] - x[i, 0]
        dy = x[j, 1] - x[i, 1]
        inv = 1.0 / math.sqrt(dx * dx + dy * dy)
        inv2 = inv * inv
        ck = (c * dx + s * dy) * inv
        sk = (c * dy - s * dx) * inv
        sth = -(cj * dy - sj * dx) * inv
        cth = -(cj * dx + sj * dy) * inv
        ex = bx - x[i, 0]
        ey = by - x[i, 1]
        invb = 1.0 / math.sqrt(ex * ex + ey * ey)
        invb2 = invb * invb
        ckb = (c * ex + s * ey) * invb
        skb = (c * ey - s * ex) * invb
        nu = coef[i, 0]
        r = coef[i, 1]
        a_ = coef[i, 2]
        b_ = coef[i, 5]
        c_ = coef[i, 8]
        sin_kb = skb * coef[i, 3] - ckb * coef[i, 4]
        cos_kb = ckb * coef[i, 3] + skb * coef[i, 4]
        sin_k = sk * coef[i, 6] - ck * coef[i, 7]
        cos_k = ck * coef[i, 6] + sk * coef[i, 7]
        big_s = sk + r * sth
        u = a_ * sin_kb + b_ * sin_k + c_ * inv * big_s
        u_phid = b_ * cos_k + c_ * inv * (ck + r * cth)
        u_hi = -a_ * cos_kb - b_ * cos_k - c_ * inv * ck
        u_hj = -c_ * inv * r * cth
        u_rho = -c_ * big_s * inv2
        u_phie = a_ * cos_kb
        f[i, 0] = nu * c
        f[i, 1] = nu * s
        f[i, 2] = nu * u
        for a in range(3):
            for b in range(3):
                diag[i, a, b] = 0.0
                off[i, a, b] = 0.0
        diag[i, 0, 2] = -nu * s
        diag[i, 1, 2] = nu * c
        diag[i, 2, 0] = nu * (u_phid * dy * inv2 - u_rho * dx * inv + u_phie * ey * invb2)
        diag[i, 2, 1] = nu * (-u_phid * dx * inv2 - u_rho * dy * inv - u_phie * ex * invb2)
        diag[i, 2, 2] = nu * u_hi
        off[i, 2, 0] = nu * (-u_phid * dy * inv2 + u_rho * dx * inv)
        off[i, 2, 1] = nu * (u_phid * dx * inv2 + u_rho * dy * inv)
        off[i, 2, 2] = nu * u_hj


@nb.njit(cache=True, nogil=True)
def _state_rhs(y, coef, bx, by):  # pragma: no cover - compiled
    n = coef.shape[0]
    x = y.reshape((n, 3))
    f = np.empty((n, 3))
    diag = np.empty((n, 3, 3))
    off = np.empty((n, 3, 3))
    _field_blocks(x, coef, bx, by, f, diag, off)
    return f.reshape(-1)


@nb.njit(cache=True, nogil=True)
def _variational_rhs(y, coef, bx, by):  # pragma: no cover - compiled
    """d/dt of (x, Phi): y = [x (3n), Phi (3n x m) row-major]."""
    n = coef.shape[0]
    d = 3 * n
    m = (y.size - d) // d
    x = y[:d].reshape((n, 3))
    phi = y[d:].reshape((n, 3, m))
    f = np.empty((n, 3))
    diag = np.empty((n, 3, 3))
    off = np.empty((n, 3, 3))
    _field_blocks(x, coef, bx, by, f, diag, off)
    out = np.empty(y.size)
    out[:d] = f.reshape(-1)
    dphi = out[d:].reshape((n, 3, m))
    for i in range(n):
        j = i + 1
        if j == n:
            j = 0
        for col in range(m):
            p0 = phi[i, 0, col]
            p1 = phi[i, 1, col]
            p2 = phi[i, 2, col]
            dphi[i, 0, col] = diag[i, 0, 2] * p2
            dphi[i, 1, col] = diag[i, 1, 2] * p2
            dphi[i, 2, col] = (
                diag[i, 2, 0] * p0
                + diag[i, 2, 1] * p1
                + diag[i, 2, 2] * p2
                + off[i, 2, 0] * phi[j, 0, col]
                + off[i, 2, 1] * phi[j, 1, col]
                + off[i, 2, 2] * phi[j, 2, col]
            )
    return out


def _setup(params: PursuitParams) -> tuple[FloatArray, float, float]:
    coef = np.ascontiguousarray(kernel_coefficients(params))
    return coef, float(params.beacon[0]), float(params.beacon[1])


def field_jacobian(params: PursuitParams, state: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """The closed-loop field and its Jacobian at one state.

    Parameters
    ----------
    params : PursuitParams
    state : array_like, shape (n, 3)

    Returns
    -------
    field : ndarray, shape (n, 3)
        The same values as :func:`~beaconpursuit.system.dynamics.full_rhs`.
    jacobian : ndarray, shape (3n, 3n)
        d field / d state, flattened agent-major (index 3 i + c, c in (x, y, heading)).
    """
    x = np.ascontiguousarray(as_state(state, params.n))
    coef, bx, by = _setup(params)
    n = params.n
    f, diag, off = np.empty((n, 3)), np.empty((n, 3, 3)), np.empty((n, 3, 3))
    _field_blocks(x, coef, bx, by, f, diag, off)
    jac = np.zeros((n, 3, n, 3))
    idx = np.arange(n)
    jac[idx, :, idx, :] = diag
    jac[idx, :, (idx + 1) % n, :] = off
    return f, jac.reshape(3 * n, 3 * n)


class _BudgetError(Exception):
    """Raised inside solve_ivp's callback when the evaluations run past the budget."""


#: Field evaluations allowed per time unit (and a floor): DOP853 at rtol 1e-12 needs about a
#: dozen per time unit on the orbits of Figure 2; far more means the step size collapsed
#: (agents about to meet), where an integration would run for minutes.
EVALUATIONS_PER_TIME = 400
EVALUATIONS_FLOOR = 20000


def _solve(fun, y0: FloatArray, duration: float, rtol: float, atol: float, **kw):
    budget = EVALUATIONS_FLOOR + EVALUATIONS_PER_TIME * abs(duration)
    count = [0]

    def counted(t: float, y: FloatArray) -> FloatArray:
        count[0] += 1
        if count[0] > budget:
            raise _BudgetError
        return fun(t, y)

    try:
        sol = solve_ivp(counted, (0.0, duration), y0, method="DOP853", rtol=rtol, atol=atol, **kw)
    except _BudgetError:
        raise IntegrationError(
            f"DOP853 took more than {budget:.0f} field evaluations over a time of "
            f"{duration:.6g}: the step size collapsed (agents may be about to meet)"
        ) from None
    if sol.status != 0 or not np.isfinite(sol.y[:, -1]).all():
        raise IntegrationError(
            f"DOP853 failed over a time of {duration:.6g}: {sol.message} (agents may have met)"
        )
    return sol


def flow(
    params: PursuitParams,
    state: npt.ArrayLike,
    duration: float,
    *,
    rtol: float = 1e-12,
    atol: float = 1e-12,
) -> FloatArray:
    """The state after ``duration`` (headings unwrapped), by DOP853 at ``rtol``, ``atol``.

    Parameters
    ----------
    params : PursuitParams
    state : array_like, shape (n, 3) or (B, n, 3)
        B states are integrated as one system (one step size for all).
    duration : float

    Returns
    -------
    ndarray, the shape of ``state``

    Raises
    ------
    IntegrationError
        If the integration fails (agents meet, the step size collapses).
    """
    x = as_state(state, params.n)
    coef, bx, by = _setup(params)
    n = params.n
    if x.ndim == 2:
        sol = _solve(lambda t, y: _state_rhs(y, coef, bx, by), x.reshape(-1), duration, rtol, atol)
        return sol.y[:, -1].reshape(n, 3)
    flat = x.reshape(-1, n * 3)
    B = flat.shape[0]

    def rhs(t, y):
        return np.concatenate([_state_rhs(y[k * 3 * n : (k + 1) * 3 * n], coef, bx, by)
                               for k in range(B)])  # fmt: skip

    sol = _solve(rhs, flat.reshape(-1), duration, rtol, atol)
    return sol.y[:, -1].reshape(x.shape)


def flow_with_monodromy(
    params: PursuitParams,
    state: npt.ArrayLike,
    duration: float,
    *,
    rtol: float = 1e-12,
    atol: float = 1e-12,
) -> tuple[FloatArray, FloatArray]:
    """The state after ``duration`` and the flow's derivative d x(duration) / d x(0).

    Parameters
    ----------
    params : PursuitParams
    state : array_like, shape (n, 3)
    duration : float

    Returns
    -------
    state : ndarray, shape (n, 3)
        Headings unwrapped.
    monodromy : ndarray, shape (3n, 3n)
        Phi(duration) of the variational equation, agent-major.

    Raises
    ------
    IntegrationError
    """
    x = as_state(state, params.n)
    coef, bx, by = _setup(params)
    d = 3 * params.n
    y0 = np.concatenate([x.reshape(-1), np.eye(d).reshape(-1)])
    sol = _solve(lambda t, y: _variational_rhs(y, coef, bx, by), y0, duration, rtol, atol)
    y = sol.y[:, -1]
    return y[:d].reshape(params.n, 3), y[d:].reshape(d, d)


def sample_flow(
    params: PursuitParams,
    state: npt.ArrayLike,
    duration: float,
    samples: int,
    *,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> tuple[FloatArray, FloatArray]:
    """``samples`` equally spaced states over [0, duration], from DOP853's dense output.

    Returns
    -------
    times : ndarray, shape (samples,)
    states : ndarray, shape (samples, n, 3)
    """
    x = as_state(state, params.n)
    coef, bx, by = _setup(params)
    times = np.linspace(0.0, duration, samples)
    sol = _solve(
        lambda t, y: _state_rhs(y, coef, bx, by), x.reshape(-1), duration, rtol, atol,
        t_eval=times,
    )  # fmt: skip
    return times, sol.y.T.reshape(samples, params.n, 3)


def solve_flow(
    params: PursuitParams,
    state: npt.ArrayLike,
    duration: float,
    *,
    rtol: float = 1e-12,
    atol: float = 1e-12,
    **options: Any,
) -> Any:
    """scipy's solve_ivp result (DOP853) for the flattened state (3n,) over [0, duration];
    ``options`` go to solve_ivp (``dense_output=True``, ``t_eval``, ``events``).

    Raises
    ------
    IntegrationError
    """
    x = as_state(state, params.n)
    coef, bx, by = _setup(params)
    return _solve(
        lambda t, y: _state_rhs(y, coef, bx, by), x.reshape(-1), duration, rtol, atol, **options
    )
