r"""Plots of local stability (Sec. `sec:Local_Stability`): maps, paths and spectra.

:func:`plot_stability_map` draws a :func:`~beaconpursuit.theory.stability.stability_map`
Dataset, :func:`plot_stability_path` a :class:`~beaconpursuit.theory.stability.StabilityPath`
and :func:`plot_spectrum` the eigenvalues of a
:class:`~beaconpursuit.theory.stability.StabilityReport`. The spectral abscissa is the largest
real part of the 3n - 1 shape-space eigenvalues: negative is stable.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import BoundaryNorm, ListedColormap, Normalize, TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ...checks import choice
from ...errors import InvalidParameterError, show_value

if TYPE_CHECKING:  # pragma: no cover
    from ...theory.stability import StabilityPath, StabilityReport

__all__ = ["PARAMETER_LABELS", "plot_spectrum", "plot_stability_map", "plot_stability_path"]

#: Axis labels of the parameters of maps and paths (``MAP_PARAMETERS``).
PARAMETER_LABELS = {
    "alpha": r"$\alpha$ (alpha, rad)",
    "alpha0": r"$\alpha_0$ (alpha0, rad)",
    "lam": r"$\lambda$ (lam)",
    "mu": r"$\mu$ (mu)",
    "m": "m",
    "n": "n",
}
# No symbol for the eigenvalues: lambda is the law's parameter, in the titles and on the axes.
_MARGIN_LABEL = "spectral abscissa: largest Re of the eigenvalues (1/time)"
_NO_EQUILIBRIUM = "0.82"
# Verdict codes of VERDICTS, in increasing order: none, unstable, marginal, stable.
_VERDICT_COLORS = (_NO_EQUILIBRIUM, "tab:red", "gold", "tab:blue")
_VERDICT_NAMES = ("none", "unstable", "marginal", "stable")
_MAP_VARIABLES = ("spectral_abscissa", "verdict", "frequency", "mode")
# Deprecated names of map variables (the Dataset variable ``margin`` of older files included).
_MAP_ALIASES = {"margin": "spectral_abscissa"}
# The legend label of the dashed line where the spectral abscissa is 0.
_ZERO_LABEL = "spectral abscissa = 0"


def _label(name: str) -> str:
    return PARAMETER_LABELS.get(name, name)


def _new_axes(size: tuple[float, float]) -> Axes:
    return Figure(figsize=size, layout="constrained").add_subplot()


def _fixed_title(attrs: Any, skip: tuple[str, ...]) -> str:
    symbols = {
        "n": "n",
        "m": "m",
        "lam": r"$\lambda$",
        "mu": r"$\mu$",
        "alpha": r"$\alpha$",
        "alpha0": r"$\alpha_0$",
    }
    parts = [f"{symbols[k]}={float(attrs[k]):.4g}" for k in symbols if k in attrs and k not in skip]
    return "leftmost equilibrium: " + ", ".join(parts)


def _contour_level(ax: Axes, x: Any, y: Any, z: Any, level: float, **kwargs: Any) -> Any:
    """A contour at ``level``, or None where z does not cross it (matplotlib would warn)."""
    finite = np.ma.masked_invalid(z).compressed()
    if min(np.shape(z)) < 2 or finite.size == 0 or not finite.min() < level < finite.max():
        return None
    return ax.contour(
        x, y, np.ma.masked_invalid(z), levels=[level], colors="black", linewidths=1.2, **kwargs
    )


def _cell_edges(v: Any) -> Any:
    v = np.asarray(v, dtype=float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def _cell_boundaries(ax: Axes, x: Any, y: Any, z: Any, level: float, **kwargs: Any) -> Any:
    """The edges between neighbouring cells (``shading="nearest"``) on opposite sides of
    ``level``, both finite, as one LineCollection; None where there are none."""
    from matplotlib.collections import LineCollection

    ok = np.isfinite(z)
    side = np.where(ok, z, level) > level
    xe, ye = _cell_edges(x), _cell_edges(y)
    segments = []
    across = (side[:, 1:] != side[:, :-1]) & ok[:, 1:] & ok[:, :-1]
    for i, j in zip(*np.nonzero(across), strict=True):
        segments.append([(xe[j + 1], ye[i]), (xe[j + 1], ye[i + 1])])
    across = (side[1:, :] != side[:-1, :]) & ok[1:, :] & ok[:-1, :]
    for i, j in zip(*np.nonzero(across), strict=True):
        segments.append([(xe[j], ye[i + 1]), (xe[j + 1], ye[i + 1])])
    if not segments:
        return None
    lines = LineCollection(segments, colors="black", linewidths=1.2, **kwargs)
    ax.add_collection(lines, autolim=False)
    return lines


def plot_stability_map(
    ds: Any, ax: Axes | None = None, *, variable: str = "spectral_abscissa"
) -> Axes:
    r"""Draw a stability map over two parameters as a heat map.

    ``variable="spectral_abscissa"``: a diverging colour map of the spectral abscissa (largest
    real part of the shape-space eigenvalues) centred at 0 (blue stable, red unstable), grey
    where the leftmost equilibrium does not exist. Over it, as contours: the existence boundary
    (solid black) and the line spectral abscissa = 0 (dashed; where the verdict changes between
    stable and unstable). On an integer axis (m, n)
    these follow the edges of the cells instead of interpolated contours. Other variables:
    ``"verdict"`` (stable / marginal / unstable / none), ``"frequency"`` (abs(Im) of the leading
    eigenvalue) and ``"mode"`` (its mode k), with the same contours.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`beaconpursuit.theory.stability.stability_map`, dims (y name, x name).
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when omitted. A colour bar is added beside it.
    variable : {"spectral_abscissa", "verdict", "frequency", "mode"}
        ``"margin"`` is accepted as a deprecated alias of ``"spectral_abscissa"``. A Dataset
        that holds ``margin`` instead of ``spectral_abscissa`` (files written before the rename)
        is read the same way.

    Returns
    -------
    matplotlib.axes.Axes
        The axes, labelled with the parameter names. The contours (a ContourSet, or a
        LineCollection of cell edges) are in ``ax.collections`` with the labels "existence
        boundary" and "spectral abscissa = 0" (:meth:`get_label`).

    Raises
    ------
    InvalidParameterError
        For an unknown ``variable``, or one the Dataset lacks (``spectral_abscissa=False`` maps
        hold only ``verdict``).

    Examples
    --------
    >>> from beaconpursuit.theory.stability import stability_map
    >>> ds = stability_map(("alpha", np.linspace(-3, 3, 31)), ("alpha0", np.linspace(-3, 3, 21)),
    ...                    n=5, m=1, lam=0.5)
    >>> ax = plot_stability_map(ds)
    >>> sorted(c.get_label() for c in ax.collections if c.get_label().startswith(("e", "s")))
    ['existence boundary', 'spectral abscissa = 0']
    """
    choice("variable", variable, _MAP_VARIABLES + tuple(_MAP_ALIASES))
    variable = _MAP_ALIASES.get(variable, variable)
    if "spectral_abscissa" not in ds and "margin" in ds:  # a file from before the rename
        ds = ds.rename({"margin": "spectral_abscissa"})
    if variable not in ds:
        raise InvalidParameterError(
            f"the Dataset has no {show_value(variable)} (a map made with "
            "spectral_abscissa=False holds only the verdict); use variable='verdict'"
        )
    if ax is None:
        ax = _new_axes((6.8, 5.2))
    yname, xname = ds["exists"].dims
    x, y = np.asarray(ds[xname].values), np.asarray(ds[yname].values)
    exists = np.asarray(ds["exists"].values, dtype=bool)
    handles: list[Line2D | Patch] = []
    if variable == "verdict":
        code = np.asarray(ds["verdict"].values, dtype=float)
        cmap = ListedColormap(_VERDICT_COLORS)
        norm = BoundaryNorm([-2.5, -1.5, -0.5, 0.5, 1.5], cmap.N)
        mesh = ax.pcolormesh(x, y, code, cmap=cmap, norm=norm, shading="nearest")
        bar = ax.figure.colorbar(mesh, ax=ax, ticks=[-2, -1, 0, 1])
        bar.ax.set_yticklabels(_VERDICT_NAMES)
        bar.set_label("verdict")
    else:
        values = np.ma.masked_where(~exists, np.asarray(ds[variable].values, dtype=float))
        values = np.ma.masked_invalid(values)
        if variable == "spectral_abscissa":
            # Centred at 0 with each side scaled to its own extreme, so that a shallow stable
            # region stays visible beside a deep unstable one.
            finite = values.compressed()
            lo = float(finite.min()) if finite.size else -1.0
            hi = float(finite.max()) if finite.size else 1.0
            eps = 1e-3 * max(abs(lo), abs(hi), 1e-12)
            cmap = _bad_grey("RdBu_r")
            norm: Normalize = TwoSlopeNorm(0.0, vmin=min(lo, -eps), vmax=max(hi, eps))
            label = _MARGIN_LABEL
        else:
            cmap = _bad_grey("viridis")
            finite = values.compressed()
            lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
            norm = Normalize(lo, hi if hi > lo else lo + 1.0)
            label = (
                "|Im| of the leading eigenvalue (1/time)"
                if variable == "frequency"
                else ("leading mode k")
            )
        mesh = ax.pcolormesh(x, y, values, cmap=cmap, norm=norm, shading="nearest")
        bar = ax.figure.colorbar(mesh, ax=ax, label=label)
        if variable == "spectral_abscissa":  # each half of the bar gets ticks, however short
            vmin, vmax = float(norm.vmin), float(norm.vmax)
            bar.set_ticks(np.unique(np.r_[np.linspace(vmin, 0, 3), np.linspace(0, vmax, 5)]))
            bar.ax.yaxis.set_major_formatter("{x:.3g}")
        handles.append(Patch(color=_NO_EQUILIBRIUM, label="no equilibrium"))
    if "spectral_abscissa" in ds:
        zero_of = np.where(exists, np.asarray(ds["spectral_abscissa"].values, dtype=float), np.nan)
    else:  # spectral_abscissa=False: the verdict's stable/unstable boundary where it exists
        zero_of = np.where(exists, -np.asarray(ds["verdict"].values, dtype=float), np.nan)
    # On an integer axis (m, n) the map is a set of cells, not samples of a smooth field:
    # outline the cells instead of interpolating contours between them.
    cells = np.issubdtype(x.dtype, np.integer) or np.issubdtype(y.dtype, np.integer)
    for label, field, level, style in (
        ("existence boundary", exists.astype(float), 0.5, "-"),
        (_ZERO_LABEL, zero_of, 0.0, "--"),
    ):
        if cells:
            drawn = _cell_boundaries(ax, x, y, field, level, linestyles=style)
        else:
            drawn = _contour_level(ax, x, y, field, level, linestyles=style)
        if drawn is not None:
            drawn.set_label(label)
            handles.append(Line2D([], [], color="black", lw=1.2, ls=style, label=label))
    ax.set_xlabel(_label(xname))
    ax.set_ylabel(_label(yname))
    ax.set_title(_fixed_title(ds.attrs, (xname, yname)), fontsize=9)
    if handles:
        ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.85)
    return ax


def _bad_grey(name: str) -> Any:
    from matplotlib import colormaps

    return colormaps[name].with_extremes(bad=_NO_EQUILIBRIUM)


def plot_stability_path(path: StabilityPath, ax: Axes | None = None) -> Axes:
    """Draw the spectral abscissa of the leftmost equilibrium along a parameter path.

    The spectral abscissa against the parameter, the zero line, every located change of stability (a
    marker on the zero line labelled with its mode k and kind, "hopf" or "real"), the
    parameter ranges where the equilibrium does not exist (shaded grey) and the existence
    boundaries (dotted).

    Parameters
    ----------
    path : StabilityPath
        From :func:`beaconpursuit.theory.stability.stability_along_path`.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when omitted.

    Returns
    -------
    matplotlib.axes.Axes
        The spectral abscissa is the line labelled "spectral abscissa", the changes the line
        labelled "change of stability" (its data are the refined parameter values, at spectral
        abscissa 0), their labels the axes' texts.

    Examples
    --------
    >>> from beaconpursuit.params import PursuitParams
    >>> from beaconpursuit.theory.stability import stability_along_path
    >>> p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.1)
    >>> ax = plot_stability_path(stability_along_path(p, "alpha", np.linspace(-3, 3, 61), m=1))
    >>> [t.get_text() for t in ax.texts]
    ['k=2 real', 'k=1 hopf']
    """
    if ax is None:
        ax = _new_axes((7.0, 4.2))
    v = np.asarray(path.values, dtype=float)
    ax.plot(v, path.spectral_abscissa, color="tab:blue", lw=1.5, label="spectral abscissa")
    ax.axhline(0.0, color="black", lw=0.8, label="_zero")
    if not path.exists.all():
        ax.fill_between(
            v,
            0.0,
            1.0,
            where=~np.asarray(path.exists),
            step="mid",
            color=_NO_EQUILIBRIUM,
            alpha=0.7,
            lw=0,
            transform=ax.get_xaxis_transform(),
            label="no equilibrium",
        )
    for b in path.existence_boundaries:
        ax.axvline(b, color="0.4", ls=":", lw=1.0, label="_boundary")
    if path.changes:
        xs = [c.value for c in path.changes]
        ax.plot(
            xs, np.zeros(len(xs)), "o", color="tab:red", ms=6, zorder=4, label="change of stability"
        )
        # The labels lean into the larger side of the zero line: above it, when the spectral
        # abscissa barely rises over 0, they ran out of the axes into the title.
        finite = np.asarray(path.spectral_abscissa, dtype=float)
        finite = finite[np.isfinite(finite)]
        up = finite.size == 0 or finite.max() >= -finite.min()
        for c in path.changes:
            ax.annotate(
                f"k={c.mode} {c.kind}",
                (c.value, 0.0),
                textcoords="offset points",
                xytext=(4, 6) if up else (4, -6),
                va="bottom" if up else "top",
                fontsize=8,
                rotation=45 if up else -45,
                rotation_mode="anchor",
            )
    ax.set_xlabel(_label(path.parameter))
    ax.set_ylabel(_MARGIN_LABEL)
    p = path.params
    ax.set_title(
        f"leftmost equilibrium m = {path.m} along {path.parameter} (n = {p.n}); below 0: stable",
        fontsize=9,
    )
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return ax


def plot_spectrum(report: StabilityReport, ax: Axes | None = None) -> Axes:
    """Draw the eigenvalues of a stability report in the complex plane.

    The 3n - 1 shape-space eigenvalues (filled circles; the leading one ringed) and, when the
    report has them, the 2n + 1 constraint eigenvalues (crosses: +-j nu mu a per mode and 0,
    which belong to the constraints, not to the motion), with the imaginary axis.

    Parameters
    ----------
    report : StabilityReport
        From :func:`beaconpursuit.theory.stability.stability_report`.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when omitted.

    Returns
    -------
    matplotlib.axes.Axes
        Lines labelled "shape space" and "constraints".

    Examples
    --------
    >>> from beaconpursuit.params import PursuitParams
    >>> from beaconpursuit.theory.stability import stability_report
    >>> p = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.1)
    >>> ax = plot_spectrum(stability_report(p, m=1))
    >>> [(ln.get_label(), len(ln.get_xdata())) for ln in ax.get_lines()
    ...  if not ln.get_label().startswith("_")]
    [('shape space', 14), ('constraints', 11)]
    """
    if ax is None:
        ax = _new_axes((5.5, 5.0))
    spec = np.asarray(report.spectrum, dtype=complex)
    ax.axvline(0.0, color="black", lw=0.8, label="_imaginary axis")
    ax.axhline(0.0, color="0.6", lw=0.5, label="_real axis")
    color = {"stable": "tab:blue", "unstable": "tab:red"}.get(report.verdict, "goldenrod")
    ax.plot(spec.real, spec.imag, "o", color=color, ms=5, label="shape space")
    constraint = report.constraint_eigenvalues
    if constraint is not None and np.size(constraint):
        c = np.asarray(constraint, dtype=complex)
        ax.plot(c.real, c.imag, "x", color="0.35", ms=6, label="constraints")
    if spec.size:
        lead = spec[0]
        ax.plot([lead.real], [lead.imag], "o", mfc="none", mec="black", ms=11, label="_leading")
        mode = "" if report.leading_mode is None else f", k={report.leading_mode}"
        ax.annotate(
            f"leading{mode}",
            (lead.real, lead.imag),
            textcoords="offset points",
            xytext=(6, 6),
            fontsize=8,
        )
    ax.set_xlabel("Re of the eigenvalue (1/time)")
    ax.set_ylabel("Im of the eigenvalue (1/time)")
    eq = report.equilibrium
    name = f"{eq.label}: " if eq is not None else ""
    ax.set_title(
        f"{name}{report.verdict}, spectral abscissa {report.spectral_abscissa:.4g} "
        f"({report.method})",
        fontsize=9,
    )
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return ax
