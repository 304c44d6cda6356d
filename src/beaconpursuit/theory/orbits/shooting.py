r"""Relative periodic orbits by Newton shooting (the precessing orbits of Sec. `sec:Pure_Shape`).

A relative periodic orbit of period T, precession phi and index shift k returns after one
period to its start rotated by phi about the beacon and relabelled by k
(:func:`~beaconpursuit.theory.orbits.symmetry.act`):

.. math:: x_i(T) = \mathbf r_b + R(\varphi)(x_{i+k}(0) - \mathbf r_b), \quad
          h_i(T) = h_{i+k}(0) + \varphi.

Its shape variables (`Scalar_Shape_DEFN`) are periodic with period T. The unknowns
(x(0), T, phi), 3n + 2 numbers, solve the 3n equations

.. math:: F(x_0, T, \varphi) = g(\varphi, k)^{-1}\,\Phi_T(x_0) - x_0 = 0

(headings compared modulo 2 pi) with two phase conditions that remove the two directions
along which solutions come in families: a Poincare condition c . (x_0 - x_ref) = 0, c the
flow at the guess x_ref less its part along the rotation (the start may slide along the
orbit), and a rotation gauge, the bearing of agent 0 from the beacon held at that of the
guess (the orbit may be rotated about the beacon). Newton's method takes dF/dx_0 from the
variational equations
(:func:`~beaconpursuit.theory.orbits.variational.flow_with_monodromy`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.optimize import minimize_scalar

from ..._types import FloatArray, wrap_angle
from ...checks import instance, integer, positive, readonly, real
from ...errors import IntegrationError
from ...params import PursuitParams
from ...system.model import as_state
from ...system.shape import shape_from_state
from .seeds import shape_features
from .symmetry import (
    act_inverse,
    check_index_shift,
    rotation_generator,
    shift_allowed,
    tangent_act_inverse,
    wrapped_difference,
)
from .variational import field_jacobian, flow, flow_with_monodromy, sample_flow, solve_flow

__all__ = [
    "PeriodicOrbit",
    "dense_orbit",
    "find_periodic_orbit",
    "orbit_amplitude",
    "orbit_distance",
    "precession_of",
    "same_orbit",
    "shooting_residual",
]

#: Residual below which the tight integration takes over from the fast one during Newton.
_LOOSE_UNTIL = 1e-6
_LOOSE_RTOL = 1e-9
_SAMPLES = 400
#: Step halvings tried before Newton gives up on a direction.
_HALVINGS = 8


@dataclasses.dataclass(frozen=True)
class PeriodicOrbit:
    """A relative periodic orbit (from :func:`find_periodic_orbit`).

    Attributes
    ----------
    state0 : ndarray, shape (n, 3)
        (x, y, heading) of every agent at the orbit's start, beacon at its configured place;
        headings in [-pi, pi).
    period : float
        T, the period of the shape variables.
    precession : float
        phi in [-pi, pi): the rotation about the beacon after one period (radians,
        counter-clockwise).
    index_shift : int
        k in 0..n-1: after one period agent i is where agent i + k was, rotated by phi.
    residual : float
        The largest coordinate of the state after one period, rotated back by phi and
        relabelled, minus ``state0`` (headings modulo 2 pi).
    amplitude : ndarray, shape (n, 5)
        Half the peak-to-peak range over one period of each shape variable
        (rho, kappa, theta, rho_b, kappa_b) of each agent; for an angle, half the shortest
        arc that holds its values (pi for an angle that turns a full circle each period).
    iterations : int
        Newton steps taken.
    converged : bool
        ``residual`` reached ``tol``.
    message : str
        Why Newton stopped.
    """

    state0: FloatArray
    period: float
    precession: float
    index_shift: int
    residual: float
    amplitude: FloatArray
    iterations: int
    converged: bool
    message: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "state0", readonly(self.state0))
        object.__setattr__(self, "amplitude", readonly(self.amplitude))

    @property
    def n(self) -> int:
        """Number of agents."""
        return int(self.state0.shape[0])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: period, precession, index_shift, state0 (n x 3 list), residual,
        amplitude (n x 5 list), iterations, converged."""
        return {
            "period": self.period,
            "precession": self.precession,
            "index_shift": self.index_shift,
            "state0": self.state0.tolist(),
            "residual": self.residual,
            "amplitude": self.amplitude.tolist(),
            "iterations": self.iterations,
            "converged": self.converged,
        }

    def __repr__(self) -> str:
        return (
            f"PeriodicOrbit(n={self.n}, period={self.period:.6g}, "
            f"precession={self.precession:.6g}, index_shift={self.index_shift}, "
            f"residual={self.residual:.2g}, converged={self.converged})"
        )


def precession_of(
    start: npt.ArrayLike, end: npt.ArrayLike, index_shift: int, beacon: npt.ArrayLike
) -> float:
    """The rotation about the beacon that best maps ``start`` (relabelled) onto ``end``.

    The angle of sum_i conj(z_{i+k}(start)) z_i(end), z the positions relative to the beacon
    as complex numbers; exact when ``end`` is ``start`` rotated and relabelled.
    """
    b = np.asarray(beacon, float)
    s, e = as_state(start), as_state(end)
    zs = np.roll((s[..., 0] - b[0]) + 1j * (s[..., 1] - b[1]), -int(index_shift), axis=-1)
    ze = (e[..., 0] - b[0]) + 1j * (e[..., 1] - b[1])
    return float(np.angle(np.sum(np.conj(zs) * ze)))


def shooting_residual(
    params: PursuitParams,
    state0: npt.ArrayLike,
    period: float,
    precession: float,
    *,
    index_shift: int = 0,
    rtol: float = 1e-12,
    jacobian: bool = False,
) -> FloatArray | tuple[FloatArray, FloatArray]:
    r"""F(x_0, T, phi) = g(phi, k)^{-1} Phi_T(x_0) - x_0, flattened, shape (3n,).

    Parameters
    ----------
    params : PursuitParams
    state0 : array_like, shape (n, 3)
    period, precession : float
    index_shift : int
    rtol : float
        DOP853's relative tolerance (absolute 1e-12).
    jacobian : bool
        Also return dF/d(x_0, T, phi), shape (3n, 3n + 2), from the variational equations:
        the columns for x_0 (agent-major), then T, then phi.

    Returns
    -------
    ndarray, shape (3n,), or (residual, jacobian)

    Raises
    ------
    IntegrationError
        If the flow cannot be integrated for ``period``.
    """
    x0 = as_state(state0, params.n)
    k = check_index_shift(params, index_shift)
    T, phi = positive("period", period), real("precession", precession)
    b = params.beacon
    if not jacobian:
        end = flow(params, x0, T, rtol=rtol)
        return wrapped_difference(act_inverse(end, phi, k, b), x0).reshape(-1)
    end, mono = flow_with_monodromy(params, x0, T, rtol=rtol)
    back = act_inverse(end, phi, k, b)
    res = wrapped_difference(back, x0).reshape(-1)
    n, d = params.n, 3 * params.n
    jac = np.empty((d, d + 2))
    jac[:, :d] = tangent_act_inverse(mono.reshape(n, 3, d), phi, k).reshape(d, d) - np.eye(d)
    f_end, _ = field_jacobian(params, end)
    jac[:, d] = tangent_act_inverse(f_end[:, :, None], phi, k).reshape(-1)
    jac[:, d + 1] = -rotation_generator(back, b).reshape(-1)
    return res, jac


def orbit_amplitude(
    params: PursuitParams, state0: npt.ArrayLike, period: float, *, samples: int = _SAMPLES
) -> FloatArray:
    """Half the peak-to-peak range of each shape variable over one period, shape (n, 5).

    For the angles (kappa, theta, kappa_b), half the shortest arc that holds every value.
    """
    _, states = sample_flow(params, state0, period, samples)
    sh = shape_from_state(states, params.beacon)
    out = 0.5 * (sh.max(axis=0) - sh.min(axis=0))
    # an angle's range is the shortest arc holding every sample: 2 pi less the widest gap
    # between neighbours on the circle (an angle that winds once a period gets pi)
    ang = np.sort(np.mod(sh[..., [1, 2, 4]], 2 * np.pi), axis=0)
    gaps = np.diff(np.concatenate([ang, ang[:1] + 2 * np.pi]), axis=0)
    out[..., [1, 2, 4]] = 0.5 * (2 * np.pi - gaps.max(axis=0))
    return out


def _phase_rows(x_ref: FloatArray, beacon: FloatArray, params: PursuitParams):
    """The two phase conditions at the reference: values and gradients.

    The Poincare plane is normal to the flow with its rotation part taken out (the part along
    the rotation about the beacon): near a circling equilibrium the flow is almost a rotation,
    and the plain flow direction would make the two conditions nearly the same condition.
    """
    f_ref, _ = field_jacobian(params, x_ref)
    f_ref = f_ref.reshape(-1)
    xi = rotation_generator(x_ref, beacon).reshape(-1)
    f_ref = f_ref - (f_ref @ xi) / (xi @ xi) * xi
    bearing_ref = math.atan2(x_ref[0, 1] - beacon[1], x_ref[0, 0] - beacon[0])

    def rows(x: FloatArray) -> tuple[FloatArray, FloatArray]:
        rx, ry = x[0, 0] - beacon[0], x[0, 1] - beacon[1]
        values = np.array([
            f_ref @ (x.reshape(-1) - x_ref.reshape(-1)),
            float(wrap_angle(math.atan2(ry, rx) - bearing_ref)),
        ])  # fmt: skip
        grad = np.zeros((2, x.size + 2))
        grad[0, : x.size] = f_ref
        r2 = rx * rx + ry * ry
        grad[1, 0], grad[1, 1] = -ry / r2, rx / r2
        return values, grad

    return rows


def find_periodic_orbit(
    params: PursuitParams,
    state_guess: npt.ArrayLike,
    period_guess: float,
    *,
    index_shift: int = 0,
    precession_guess: float | None = None,
    tol: float = 1e-10,
    max_iter: int = 40,
) -> PeriodicOrbit:
    """Refine a guess into a relative periodic orbit by Newton shooting.

    Parameters
    ----------
    params : PursuitParams
        One fixed beacon (``params.beacon``), the ring i -> i + 1.
    state_guess : array_like, shape (n, 3)
        A state near the orbit, e.g. the end of a run that does not settle
        (:func:`~beaconpursuit.theory.orbits.seeds.orbit_seed`).
    period_guess : float
        Its period, > 0.
    index_shift : int
        k of the orbit (0 unless the parameters are invariant under relabelling by k).
    precession_guess : float or None
        None: read off the guess integrated for ``period_guess``.
    tol : float
        Newton stops when the largest residual coordinate is below ``tol``; the final steps
        integrate with DOP853 at rtol 1e-12.
    max_iter : int
        Newton steps allowed.

    Returns
    -------
    PeriodicOrbit
        ``converged`` False (and ``message`` why) when Newton did not reach ``tol``.

    Raises
    ------
    InvalidParameterError
        Bad arguments, or an ``index_shift`` that is not a symmetry of ``params``.
    ShapeError
        A ``state_guess`` of the wrong shape or not finite.

    Notes
    -----
    A circling equilibrium solves the same equations for every period (with the precession
    its angular speed times the period), and there the equations are singular: a guess that
    is almost an equilibrium refines to nothing useful. Near a Hopf point, start from the
    equilibrium moved by a finite amplitude along the crossing eigenvector.
    """
    instance("params", params, PursuitParams)
    x = np.array(as_state(state_guess, params.n), dtype=float)
    T = positive("period_guess", period_guess)
    k = check_index_shift(params, index_shift)
    tol = positive("tol", tol)
    max_iter = integer("max_iter", max_iter, 1)
    b = params.beacon
    if precession_guess is None:
        try:
            phi = precession_of(x, flow(params, x, T, rtol=_LOOSE_RTOL), k, b)
        except IntegrationError as exc:
            return _failed(x, T, 0.0, k, 0, f"the guess cannot be integrated: {exc}")
    else:
        phi = real("precession_guess", precession_guess)
    rows = _phase_rows(x.copy(), b, params)
    d = x.size
    rtol = _LOOSE_RTOL

    def evaluate(x: FloatArray, T: float, phi: float) -> tuple[FloatArray, FloatArray, float]:
        res, jac = shooting_residual(params, x, T, phi, index_shift=k, rtol=rtol, jacobian=True)
        values, grad = rows(x)
        return (
            np.concatenate([res, values]),
            np.vstack([jac, grad]),
            float(np.max(np.abs(res))),
        )

    steps = 0
    try:
        full, jac, norm = evaluate(x, T, phi)
    except IntegrationError as exc:
        return _failed(x, T, phi, k, 0, f"the flow could not be integrated: {exc}")
    message = f"no convergence in {max_iter} Newton steps"
    while True:
        if norm < _LOOSE_UNTIL and rtol > 1e-12:
            rtol = 1e-12  # the last steps need the tight flow: evaluate again with it
            full, jac, norm = evaluate(x, T, phi)
            continue
        if norm < tol and rtol <= 1e-12:
            message = f"residual {norm:.2g} < tol {tol:g} after {steps} Newton steps"
            break
        if steps == max_iter:
            break
        step, *_ = np.linalg.lstsq(jac, -full, rcond=None)
        largest = float(np.max(np.abs(step[:d])))
        # a step that would move an agent by more than half a unit leaves Newton's region
        scale = 0.5 / largest if largest > 0.5 else 1.0
        merit = float(full @ full)
        for _ in range(_HALVINGS):  # backtrack until the residual falls
            x_new = x + scale * step[:d].reshape(x.shape)
            T_new, phi_new = T + scale * step[d], phi + scale * step[d + 1]
            if T_new > 0:
                try:
                    trial = evaluate(x_new, T_new, phi_new)
                except IntegrationError:
                    trial = None
                if trial is not None and float(trial[0] @ trial[0]) < merit:
                    break
            scale *= 0.5
        else:
            message = f"no step lowers the residual {norm:.2g} (after {steps} Newton steps)"
            break
        x, T, phi = x_new, T_new, phi_new
        full, jac, norm = trial
        steps += 1
    converged = norm < tol and rtol <= 1e-12
    x[:, 2] = wrap_angle(x[:, 2])
    try:
        amplitude = orbit_amplitude(params, x, T) if T > 0 else np.full((params.n, 5), np.nan)
    except IntegrationError:
        amplitude = np.full((params.n, 5), np.nan)
    return PeriodicOrbit(
        state0=x,
        period=float(T),
        precession=float(wrap_angle(phi)),
        index_shift=k,
        residual=norm,
        amplitude=amplitude,
        iterations=steps,
        converged=bool(converged),
        message=message,
    )


def _failed(x: FloatArray, T: float, phi: float, k: int, it: int, message: str) -> PeriodicOrbit:
    return PeriodicOrbit(
        state0=x, period=T, precession=phi, index_shift=k, residual=math.inf,
        amplitude=np.full((x.shape[0], 5), np.nan), iterations=it, converged=False,
        message=message,
    )  # fmt: skip


def orbit_distance(
    params: PursuitParams,
    orbit: PeriodicOrbit,
    state: npt.ArrayLike,
    *,
    samples: int = _SAMPLES,
) -> float:
    """How far a state's shape is from the orbit's shape curve.

    The largest difference of :func:`~beaconpursuit.theory.orbits.seeds.shape_features`
    (rho, rho_b and the cosines and sines of the angles; rotation about the beacon removed)
    between ``state`` and the nearest point of the orbit, the nearest over every relabelling
    that is a symmetry of ``params``. The orbit is sampled at ``samples`` points of its
    period and the nearest sample refined on DOP853's dense output.

    Parameters
    ----------
    params : PursuitParams
    orbit : PeriodicOrbit
    state : array_like, shape (n, 3)

    Returns
    -------
    float
    """
    x = as_state(state, params.n)
    sol = dense_orbit(params, orbit)
    T = orbit.period
    times = np.linspace(0.0, T, integer("samples", samples, 8), endpoint=False)
    h = times[1]
    curve = shape_features(
        shape_from_state(sol.sol(times).T.reshape(-1, params.n, 3), params.beacon)
    )
    target = shape_features(shape_from_state(x, params.beacon))
    best = math.inf
    for k in (k for k in range(params.n) if shift_allowed(params, k)):
        rolled = np.roll(target, k, axis=0)

        def dist(t: float, rolled: FloatArray = rolled) -> float:
            # the shape is T-periodic: a time before 0 is the same shape a period later
            at = sol.sol(float(np.mod(t, T))).reshape(params.n, 3)
            return float(
                np.max(np.abs(shape_features(shape_from_state(at, params.beacon)) - rolled))
            )

        j = int(np.argmin(np.max(np.abs(curve - rolled), axis=(1, 2))))
        found = minimize_scalar(
            dist, bounds=(times[j] - h, times[j] + h), method="bounded",
            options={"xatol": 1e-10 * max(1.0, T)},
        )  # fmt: skip
        best = min(best, float(found.fun), dist(float(times[j])))
    return best


def dense_orbit(params: PursuitParams, orbit: PeriodicOrbit, *, rtol: float = 1e-11) -> Any:
    """scipy's solve_ivp solution over one period from ``orbit.state0`` with dense output
    (``.sol(t)`` gives the flattened state, shape (3n,), at any t in [0, period])."""
    return solve_flow(params, orbit.state0, orbit.period, rtol=rtol, dense_output=True)


def same_orbit(
    params: PursuitParams,
    a: PeriodicOrbit,
    b: PeriodicOrbit,
    *,
    tol: float = 1e-6,
) -> bool:
    """Whether two orbits are one: the same index shift, period and precession (to ``tol``,
    relative for the period), and the start of ``b`` on the shape curve of ``a`` up to a
    relabelling (:func:`orbit_distance` <= ``tol``)."""
    tol = positive("tol", tol)
    if a.n != b.n or a.index_shift != b.index_shift:
        return False
    if abs(a.period - b.period) > tol * max(1.0, a.period):
        return False
    if abs(float(wrap_angle(a.precession - b.precession))) > tol:
        return False
    return orbit_distance(params, a, b.state0) <= tol
