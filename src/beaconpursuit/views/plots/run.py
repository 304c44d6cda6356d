"""Plots: one run (the agents' paths, the shape variables against time), phase portraits,
stability maps, paths and spectra, robot runs and robustness sweeps, ensembles (outcome maps
over two swept parameters, basin bars of one point).

Every ``plot_*`` function takes a result and an optional ``ax``/``axes``, draws, and returns
what it drew on. Without ``ax`` it builds a new :class:`matplotlib.figure.Figure` directly (not
through :mod:`matplotlib.pyplot`), so nothing is registered with pyplot's global figure
manager, no GUI backend is needed and nothing leaks between calls; pass axes from
``plt.subplots()`` to draw into an interactive session. Nothing here calls ``pyplot.show``.
"""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..._types import KAPPA, KAPPA_B, RHO, RHO_B, THETA, FloatArray
from ...atomic import atomic_path
from ...errors import InvalidParameterError, show_value

if TYPE_CHECKING:  # pragma: no cover
    from ...simulation.trajectory import Trajectory


__all__ = [
    "agent_colors_of",
    "beacon_colors",
    "beacon_layout",
    "plot_run",
    "plot_shape_variables",
    "plot_trajectories",
    "save_figure",
]

# Panels of plot_shape_variables: (column of the shape array, y label, is an angle).
_SHAPE_PANELS: tuple[tuple[int, str, bool], ...] = (
    (RHO, r"$\rho_i$", False),
    (RHO_B, r"$\rho_{ib}$", False),
    (KAPPA, r"$\kappa_i$ (rad)", True),
    (THETA, r"$\theta_i$ (rad)", True),
    (KAPPA_B, r"$\kappa_{ib}$ (rad)", True),
)
# With more agents a per-agent legend only clutters the plot.
_MAX_LEGEND_AGENTS = 10
_SAVE_FORMATS = frozenset({"png", "svg", "pdf"})


def _colors(n: int) -> FloatArray:
    from matplotlib import colormaps

    cmap = colormaps["viridis" if n > 10 else "tab10"]
    return cmap(np.linspace(0.0, 1.0, n) if n > 10 else np.arange(n) % 10)


def beacon_layout(traj: Trajectory) -> tuple[FloatArray, npt.NDArray[np.int64]]:
    """The beacons of a run: their path (T, K, 2) at ``traj.times`` and the beacon of each
    agent (n,), from ``traj.beacon_path`` and ``traj.beacon_of``.

    A trajectory that carries neither (built by hand from the paper's quantities) has the
    paper's one beacon at rest at ``traj.params.beacon``.
    """
    path = getattr(traj, "beacon_path", None)
    if path is None:
        at = np.asarray(traj.params.beacon, dtype=float)
        return np.broadcast_to(at, (traj.times.size, 1, 2)), np.zeros(traj.n, dtype=np.int64)
    of = getattr(traj, "beacon_of", None)
    of = np.zeros(traj.n, dtype=np.int64) if of is None else np.asarray(of, dtype=np.int64)
    return np.asarray(path, dtype=float).reshape(traj.times.size, -1, 2), of


def beacon_colors(k: int) -> FloatArray:
    """The colour of each of k beacons: crimson for the paper's one beacon; with several,
    one tab10 colour each, which their agents share."""
    from matplotlib import colormaps
    from matplotlib.colors import to_rgba

    if k == 1:
        return np.array([to_rgba("crimson")])
    return colormaps["tab10"](np.arange(k) % 10)


def agent_colors_of(traj: Trajectory) -> FloatArray:
    """The colour of each agent (n, 4): one per agent with one beacon (tab10, viridis beyond
    ten agents), and with several beacons the colour of the agent's beacon."""
    path, of = beacon_layout(traj)
    if path.shape[1] == 1:
        return _colors(traj.n)
    return beacon_colors(path.shape[1])[of]


def _moves(path: FloatArray) -> bool:
    """Whether a beacon's path (T, 2) leaves its first point."""
    return bool(np.any(path != path[:1]))


def _draw_beacons(ax: Axes, traj: Trajectory) -> None:
    """Each beacon's path (a dashed line, gid ``beacon-path-k``) when it moves, and its
    position at the end (a star, gid ``beacon-k``), in its colour."""
    path, _ = beacon_layout(traj)
    k = path.shape[1]
    colors = beacon_colors(k)
    for b in range(k):
        name = "beacon" if k == 1 else f"beacon {b + 1}"
        if _moves(path[:, b]):
            ax.plot(path[:, b, 0], path[:, b, 1], ls="--", lw=1.2, color=colors[b], zorder=2,
                    gid=f"beacon-path-{b}", label=f"{name}'s path")  # fmt: skip
        edge = colors[b] if k == 1 else "black"
        ax.plot([path[-1, b, 0]], [path[-1, b, 1]], marker="*", ms=14, color=colors[b],
                mec=edge, ls="none", label=name, zorder=4, gid=f"beacon-{b}")  # fmt: skip


def _break_wraps(values: FloatArray) -> FloatArray:
    """Insert NaN where a wrapped angle jumps by more than pi, so lines do not cross the plot."""
    out = np.array(values, dtype=float)
    jump = np.abs(np.diff(out, axis=0)) > np.pi
    out[1:][jump] = np.nan
    return out


def plot_trajectories(traj: Trajectory, ax: Axes | None = None) -> Axes:
    """Draw the path of every agent in the plane, with start/end markers and the beacons.

    A moving beacon's path is a dashed line (gid ``"beacon-path-k"``), and every beacon is
    a star where it is at the end (gid ``"beacon-k"``); with several beacons each agent
    (gid ``"agent-i"``) takes the colour of its beacon.

    Parameters
    ----------
    traj : Trajectory
        The run; ``traj.states`` has shape (T, n, 3).
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure is made if omitted.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on (``ax.figure`` is its figure). The aspect ratio is equal, so circles
        look round. A run that stopped on a collision has the colliding agents' last positions
        ringed (the line with gid ``"collision"``, in the legend) and a note of who collided
        and when.

    Examples
    --------
    >>> import beaconpursuit as bp
    >>> from beaconpursuit.simulation.trajectory import Trajectory
    >>> p = bp.PursuitParams.from_common(2, lam=0.5, mu=1.0, alpha0=0.0, alpha=0.0)
    >>> s = np.array([[[1.0, 0.0, 1.5708], [-1.0, 0.0, -1.5708]]] * 2)
    >>> ax = plot_trajectories(Trajectory(np.array([0.0, 1.0]), s, p, "success"))
    >>> ax.get_aspect()
    1.0
    """
    if ax is None:
        ax = Figure(figsize=(5.5, 5.0), layout="constrained").add_subplot()
    states = traj.states
    colors = agent_colors_of(traj)
    _, of = beacon_layout(traj)
    groups = len(set(of.tolist())) > 1
    for i in range(traj.n):
        label = f"agent {i + 1}" if traj.n <= _MAX_LEGEND_AGENTS else None
        if groups:  # one legend entry per beacon's group
            label = f"agents of beacon {of[i] + 1}" if i == np.flatnonzero(of == of[i])[0] else None
        ax.plot(states[:, i, 0], states[:, i, 1], color=colors[i], lw=1.0, label=label,
                gid=f"agent-{i}")  # fmt: skip
    ax.scatter(states[0, :, 0], states[0, :, 1], s=18, facecolors="none", edgecolors=colors)
    ax.scatter(states[-1, :, 0], states[-1, :, 1], s=24, color=colors, zorder=3)
    ends = states[-1]
    ax.quiver(
        ends[:, 0],
        ends[:, 1],
        np.cos(ends[:, 2]),
        np.sin(ends[:, 2]),
        color=colors,
        angles="xy",
        scale=25,
        width=0.004,
        zorder=3,
    )
    _draw_beacons(ax, traj)
    _mark_collision(ax, traj)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(f"{traj.n} agents, t = {traj.times[0]:g} to {traj.t_final:g} ({traj.status})")
    ax.legend(loc="upper right", fontsize="x-small", ncols=2, framealpha=0.8)
    return ax


def _collision(traj: Trajectory) -> tuple[float, tuple[int, ...]] | None:
    """The stop time of a run that stopped on a collision and the agents involved (no beacon);
    None for any other run."""
    if traj.status != "collision":
        return None
    info = traj.collision
    if info is None:  # a collision status without its record: the time, but nobody to mark
        return traj.t_final, ()
    return float(info.time), tuple(int(i) for i in info.agents if i >= 0)


def _mark_collision(ax: Axes, traj: Trajectory) -> None:
    """Ring the colliding agents' last positions (the agent and the beacon for a beacon
    collision) and say who collided when, on a run that stopped on a collision."""
    hit = _collision(traj)
    if hit is None:
        return
    time, agents = hit
    info = traj.collision
    last = traj.states[-1]
    points = [last[i, :2] for i in agents]
    if info is not None and -1 in info.agents:
        path, of = beacon_layout(traj)  # the beacon of the agent that hit it, at the end
        points.append(path[-1, of[info.agents[0]]])
    if info is None:
        who = "collision"
    elif info.agents[1] == -1:
        who = f"agent {info.agents[0]} hit the beacon"
    else:
        who = f"agents {info.agents[0]} and {info.agents[1]} collided"
    text = f"{who} at t = {time:.4g}"
    if not points:
        ax.text(0.02, 0.02, text, transform=ax.transAxes, fontsize="small", color="crimson",
                gid="collision-note")  # fmt: skip
        return
    xy = np.array(points)
    ax.plot(xy[:, 0], xy[:, 1], "o", ms=13, mfc="none", mec="crimson", mew=2.0, ls="none",
            zorder=5, gid="collision", label="collision")  # fmt: skip
    # The note goes from the point towards the middle of the drawing, so it stays inside it.
    where = xy.mean(axis=0)
    (x0, y0), (x1, y1) = ax.dataLim.get_points()
    right = where[0] > 0.5 * (x0 + x1)
    above = where[1] > 0.5 * (y0 + y1)
    ax.annotate(text, tuple(where), xytext=(-12 if right else 12, -16 if above else 16),
                textcoords="offset points", ha="right" if right else "left",
                va="top" if above else "bottom",
                fontsize="small", color="crimson", zorder=6, gid="collision-note",
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "crimson", "alpha": 0.9},
                arrowprops={"arrowstyle": "-", "color": "crimson", "lw": 1.0})  # fmt: skip


def plot_shape_variables(traj: Trajectory, axes: Sequence[Axes] | None = None) -> list[Axes]:
    """Draw rho_i, rho_ib, kappa_i, theta_i and kappa_ib against time, one panel each.

    Parameters
    ----------
    traj : Trajectory
        The run; its shape variables (`Scalar_Shape_DEFN`) have shape (T, n, 5).
    axes : sequence of 5 matplotlib.axes.Axes, optional
        Where to draw, in the order (rho, rho_b, kappa, theta, kappa_b); a new figure with five
        stacked panels sharing the time axis is made if omitted.

    Returns
    -------
    list of matplotlib.axes.Axes
        The five panels. Angles are wrapped to [-pi, pi); the line breaks at each wrap. On a
        run that stopped on a collision a dashed line (gid ``"collision-time"``) marks the
        time in every panel.

    Raises
    ------
    InvalidParameterError
        If ``axes`` does not hold exactly five axes.
    """
    if axes is None:
        fig = Figure(figsize=(6.5, 8.0), layout="constrained")
        axes = list(fig.subplots(len(_SHAPE_PANELS), 1, sharex=True))
    axes = list(axes)
    if len(axes) != len(_SHAPE_PANELS):
        raise InvalidParameterError(
            f"`axes` must hold {len(_SHAPE_PANELS)} axes (rho, rho_b, kappa, theta, kappa_b), "
            f"got {len(axes)}"
        )
    shape = traj.shape_variables()
    t = traj.times
    colors = agent_colors_of(traj)
    for ax, (column, label, is_angle) in zip(axes, _SHAPE_PANELS, strict=True):
        values = shape[:, :, column]
        if is_angle:
            values = _break_wraps(values)
            ax.set_ylim(-np.pi * 1.05, np.pi * 1.05)
            ax.set_yticks([-np.pi, -np.pi / 2, 0.0, np.pi / 2, np.pi])
            ax.set_yticklabels([r"$-\pi$", r"$-\pi/2$", "0", r"$\pi/2$", r"$\pi$"])
        for i in range(traj.n):
            ax.plot(t, values[:, i], color=colors[i], lw=0.9)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    hit = _collision(traj)
    if hit is not None:
        for ax in axes:
            ax.axvline(hit[0], color="crimson", ls="--", lw=1.0, gid="collision-time")
        # Above the top panel, clear of the lines (the right-hand title may hold other notes).
        axes[0].set_title(f"dashed: collision at t = {hit[0]:.4g}", loc="left",
                          fontsize="small", color="crimson")  # fmt: skip
    axes[-1].set_xlabel("time")
    return axes


def plot_run(traj: Trajectory) -> Figure:
    """One figure with the paths (left) and the shape variables against time (right).

    Parameters
    ----------
    traj : Trajectory
        The run.

    Returns
    -------
    matplotlib.figure.Figure
        A figure not registered with pyplot; save it with :func:`save_figure`.
    """
    fig = Figure(figsize=(12.0, 7.5), layout="constrained")
    left, right = fig.subfigures(1, 2, width_ratios=[1.1, 1.0])
    plot_trajectories(traj, left.add_subplot())
    plot_shape_variables(traj, list(right.subplots(len(_SHAPE_PANELS), 1, sharex=True)))
    name = traj.attrs.get("scenario_name")
    if name:
        fig.suptitle(str(name))
    return fig


def save_figure(fig: Figure, path: str | PathLike[str], *, dpi: int = 120, **kwargs: Any) -> Path:
    """Write a figure to PNG, SVG or PDF (chosen by the file suffix); returns the path.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : path-like
        Where to write; the suffix (``.png``, ``.svg``, ``.pdf``) picks the format. Missing
        parent folders are created; an existing file is replaced atomically: a failed or
        interrupted write leaves it as it was.
    dpi : int
        Resolution of raster output.
    **kwargs
        Passed on to :meth:`matplotlib.figure.Figure.savefig`.

    Raises
    ------
    InvalidParameterError
        If the suffix is not one of the supported formats.
    """
    out = Path(path)
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in _SAVE_FORMATS:
        raise InvalidParameterError(
            f"`path` must end in one of {', '.join('.' + f for f in sorted(_SAVE_FORMATS))}, "
            f"got {show_value(str(out))}"
        )
    import matplotlib

    # Fixed metadata and SVG ids keep the files reproducible (no creation date in PNG/SVG/PDF,
    # no random salt in the SVG element ids).
    metadata = {"png": {"Software": None}, "svg": {"Date": None}, "pdf": {"CreationDate": None}}
    with atomic_path(out) as part, matplotlib.rc_context({"svg.hashsalt": "beaconpursuit"}):
        fig.savefig(part, format=fmt, dpi=dpi, metadata=metadata[fmt], **kwargs)
    return out
