"""Plots of ensembles: an outcome map over two swept parameters, basin bars of one point.

:func:`plot_outcome_map` draws a sweep's dataset (:func:`~beaconpursuit.ensembles.
run_sweep`, :func:`~beaconpursuit.ensembles.read_sweep`) over two of its grid
parameters: the most frequent basin per point (colour) with its fraction (shade), or the
fraction of one chosen basin. :func:`plot_basins` draws the basin fractions of one point with
their Wilson intervals, from a :class:`~beaconpursuit.ensembles.BasinResult` or a
dataset. Both take ``ax=None`` (a new :class:`matplotlib.figure.Figure`, never pyplot) and
return the axes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib import patheffects
from matplotlib.axes import Axes
from matplotlib.colors import LinearSegmentedColormap, ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ...checks import choice
from ...errors import InvalidParameterError, show_value

__all__ = ["plot_basins", "plot_outcome_map"]

_LABELS = {
    "alpha": r"$\alpha$ (rad)",
    "alpha0": r"$\alpha_0$ (rad)",
    "lam": r"$\lambda$",
    "mu": r"$\mu$",
    "mu_b": r"$\mu^b$",
    "speed": r"$\nu$",
}
# Outcomes that are not an equilibrium keep one colour everywhere; equilibria take tab10.
_OUTCOME_COLORS = {
    "circling": "tab:cyan",
    "spiral_out": "tab:red",
    "spiral_in": "tab:pink",
    "periodic": "tab:purple",
    "collision": "black",
    "failed": "0.45",
    "not_settled": "0.75",
}
_EQUILIBRIUM_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:olive", "tab:brown", "gold")


def _short(label: str) -> str:
    """A basin name that fits under a bar: sigma by runs, ``ccw m=2 sigma=+×8,-×2`` (eight
    plus signs, then two minus signs; "+10" would read as a number)."""
    if " sigma=(" not in label or label.count(",") < 4:
        return label
    head, rest = label.split(" sigma=(", 1)
    signs, m = rest.split(") ", 1)
    runs: list[list[Any]] = []
    for s in signs.split(","):
        if runs and runs[-1][0] == s:
            runs[-1][1] += 1
        else:
            runs.append([s, 1])
    return f"{head} {m} sigma=" + ",".join(f"{s}\u00d7{k}" for s, k in runs)


def _new_axes(size: tuple[float, float]) -> Axes:
    return Figure(figsize=size, layout="constrained").add_subplot()


def _colors(basins: list[str]) -> list[Any]:
    out, k = [], 0
    for b in basins:
        if b in _OUTCOME_COLORS:
            out.append(_OUTCOME_COLORS[b])
        else:
            out.append(_EQUILIBRIUM_COLORS[k % len(_EQUILIBRIUM_COLORS)])
            k += 1
    return out


def _edges(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def _check_dataset(dataset: Any) -> None:
    if not hasattr(dataset, "data_vars") or "basin_fraction" not in dataset:
        raise InvalidParameterError(
            f"`dataset` must be a sweep's dataset (run_sweep(...).dataset or read_sweep), got "
            f"{type(dataset).__name__}"
        )


def plot_outcome_map(
    dataset: Any,
    x: str | None = None,
    y: str | None = None,
    *,
    basin: str | None = None,
    select: Mapping[str, Any] | None = None,
    ax: Axes | None = None,
) -> Axes:
    """Draw a sweep over two grid parameters: which basin wins where, or one basin's fraction.

    Parameters
    ----------
    dataset : xarray.Dataset
        A sweep's dataset with at least two grid dimensions besides ``replicate`` and ``basin``.
    x, y : str, optional
        The parameters on the axes (default: the first two grid dimensions).
    basin : str, optional
        Draw this basin's fraction (0..1, a colour bar) instead of the most frequent basin
        (a colour per basin, shaded by its fraction, with a legend).
    select : Mapping, optional
        Values of the other grid dimensions (``{"mu": 1.0}``), passed to ``Dataset.sel``.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
    """
    _check_dataset(dataset)
    ds = dataset.sel(**dict(select)) if select else dataset
    dims = [d for d in ds["basin_fraction"].dims if d != "basin"]
    if x is None or y is None:
        if len(dims) < 2:
            raise InvalidParameterError(
                f"`dataset` must vary two grid parameters for a map, got dims {dims}"
            )
        x, y = (x or dims[0]), (y or next(d for d in dims if d != (x or dims[0])))
    for name in (x, y):
        if name not in dims:
            raise InvalidParameterError(
                f"`x`/`y` must be grid dimensions {dims}, got {show_value(name)}"
            )
    if set(dims) != {x, y}:
        extra = sorted(set(dims) - {x, y})
        raise InvalidParameterError(f"`select` must fix the other grid dimensions {extra}")
    frac = ds["basin_fraction"].transpose(y, x, "basin")
    xs, ys = ds[x].to_numpy(), ds[y].to_numpy()
    basins = [str(b) for b in ds["basin"].to_numpy()]
    if ax is None:
        ax = _new_axes((6.8, 5.0))
    if basin is not None:
        choice("basin", basin, basins)
        values = frac.sel(basin=basin).to_numpy()
        mesh = ax.pcolormesh(
            _edges(xs),
            _edges(ys),
            np.ma.masked_invalid(values),
            vmin=0.0,
            vmax=1.0,
            cmap="viridis",
            shading="flat",
        )
        ax.figure.colorbar(mesh, ax=ax, label=f"fraction: {basin}")
        ax.set_title(f"basin fraction over {x} x {y}")
    else:
        f = frac.to_numpy()
        has = np.isfinite(f).any(axis=-1)
        win = np.where(has, np.nanargmax(np.where(np.isfinite(f), f, -1.0), axis=-1), 0)
        share = np.where(has, np.take_along_axis(np.nan_to_num(f), win[..., None], -1)[..., 0], 0)
        colors = _colors(basins)
        cmap = ListedColormap(colors)
        ax.pcolormesh(
            _edges(xs),
            _edges(ys),
            np.ma.masked_where(~has, win),
            cmap=cmap,
            vmin=-0.5,
            vmax=len(basins) - 0.5,
            shading="flat",
        )
        # Shade by how dominant the winner is: a white veil of opacity 0.75 (1 - fraction).
        veil = LinearSegmentedColormap.from_list("veil", [(1, 1, 1, 0), (1, 1, 1, 0.75)])
        ax.pcolormesh(
            _edges(xs),
            _edges(ys),
            np.ma.masked_where(~has, 1.0 - share),
            cmap=veil,
            vmin=0.0,
            vmax=1.0,
            shading="flat",
        )
        shown = sorted(set(win[has].tolist()))
        handles = [Patch(facecolor=colors[i], label=_short(basins[i])) for i in shown]
        ax.legend(
            handles=handles,
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            fontsize=8,
            title="most frequent (pale: < 100 %)",
            title_fontsize=8,
        )
        ax.set_title(f"outcome over {x} x {y}")
    ax.set_xlabel(_LABELS.get(x, x))
    ax.set_ylabel(_LABELS.get(y, y))
    ax.set_xlim(*_edges(xs)[[0, -1]])
    ax.set_ylim(*_edges(ys)[[0, -1]])
    return ax


def plot_basins(result: Any, *, select: Mapping[str, Any] | None = None, ax: Axes | None = None):
    """Bars of the basin fractions of one parameter point, with Wilson interval whiskers.

    Parameters
    ----------
    result : BasinResult or xarray.Dataset
        From :func:`~beaconpursuit.ensembles.basins`, or a sweep's dataset (with
        ``select`` fixing every grid dimension when it has any).
    select : Mapping, optional
        For a dataset: the point, e.g. ``{"lam": 0.5, "alpha0": 0.785}`` (nearest values).
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
    """
    if hasattr(result, "fractions") and hasattr(result, "labels"):
        labels = list(result.labels)
        frac, lo, hi = (
            np.asarray(v, float) for v in (result.fractions, result.ci_low, result.ci_high)
        )
        total = int(np.sum(result.counts))
        level = float(result.confidence)
    else:
        _check_dataset(result)
        ds = result.sel(**dict(select), method="nearest") if select else result
        if ds["basin_fraction"].ndim != 1:
            dims = [d for d in ds["basin_fraction"].dims if d != "basin"]
            raise InvalidParameterError(f"`select` must fix the grid dimensions {dims}")
        labels = [str(b) for b in ds["basin"].to_numpy()]
        frac = ds["basin_fraction"].to_numpy()
        lo, hi = ds["basin_ci_low"].to_numpy(), ds["basin_ci_high"].to_numpy()
        total = int(ds["runs"])
        level = float(result.attrs.get("confidence", 0.95))
    keep = np.flatnonzero(np.nan_to_num(frac) > 0) if frac.size else np.array([], int)
    if ax is None:
        ax = _new_axes((max(5.0, 1.1 * len(keep) + 2.5), 4.2))
    pos = np.arange(keep.size)
    colors = [_colors(labels)[i] for i in keep]
    ax.bar(pos, frac[keep], color=colors, edgecolor="black", linewidth=0.6)
    err = np.vstack([frac[keep] - lo[keep], hi[keep] - frac[keep]])
    # A white edge keeps the whisker visible where it runs inside a dark bar (collision: black).
    halo = [patheffects.withStroke(linewidth=2.6, foreground="white")]
    bars = ax.errorbar(pos, frac[keep], yerr=err, fmt="none", ecolor="black", capsize=4,
                       linewidth=1, capthick=1)  # fmt: skip
    for artist in (*bars.lines[1], *bars.lines[2]):
        artist.set_path_effects(halo)
    # Each percentage sits above its whisker's upper cap (half the cap's marker height, 2 pt,
    # plus a 3 pt gap), where neither the bar nor the whisker runs through it.
    top = np.fmax(hi[keep], frac[keep])
    for p, f, y in zip(pos, frac[keep], top, strict=True):
        ax.annotate(f"{f:.1%}", (p, y), textcoords="offset points", xytext=(0, 5), ha="center",
                    va="bottom", fontsize=8, gid="basin-percentage")  # fmt: skip
    ax.set_xticks(
        pos,
        [_short(labels[i]).replace(" sigma=", "\nsigma=") for i in keep],
        fontsize=7,
        rotation=0,
    )
    ax.set_ylim(0.0, 1.12)  # room for a percentage above a whisker that reaches 1
    ax.set_ylabel("fraction of random starts")
    ax.set_title(f"basins of attraction ({total} runs, {level:.0%} Wilson intervals)")
    return ax
