r"""The rotating frame about the beacon: the field in minimal coordinates and its shooting system.

In the minimal coordinates of :func:`~beaconpursuit.theory.stability.minimal_coordinates`
(polar coordinates about the beacon with agent 0's angle removed, 3n - 1 numbers) the rotation
about the beacon is quotiented out: a circling equilibrium is a fixed point and a relative
periodic orbit x(T) = R(phi) x(0) a periodic orbit z(T) = z(0), phi being the angle agent 0
turns about the beacon in one period.

* :class:`MinimalFlow` - the field there at one parameter value (compiled, from the kernel of
  :func:`~beaconpursuit.system.dynamics.member_field`), its Jacobian and parameter derivative
  by central differences;
* :func:`shoot` - one period of the variational equations (scipy DOP853): z(T), the monodromy
  matrix, dz(T)/dp and the precession;
* :func:`correct` - Newton's method on the shooting system in (z(0), T, p) with a Poincare phase
  condition, at a fixed parameter or with a pseudo-arclength equation.
"""

from __future__ import annotations

import dataclasses
import math
import re
from typing import Any

import numba as nb
import numpy as np
from scipy.integrate import solve_ivp

from ..._types import FloatArray
from ...errors import InvalidParameterError, show_value
from ...params import PursuitParams
from ...system.dynamics import kernel_coefficients, member_field

__all__ = [
    "CONTINUATION_PARAMETERS",
    "DEFAULT_RTOL",
    "MinimalFlow",
    "ShootingPoint",
    "ShootingSettings",
    "Shot",
    "branch_tangent",
    "correct",
    "parameter_value",
    "shoot",
    "with_parameter",
    "wrap_angles",
]

#: Parameters a branch may follow; ``"alpha[i]"`` (0-based i) moves alpha_i alone, ``"alpha"``
#: every alpha_i together, ``"mu"`` both gains (mu_i = mu_i^b), ``"alpha0"`` every alpha_ib.
CONTINUATION_PARAMETERS = ("lam", "mu", "alpha0", "alpha", "alpha[i]")

#: Relative and absolute tolerance of the variational integration.
DEFAULT_RTOL = 1e-11

_ALPHA_I = re.compile(r"alpha\[(\d+)\]")
_FD_STEP = 1e-6  # central differences of the field: error ~ step^2 + eps / step


# -- the parameter -------------------------------------------------------------------------------


def _parse(params: PursuitParams, parameter: Any) -> tuple[str, int | None]:
    if not isinstance(parameter, str):
        raise InvalidParameterError(f"`parameter` must be a string, got {show_value(parameter)}")
    match = _ALPHA_I.fullmatch(parameter)
    if match:
        i = int(match.group(1))
        if i >= params.n:
            raise InvalidParameterError(
                f"`parameter` {parameter!r} names agent {i}, but n = {params.n} (0-based index)"
            )
        return "alpha", i
    if parameter not in CONTINUATION_PARAMETERS[:-1]:
        raise InvalidParameterError(
            f"`parameter` must be one of {', '.join(CONTINUATION_PARAMETERS)}, got "
            f"{show_value(parameter)}"
        )
    return parameter, None


def parameter_value(params: PursuitParams, parameter: str) -> float:
    """The value of ``parameter`` (:data:`CONTINUATION_PARAMETERS`) in ``params``.

    For ``"mu"``, ``"alpha0"`` and ``"alpha"`` the first agent's value (they move together).
    """
    name, i = _parse(params, parameter)
    if name == "lam":
        return float(params.lam)
    table = {"mu": params.mu, "alpha0": params.alpha_b, "alpha": params.alpha}
    return float(table[name][0 if i is None else i])


def with_parameter(params: PursuitParams, parameter: str, value: float) -> PursuitParams:
    """``params`` with ``parameter`` set to ``value`` (validated again).

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.1)
    >>> with_parameter(p, "alpha[1]", 0.4).alpha.tolist()
    [0.1, 0.4, 0.1]
    """
    name, i = _parse(params, parameter)
    v = float(value)
    if name == "lam":
        return params.replace(lam=v)
    if name == "mu":
        return params.replace(mu=v, mu_b=v)
    if name == "alpha0":
        return params.replace(alpha_b=v)
    if i is None:
        return params.replace(alpha=v)
    alpha = np.array(params.alpha)
    alpha[i] = v
    return params.replace(alpha=alpha)


# -- the field in minimal coordinates ------------------------------------------------------------


@nb.njit(cache=True, nogil=True)
def _member(z, coef, bx, by, S, F, trig, zdot):  # pragma: no cover - compiled
    """dz/dt of one member z (3n - 1,) into ``zdot``; returns agent 0's angular speed.

    S, F (n, 3) and trig (n, 2) are scratch. The state has agent 0 at angle 0 about the
    beacon (:func:`~beaconpursuit.theory.stability.state_from_minimal`), the field is
    :func:`~beaconpursuit.system.dynamics.member_field`.
    """
    n = S.shape[0]
    for i in range(n):
        phi = 0.0 if i == 0 else z[n + i - 1]
        S[i, 0] = bx + z[i] * math.cos(phi)
        S[i, 1] = by + z[i] * math.sin(phi)
        S[i, 2] = phi + z[2 * n - 1 + i]
    member_field(S, coef, bx, by, trig, F)
    w0 = 0.0
    for i in range(n):
        rx = S[i, 0] - bx
        ry = S[i, 1] - by
        r2 = rx * rx + ry * ry
        w = (rx * F[i, 1] - ry * F[i, 0]) / r2
        zdot[i] = (rx * F[i, 0] + ry * F[i, 1]) / math.sqrt(r2)
        zdot[2 * n - 1 + i] = F[i, 2] - w
        if i == 0:
            w0 = w
        else:
            zdot[n + i - 1] = w
    for i in range(1, n):
        zdot[n + i - 1] -= w0
    return w0


@nb.njit(cache=True, nogil=True)
def _linear(z, coef, coef_p, coef_m, bx, by, hp, f, J, fp):  # pragma: no cover - compiled
    """f(z), df/dz (N, N) and df/dp (N,) by central differences; returns agent 0's angular
    speed."""
    N = z.size
    n = (N + 1) // 3
    S = np.empty((n, 3))
    F = np.empty((n, 3))
    trig = np.empty((n, 2))
    a = np.empty(N)
    b = np.empty(N)
    w = _member(z, coef, bx, by, S, F, trig, f)
    zz = z.copy()
    for j in range(N):
        h = 1e-6 * max(1.0, abs(z[j]))
        zz[j] = z[j] + h
        _member(zz, coef, bx, by, S, F, trig, a)
        zz[j] = z[j] - h
        _member(zz, coef, bx, by, S, F, trig, b)
        zz[j] = z[j]
        for k in range(N):
            J[k, j] = (a[k] - b[k]) / (2.0 * h)
    _member(z, coef_p, bx, by, S, F, trig, a)
    _member(z, coef_m, bx, by, S, F, trig, b)
    for k in range(N):
        fp[k] = (a[k] - b[k]) / (2.0 * hp)
    return w


@nb.njit(cache=True, nogil=True)
def _variational(y, coef, coef_p, coef_m, bx, by, hp, N, out):  # pragma: no cover - compiled
    """The variational equations: y = (z, phi_0, Phi (N*N), psi (N)) -> dy/dt in ``out``."""
    f = np.empty(N)
    J = np.empty((N, N))
    fp = np.empty(N)
    z = y[:N].copy()
    w = _linear(z, coef, coef_p, coef_m, bx, by, hp, f, J, fp)
    Phi = y[N + 1 : N + 1 + N * N].copy().reshape((N, N))
    psi = y[N + 1 + N * N :].copy()
    out[:N] = f
    out[N] = w
    out[N + 1 : N + 1 + N * N] = (J @ Phi).ravel()
    out[N + 1 + N * N :] = J @ psi + fp


def wrap_angles(dz: FloatArray, n: int) -> FloatArray:
    out = np.array(dz, dtype=float)
    out[..., n:] = np.mod(out[..., n:] + np.pi, 2 * np.pi) - np.pi
    return out


class MinimalFlow:
    """The minimal-coordinate field at one parameter value, with its parameter derivative."""

    def __init__(self, params: PursuitParams, parameter: str, value: float) -> None:
        self.params = with_parameter(params, parameter, value)
        self.n = params.n
        self.N = 3 * params.n - 1
        h = _FD_STEP * max(1.0, abs(value))

        def table(p: PursuitParams) -> FloatArray:
            return np.ascontiguousarray(kernel_coefficients(p), dtype=float)

        def beside(x: float) -> tuple[FloatArray, float]:
            # one-sided at the edge of the domain (lam near 0 or 1, mu near 0)
            try:
                return table(with_parameter(params, parameter, x)), x
            except InvalidParameterError:
                return self.coef, value

        self.coef = table(self.params)
        (self.coef_p, up), (self.coef_m, down) = beside(value + h), beside(value - h)
        self.hp = 0.5 * (up - down) if up != down else 1.0
        self.bx, self.by = (float(v) for v in self.params.beacon)

    def field(self, z: FloatArray) -> tuple[FloatArray, float]:
        """f(z) (N,) and agent 0's angular speed."""
        n = self.n
        f = np.empty(self.N)
        w = _member(np.asarray(z, dtype=float), self.coef, self.bx, self.by, np.empty((n, 3)),
                    np.empty((n, 3)), np.empty((n, 2)), f)  # fmt: skip
        return f, float(w)

    def linear(self, z: FloatArray) -> tuple[FloatArray, float, FloatArray, FloatArray]:
        """f(z), agent 0's angular speed, df/dz (N, N) and df/dp (N,) by central differences."""
        N = self.N
        f, J, fp = np.empty(N), np.empty((N, N)), np.empty(N)
        w = _linear(np.asarray(z, dtype=float), self.coef, self.coef_p, self.coef_m, self.bx,
                    self.by, self.hp, f, J, fp)  # fmt: skip
        return f, float(w), J, fp


class Shot:
    """One period of the variational equations: z(T), the monodromy and the derivatives."""

    def __init__(self, zT, phi, M, zp, fT, ok):
        self.zT, self.phi, self.M, self.zp, self.fT, self.ok = zT, phi, M, zp, fT, ok


def shoot(system: MinimalFlow, z0: FloatArray, T: float, rtol: float) -> Shot:
    N = system.N
    args = (system.coef, system.coef_p, system.coef_m, system.bx, system.by, system.hp, N)

    def rhs(t: float, y: FloatArray) -> FloatArray:
        out = np.empty_like(y)
        _variational(y, *args, out)
        return out

    y0 = np.concatenate([z0, [0.0], np.eye(N).ravel(), np.zeros(N)])
    with np.errstate(all="ignore"):
        sol = solve_ivp(rhs, (0.0, T), y0, method="DOP853", rtol=rtol, atol=rtol)
    y = sol.y[:, -1]
    ok = bool(sol.success) and bool(np.isfinite(y).all()) and bool((y[: system.n] > 0).all())
    zT = y[:N]
    fT = system.field(zT)[0] if ok else np.zeros(N)
    return Shot(zT, float(y[N]), y[N + 1 : N + 1 + N * N].reshape(N, N), y[N + 1 + N * N :], fT, ok)


# -- the shooting system --------------------------------------------------------------------------


@dataclasses.dataclass
class ShootingPoint:
    """A corrected point (z0, T, p) of the shooting system, with what the branch records."""

    X: FloatArray
    shot: Shot
    A: FloatArray  # the N + 1 rows of the shooting system's Jacobian, (N + 1, N + 2)
    iterations: int


class ShootingSettings:
    def __init__(self, params, parameter, tol, rtol, max_iter, min_distance):
        self.params, self.parameter = params, parameter
        self.min_distance = min_distance
        self.tol, self.rtol, self.max_iter = tol, rtol, max_iter
        self.N = 3 * params.n - 1


def correct(
    cfg: ShootingSettings, X: FloatArray, ref_z: FloatArray, ref_f: FloatArray, row: Any
) -> tuple[ShootingPoint | None, str]:
    """Newton's method on the shooting system from X = (z0, T, p).

    ``row`` is (tangent, X_pred) for the pseudo-arclength equation, or None for a fixed
    parameter. Returns the point, or None and why it failed.
    """
    N, n = cfg.N, cfg.params.n
    X = np.array(X, dtype=float)
    last = math.inf
    for it in range(cfg.max_iter + 1):
        z0, T, p = X[:N], float(X[N]), float(X[N + 1])
        if not T > 0:
            return None, f"the period became {T:.3g}"
        try:
            system = MinimalFlow(cfg.params, cfg.parameter, p)
        except InvalidParameterError as err:
            return None, f"the parameter left its domain ({err})"
        shot = shoot(system, z0, T, cfg.rtol)
        if not shot.ok:
            return None, f"the integration failed at {cfg.parameter} = {p:.9g}"
        A = np.zeros((N + 1, N + 2))
        A[:N, :N] = shot.M - np.eye(N)
        A[:N, N] = shot.fT
        A[:N, N + 1] = shot.zp
        A[N, :N] = ref_f
        G = np.concatenate([wrap_angles(shot.zT - z0, n), [ref_f @ (z0 - ref_z)]])
        if row is not None:
            tangent, X_pred = row
            Jac = np.vstack([A, tangent])
            G = np.append(G, tangent @ (X - X_pred))
        else:
            Jac = A[:, : N + 1]
        size = float(np.max(np.abs(G)))
        if size < cfg.tol:
            return ShootingPoint(X, shot, A, it), ""
        if it == cfg.max_iter or size > 2.0 * last:
            break
        last = size
        try:
            dX = np.linalg.solve(Jac, -G)
        except np.linalg.LinAlgError:
            return None, "the shooting system is singular"
        if row is None:
            dX = np.append(dX, 0.0)
        X = X + dX
    return None, f"Newton's method did not converge (residual {size:.3g} after {it} iterations)"


def branch_tangent(A: FloatArray, previous: FloatArray | None) -> FloatArray:
    if previous is None:
        t = np.linalg.svd(A)[2][-1]
    else:
        t = np.linalg.solve(np.vstack([A, previous]), np.eye(A.shape[0] + 1)[-1])
    t = t / np.linalg.norm(t)
    return t if previous is None or t @ previous >= 0 else -t
