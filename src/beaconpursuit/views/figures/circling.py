r"""Figure `fig:circling` (Figure 2) rebuilt: ten agents converge to a circling equilibrium.

Private: the builders are registered in :mod:`beaconpursuit.views.figures` as ``circling`` and
``shape-variables``. Theorem `prop:existenceProp` beside the simulation: the equilibrium the run
reaches is read off its final state (:func:`~beaconpursuit.theory.equilibria.identify_equilibrium`)
and looked up by name in :func:`~beaconpursuit.theory.equilibria.find_equilibria`, whose radius
rho_b (`eqn:equilibriumValuesFromTheorem`) is what is drawn.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from ..._types import KAPPA, KAPPA_B, RHO, RHO_B, THETA, FloatArray, wrap_angle
from ...errors import InvalidParameterError
from .result import FigureResult, NumberTable
from .scenarios import check_run, display_source, resolve_scenario

if TYPE_CHECKING:  # pragma: no cover
    from ...simulation.trajectory import Trajectory
    from ...theory.equilibria import Equilibrium, EquilibriumMatch

__all__ = [
    "SETTLE_TOL",
    "CirclingPrediction",
    "agent_colors",
    "circling_figure",
    "circling_prediction",
    "shape_variables_figure",
]

#: A run has settled on its orbit once every |rho_ib - rho_b| stays below this (length units).
SETTLE_TOL = 1e-6
#: Shape-space distance (identify_equilibrium) below which the run counts as on the equilibrium.
MATCH_TOL = 1e-6
# Fraction of the run, at its end, over which the simulated angular speed is fitted.
_RATE_WINDOW = 0.1

_CAPTION_FIG2 = (
    "Figure 2 of the paper: a collective of 10 agents with alpha_1 = alpha_2 = "
    "alpha_3 = pi/6, alpha_4 = alpha_5 = alpha_6 = pi/7, alpha_7 = ... = alpha_10 = pi/8, "
    "alpha_0 = pi/4, mu = 1 and lambda = 0.5 converges to a circling equilibrium about the "
    "beacon; the dashed circle is the orbit Theorem 1 predicts for the equilibrium reached."
)


def agent_colors(n: int) -> Any:
    """One colour per agent: tab10 up to ten agents, viridis beyond (as the run plots)."""
    from matplotlib import colormaps

    if n > 10:
        return colormaps["viridis"](np.linspace(0.0, 1.0, n))
    return colormaps["tab10"](np.arange(n) % 10)


@dataclasses.dataclass(frozen=True, eq=False)
class CirclingPrediction:
    """Theorem 1 beside one run: the equilibrium reached and how closely the run sits on it.

    Attributes
    ----------
    match : EquilibriumMatch
        :func:`identify_equilibrium` of the final state.
    equilibrium : Equilibrium or None
        The same equilibrium as listed by :func:`find_equilibria` (None if there is none).
    branch : str
        The branch searched ("leftmost" or "all").
    radius_error : ndarray, shape (T,)
        max_i |rho_ib(t) - rho_b| per frame (NaN without an equilibrium).
    settle_time : float
        First time after which radius_error stays below :data:`SETTLE_TOL` (NaN if never).
    simulated_angular_speed : float
        Slope of agent 0's unwrapped polar angle about the beacon over the last tenth of the run.
    """

    match: EquilibriumMatch
    equilibrium: Equilibrium | None
    branch: str
    radius_error: FloatArray
    settle_time: float
    simulated_angular_speed: float

    @property
    def reached(self) -> bool:
        """The final state is within MATCH_TOL of the equilibrium."""
        return bool(self.match.matched)


def _polar_rate(traj: Trajectory) -> float:
    T = traj.times.size
    start = min(int(T * (1.0 - _RATE_WINDOW)), T - 2)
    if start < 0:
        return math.nan
    d = traj.states[start:, 0, :2] - traj.params.beacon
    angle = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    slope = np.polyfit(traj.times[start:], angle, 1)[0]
    return float(slope)


def circling_prediction(traj: Trajectory) -> CirclingPrediction:
    """Which circling equilibrium a run reaches (Theorem 1) and how it gets there.

    Raises
    ------
    InvalidParameterError
        If the run's parameters break A1-A3 (Theorem 1 does not apply).
    """
    from ...theory.equilibria import MAX_FULL_ENUMERATION_N, find_equilibria, identify_equilibrium

    params = traj.params
    if not params.satisfies_a1_a3():
        raise InvalidParameterError(
            "Theorem 1 needs A1-A3 (common speed, gains and alpha_0); "
            "the run's parameters break them"
        )
    match = identify_equilibrium(traj.final_state, params, tol=MATCH_TOL)
    listed = None
    branch = "leftmost"
    if match.equilibrium is not None:
        key = match.equilibrium.key
        if any(s < 0 for s in key[1]):
            branch = "all"
        limit = None if branch == "leftmost" or params.n <= MAX_FULL_ENUMERATION_N else 10_000
        found = find_equilibria(params, branch=branch, limit=limit)
        listed = next((eq for eq in found if eq.key == key), None)
    if listed is None:
        error = np.full(traj.times.size, math.nan)
        settle = math.nan
    else:
        error = np.max(np.abs(traj.beacon_distances() - listed.rho_b), axis=1)
        above = np.flatnonzero(error >= SETTLE_TOL)
        if above.size == 0:
            settle = float(traj.times[0])
        elif above[-1] + 1 < traj.times.size:
            settle = float(traj.times[above[-1] + 1])
        else:
            settle = math.nan
    error.setflags(write=False)
    return CirclingPrediction(match, listed, branch, error, settle, _polar_rate(traj))


def _pi_fraction(x: float) -> str:
    """An angle as a multiple of pi when it is a simple one (pi/6, 7pi/12), else decimals."""
    for den in (1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 12):
        num = x * den / math.pi
        if abs(num - round(num)) < 1e-9 and round(num) != 0:
            k = round(num)
            head = {1: "", -1: "-"}.get(k, str(k))
            return f"{head}pi" + ("" if den == 1 else f"/{den}")
    return f"{x:.6g}"


def _record_law(nums: NumberTable, traj: Trajectory) -> None:
    p = traj.params
    nums.add("n", p.n, "number of agents")
    nums.add("lam", p.lam, "lambda, weight of the beacon term in equation (5)")
    nums.add("mu", p.mu_common, "mu = mu_i = mu_i^b (A2)")
    nums.add("alpha0", p.alpha0, "alpha_0, bearing offset to the beacon (rad, A3)")
    nums.add(
        "alpha", tuple(float(a) for a in p.alpha), "alpha_i, bearing offsets to agent i+1 (rad)"
    )
    nums.add("t_end", traj.t_final, "end of the run")
    seed = traj.attrs.get("seed")
    if seed is not None:
        nums.add("seed", int(seed), "seed of the random initial condition")


def circling_figure(*, scenario: Any = None, trajectory: Trajectory | None = None) -> FigureResult:
    """Figure `fig:circling`: the paths with the beacon and Theorem 1's orbit, and rho_ib(t).

    Top: every agent's path, the beacon and the circle of radius rho_b about it of the
    equilibrium the run reaches (dashed). Bottom left: the distances rho_ib(t) to the beacon
    with rho_b; bottom right: max_i abs(rho_ib - rho_b) on a log scale, with the settling time.

    Parameters
    ----------
    scenario : Scenario, path or shipped name, optional
        Default: the shipped ``circling`` scenario (``examples/circling.toml``).
    trajectory : Trajectory, optional
        A run of that scenario (to share one run between figures); simulated if omitted.

    Returns
    -------
    FigureResult
        ``numbers["predicted_radius"]`` is rho_b of the :func:`find_equilibria` entry drawn.
    """
    from ..plots import plot_trajectories

    scen = resolve_scenario(scenario, "circling")
    traj = check_run(trajectory, scen)
    pred = circling_prediction(traj)
    eq = pred.equilibrium
    nums = NumberTable()
    _record_law(nums, traj)
    nums.add("reached", pred.reached, f"the final state is within {MATCH_TOL:g} of the equilibrium")
    nums.add("shape_distance", pred.match.distance, "shape-space distance of the final state to it")

    fig = Figure(figsize=(8.0, 10.0), layout="constrained")
    grid = fig.add_gridspec(2, 2, height_ratios=[1.55, 1.0])
    ax = fig.add_subplot(grid[0, :])
    plot_trajectories(traj, ax)
    beacon = traj.params.beacon
    dist = traj.beacon_distances()
    colors = agent_colors(traj.n)
    ax_d = fig.add_subplot(grid[1, 0])
    for i in range(traj.n):
        ax_d.plot(traj.times, dist[:, i], color=colors[i], lw=0.9)
    ax_e = fig.add_subplot(grid[1, 1])
    if eq is not None:
        nums.add("equilibrium", eq.label, "(direction, sigma, m) of Theorem 1 reached by the run")
        nums.add("direction", eq.direction, "+1 counter-clockwise, -1 clockwise")
        nums.add("m", eq.m, "m of equation (29), sum kappa_i = m pi")
        nums.add("alpha_star", eq.alpha_star, "alpha* of equation (25) (rad)")
        rho_b = nums.add("predicted_radius", eq.rho_b, "rho_b of Theorem 1 (find_equilibria)")
        nums.add("predicted_rho", tuple(float(r) for r in eq.rho), "rho_i of Theorem 1")
        nums.add("predicted_angular_speed", eq.angular_speed, "direction nu / rho_b (rad/time)")
        final = dist[-1]
        nums.add("simulated_radius", float(final.mean()), "mean rho_ib at t_end")
        nums.add("radius_error", float(pred.radius_error[-1]), "max_i |rho_ib - rho_b| at t_end")
        nums.add(
            "settle_time", pred.settle_time, f"from then on max_i |rho_ib - rho_b| < {SETTLE_TOL:g}"
        )
        nums.add(
            "simulated_angular_speed",
            pred.simulated_angular_speed,
            "fitted rate of agent 0's polar angle about the beacon, last tenth of the run",
        )
        state = "reached" if pred.reached else "nearest, not reached"
        ax.add_patch(
            Circle(
                tuple(beacon), rho_b, fill=False, ls="--", lw=1.5, color="black", zorder=5,
                label=rf"Theorem 1 orbit $\rho_b$ = {rho_b:.6g} ({state})", gid="theorem1-orbit",
            )
        )  # fmt: skip
        # Under the paths, not on them: inside, it hid a quarter of the orbit.
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncols=6,
                  fontsize="x-small", framealpha=0.85)  # fmt: skip
        ax_d.axhline(rho_b, color="black", ls="--", lw=1.2, gid="theorem1-radius",
                     label=rf"Theorem 1 $\rho_b$ = {rho_b:.6g}")  # fmt: skip
        ax_d.legend(loc="upper right", fontsize="small")
        positive = np.where(pred.radius_error > 0, pred.radius_error, np.nan)
        ax_e.semilogy(traj.times, positive, color="tab:blue", lw=1.0,
                      label=r"max$_i\,|\rho_{ib} - \rho_b|$")  # fmt: skip
        ax_e.axhline(SETTLE_TOL, color="0.4", ls=":", lw=1.0, label=f"{SETTLE_TOL:g}")
        if math.isfinite(pred.settle_time):
            ax_e.axvline(pred.settle_time, color="tab:red", ls="--", lw=1.0,
                         label=f"settled at t = {pred.settle_time:.4g}")  # fmt: skip
        ax_e.legend(loc="upper right", fontsize="small")
        ax.set_title(
            f"{eq.label}: predicted $\\rho_b$ = {rho_b:.9g}, simulated {final.mean():.9g}",
            fontsize=9,
        )
    else:
        nums.add("equilibrium", "none", "no circling equilibrium near the final state")
        ax_e.text(0.5, 0.5, pred.match.reason or "no equilibrium", ha="center", va="center",
                  wrap=True, transform=ax_e.transAxes, fontsize=8)  # fmt: skip
    ax_d.set_xlabel("time")
    ax_d.set_ylabel(r"distance to the beacon $\rho_{ib}$")
    ax_d.grid(True, alpha=0.3)
    ax_e.set_xlabel("time")
    ax_e.set_ylabel(r"max$_i\,|\rho_{ib} - \rho_b|$")
    ax_e.grid(True, alpha=0.3, which="both")
    p = traj.params
    # In the agents' order (a set's order changes with the string hash seed, run to run).
    alphas = ", ".join(dict.fromkeys(_pi_fraction(float(a)) for a in p.alpha))
    fig.suptitle(
        f"Figure 2: n = {p.n}, $\\alpha_i$ in {{{alphas}}}, $\\alpha_0$ = "
        f"{_pi_fraction(p.alpha0)}, $\\mu$ = {p.mu_common:g}, $\\lambda$ = {p.lam:g}",
        fontsize=10,
    )
    values, meanings = nums.freeze()
    return FigureResult(
        name="circling",
        label="fig:circling",
        title="Figure 2: the agents converge to the circling equilibrium of Theorem 1",
        figure=fig,
        numbers=values,
        meanings=meanings,
        scenario=display_source(scen),
        caption=_CAPTION_FIG2,
    )


# (shape column, key, panel, is an angle)
_PANELS = (
    (RHO, "rho", 0, False),
    (RHO_B, "rho_b", 1, False),
    (KAPPA, "kappa", 2, True),
    (THETA, "theta", 3, True),
    (KAPPA_B, "kappa_b", 4, True),
)


def _distinct(values: FloatArray, scale: float) -> tuple[float, ...]:
    out: list[float] = []
    for v in np.sort(np.asarray(values, dtype=float)):
        if not out or abs(v - out[-1]) > 1e-9 * scale:
            out.append(float(v))
    return tuple(out)


def shape_variables_figure(
    *, scenario: Any = None, trajectory: Trajectory | None = None
) -> FigureResult:
    """The shape variables of the Figure 2 run against time, with Theorem 1's values.

    Five panels, rho_i, rho_ib, kappa_i, theta_i, kappa_ib (`Scalar_Shape_DEFN`), as drawn by
    :func:`~beaconpursuit.views.plots.plot_shape_variables`, and dashed lines at the distinct
    equilibrium values of `eqn:equilibriumValuesFromTheorem` (theta_{i+1} = pi - kappa_i,
    kappa_ib = direction pi/2).

    Parameters
    ----------
    scenario, trajectory
        As for :func:`circling_figure`.

    Returns
    -------
    FigureResult
    """
    from ..plots import plot_shape_variables

    scen = resolve_scenario(scenario, "circling")
    traj = check_run(trajectory, scen)
    pred = circling_prediction(traj)
    eq = pred.equilibrium
    nums = NumberTable()
    _record_law(nums, traj)
    fig = Figure(figsize=(7.5, 9.0), layout="constrained")
    axes = plot_shape_variables(traj, list(fig.subplots(5, 1, sharex=True)))
    if eq is None:
        nums.add("equilibrium", "none", "no circling equilibrium near the final state")
    else:
        nums.add("equilibrium", eq.label, "(direction, sigma, m) of Theorem 1 reached by the run")
        final = traj.shape_variables()[-1]
        for column, key, panel, is_angle in _PANELS:
            target = eq.shape[:, column]
            levels = _distinct(target, 1.0 if is_angle else eq.rho_b)
            nums.add(f"{key}_equilibrium", levels, f"distinct values of {key} at the equilibrium")
            diff = final[:, column] - target
            if is_angle:
                diff = wrap_angle(diff)
            nums.add(f"{key}_error", float(np.max(np.abs(diff))),
                     f"max_i |{key}(t_end) - equilibrium value|")  # fmt: skip
            for v in levels:
                axes[panel].axhline(v, color="black", ls="--", lw=1.0, zorder=4,
                                    gid=f"equilibrium-{key}")  # fmt: skip
            text = ", ".join(f"{v:.5g}" for v in levels)
            axes[panel].set_title(f"Theorem 1: {text}", fontsize=8, loc="right")
    fig.suptitle(
        "Shape variables of the Figure 2 run; dashed: the equilibrium values of Theorem 1"
        + ("" if eq is None else f" ({eq.label})"),
        fontsize=10,
        wrap=True,  # the equilibrium's label makes it wider than the figure
    )
    values, meanings = nums.freeze()
    return FigureResult(
        name="shape-variables",
        label="",
        title="The shape variables of the Figure 2 run converge to Theorem 1's values",
        figure=fig,
        numbers=values,
        meanings=meanings,
        scenario=display_source(scen),
        caption=(
            "Scalar shape variables (equation (2)) of the Figure 2 run against time, "
            "with the values of equation (26) at the equilibrium reached."
        ),
    )
