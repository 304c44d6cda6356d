r"""Continuation in one parameter: branches of circling equilibria and of relative periodic orbits.

Both kinds of branch live in the rotating frame of :mod:`.rotating_frame` (minimal
coordinates, 3n - 1 numbers), where a circling equilibrium is a fixed point and a relative
periodic orbit x(T) = R(phi) x(0) a periodic orbit z(T) = z(0).

* :func:`continue_equilibria` follows a named equilibrium (direction, sigma, m) of Theorem 1 in
  closed form and locates the changes of stability (Hopf pairs, real eigenvalues) on the
  eigenvalues of the full dynamics in minimal coordinates.
* :func:`continue_periodic` follows a periodic orbit by pseudo-arclength on the shooting system
  in (z(0), T, parameter) with a Poincare phase condition, with the Floquet multipliers of the
  monodromy matrix (variational equations) at every point; folds, period doublings and torus
  (Neimark-Sacker) bifurcations are located on test functions of the multipliers.
* :func:`hopf_branch` switches branches at a Hopf point: it starts the periodic branch from the
  critical eigenvector (amplitude ``epsilon``, period 2 pi / omega_H) and continues it.

Every branch ends with a :attr:`Branch.status` that says why (the end of the range, a Newton
failure, a step below the minimum, an equilibrium that ceases to exist).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import optimize
from scipy.integrate import solve_ivp

from ..._types import FloatArray
from ...checks import instance, integer, readonly, real
from ...errors import InvalidParameterError, show_value
from ...params import PursuitParams
from ..equilibria import Equilibrium, named_equilibrium
from ..stability import StabilityChange, minimal_coordinates, state_from_minimal
from .rotating_frame import (
    CONTINUATION_PARAMETERS,
    DEFAULT_RTOL,
    MinimalFlow,
    ShootingPoint,
    ShootingSettings,
    branch_tangent,
    correct,
    parameter_value,
    with_parameter,
    wrap_angles,
)

__all__ = [
    "CONTINUATION_PARAMETERS",
    "STATUSES",
    "BifurcationPoint",
    "Branch",
    "continue_equilibria",
    "continue_periodic",
    "hopf_branch",
    "parameter_value",
    "with_parameter",
]


#: Why a branch ended.
STATUSES = {
    "completed": "reached the end of the parameter range",
    "max_points": "reached the largest number of points",
    "ceased_to_exist": "the equilibrium ceases to exist (Theorem 1 fails)",
    "newton_failed": "Newton's method did not converge",
    "step_too_small": "the step fell below its minimum",
    "integration_failed": "the integrator failed (a collision or a stiff stretch)",
    "period_limit": "the period exceeded its limit (a homoclinic approach)",
    "collapsed": "the orbit shrank onto an equilibrium",
    "near_collision": "the orbit came closer than min_distance to the beacon or an agent",
    "left_domain": "the parameter left its domain (lam in (0, 1), mu > 0)",
}


# -- results -------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class BifurcationPoint:
    """A special point on a branch.

    Attributes
    ----------
    kind : str
        On an equilibrium branch "hopf" (a complex pair crosses the imaginary axis), "real" (a
        real eigenvalue crosses 0) or "existence_boundary" (rho_b -> infinity or rho_i -> 0);
        on a periodic branch "fold" (the parameter turns back; a multiplier passes +1),
        "branch_point" (a multiplier passes +1 without a fold: a pitchfork or transcritical
        bifurcation of orbits, where another branch crosses), "period_doubling" (a multiplier
        passes -1) or "torus" (a complex pair crosses the unit circle, Neimark-Sacker).
    parameter : str
    value : float
        The parameter value: refined by root finding on equilibrium branches, interpolated
        linearly between the two neighbouring points on periodic branches.
    index : int
        The branch point after which it lies (0-based).
    frequency : float
        For "hopf": omega_H, the imaginary part of the crossing pair (1/time); for "torus" the
        angle of the crossing multipliers (radians); else 0.
    transition : str
        "stable->unstable", "unstable->stable" or "" (no change of stability), in branch order.
    equilibrium : tuple or None
        (direction, sigma, m) of the equilibrium on whose branch it lies.
    """

    kind: str
    parameter: str
    value: float
    index: int
    frequency: float = 0.0
    transition: str = ""
    equilibrium: tuple[int, tuple[int, ...], int] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        d = dataclasses.asdict(self)
        if self.equilibrium is not None:
            s, sig, m = self.equilibrium
            d["equilibrium"] = {"direction": s, "sigma": list(sig), "m": m}
        return d


@dataclasses.dataclass(frozen=True, eq=False)
class Branch:
    """A branch of circling equilibria or of relative periodic orbits along one parameter.

    Attributes
    ----------
    kind : {"equilibrium", "periodic"}
    parameter : str
        One of :data:`CONTINUATION_PARAMETERS`.
    values : ndarray, shape (N,)
        Parameter value of each point, in branch order.
    states : ndarray, shape (N, n, 3)
        A physical state on each point (x, y, heading; beacon at ``params.beacon``, agent 0 at
        angle 0 about it): the equilibrium, or the orbit's start.
    minimal : ndarray, shape (N, 3n - 1)
        The same in minimal coordinates.
    period : ndarray, shape (N,)
        The orbit's period; for an equilibrium the time of one revolution, 2 pi rho_b / nu.
    precession : ndarray, shape (N,)
        Angle agent 0 turns about the beacon in one period (radians, [-pi, pi)); 0 for an
        equilibrium.
    radius_min, radius_max : ndarray, shape (N,)
        Least and largest value over the orbit of the mean distance to the beacon (rho_b for
        an equilibrium).
    amplitude : ndarray, shape (N,)
        Half the largest peak-to-peak excursion of a minimal coordinate over the orbit (0 for an
        equilibrium).
    spectrum : ndarray of complex, shape (N, 3n - 1)
        Eigenvalues of the linearisation (equilibria) or Floquet multipliers (periodic orbits,
        the trivial multiplier 1 of the flow direction included), sorted by decreasing real
        part or modulus.
    margin : ndarray, shape (N,)
        Spectral abscissa (equilibria) or largest nontrivial multiplier modulus minus 1
        (periodic orbits): negative is stable.
    stable : ndarray of bool, shape (N,)
    residual : ndarray, shape (N,)
        Shooting residual max abs(z(T) - z(0)) (0 for the closed-form equilibria).
    bifurcations : tuple of BifurcationPoint
    status : str
        A key of :data:`STATUSES`.
    message : str
    name : str
    params : PursuitParams
        The base parameters (the branch's parameter replaced by each value).
    """

    kind: str
    parameter: str
    values: FloatArray
    states: FloatArray
    minimal: FloatArray
    period: FloatArray
    precession: FloatArray
    radius_min: FloatArray
    radius_max: FloatArray
    amplitude: FloatArray
    spectrum: npt.NDArray[np.complex128]
    margin: FloatArray
    stable: npt.NDArray[np.bool_]
    residual: FloatArray
    bifurcations: tuple[BifurcationPoint, ...]
    status: str
    message: str
    name: str
    params: PursuitParams

    def __len__(self) -> int:
        return int(self.values.size)

    def __repr__(self) -> str:
        span = f"{self.values[0]:.6g}..{self.values[-1]:.6g}" if len(self) else "empty"
        kinds = ", ".join(f"{b.kind} at {b.value:.6g}" for b in self.bifurcations) or "none"
        return (
            f"Branch({self.kind} {self.name!r}, {self.parameter} = {span}, {len(self)} points, "
            f"status={self.status!r}, bifurcations: {kinds})"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (complex numbers as [re, im])."""

        def num(a: Any) -> list[Any]:
            return [float(x) for x in np.asarray(a).ravel()]

        return {
            "kind": self.kind,
            "name": self.name,
            "parameter": self.parameter,
            "values": num(self.values),
            "states": np.asarray(self.states).tolist(),
            "period": num(self.period),
            "precession": num(self.precession),
            "radius_min": num(self.radius_min),
            "radius_max": num(self.radius_max),
            "amplitude": num(self.amplitude),
            "spectrum": [[[float(c.real), float(c.imag)] for c in row] for row in self.spectrum],
            "margin": num(self.margin),
            "stable": [bool(s) for s in self.stable],
            "residual": num(self.residual),
            "bifurcations": [b.to_dict() for b in self.bifurcations],
            "status": self.status,
            "message": self.message,
            "params": self.params.to_dict(),
        }


def _branch(kind, parameter, rows, bifurcations, status, message, name, params) -> Branch:
    n = params.n
    N = 3 * n - 1

    def col(key: str, shape: tuple[int, ...], dtype: Any = float) -> Any:
        if not rows:
            return readonly(np.zeros((0, *shape), dtype=dtype), None)
        return readonly(np.array([r[key] for r in rows], dtype=dtype), None)

    minimal = col("z", (N,))
    states = state_from_minimal(minimal, params.beacon) if rows else np.zeros((0, n, 3))
    return Branch(
        kind,
        parameter,
        col("p", ()),
        readonly(states, None),
        minimal,
        col("T", ()),
        col("phi", ()),
        col("rmin", ()),
        col("rmax", ()),
        col("amp", ()),
        col("spec", (N,), complex),
        col("margin", ()),
        col("stable", (), bool),
        col("res", ()),
        tuple(bifurcations),
        status,
        message,
        name,
        params,
    )


# -- equilibria ----------------------------------------------------------------------------------


def _as_name(name: Any, n: int) -> tuple[int | None, tuple[int, ...], int]:
    if isinstance(name, Equilibrium):
        return name.key
    try:
        direction, sigma, m = name
        return direction, tuple(sigma), int(m)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            "`name` must be an Equilibrium or (direction, sigma, m), e.g. (1, (1,) * n, 1), got "
            f"{show_value(name)}"
        ) from None


def _path(start: float, stop: float, step: Any, points: Any) -> FloatArray:
    if step is None:
        count = integer("points", points, 2)
        return np.linspace(start, stop, count)
    h = real("step", step, above=0.0)
    count = math.floor(abs(stop - start) / h + 1e-9) + 1
    values = start + math.copysign(h, stop - start) * np.arange(count)
    return values if values[-1] == stop else np.append(values, stop)


def _eq_point(params, parameter, name, value):
    p = with_parameter(params, parameter, value)
    direction, sigma, m = name
    eq = named_equilibrium(p, sigma, m, direction=direction, min_distance=0.0)
    return p, eq


def _eq_spectrum(params: PursuitParams, eq: Equilibrium) -> npt.NDArray[np.complex128]:
    z = minimal_coordinates(eq.place(params.beacon), params.beacon)
    J = MinimalFlow(params, "lam", params.lam).linear(z)[2]
    ev = np.linalg.eigvals(J)
    return ev[np.lexsort((-ev.imag, -ev.real))]


def continue_equilibria(
    params: PursuitParams,
    name: Any,
    parameter: str,
    stop: float,
    *,
    step: float | None = None,
    points: int = 200,
    tol: float = 1e-9,
) -> Branch:
    r"""Follow the circling equilibrium ``name`` from ``params`` to ``parameter = stop``.

    The equilibrium is the closed form `eqn:equilibriumValuesFromTheorem` at every value; its
    stability comes from the eigenvalues of the full dynamics in minimal coordinates (3n - 1 of
    them, central differences of the compiled field), so any alpha_i works, not only A4. A sign
    change of the spectral abscissa between neighbouring points is refined by Brent's method
    and named "hopf" or "real" by the crossing eigenvalue. Where Theorem 1 stops holding the
    branch ends, status ``"ceased_to_exist"``, with the boundary located by bisection.

    Parameters
    ----------
    params : PursuitParams
        A1-A3; the start of the branch is ``parameter_value(params, parameter)``.
    name : Equilibrium or tuple (direction, sigma, m)
        The equilibrium of Theorem 1 to follow (direction None tries both).
    parameter : str
        One of :data:`CONTINUATION_PARAMETERS`.
    stop : float
    step : float, optional
        Parameter step (> 0); without it ``points`` equally spaced values.
    points : int
        Number of values when ``step`` is None, >= 2.
    tol : float
        Absolute tolerance of the located points.

    Returns
    -------
    Branch

    Raises
    ------
    InvalidParameterError
        If the arguments break a rule, or the equilibrium does not exist at the start.

    Examples
    --------
    >>> p = PursuitParams.from_common(5, lam=0.6, mu=1.0, alpha0=0.3, alpha=0.0)
    >>> b = continue_equilibria(p, (1, (1,) * 5, 2), "lam", 0.7, points=21)
    >>> [(x.kind, round(x.value, 6), x.transition) for x in b.bifurcations]
    [('hopf', 0.637389, 'unstable->stable')]
    """
    instance("params", params, PursuitParams)
    start = parameter_value(params, parameter)
    stop = real("stop", stop)
    key = _as_name(name, params.n)
    values = _path(start, stop, step, points)
    rows: list[dict[str, Any]] = []
    status, message, label = "completed", STATUSES["completed"], ""
    bifurcations: list[BifurcationPoint] = []

    def exists(x: float) -> bool:
        return isinstance(_eq_point(params, parameter, key, x)[1], Equilibrium)

    for value in values:
        try:
            p, eq = _eq_point(params, parameter, key, float(value))
        except InvalidParameterError as err:
            if not rows:
                raise
            status, message = "left_domain", f"{STATUSES['left_domain']}: {err}"
            break
        if not isinstance(eq, Equilibrium):
            if not rows:
                raise InvalidParameterError(
                    f"`name` {show_value(name)} is no equilibrium at {parameter} = {value:.9g}: "
                    f"{eq.reason}"
                )
            lo, hi = rows[-1]["p"], float(value)
            while abs(hi - lo) > tol:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if exists(mid) else (lo, mid)
            status = "ceased_to_exist"
            message = f"the equilibrium ceases to exist at {parameter} = {lo:.9g}: {eq.reason}"
            bifurcations.append(
                BifurcationPoint(
                    "existence_boundary", parameter, lo, len(rows) - 1, equilibrium=key
                )
            )
            break
        label = label or eq.label
        key = eq.key
        spec = _eq_spectrum(p, eq)
        rows.append(
            {
                "p": float(value),
                "z": minimal_coordinates(eq.place(p.beacon), p.beacon),
                "T": 2 * math.pi * eq.rho_b / p.speed_common,
                "phi": 0.0,
                "rmin": eq.rho_b,
                "rmax": eq.rho_b,
                "amp": 0.0,
                "spec": spec,
                "margin": float(spec[0].real),
                "stable": bool(spec[0].real < 0),
                "res": 0.0,
            }
        )

    def abscissa(x: float) -> float:
        p, eq = _eq_point(params, parameter, key, x)
        return float(_eq_spectrum(p, eq)[0].real)

    for i in range(len(rows) - 1):
        g0, g1 = rows[i]["margin"], rows[i + 1]["margin"]
        if g0 * g1 >= 0:
            continue
        x = float(optimize.brentq(abscissa, rows[i]["p"], rows[i + 1]["p"], xtol=tol))
        p, eq = _eq_point(params, parameter, key, x)
        lead = _eq_spectrum(p, eq)[0]
        omega = abs(float(lead.imag))
        kind = "hopf" if omega > 1e-6 else "real"
        transition = "stable->unstable" if g0 < 0 else "unstable->stable"
        bifurcations.append(
            BifurcationPoint(
                kind, parameter, x, i, omega if kind == "hopf" else 0.0, transition, key
            )
        )
    bifurcations.sort(key=lambda b: b.index)
    return _branch("equilibrium", parameter, rows, bifurcations, status, message, label, params)


# -- periodic orbits -----------------------------------------------------------------------------


def _trivial(mult: npt.NDArray[np.complex128]) -> int:
    return int(np.argmin(np.abs(mult - 1.0)))


def _summary(cfg: ShootingSettings, pt: ShootingPoint) -> dict[str, Any]:
    """What the branch records about a corrected point: one more run of z alone, sampled."""
    N, n = cfg.N, cfg.params.n
    z0, T, p = pt.X[:N], float(pt.X[N]), float(pt.X[N + 1])
    system = MinimalFlow(cfg.params, cfg.parameter, p)
    t = np.linspace(0.0, T, 129)
    with np.errstate(all="ignore"):
        sol = solve_ivp(
            lambda _, z: system.field(z)[0],
            (0.0, T),
            z0,
            method="DOP853",
            t_eval=t,
            rtol=1e-9,
            atol=1e-9,
        )
    Z = sol.y.T if sol.success else z0[None]
    S = state_from_minimal(Z, cfg.params.beacon)
    gaps = np.hypot(*np.moveaxis(np.roll(S[..., :2], -1, axis=-2) - S[..., :2], -1, 0))
    closest = float(min(Z[:, :n].min(), gaps.min()))
    Z = np.concatenate([Z[:, :n], np.unwrap(Z[:, n:], axis=0)], axis=1)
    mean_r = Z[:, :n].mean(axis=1)
    mult = np.linalg.eigvals(pt.shot.M)
    mult = mult[np.lexsort((-mult.imag, -np.abs(mult)))]
    others = np.delete(mult, _trivial(mult))
    margin = float(np.max(np.abs(others)) - 1.0)
    return {
        "p": p, "z": z0, "T": T, "phi": float(np.mod(pt.shot.phi + np.pi, 2 * np.pi) - np.pi),
        "rmin": float(mean_r.min()), "rmax": float(mean_r.max()),
        "amp": float(np.max(np.ptp(Z, axis=0)) / 2.0), "spec": mult, "margin": margin,
        "stable": margin < 0.0,
        "res": float(np.max(np.abs(wrap_angles(pt.shot.zT - z0, n)))), "others": others,
        "closest": closest,
    }  # fmt: skip


def _amplitude(cfg: ShootingSettings, pt: ShootingPoint) -> float:
    return float(_summary(cfg, pt)["amp"])


def _crossing(before: Any, after: Any, pick: Callable[[Any], Any]) -> tuple[float, float]:
    """Linear interpolation weight of the multiplier ``pick`` chooses crossing the unit circle,
    and its angle."""
    a, b = pick(before), pick(after)
    ga, gb = abs(a) - 1.0, abs(b) - 1.0
    w = ga / (ga - gb) if ga != gb else 0.5
    return min(max(w, 0.0), 1.0), float(abs(np.angle(b)))


def _periodic_bifurcations(parameter: str, rows: list, tangents: list) -> list[BifurcationPoint]:
    found: list[BifurcationPoint] = []

    def near(target: complex, real_only: bool) -> Callable[[Any], Any]:
        def pick(others: Any) -> Any:
            cand = others[np.abs(others.imag) < 1e-7] if real_only else others
            cand = cand if not real_only else cand[np.sign(cand.real) == np.sign(target.real)]
            if not real_only:
                cand = cand[np.abs(cand.imag) >= 1e-7]
            if cand.size == 0:
                return target
            return cand[np.argmin(np.abs(np.abs(cand) - 1.0))]

        return pick

    def transition(a: dict, b: dict) -> str:
        if a["stable"] == b["stable"]:
            return ""
        return "stable->unstable" if a["stable"] else "unstable->stable"

    for i in range(len(rows) - 1):
        a, b = rows[i], rows[i + 1]
        pa, pb = a["p"], b["p"]
        ta, tb = tangents[i][-1], tangents[i + 1][-1]
        if ta * tb < 0:
            ds = float(np.linalg.norm(np.append(b["z"] - a["z"], [b["T"] - a["T"], pb - pa])))
            curv = (tb - ta) / ds if ds > 0 else 0.0
            value = pa - 0.5 * ta * ta / curv if curv else 0.5 * (pa + pb)
            found.append(
                BifurcationPoint("fold", parameter, float(value), i, 0.0, transition(a, b))
            )
        oa, ob = a["others"], b["others"]
        if ta * tb >= 0 and np.sign(np.prod(oa - 1.0).real) != np.sign(np.prod(ob - 1.0).real):
            w, _ = _crossing(oa, ob, near(1.0 + 0j, True))
            found.append(
                BifurcationPoint(
                    "branch_point",
                    parameter,
                    float(pa + w * (pb - pa)),
                    i,
                    0.0,
                    transition(a, b),
                )
            )
        if np.sign(np.prod(oa + 1.0).real) != np.sign(np.prod(ob + 1.0).real):
            w, _ = _crossing(oa, ob, near(-1.0 + 0j, True))
            found.append(
                BifurcationPoint(
                    "period_doubling",
                    parameter,
                    float(pa + w * (pb - pa)),
                    i,
                    0.0,
                    transition(a, b),
                )
            )
        ca = int(np.sum((np.abs(oa) > 1.0) & (np.abs(oa.imag) >= 1e-7)))
        cb = int(np.sum((np.abs(ob) > 1.0) & (np.abs(ob.imag) >= 1e-7)))
        pick = near(1j, False)
        if ca != cb and (abs(pick(oa)) - 1.0) * (abs(pick(ob)) - 1.0) < 0:
            w, angle = _crossing(oa, ob, pick)
            found.append(
                BifurcationPoint(
                    "torus", parameter, float(pa + w * (pb - pa)), i, angle, transition(a, b)
                )
            )
    return found


def _run(
    cfg: ShootingSettings,
    first: ShootingPoint,
    tangent: FloatArray,
    lo: float,
    hi: float,
    *,
    step: float,
    min_step: float,
    max_step: float,
    max_points: int,
    period_limit: float,
    floor: float,
    name: str,
) -> Branch:
    N = cfg.N
    rows = [_summary(cfg, first)]
    tangents = [tangent]
    point, ds = first, step
    status, message = "max_points", STATUSES["max_points"]
    while len(rows) < max_points:
        X_pred = point.X + ds * tangent
        ref_z = point.X[:N]
        ref_f = point.shot.fT
        new, why = correct(cfg, X_pred, ref_z, ref_f / np.linalg.norm(ref_f), (tangent, X_pred))
        if new is None:
            if "domain" in why:
                status, message = "left_domain", why
                break
            ds *= 0.5
            if ds < min_step:
                status = "integration_failed" if "integration" in why else "step_too_small"
                message = f"the step fell below {min_step:.3g}: {why}"
                break
            continue
        p = float(new.X[N + 1])
        if not lo <= p <= hi:
            status, message = "completed", STATUSES["completed"]
            break
        row = _summary(cfg, new)
        if row["T"] > period_limit:
            status = "period_limit"
            message = f"the period {row['T']:.6g} exceeded {period_limit:.6g}"
            break
        if row["closest"] < cfg.min_distance:
            status = "near_collision"
            message = (
                f"the orbit at {cfg.parameter} = {p:.9g} comes within {row['closest']:.3g} of "
                f"the beacon or of an agent (min_distance {cfg.min_distance:.3g})"
            )
            break
        if row["amp"] < floor:
            status = "collapsed"
            message = f"the amplitude fell to {row['amp']:.3g} at {cfg.parameter} = {p:.9g}"
            break
        tangent = branch_tangent(new.A, tangent)
        rows.append(row)
        tangents.append(tangent)
        point = new
        if new.iterations <= 3:
            ds = min(1.5 * ds, max_step)
    bif = _periodic_bifurcations(cfg.parameter, rows, tangents)
    for r in rows:
        r.pop("others")
    return _branch("periodic", cfg.parameter, rows, bif, status, message, name, cfg.params)


def _settings(params, parameter, tol, rtol, max_iter, min_distance) -> ShootingSettings:
    return ShootingSettings(
        params,
        parameter,
        real("tol", tol, above=0.0),
        real("rtol", rtol, above=0.0),
        integer("max_iter", max_iter, 1),
        real("min_distance", min_distance, at_least=0.0),
    )


def _defaults(step: Any, min_step: Any, max_step: Any) -> tuple[float, float, float]:
    h = real("step", step, above=0.0)
    lo = real("min_step", h * 1e-3 if min_step is None else min_step, above=0.0)
    hi = real("max_step", 4.0 * h if max_step is None else max_step, above=0.0)
    if not lo <= h <= hi:
        raise InvalidParameterError(
            f"`step` must lie in [min_step, max_step] = [{lo:.3g}, {hi:.3g}], got {h:.3g}"
        )
    return h, lo, hi


def _start_point(params: PursuitParams, start: Any) -> tuple[FloatArray, float]:
    if isinstance(start, tuple) and len(start) == 2:
        state0, period = start
    elif hasattr(start, "state0") and hasattr(start, "period"):
        if int(getattr(start, "index_shift", 0) or 0) != 0:
            raise InvalidParameterError(
                "`start` has a nonzero index_shift: continue_periodic follows orbits with "
                "x(T) = R(phi) x(0) only"
            )
        state0, period = start.state0, start.period
    else:
        raise InvalidParameterError(
            "`start` must be (state0, period) or an orbit with attributes state0 and period, "
            f"got {show_value(start)}"
        )
    s = np.asarray(state0, dtype=float)
    if s.shape == (params.n, 3):
        s = minimal_coordinates(s, params.beacon)
    if s.shape != (3 * params.n - 1,):
        raise InvalidParameterError(
            f"`start`'s state0 must have shape ({params.n}, 3) or ({3 * params.n - 1},), got "
            f"{s.shape}"
        )
    return s, real("period", period, above=0.0)


def continue_periodic(
    params: PursuitParams,
    start: Any,
    parameter: str,
    stop: float,
    *,
    step: float = 0.02,
    min_step: float | None = None,
    max_step: float | None = None,
    max_points: int = 200,
    tol: float = 1e-10,
    rtol: float = DEFAULT_RTOL,
    max_iter: int = 6,
    period_limit: float | None = None,
    min_distance: float = 0.01,
) -> Branch:
    r"""Follow a relative periodic orbit from ``params`` towards ``parameter = stop``.

    Pseudo-arclength continuation of the shooting system in minimal coordinates (see the
    module's docstring): the unknowns X = (z(0), T, p), 3n + 1 numbers, solve

    .. math::
        z(T; z(0), p) - z(0) = 0, \qquad
        f(z_{\mathrm{prev}}) \cdot (z(0) - z_{\mathrm{prev}}) = 0, \qquad
        t_{\mathrm{prev}} \cdot (X - X_{\mathrm{prev}}) - \Delta s = 0

    (angle differences wrapped), by Newton's method with the monodromy matrix and dz(T)/dp
    from the variational equations (scipy DOP853). The eigenvalues of the monodromy are the
    Floquet multipliers: one is 1 (the flow direction; the rotation about the beacon is already
    quotiented out), the orbit is stable when the others lie inside the unit circle.

    Parameters
    ----------
    params : PursuitParams
        The start of the branch is ``parameter_value(params, parameter)``.
    start : tuple (state0, period) or orbit
        A guess of the orbit at the start: state0 of shape (n, 3) (or its minimal coordinates,
        (3n - 1,)) and the period; an object with ``state0`` and ``period`` attributes (a
        ``PeriodicOrbit``) works too. It is corrected first at the fixed parameter.
    parameter : str
        One of :data:`CONTINUATION_PARAMETERS`.
    stop : float
        The branch ends when the parameter leaves the interval between its start and ``stop``.
    step : float
        First arclength step, in the Euclidean norm of X.
    min_step, max_step : float, optional
        Bounds of the adaptive step (default step / 1000 and 4 step).
    max_points : int
    tol : float
        Newton tolerance on the largest residual (the shooting residual included).
    rtol : float
        Relative and absolute tolerance of the variational integration.
    max_iter : int
        Newton iterations per point.
    period_limit : float, optional
        The branch ends when the period exceeds this (default 50 times the first period).
    min_distance : float
        The branch ends, status ``"near_collision"``, when an orbit comes closer than this to
        the beacon or an agent to its successor (the law is singular there).

    Returns
    -------
    Branch
        Status ``"newton_failed"`` (and no points) when the start does not converge;
        ``"collapsed"`` when the amplitude falls below the smaller of step / 2 and a tenth of
        the first orbit's (the branch reaches a Hopf point, where it meets an equilibrium).

    Raises
    ------
    InvalidParameterError
        If an argument breaks a rule.
    """
    instance("params", params, PursuitParams)
    p0 = parameter_value(params, parameter)
    stop = real("stop", stop)
    h, hmin, hmax = _defaults(step, min_step, max_step)
    cfg = _settings(params, parameter, tol, rtol, max_iter, min_distance)
    max_points = integer("max_points", max_points, 1)
    z0, T0 = _start_point(params, start)
    f0 = MinimalFlow(params, parameter, p0).field(z0)[0]
    first, why = correct(cfg, np.concatenate([z0, [T0, p0]]), z0, f0 / np.linalg.norm(f0), None)
    name = f"periodic from {parameter} = {p0:.6g}"
    if first is None:
        return _branch("periodic", parameter, [], [], "newton_failed", why, name, params)
    t = branch_tangent(first.A, None)
    if t[-1] * (stop - p0) < 0:
        t = -t
    limit = 50.0 * float(first.X[cfg.N]) if period_limit is None else period_limit
    return _run(
        cfg,
        first,
        t,
        min(p0, stop),
        max(p0, stop),
        step=h,
        min_step=hmin,
        max_step=hmax,
        max_points=max_points,
        period_limit=limit,
        floor=min(0.5 * h, 0.1 * _amplitude(cfg, first)),
        name=name,
    )


def _hopf_source(params: PursuitParams, hopf_point: Any, m: Any) -> tuple[str, float, Any, float]:
    if isinstance(hopf_point, BifurcationPoint):
        if hopf_point.kind != "hopf" or hopf_point.equilibrium is None:
            raise InvalidParameterError(
                f"`hopf_point` must be a Hopf point of an equilibrium branch, got kind "
                f"{hopf_point.kind!r}"
            )
        return hopf_point.parameter, hopf_point.value, hopf_point.equilibrium, hopf_point.frequency
    if isinstance(hopf_point, StabilityChange):
        if hopf_point.kind != "hopf":
            raise InvalidParameterError(
                f"`hopf_point` must be a Hopf change of stability, got kind {hopf_point.kind!r}"
            )
        if m is None:
            raise InvalidParameterError(
                "`m` is needed with a StabilityChange (the m of stability_along_path)"
            )
        key = (None, (1,) * params.n, integer("m", m))
        return hopf_point.parameter, hopf_point.value, key, hopf_point.frequency
    raise InvalidParameterError(
        "`hopf_point` must be a BifurcationPoint or a StabilityChange, got "
        f"{show_value(hopf_point)}"
    )


def hopf_branch(
    params: PursuitParams,
    hopf_point: Any,
    *,
    stop: float,
    m: int | None = None,
    epsilon: float = 0.01,
    step: float = 0.02,
    min_step: float | None = None,
    max_step: float | None = None,
    max_points: int = 200,
    tol: float = 1e-10,
    rtol: float = DEFAULT_RTOL,
    max_iter: int = 6,
    period_limit: float | None = None,
    min_distance: float = 0.01,
    bounds: tuple[float, float] | None = None,
) -> Branch:
    r"""The periodic branch born at a Hopf point of a circling equilibrium, continued.

    At the Hopf value p_H the linearisation in minimal coordinates has the pair
    :math:`\pm i\omega_H` with eigenvector v (phased so that Re v and Im v are orthogonal,
    scaled to abs(Re v) = 1). The first orbit is corrected from

    .. math:: z(0) = z_e + \varepsilon\,\mathrm{Re}\,v, \qquad T = 2\pi/\omega_H, \qquad p = p_H

    with the pseudo-arclength equation along (Re v, 0, 0), so that its projection on Re v is
    epsilon and Newton's method finds the parameter; then :func:`continue_periodic`'s loop
    continues it. Near p_H the amplitude grows like sqrt(abs(p - p_H)).

    Parameters
    ----------
    params : PursuitParams
        A1-A3 (the equilibrium is Theorem 1's).
    hopf_point : BifurcationPoint or StabilityChange
        A "hopf" point of :func:`continue_equilibria`, or of
        :func:`~beaconpursuit.theory.stability.stability_along_path` (then ``m`` names its
        leftmost equilibrium).
    stop : float
        The branch ends when the parameter leaves p_H +- abs(stop - p_H).
    m : int, optional
        With a StabilityChange: the path's m.
    epsilon : float
        Amplitude of the first orbit along Re v (> 0).
    step, min_step, max_step, max_points, tol, rtol, max_iter, period_limit, min_distance
        As :func:`continue_periodic`. The branch ends, status ``"collapsed"``, when the
        amplitude falls below epsilon / 10 (back onto an equilibrium).
    bounds : tuple (low, high), optional
        A parameter range that the branch must also stay in.

    Returns
    -------
    Branch

    Raises
    ------
    InvalidParameterError
        If an argument breaks a rule or the point is no Hopf point of its equilibrium.
    """
    instance("params", params, PursuitParams)
    parameter, pH, key, omega_hint = _hopf_source(params, hopf_point, m)
    eps = real("epsilon", epsilon, above=0.0)
    stop = real("stop", stop)
    h, hmin, hmax = _defaults(step, min_step, max_step)
    cfg = _settings(params, parameter, tol, rtol, max_iter, min_distance)
    max_points = integer("max_points", max_points, 1)
    pp, eq = _eq_point(params, parameter, key, pH)
    if not isinstance(eq, Equilibrium):
        raise InvalidParameterError(f"no equilibrium {key} at {parameter} = {pH:.9g}: {eq.reason}")
    ze = minimal_coordinates(eq.place(pp.beacon), pp.beacon)
    J = MinimalFlow(params, parameter, pH).linear(ze)[2]
    w, V = np.linalg.eig(J)
    upper = np.flatnonzero(w.imag > 1e-9)
    if upper.size == 0:
        raise InvalidParameterError(f"{parameter} = {pH:.9g} is no Hopf point of {eq.label}")
    i = upper[np.argmin(np.abs(w[upper].real) + 1e-3 * np.abs(w[upper].imag - omega_hint))]
    if abs(w[i].real) > 1e-4 * max(1.0, abs(w[i].imag)):
        raise InvalidParameterError(
            f"{parameter} = {pH:.9g} is no Hopf point of {eq.label}: the nearest pair has real "
            f"part {w[i].real:.3g}"
        )
    omega = float(w[i].imag)
    v = V[:, i]
    a, b = v.real, v.imag
    theta = 0.5 * math.atan2(-2.0 * (a @ b), a @ a - b @ b)
    u = v * np.exp(1j * theta)
    u = u / np.linalg.norm(u.real)
    N = cfg.N
    X0 = np.concatenate([ze, [2.0 * math.pi / omega, pH]])
    t0 = np.concatenate([u.real, [0.0, 0.0]])
    X_pred = X0 + eps * t0
    ref_f = -u.imag / np.linalg.norm(u.imag)
    first, why = correct(cfg, X_pred, X_pred[:N], ref_f, (t0, X_pred))
    name = f"periodic from the Hopf point {parameter} = {pH:.6g} of {eq.label}"
    if first is None:
        return _branch("periodic", parameter, [], [], "newton_failed", why, name, params)
    t = branch_tangent(first.A, t0)
    width = abs(stop - pH)
    lo, hi = pH - width, pH + width
    if bounds is not None:
        b0, b1 = sorted(real("bounds", v) for v in bounds)
        lo, hi = max(lo, b0), min(hi, b1)
    limit = 50.0 * float(first.X[N]) if period_limit is None else period_limit
    return _run(
        cfg,
        first,
        t,
        lo,
        hi,
        step=h,
        min_step=hmin,
        max_step=hmax,
        max_points=max_points,
        period_limit=limit,
        floor=0.1 * eps,
        name=name,
    )
