r"""Figures `fig:pureShapeTrajectories` (Figure 4) and `fig:phasePortrait` (Figure 5) rebuilt.

Private: registered in :mod:`beaconpursuit.views.figures` as ``pure-shape-trajectories`` and
``phase-portrait``. Both come from the shipped ``spiral`` scenario (n = 3, alpha_0 = 11 pi/12,
alpha = 7 pi/12, A6), whose start lies on the pure-shape manifold M_2
(`eqn:invariantManifoldDefn`). The phase portrait draws the reduced flow
`eqn:dynamics_on_manifold` with Delta (`prop:invariantRegionReducedDynamics`) and the asymptote,
the reduced trajectory from the run's start, and the full simulation's (kappa_1, rho_1) on top.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.figure import Figure

from ..._types import KAPPA, RHO, FloatArray, wrap_angle
from ...errors import InvalidParameterError
from .circling import agent_colors
from .result import FigureResult, NumberTable, extend_legend
from .scenarios import check_run, display_source, resolve_scenario

if TYPE_CHECKING:  # pragma: no cover
    from ...simulation.trajectory import Trajectory
    from ...theory.pure_shape import Asymptote, DeltaRegion, ManifoldMembership

__all__ = [
    "ManifoldRun",
    "manifold_run",
    "phase_portrait_figure",
    "pure_shape_trajectories_figure",
]

#: A start this close to M_k (manifold_distance) counts as on it.
ON_MANIFOLD_ATOL = 1e-8
# Fraction of the run, at its end, over which the radial speed is fitted.
_FIT_WINDOW = 0.2
_TWO_PI = 2.0 * math.pi


@dataclasses.dataclass(frozen=True, eq=False)
class ManifoldRun:
    """A run that starts on a pure-shape manifold M_k, beside the reduced flow there.

    Attributes
    ----------
    membership : ManifoldMembership
        Of the initial shape.
    k : int
    distance : ndarray, shape (T,)
        :func:`manifold_distance` to M_k along the run (the M_k residual).
    kappa1, rho1 : ndarray, shape (T,)
        Agent 0's kappa (unwrapped) and rho along the run.
    reduced_kappa1, reduced_rho1 : ndarray, shape (T,)
        The reduced flow `eqn:dynamics_on_manifold` from the same start at the same times
        (kappa unwrapped from the same value).
    delta : DeltaRegion
    asymptote : Asymptote
    radial_speed : float
        Fitted d rho_ib / dt over the last fifth of the run (mean over agents).
    """

    membership: ManifoldMembership
    k: int
    distance: FloatArray
    kappa1: FloatArray
    rho1: FloatArray
    reduced_kappa1: FloatArray
    reduced_rho1: FloatArray
    delta: DeltaRegion
    asymptote: Asymptote
    radial_speed: float

    @property
    def kappa1_error(self) -> float:
        """max_t abs(kappa_1 (simulation) - kappa_1 (reduced flow)) (rad)."""
        return float(np.max(np.abs(wrap_angle(self.kappa1 - self.reduced_kappa1))))

    @property
    def rho1_error(self) -> float:
        """max_t abs(rho_1 (simulation) / rho_1 (reduced flow) - 1)."""
        return float(np.max(np.abs(self.rho1 / self.reduced_rho1 - 1.0)))


def manifold_run(traj: Trajectory) -> ManifoldRun:
    """A run that starts on some M_k, held against the reduced flow on M_k.

    Raises
    ------
    InvalidParameterError
        If A1-A4 fail or the run does not start on a manifold M_k.
    """
    from scipy.integrate import solve_ivp

    from ...theory.pure_shape import (
        asymptote,
        delta_region,
        manifold_distance,
        manifold_membership,
        reduced_rhs,
    )

    params = traj.params
    if not params.is_homogeneous():
        raise InvalidParameterError("the pure-shape manifolds M_k need A1-A4 (Section 6)")
    shape = traj.shape_variables()
    member = manifold_membership(shape[0], atol=ON_MANIFOLD_ATOL)
    if not member.on_manifold:
        raise InvalidParameterError(
            f"the run does not start on a pure-shape manifold: nearest M_{member.k} at distance "
            f"{member.distance:.3g} > {ON_MANIFOLD_ATOL:g}"
        )
    k = member.k
    kappa1 = np.unwrap(shape[:, 0, KAPPA])
    rho1 = shape[:, 0, RHO]
    sol = solve_ivp(
        reduced_rhs, (float(traj.times[0]), traj.t_final), [kappa1[0], rho1[0]],
        method="DOP853", t_eval=traj.times, rtol=1e-12, atol=1e-12, args=(params, k),
    )  # fmt: skip
    if not sol.success or sol.y.shape[1] != traj.times.size:  # pragma: no cover
        raise InvalidParameterError(f"the reduced flow could not be integrated: {sol.message}")
    T = traj.times.size
    start = min(int(T * (1.0 - _FIT_WINDOW)), T - 2)
    slope = np.polyfit(traj.times[start:], traj.beacon_distances()[start:].mean(axis=1), 1)[0]
    distance = np.asarray(manifold_distance(shape, k), dtype=float)
    for a in (distance, kappa1, rho1):
        a.setflags(write=False)
    return ManifoldRun(
        membership=member, k=k, distance=distance, kappa1=kappa1, rho1=rho1,
        reduced_kappa1=sol.y[0], reduced_rho1=sol.y[1], delta=delta_region(params, k),
        asymptote=asymptote(params, k), radial_speed=float(slope),
    )  # fmt: skip


def _record_law(nums: NumberTable, traj: Trajectory) -> None:
    p = traj.params
    nums.add("n", p.n, "number of agents")
    nums.add("lam", p.lam, "lambda")
    nums.add("mu", p.mu_common, "mu")
    nums.add("alpha0", p.alpha0, "alpha_0 (rad)")
    nums.add("alpha", float(p.alpha[0]), "alpha = alpha_i (rad, A4)")
    nums.add("t_end", traj.t_final, "end of the run")


def _record_manifold(nums: NumberTable, run: ManifoldRun) -> None:
    nums.add("k", run.k, "the run starts on M_k")
    nums.add("manifold_residual", float(np.max(run.distance)),
             "max_t manifold_distance(shape(t), k): the run stays on M_k")  # fmt: skip
    nums.add("D_k", run.delta.margin, "invariance_margin, equation (83) (<= 0: no "
             "circling equilibrium on M_k, Delta positively invariant)")  # fmt: skip
    nums.add("asymptote_kappa1", run.asymptote.kappa1, "kappa_1 -> kappa_inf (rad)")


def pure_shape_trajectories_figure(
    *, scenario: Any = None, trajectory: Trajectory | None = None
) -> FigureResult:
    """Figure `fig:pureShapeTrajectories`: n = 3 agents spiral out, keeping their shape.

    Left: the paths of the full dynamics (`Explicit_MODEL` with `u_i_top_level`) and the beacon.
    Right: the distances to the beacon against time, with the line of slope
    ``asymptote.radial_speed`` (the limiting spiral of Sec. `sec:reducedDynamics`).

    Parameters
    ----------
    scenario : Scenario, path or shipped name, optional
        Default: the shipped ``spiral`` scenario (``examples/spiral.toml``); its start must lie
        on a manifold M_k.
    trajectory : Trajectory, optional
        A run of that scenario; simulated if omitted.

    Returns
    -------
    FigureResult
    """
    from ...theory.equilibria import find_equilibria
    from ..plots import plot_trajectories

    scen = resolve_scenario(scenario, "spiral")
    traj = check_run(trajectory, scen)
    run = manifold_run(traj)
    nums = NumberTable()
    _record_law(nums, traj)
    _record_manifold(nums, run)
    found = find_equilibria(traj.params, branch="all")
    nums.add("circling_equilibria", len(found), "find_equilibria(params, branch='all')")
    dist = traj.beacon_distances()
    nums.add("beacon_distance_start", float(dist[0].mean()), "mean rho_ib at t = 0")
    nums.add("beacon_distance_end", float(dist[-1].mean()), "mean rho_ib at t_end")
    nums.add(
        "radial_speed_simulated", run.radial_speed, "fitted d rho_ib/dt, last fifth of the run"
    )
    nums.add("radial_speed_asymptote", run.asymptote.radial_speed,
             "nu sin(kappa_inf - k pi/n): the limiting spiral's d rho_ib/dt")  # fmt: skip

    fig = Figure(figsize=(11.0, 5.2), layout="constrained")
    ax, ax_d = fig.subplots(1, 2, width_ratios=[1.15, 1.0])
    plot_trajectories(traj, ax)
    ax.set_title(
        f"Figure 4: n = {traj.n}, $\\alpha_0$ = {traj.params.alpha0:.4g}, "
        f"$\\alpha$ = {float(traj.params.alpha[0]):.4g}; on $M_{run.k}$ "
        f"(residual {float(np.max(run.distance)):.1e})",
        fontsize=9,
    )
    colors = agent_colors(traj.n)
    for i in range(traj.n):
        ax_d.plot(traj.times, dist[:, i], color=colors[i], lw=1.4 if i == 0 else 0.9,
                  ls="-" if i == 0 else "--", label=f"agent {i + 1}")  # fmt: skip
    v = run.asymptote.radial_speed
    t_end = traj.t_final
    ax_d.plot(traj.times, dist[-1].mean() + v * (traj.times - t_end), color="black", ls=":",
              lw=1.2, label=f"slope {v:.4g} (asymptote)", gid="asymptote-slope")  # fmt: skip
    ax_d.set_xlabel("time")
    ax_d.set_ylabel(r"distance to the beacon $\rho_{ib}$")
    ax_d.set_title(
        f"no circling equilibrium ({len(found)} found); simulated slope {run.radial_speed:.4g}",
        fontsize=9,
    )
    ax_d.grid(True, alpha=0.3)
    ax_d.legend(loc="upper left", fontsize=8)
    values, meanings = nums.freeze()
    return FigureResult(
        name="pure-shape-trajectories",
        label="fig:pureShapeTrajectories",
        title="Figure 4: three agents spiral out on the pure-shape manifold",
        figure=fig,
        numbers=values,
        meanings=meanings,
        scenario=display_source(scen),
        caption=(
            "Spiralling-out trajectories of the full space dynamics (equation (1)) for n = 3, "
            "with alpha_0 = 11 pi/12 and alpha_1 = alpha_2 = alpha_3 = 7 pi/12; the formation "
            "keeps its shape (it stays on M_2) while its distance to the beacon grows."
        ),
    )


def _into(angle: FloatArray, low: float) -> FloatArray:
    return low + np.mod(np.asarray(angle, dtype=float) - low, _TWO_PI)


def phase_portrait_figure(
    *,
    scenario: Any = None,
    trajectory: Trajectory | None = None,
    grid: tuple[int, int] = (121, 101),
    rho1_max: float = 6.0,
) -> FigureResult:
    """Figure `fig:phasePortrait`: the (kappa_1, rho_1) flow on M_k with Delta and the asymptote.

    :func:`~beaconpursuit.views.plots.plot_phase_portrait` of the reduced flow over one period
    of kappa_1 (0 to 2 pi), with the reduced trajectory from the spiral run's start (the solid
    circle), those of :data:`~beaconpursuit.theory.pure_shape.FIGURE5_STARTS` for context, and
    the full simulation's (kappa_1, rho_1) on top (crosses).

    Parameters
    ----------
    scenario, trajectory
        As for :func:`pure_shape_trajectories_figure`.
    grid : (int, int)
        Grid of the vector field (kappa_1, rho_1).
    rho1_max : float
        Top of the rho_1 axis.

    Returns
    -------
    FigureResult
    """
    from ...theory.pure_shape import FIGURE5_STARTS, a6_angles, phase_portrait
    from ..plots import plot_phase_portrait

    scen = resolve_scenario(scenario, "spiral")
    traj = check_run(trajectory, scen)
    run = manifold_run(traj)
    p = traj.params
    k = run.k
    nums = NumberTable()
    _record_law(nums, traj)
    _record_manifold(nums, run)
    gamma, a_plus, a_minus = a6_angles(p, k)
    nums.add("gamma_kn", gamma, "gamma_{k,n} = (2k - n)/(4n), equation (87)")
    nums.add("alpha0_plus", a_plus, "alpha_0^+ = (alpha_0 + alpha)/2 (rad)")
    nums.add("alpha0_minus", a_minus, "alpha_0^- = (alpha_0 - alpha)/2 (rad)")
    nums.add("asymptote_over_pi", run.asymptote.kappa1 / math.pi,
             "kappa_inf / pi (the caption's 5 pi/6 is 0.8333)")  # fmt: skip
    nums.add("delta_invariant", run.delta.positively_invariant,
             "Delta is positively invariant (D_k <= 0)")  # fmt: skip
    nums.add("delta_kappa1", (run.delta.kappa1_low, run.delta.kappa1_high),
             "Delta = (k pi/n, k pi/n + pi) x (0, inf) in kappa_1 (rad)")  # fmt: skip
    start = (float(_into(run.kappa1[0], 0.0)), float(run.rho1[0]))
    nums.add("start", start, "(kappa_1, rho_1) of the run's start, the solid circle")
    others = [s for s in FIGURE5_STARTS if s[1] < rho1_max]
    portrait = phase_portrait(
        p, k, kappa1_range=(0.0, _TWO_PI), rho1_range=(0.0, float(rho1_max)), grid=grid,
        starts=[start, *others], t_max=traj.t_final,
    )  # fmt: skip
    nums.add("reduced_outcome", portrait.trajectories[0].outcome,
             "outcome of the reduced flow from the start (integrate_reduced)")  # fmt: skip
    nums.add("kappa1_end_simulated", float(wrap_angle(run.kappa1[-1])), "kappa_1(t_end), full run")
    nums.add("kappa1_end_reduced", float(wrap_angle(run.reduced_kappa1[-1])),
             "kappa_1(t_end), reduced flow from the same start")  # fmt: skip
    nums.add("kappa1_deviation", run.kappa1_error,
             "max_t |kappa_1 full - reduced| (rad)")  # fmt: skip
    nums.add("rho1_deviation", run.rho1_error, "max_t |rho_1 full / reduced - 1|")

    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    ax = plot_phase_portrait(portrait, fig.add_subplot())
    shown = run.rho1 <= rho1_max
    (full,) = ax.plot(_into(run.kappa1[shown], 0.0), run.rho1[shown], "x", color="black",
                      ms=4, mew=0.8, markevery=max(1, int(shown.sum()) // 60), zorder=6,
                      label="full simulation", gid="full-simulation")  # fmt: skip
    ax.plot([start[0]], [start[1]], "o", color="black", ms=8, zorder=7, gid="spiral-start")
    # Upper left: only streamlines there (upper right, the legend hid the kappa_1-nullcline).
    extend_legend(ax, [full], loc="upper left", fontsize=8, framealpha=0.9)
    ax.set_title(
        f"Figure 5: n = {p.n}, k = {k}, $\\mu$ = {p.mu_common:g}, "
        f"$\\lambda$ = {p.lam:g}, $\\alpha_0$ = {p.alpha0:.4g}, "
        f"$\\alpha$ = {float(p.alpha[0]):.4g};"
        f"\nasymptote $\\kappa_1$ = {run.asymptote.kappa1:.6g} = "
        f"{run.asymptote.kappa1 / math.pi:.6g}$\\pi$; run vs reduced flow: "
        f"{run.kappa1_error:.1e} rad",
        fontsize=9,
    )
    values, meanings = nums.freeze()
    return FigureResult(
        name="phase-portrait",
        label="fig:phasePortrait",
        title="Figure 5: the reduced flow on M_k, Delta, the asymptote and the spiral's path",
        figure=fig,
        numbers=values,
        meanings=meanings,
        scenario=display_source(scen),
        caption=(
            "The (kappa_1, rho_1) phase portrait for the dynamics (80) with "
            "n = 3, k = 2, mu = 2, lambda = 1/2, alpha_0 = 11 pi/12 and alpha = 7 pi/12. The "
            "shaded area is the positively invariant region Delta; trajectories approach the "
            "asymptote kappa_1 = gamma_{2,3} pi + alpha_0^+ = 5 pi/6. The trajectory from the "
            "solid circle is the spiral of Figure 4; crosses: the full simulation."
        ),
    )
