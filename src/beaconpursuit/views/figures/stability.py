r"""The stability map over (alpha, alpha_0) with the existence region (Sec. `sec:Local_Stability`).

Private: registered in :mod:`beaconpursuit.views.figures` as ``stability-map``. The paper states
Theorem `THM:MAIN_Stability` as a guide for choosing parameters but draws no map; this figure
draws it for the two shipped scenarios, under A4:

* left, the Figure 2 law (n = 10, lambda = 1/2, mu = 1) for the leftmost equilibrium m that the
  Figure 2 run reaches, with Figure 2's alpha_i range at its alpha_0 (its alpha_i differ, so the
  run sits beside the map, not on it; its own spectral abscissa is printed);
* right, the Figure 4 law (n = 3, lambda = 1/2, mu = 2) for m = k of the manifold M_k its start
  lies on, with the Figure 4 point. Outside the existence region D_k <= 0
  (`eqn:invarianceCondition`: D_k = lambda a), so the reduced flow has no circling equilibrium
  and Delta is positively invariant: the spiral of Figure 4.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ...checks import integer
from ...errors import InvalidParameterError, show_value
from .circling import circling_prediction
from .result import FigureResult, NumberTable, extend_legend
from .scenarios import check_run, display_source, resolve_scenario

if TYPE_CHECKING:  # pragma: no cover
    from ...simulation.trajectory import Trajectory

__all__ = ["stability_map_figure"]

_VERDICT_NAMES = {1: "stable", 0: "marginal", -1: "unstable", -2: "none"}


def _record_map(nums: NumberTable, prefix: str, ds: Any) -> None:
    exists = np.asarray(ds["exists"].values, dtype=bool)
    verdict = np.asarray(ds["verdict"].values)
    stable = verdict == 1
    nums.add(f"{prefix}_grid", tuple(int(v) for v in exists.shape), "grid points (alpha0, alpha)")
    nums.add(f"{prefix}_exists_fraction", float(exists.mean()),
             "fraction of the grid where the leftmost equilibrium exists")  # fmt: skip
    nums.add(f"{prefix}_stable_fraction", float(stable.mean()),
             "fraction of the grid where it is stable (spectral abscissa < -tol)")  # fmt: skip
    nums.add(f"{prefix}_stable_of_existing", float(stable.sum() / max(1, exists.sum())),
             "stable fraction of the existence region")  # fmt: skip


def _mark(ax: Any, x: float, y: float, label: str, gid: str) -> Line2D:
    (line,) = ax.plot([x], [y], marker="*", ms=15, mfc="gold", mec="black", ls="none",
                      zorder=6, label=label, gid=gid)  # fmt: skip
    return line


def stability_map_figure(
    *,
    scenario: Any = None,
    trajectory: Trajectory | None = None,
    spiral_scenario: Any = None,
    resolution: int = 181,
) -> FigureResult:
    """The spectral abscissa of the leftmost circling equilibrium over (alpha, alpha_0), two panels.

    Each panel is :func:`~beaconpursuit.views.plots.plot_stability_map` of
    :func:`~beaconpursuit.theory.stability.stability_map` over alpha, alpha_0 in [-pi, pi]:
    blue stable, red unstable, grey no equilibrium, the existence boundary (solid) and the
    marginal line (dashed).

    Parameters
    ----------
    scenario : Scenario, path or shipped name, optional
        The left panel's law and its run; default the shipped ``circling`` scenario.
    trajectory : Trajectory, optional
        A run of ``scenario`` (it fixes m); simulated if omitted.
    spiral_scenario : Scenario, path or shipped name, optional
        The right panel's law; default the shipped ``spiral`` scenario (its start fixes k = m).
    resolution : int
        Grid points per axis (>= 3).

    Returns
    -------
    FigureResult
    """
    from ...system.shape import shape_from_state
    from ...theory.pure_shape import invariance_margin, manifold_membership
    from ...theory.stability import stability_map, stability_margin, stability_report
    from ..plots import plot_stability_map

    resolution = integer("resolution", resolution, 3)
    left = resolve_scenario(scenario, "circling")
    traj = check_run(trajectory, left)
    right = resolve_scenario(spiral_scenario, "spiral")
    pred = circling_prediction(traj)
    if pred.equilibrium is None:
        raise InvalidParameterError(
            f"the run of {show_value(left.name)} reaches no circling equilibrium: "
            f"{pred.match.reason}"
        )
    eq = pred.equilibrium
    p2 = traj.params
    p4 = right.params
    if not p4.is_homogeneous():
        raise InvalidParameterError("the right panel needs a scenario satisfying A1-A4")
    member = manifold_membership(shape_from_state(right.initial.state, p4.beacon))
    k = member.k
    grid = np.linspace(-math.pi, math.pi, resolution)
    nums = NumberTable()

    fig = Figure(figsize=(13.0, 5.6), layout="constrained")
    ax2, ax4 = fig.subplots(1, 2)
    # Left: the Figure 2 law.
    ds2 = stability_map(("alpha", grid), ("alpha0", grid), n=p2.n, m=eq.m, lam=p2.lam,
                        mu=p2.mu_common)  # fmt: skip
    plot_stability_map(ds2, ax2)
    nums.add("fig2_n", p2.n, "left: n of the Figure 2 law")
    nums.add("fig2_m", eq.m, "left: m of the equilibrium the Figure 2 run reaches")
    nums.add("fig2_lam", p2.lam, "left: lambda")
    nums.add("fig2_mu", p2.mu_common, "left: mu")
    _record_map(nums, "fig2", ds2)
    lo, hi = float(np.min(p2.alpha)), float(np.max(p2.alpha))
    a0 = p2.alpha0
    nums.add("fig2_alpha_range", (lo, hi), "left: Figure 2's alpha_i, drawn at its alpha_0")
    nums.add("fig2_alpha0", a0, "left: Figure 2's alpha_0")
    (segment,) = ax2.plot(
        [lo, hi],
        [a0, a0],
        color="black",
        lw=3.0,
        solid_capstyle="butt",
        zorder=6,
        gid="fig2-alpha-range",
        label="Figure 2's alpha_i",
    )
    mean = float(np.mean(p2.alpha))
    homog = stability_margin(p2.lam, p2.mu_common, mean, a0, eq.m, p2.n)
    star2 = _mark(ax2, mean, a0, f"Figure 2 (mean $\\alpha_i$ = {mean:.4g})", "fig2-point")
    nums.add("fig2_mean_alpha_margin", float(homog.margin),
             "left: spectral abscissa of the map at (mean alpha_i, alpha_0)")  # fmt: skip
    own = stability_report(p2, eq)
    nums.add(
        "fig2_run_margin",
        own.margin,
        "spectral abscissa of the Figure 2 equilibrium itself (heterogeneous alpha_i, "
        f"{own.method})",
    )
    nums.add("fig2_run_verdict", own.verdict, "its verdict")
    extend_legend(ax2, [segment, star2], loc="lower right", fontsize=8, framealpha=0.9)
    ax2.set_title(
        f"Figure 2 law: n = {p2.n}, m = {eq.m}, $\\lambda$ = {p2.lam:g}, $\\mu$ = "
        f"{p2.mu_common:g};\nthe run's equilibrium: {own.verdict}, spectral abscissa "
        f"{own.spectral_abscissa:.4g}",
        fontsize=9,
    )
    # Right: the Figure 4 law.
    mu4 = p4.mu_common
    ds4 = stability_map(("alpha", grid), ("alpha0", grid), n=p4.n, m=k, lam=p4.lam, mu=mu4)
    plot_stability_map(ds4, ax4)
    al4, a04 = float(p4.alpha[0]), p4.alpha0
    nums.add("fig4_n", p4.n, "right: n of the Figure 4 law")
    nums.add("fig4_m", k, "right: m = k of the manifold M_k the Figure 4 start lies on")
    nums.add("fig4_lam", p4.lam, "right: lambda")
    nums.add("fig4_mu", mu4, "right: mu")
    _record_map(nums, "fig4", ds4)
    nums.add("fig4_point", (al4, a04), "right: Figure 4's (alpha, alpha_0)")
    point = stability_margin(p4.lam, mu4, al4, a04, k, p4.n)
    nums.add("fig4_exists", bool(point.exists), "right: the equilibrium exists at Figure 4's point")
    d_k = invariance_margin(p4, k)
    nums.add("fig4_D_k", d_k, "right: D_k there (equation (83); = lambda a)")
    star4 = _mark(ax4, al4, a04, f"Figure 4 ($D_{k}$ = {d_k:.4g}: no equilibrium)", "fig4-point")
    extend_legend(ax4, [star4], loc="lower right", fontsize=8, framealpha=0.9)
    ax4.set_title(
        f"Figure 4 law: n = {p4.n}, m = k = {k}, $\\lambda$ = {p4.lam:g}, $\\mu$ = {mu4:g}; "
        "grey = $D_k \\leq 0$, $\\Delta$ invariant",
        fontsize=9,
    )
    fig.suptitle(
        "Stability of the leftmost circling equilibrium (Theorem 2, corrected) over "
        "($\\alpha$, $\\alpha_0$): blue stable, red unstable, grey no equilibrium",
        fontsize=10,
    )
    values, meanings = nums.freeze()
    return FigureResult(
        name="stability-map",
        label="",
        title="Where the circling equilibrium exists and is stable, over (alpha, alpha_0)",
        figure=fig,
        numbers=values,
        meanings=meanings,
        scenario=f"{display_source(left)}; {display_source(right)}",
        caption=(
            "Margin (largest real part of the 3n - 1 shape-space eigenvalues) of the leftmost "
            "circling equilibrium under A4, with the existence region of Theorem 1 (solid "
            "boundary) and the change of stability (dashed), for the laws of Figures 2 and 4."
        ),
    )
