"""Plots of robot runs and robustness sweeps (:mod:`beaconpursuit.robots`).

:func:`plot_robustness` draws a :class:`~beaconpursuit.robots.RobustnessResult`: the radius
error and the spacing error against the disturbance level, failed runs marked;
:func:`plot_robot_run` draws the paths of a :class:`~beaconpursuit.robots.RobotRun` with the
beacon's track. Both take ``ax=None`` and return what they drew on.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ...errors import InvalidParameterError

if TYPE_CHECKING:  # pragma: no cover
    from ...robots import RobotRun, RobustnessResult

__all__ = ["plot_robot_run", "plot_robustness"]

# The axis names; the unit comes from the sweep (``RobustnessResult.unit``), once.
_LABELS = {
    "noise": "bearing noise std",
    "delay": "sensing delay",
    "period": "sample period",
    "speed_spread": "speed spread",
    "beacon_speed": "beacon speed",
    "beacon_jump": "beacon jump distance",
}


def plot_robustness(result: RobustnessResult, axes: Sequence[Axes] | None = None) -> list[Axes]:
    """Radius error and spacing error against the disturbance level, one panel each.

    Parameters
    ----------
    result : RobustnessResult
    axes : two matplotlib Axes, optional
        Where to draw; a new figure with two panels if omitted.

    Returns
    -------
    list of Axes
        [radius panel, spacing panel]. Levels whose run failed (collision) are marked with a
        cross on the axis; the dotted line is the settling tolerance.

    Examples
    --------
    >>> import beaconpursuit as bp
    >>> from beaconpursuit.robots import robustness_sweep
    >>> s = bp.parse_scenario('''
    ... [params]
    ... n = 3
    ... lam = 0.5
    ... mu = 1.0
    ... alpha = "pi/6"
    ... alpha0 = "pi/2"
    ... [initial]
    ... kind = "ring"
    ... radius = 1.2
    ... [time]
    ... t_end = 20.0
    ... [integrator]
    ... dt = 0.05
    ... ''')
    >>> ax = plot_robustness(robustness_sweep(s, "noise", [0.0, 0.01], seed=1))
    >>> len(ax)
    2
    """
    if axes is None:
        fig = Figure(figsize=(9.0, 3.6), layout="constrained")
        axes = list(fig.subplots(1, 2))
    axes = list(axes)
    if len(axes) != 2:
        raise InvalidParameterError(f"`axes` must be two Axes, got {len(axes)}")
    x = result.levels
    failed = np.array([s != "ok" for s in result.status])
    name = _LABELS.get(result.disturbance, result.disturbance)
    xlabel = f"{name} ({result.unit})" if result.unit else name
    tol = float(result.settings.get("tolerance", np.nan))
    ra, sa = axes
    ra.plot(x, 100 * result.radius_error, "o-", label="RMS over the window")
    ra.plot(x, 100 * result.max_radius_error, "s--", ms=4, label="largest")
    if np.isfinite(tol):
        ra.axhline(100 * tol, color="0.5", ls=":", lw=1, label=f"tolerance {100 * tol:g}%")
    sa.plot(x, result.spacing_error, "o-", color="tab:green", label="RMS spacing error")
    for ax in axes:
        if failed.any():
            ax.plot(x[failed], np.zeros(failed.sum()), "x", color="crimson", ms=9,
                    label="run failed", clip_on=False)  # fmt: skip
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize="x-small")
    ra.set_ylabel(f"radius error (% of R = {result.reference_radius:.3g})")
    sa.set_ylabel("spacing error (rad)")
    ra.set_title(f"{result.settings.get('scenario', '')}: {result.disturbance}", fontsize="small")
    return axes


def plot_robot_run(run: RobotRun, ax: Axes | None = None) -> Axes:
    """The robots' paths in the plane, the beacon's track and the final poses.

    Returns
    -------
    Axes
        Equal aspect ratio.
    """
    if ax is None:
        ax = Figure(figsize=(5.5, 5.0), layout="constrained").add_subplot()
    p = run.poses
    for i in range(run.n):
        ax.plot(p[:, i, 0], p[:, i, 1], lw=0.9, label=f"robot {i}" if run.n <= 10 else None)
    ax.quiver(p[-1, :, 0], p[-1, :, 1], np.cos(p[-1, :, 2]), np.sin(p[-1, :, 2]),
              angles="xy", scale=25, width=0.004, zorder=3)  # fmt: skip
    b = run.beacon
    ax.plot(b[:, 0], b[:, 1], color="crimson", lw=1.5, ls="--", label="beacon track")
    ax.plot(b[-1:, 0], b[-1:, 1], marker="*", ms=14, color="crimson", ls="none", zorder=4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(
        f"{run.n} robots, period {run.period:g}, t = 0 to {run.t_final:g} ({run.status})",
        fontsize="small",
    )
    ax.legend(loc="upper right", fontsize="x-small", ncols=2, framealpha=0.8)
    return ax
