r"""The reduced flow on M_k, integrated: trajectories, outcomes, phase portraits, predictions.

Private: the public names are listed in :mod:`beaconpursuit.theory.pure_shape`.

Trajectories of `eqn:dynamics_on_manifold` are integrated with scipy's DOP853 and stopped by
events at rho_1 -> 0 (the agents collide) and rho_1 -> infinity (the formation escapes along
its spiral). Their outcome is one of :data:`OUTCOMES`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numba as nb
import numpy as np
import numpy.typing as npt

from ..._types import FloatArray, wrap_angle
from ...checks import positive, readonly
from ...errors import InvalidParameterError
from ...params import PursuitParams
from ...system.shape import shape_from_state
from .manifold import manifold_membership
from .reduced import (
    Asymptote,
    DeltaRegion,
    ReducedEquilibrium,
    asymptote,
    delta_region,
    reduced_coefficients,
    reduced_equilibria,
    reduced_field,
)
from .variables import homogeneous

__all__ = [
    "FIGURE5_K",
    "FIGURE5_STARTS",
    "OUTCOMES",
    "ManifoldPrediction",
    "PhasePortrait",
    "ReducedTrajectory",
    "figure5_params",
    "figure5_portrait",
    "integrate_reduced",
    "phase_portrait",
    "predict_manifold_motion",
    "reduced_outcomes",
]


OUTCOMES: tuple[str, ...] = (
    "circling",
    "spiral-out",
    "spiral-in-then-out",
    "collapse",
    "undetermined",
)
"""Outcomes of a reduced trajectory:

* "circling" - on, or converging to, a stable circling equilibrium (kappa_1, rho_1*);
* "spiral-out" - rho_1 grows without bound from the start (the asymptote's spiral);
* "spiral-in-then-out" - rho_1 first shrinks, then grows without bound;
* "collapse" - rho_1 -> 0: neighbours collide;
* "undetermined" - none of these within the horizon (bounded, maybe periodic, or slow).
"""

#: Relative distance (|d kappa_1| + |d rho_1| / rho_1*) below which a trajectory has reached
#: an equilibrium.
_EQ_TOL = 1e-6


@dataclasses.dataclass(frozen=True, eq=False)
class ReducedTrajectory:
    """One integrated trajectory of the reduced flow on M_k.

    Attributes
    ----------
    k : int
    t : ndarray, shape (T,)
    kappa1 : ndarray, shape (T,)
        Unwrapped (continuous); wrap with :func:`beaconpursuit._types.wrap_angle` to plot.
    rho1 : ndarray, shape (T,)
    status : str
        "horizon", "collapse" (rho_1 reached ``rho1_min``) or "escape" (``rho1_max``).
    outcome : str
        One of :data:`OUTCOMES`.
    message : str
        The outcome in words.
    """

    k: int
    t: FloatArray
    kappa1: FloatArray
    rho1: FloatArray
    status: str
    outcome: str
    message: str

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form, for JSON."""
        return {
            "k": self.k,
            "t": self.t.tolist(),
            "kappa1": self.kappa1.tolist(),
            "rho1": self.rho1.tolist(),
            "status": self.status,
            "outcome": self.outcome,
            "message": self.message,
        }


def _classify(
    params: PursuitParams,
    k: int,
    t: FloatArray,
    kappa1: FloatArray,
    rho1: FloatArray,
    status: str,
) -> tuple[str, str]:
    if status == "collapse":
        return "collapse", f"rho_1 -> 0 at t = {t[-1]:.6g}: neighbouring agents collide"
    eqs = reduced_equilibria(params, k)

    def gap(i: int, eq: ReducedEquilibrium) -> float:
        d = abs(math.remainder(float(kappa1[i]) - eq.kappa1, 2 * math.pi))
        return d + abs(float(rho1[i]) / eq.rho1 - 1.0)

    for eq in eqs:
        name = "counter-clockwise" if eq.direction > 0 else "clockwise"
        if gap(0, eq) <= _EQ_TOL:
            return (
                "circling",
                f"on the {name} circling equilibrium rho_1* = {eq.rho1:.6g} ({eq.kind})",
            )
        if eq.stable and gap(-1, eq) <= _EQ_TOL:
            how = "spiralling in" if rho1[0] > eq.rho1 else "spiralling out"
            return (
                "circling",
                f"converges ({how}) to the {name} circling equilibrium rho_1* = {eq.rho1:.6g} "
                f"({eq.kind})",
            )
    delta = delta_region(params, k)
    grows = status == "escape" or (
        delta.positively_invariant and bool(delta.contains(kappa1[-1], rho1[-1]))
    )
    if grows:
        dipped = bool(np.min(rho1) < rho1[0] * (1 - 1e-9))
        asym = f" along the asymptote kappa_1 -> {asymptote(params, k).kappa1:.6g}"
        if dipped:
            return (
                "spiral-in-then-out",
                f"rho_1 shrinks to {float(np.min(rho1)):.6g}, then grows without bound{asym}",
            )
        return "spiral-out", f"rho_1 grows without bound{asym}"
    return (
        "undetermined",
        f"no limit reached by t = {t[-1]:.6g} (rho_1 in [{float(np.min(rho1)):.4g}, "
        f"{float(np.max(rho1)):.4g}]): bounded, possibly periodic",
    )


@nb.njit(cache=True, nogil=True)
def _reduced_batch_kernel(n, k, coef, start, s_final, ds, rho1_min, out):  # pragma: no cover
    """RK4 of `eqn:dynamics_on_manifold` for G members in the clock s (ds/dt = nu (mu + 1/rho)).

    coef (G, 5) = (mu, lam, alpha, alpha0, nu); start (G, 2); out (G, 7) = (kappa_end, rho_end,
    t_end, kappa_at_min, rho_min, t_at_min, collapsed).
    """
    c = k * math.pi / n
    sc = math.sin(c)
    steps = math.ceil(s_final / ds)
    for g in range(start.shape[0]):
        mu, lam, alpha, alpha0, nu = coef[g, 0], coef[g, 1], coef[g, 2], coef[g, 3], coef[g, 4]
        y = np.array([start[g, 0], start[g, 1], 0.0])
        kmin, rmin, tmin = y[0], y[1], 0.0
        collapsed = 0.0
        ky = np.empty((4, 3))
        for _ in range(steps):
            for stage in range(4):
                w = 0.0 if stage == 0 else (0.5 * ds if stage < 3 else ds)
                kap = y[0] + w * ky[stage - 1, 0] if stage else y[0]
                rho = y[1] + w * ky[stage - 1, 1] if stage else y[1]
                h = rho / (nu * (mu * rho + 1.0))
                dk = -mu * ((1 - lam) * math.sin(kap - alpha) + lam * math.cos(kap - c - alpha0))
                dk += 2 * lam * math.cos(kap - c) * sc / rho
                dr = -math.cos(kap) + math.cos(kap - 2 * c)
                ky[stage, 0] = nu * dk * h
                ky[stage, 1] = nu * dr * h
                ky[stage, 2] = h
            for j in range(3):
                y[j] += ds / 6 * (ky[0, j] + 2 * ky[1, j] + 2 * ky[2, j] + ky[3, j])
            if y[1] < rmin:
                kmin, rmin, tmin = y[0], y[1], y[2]
            if y[1] <= rho1_min:
                collapsed = 1.0
                break
        out[g, 0], out[g, 1], out[g, 2] = y[0], y[1], y[2]
        out[g, 3], out[g, 4], out[g, 5], out[g, 6] = kmin, rmin, tmin, collapsed


def reduced_outcomes(
    params: Sequence[PursuitParams],
    k: int,
    start: Sequence[float],
    *,
    s_final: float = 4000.0,
    ds: float = 0.05,
    rho1_min: float = 1e-6,
) -> list[tuple[str, str]]:
    """Outcomes (:data:`OUTCOMES`) of the reduced flow for many parameter sets, compiled.

    A batch version of :func:`integrate_reduced` for sweeps: fixed-step RK4 in the clock
    s = nu mu t + tau (bounded rates for small and large rho_1), classified by the same rules.

    Parameters
    ----------
    params : sequence of PursuitParams
        Each A1-A4, all with the same n.
    k : int
    start : (float, float)
        (kappa1, rho1), shared.
    s_final, ds : float
        Clock length (about nu mu t for large rho_1) and RK4 step.
    rho1_min : float
        Collapse threshold.

    Returns
    -------
    list of (outcome, message)

    Examples
    --------
    >>> reduced_outcomes([figure5_params()], 2, (np.pi, 0.5))[0][0]
    'spiral-out'
    """
    plist = list(params)
    if not plist:
        return []
    coef = np.array([reduced_coefficients(p, k, "the reduced flow")[1:] for p in plist])
    n = plist[0].n
    if any(p.n != n for p in plist):
        raise InvalidParameterError("`params` must all have the same n")
    kappa0, rho0 = (float(v) for v in start)
    rho0 = positive("start rho1", rho0)
    for name, v in (("s_final", s_final), ("ds", ds), ("rho1_min", rho1_min)):
        positive(name, v)
    out = np.empty((len(plist), 7))
    starts = np.tile([kappa0, rho0], (len(plist), 1))
    _reduced_batch_kernel(n, int(k), coef, starts, float(s_final), float(ds), float(rho1_min), out)
    result = []
    for p, row in zip(plist, out, strict=True):
        t = np.array([0.0, row[5], row[2]])
        kap = np.array([kappa0, row[3], row[0]])
        rho = np.array([rho0, row[4], row[1]])
        status = "collapse" if row[6] else "horizon"
        result.append(_classify(p, int(k), t, kap, rho, status))
    return result


def integrate_reduced(
    params: PursuitParams,
    k: int,
    start: Sequence[float],
    *,
    t_max: float | None = None,
    rho1_min: float = 1e-6,
    rho1_max: float | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_step: float | None = None,
) -> ReducedTrajectory:
    """Integrate the reduced flow `eqn:dynamics_on_manifold` from (kappa1, rho1).

    Parameters
    ----------
    params : PursuitParams
        A1-A4.
    k : int
    start : (float, float)
        (kappa1, rho1), rho1 > 0.
    t_max : float or None
        Horizon; default 400 / (nu mu).
    rho1_min : float
        Collapse threshold (terminal event).
    rho1_max : float or None
        Escape threshold (terminal event); default 1e4 times max(rho1_start, 1/mu, rho_1*).
    rtol, atol : float
        DOP853 tolerances.
    max_step : float or None
        Largest solver step; default t_max / 2000, which keeps the saved curve smooth.

    Returns
    -------
    ReducedTrajectory

    Examples
    --------
    Figure 5 of the paper: from inside Delta the formation spirals out.

    >>> p = PursuitParams.from_common(3, lam=0.5, mu=2.0, alpha0=11 * np.pi / 12,
    ...                               alpha=7 * np.pi / 12)
    >>> integrate_reduced(p, 2, (np.pi, 0.5)).outcome
    'spiral-out'
    """
    from scipy.integrate import solve_ivp

    k, mu, lam, alpha, alpha0, nu = reduced_coefficients(params, k, "the reduced flow")
    kappa0, rho0 = (float(v) for v in start)
    if not math.isfinite(kappa0):
        raise InvalidParameterError(f"`start` kappa1 must be finite, got {kappa0}")
    rho0 = positive("start rho1", rho0)
    rho1_min = positive("rho1_min", rho1_min)
    if rho0 <= rho1_min:
        raise InvalidParameterError(f"`start` rho1 must exceed rho1_min = {rho1_min}, got {rho0}")
    t_max = positive("t_max", 400.0 / (nu * mu) if t_max is None else t_max)
    scale = max([rho0, 1.0 / mu, *(e.rho1 for e in reduced_equilibria(params, k))])
    rho1_max = positive("rho1_max", 1e4 * scale if rho1_max is None else rho1_max)
    coef = (mu, lam, alpha, alpha0, nu)
    n = params.n

    def rhs(t: float, y: FloatArray) -> list[float]:
        dk, dr = reduced_field(n, k, coef, y[0], y[1])
        return [float(dk), float(dr)]

    def collapse(t: float, y: FloatArray) -> float:
        return float(y[1] - rho1_min)

    def escape(t: float, y: FloatArray) -> float:
        return float(y[1] - rho1_max)

    collapse.terminal = True  # type: ignore[attr-defined]
    escape.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(
        rhs,
        (0.0, t_max),
        [kappa0, rho0],
        method="DOP853",
        rtol=rtol,
        atol=atol,
        max_step=t_max / 2000 if max_step is None else positive("max_step", max_step),
        events=(collapse, escape),
    )
    status = "horizon"
    if sol.status == 1:
        status = "collapse" if sol.t_events[0].size else "escape"
    elif sol.status < 0:  # pragma: no cover - DOP853 on a smooth planar field
        from ...errors import IntegrationError

        raise IntegrationError(f"the reduced flow failed: {sol.message}")
    t, kap, rho = sol.t, sol.y[0], sol.y[1]
    outcome, message = _classify(params, k, t, kap, rho, status)
    return ReducedTrajectory(
        k=k,
        t=readonly(t),
        kappa1=readonly(kap),
        rho1=readonly(rho),
        status=status,
        outcome=outcome,
        message=message,
    )


@dataclasses.dataclass(frozen=True, eq=False)
class PhasePortrait:
    r"""Everything a (kappa_1, rho_1) phase portrait of the reduced flow on M_k needs.

    Arrays on the grid follow the ``contour(x, y, Z)`` convention: rows are rho_1, columns are
    kappa_1, shape (R, K).

    Attributes
    ----------
    k : int
    params : PursuitParams
    kappa1 : ndarray, shape (K,)
    rho1 : ndarray, shape (R,)
    d_kappa1, d_rho1 : ndarray, shape (R, K)
        The vector field `eqn:dynamics_on_manifold`.
    kappa1_nullcline : ndarray, shape (K,)
        rho_1 on the kappa_1-nullcline over the kappa_1 grid,
        rho_1 = 2 lambda sin(k pi/n) cos(kappa_1 - k pi/n) / (mu [(1-lambda) sin(kappa_1 -
        alpha) + lambda cos(kappa_1 - k pi/n - alpha_0)]), NaN where not positive. (The zero
        contour of ``d_kappa1`` is the same curve.)
    rho1_nullcline : ndarray, shape (2,)
        The rho_1-nullclines, vertical lines kappa_1 = k pi/n and k pi/n + pi, shifted into
        the kappa_1 window.
    equilibria : tuple of ReducedEquilibrium
        With ``kappa1`` shifted into the window.
    delta : DeltaRegion
    delta_mask : ndarray of bool, shape (R, K)
        The grid points inside Delta.
    asymptote : Asymptote
    asymptote_kappa1 : float
        The asymptote shifted into the window.
    trajectories : tuple of ReducedTrajectory
    """

    k: int
    params: PursuitParams
    kappa1: FloatArray
    rho1: FloatArray
    d_kappa1: FloatArray
    d_rho1: FloatArray
    kappa1_nullcline: FloatArray
    rho1_nullcline: FloatArray
    equilibria: tuple[ReducedEquilibrium, ...]
    delta: DeltaRegion
    delta_mask: npt.NDArray[np.bool_]
    asymptote: Asymptote
    asymptote_kappa1: float
    trajectories: tuple[ReducedTrajectory, ...]


def _into(angle: float, low: float) -> float:
    """``angle`` shifted by a multiple of 2 pi into [low, low + 2 pi)."""
    return low + float(np.mod(angle - low, 2 * math.pi))


def phase_portrait(
    params: PursuitParams,
    k: int,
    *,
    kappa1_range: tuple[float, float] | None = None,
    rho1_range: tuple[float, float] | None = None,
    grid: tuple[int, int] = (121, 101),
    starts: Sequence[Sequence[float]] = (),
    t_max: float | None = None,
) -> PhasePortrait:
    """The data of a phase portrait of the reduced flow on M_k (plotting lives in views).

    Parameters
    ----------
    params : PursuitParams
        A1-A4.
    k : int
    kappa1_range : (float, float) or None
        Default (k pi/n - pi, k pi/n + pi): one period, Delta on the right half.
    rho1_range : (float, float) or None
        Default (0, 3 max(rho_1*, 1/mu)); the grid starts just above 0.
    grid : (int, int)
        Number of kappa_1 and rho_1 grid points.
    starts : sequence of (kappa1, rho1)
        Starts of the trajectories to integrate (:func:`integrate_reduced`).
    t_max : float or None
        Their horizon.

    Returns
    -------
    PhasePortrait

    Examples
    --------
    >>> pp = phase_portrait(figure5_params(), 2, grid=(5, 4))
    >>> pp.d_kappa1.shape, pp.delta.positively_invariant, round(pp.asymptote_kappa1 / np.pi, 6)
    ((4, 5), True, 0.833333)
    """
    k, mu, lam, alpha, alpha0, nu = reduced_coefficients(params, k, "the phase portrait")
    n = params.n
    c = k * math.pi / n
    eqs = reduced_equilibria(params, k)
    lo, hi = kappa1_range if kappa1_range is not None else (c - math.pi, c + math.pi)
    top = 3.0 * max([1.0 / mu, *(e.rho1 for e in eqs)])
    r_lo, r_hi = rho1_range if rho1_range is not None else (0.0, top)
    nk, nr = (int(g) for g in grid)
    if nk < 2 or nr < 2 or not (hi > lo) or not (r_hi > r_lo >= 0):
        raise InvalidParameterError(
            f"need grid >= (2, 2), kappa1_range increasing and 0 <= rho1_range increasing; got "
            f"grid={grid}, kappa1_range={(lo, hi)}, rho1_range={(r_lo, r_hi)}"
        )
    kappa = np.linspace(lo, hi, nk)
    rho = np.linspace(r_lo, r_hi, nr)
    if rho[0] == 0.0:
        rho[0] = 1e-3 * (rho[1] - rho[0])
    K, R = np.meshgrid(kappa, rho)
    coef = (mu, lam, alpha, alpha0, nu)
    dk, dr = reduced_field(n, k, coef, K, R)
    bracket = (1 - lam) * np.sin(kappa - alpha) + lam * np.cos(kappa - c - alpha0)
    with np.errstate(divide="ignore", invalid="ignore"):
        null = 2 * lam * math.sin(c) * np.cos(kappa - c) / (mu * bracket)
    null = np.where(np.isfinite(null) & (null > 0), null, np.nan)
    delta = delta_region(params, k)
    asym = asymptote(params, k)
    shifted = tuple(dataclasses.replace(e, kappa1=_into(e.kappa1, lo)) for e in eqs)
    trajs = tuple(integrate_reduced(params, k, s, t_max=t_max) for s in starts)
    return PhasePortrait(
        k=k,
        params=params,
        kappa1=readonly(kappa),
        rho1=readonly(rho),
        d_kappa1=readonly(dk),
        d_rho1=readonly(dr),
        kappa1_nullcline=readonly(null),
        rho1_nullcline=readonly([_into(c, lo), _into(c + math.pi, lo)]),
        equilibria=shifted,
        delta=delta,
        delta_mask=np.asarray(delta.contains(K, R)),
        asymptote=asym,
        asymptote_kappa1=_into(asym.kappa1, lo),
        trajectories=trajs,
    )


#: Figure 5 (and Figure 4) of the paper: n = 3 on M_2.
FIGURE5_K = 2

#: Starts of the trajectories drawn by :func:`figure5_portrait`: inside Delta (spiral out),
#: outside (spiral in, then out).
FIGURE5_STARTS: tuple[tuple[float, float], ...] = (
    (math.pi, 0.5),
    (4.5, 1.5),
    (0.0, 3.0),
    (-0.5, 2.5),
    (1.5, 0.6),
)


def figure5_params() -> PursuitParams:
    """The parameters of the paper's Figures 4-5: n = 3, mu = 2, lambda = 1/2,
    alpha_0 = 11 pi/12, alpha = 7 pi/12.

    Examples
    --------
    >>> figure5_params().n
    3
    """
    return PursuitParams.from_common(
        3, lam=0.5, mu=2.0, alpha0=11 * math.pi / 12, alpha=7 * math.pi / 12
    )


def figure5_portrait(
    *,
    starts: Sequence[Sequence[float]] = FIGURE5_STARTS,
    grid: tuple[int, int] = (121, 101),
    t_max: float = 30.0,
) -> PhasePortrait:
    """Figure 5 of the paper rebuilt as data: the phase portrait on M_2 for n = 3.

    The caption's asymptote kappa_1 = gamma_{2,3} pi + alpha_0^+ = 5 pi/6 is
    ``asymptote_kappa1``; Delta = (2 pi/3, 5 pi/3) is positively invariant.

    Returns
    -------
    PhasePortrait
    """
    return phase_portrait(
        figure5_params(),
        FIGURE5_K,
        kappa1_range=(0.0, 2 * math.pi),
        rho1_range=(0.0, 4.0),
        grid=grid,
        starts=starts,
        t_max=t_max,
    )


@dataclasses.dataclass(frozen=True, eq=False)
class ManifoldPrediction:
    """Is a state on some M_k, and what the reduced flow predicts for it.

    Attributes
    ----------
    k : int
        The nearest manifold.
    on_manifold : bool
    distance : float
        :func:`manifold_distance` to M_k (scale-free).
    distances : ndarray, shape (n-1,)
        To M_1, ..., M_{n-1}.
    kappa1, rho1 : float
        The state's coordinates on M_k (agent 0's kappa and rho).
    outcome : str
        One of :data:`OUTCOMES`, for the reduced flow on M_k from (kappa1, rho1); meaningful
        as a prediction of the full system only when ``on_manifold``.
    message : str
    margin : float
        D_k (`eqn:invarianceCondition`).
    delta_invariant : bool
    in_delta : bool
    equilibria : tuple of ReducedEquilibrium
    asymptote : Asymptote
    t_final, rho1_final, kappa1_final, rho1_min : float
        End of the integrated reduced trajectory, and its smallest rho_1.
    coincident_agents : bool
        gcd(n, k) > 1: on M_k agents i and i + n/gcd(n, k) coincide.
    """

    k: int
    on_manifold: bool
    distance: float
    distances: FloatArray
    kappa1: float
    rho1: float
    outcome: str
    message: str
    margin: float
    delta_invariant: bool
    in_delta: bool
    equilibria: tuple[ReducedEquilibrium, ...]
    asymptote: Asymptote
    t_final: float
    rho1_final: float
    kappa1_final: float
    rho1_min: float
    coincident_agents: bool

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form, for JSON."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name == "equilibria":
                v = [e.to_dict() for e in v]
            elif f.name == "asymptote":
                v = v.to_dict()
            elif isinstance(v, np.ndarray):
                v = v.tolist()
            out[f.name] = v
        return out


def predict_manifold_motion(
    params: PursuitParams,
    state: npt.ArrayLike,
    *,
    atol: float = 1e-6,
    t_max: float | None = None,
) -> ManifoldPrediction:
    """Which M_k a physical state is on, and what the reduced flow there predicts.

    Parameters
    ----------
    params : PursuitParams
        A1-A4.
    state : array_like, shape (n, 3)
        (x, y, heading) per agent; the beacon is ``params.beacon``.
    atol : float
        Largest :func:`manifold_distance` that counts as on the manifold.
    t_max : float or None
        Horizon of the reduced integration (:func:`integrate_reduced`).

    Returns
    -------
    ManifoldPrediction

    Examples
    --------
    >>> from beaconpursuit.theory.pure_shape import manifold_state
    >>> p = figure5_params()
    >>> pred = predict_manifold_motion(p, manifold_state(3, 2, 0.0, 3.0))
    >>> pred.k, pred.on_manifold, pred.outcome
    (2, True, 'spiral-in-then-out')
    """
    homogeneous(params, "the manifold prediction")
    shape = shape_from_state(state, params.beacon)
    member = manifold_membership(shape, atol=atol)
    k = member.k
    traj = integrate_reduced(params, k, (member.kappa1, member.rho1), t_max=t_max)
    delta = delta_region(params, k)
    message = traj.message
    if not member.on_manifold:
        message = (
            f"not on any M_k (nearest M_{k} at distance {member.distance:.3g} > atol = {atol:g});"
            f" on M_{k} the reduced flow would give: {message}"
        )
    return ManifoldPrediction(
        k=k,
        on_manifold=member.on_manifold,
        distance=member.distance,
        distances=member.distances,
        kappa1=float(wrap_angle(member.kappa1)),
        rho1=member.rho1,
        outcome=traj.outcome,
        message=message,
        margin=delta.margin,
        delta_invariant=delta.positively_invariant,
        in_delta=bool(delta.contains(member.kappa1, member.rho1)),
        equilibria=reduced_equilibria(params, k),
        asymptote=asymptote(params, k),
        t_final=float(traj.t[-1]),
        rho1_final=float(traj.rho1[-1]),
        kappa1_final=float(traj.kappa1[-1]),
        rho1_min=float(np.min(traj.rho1)),
        coincident_agents=math.gcd(params.n, k) > 1,
    )
