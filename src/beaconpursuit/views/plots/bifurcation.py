"""The bifurcation diagram of continued branches (:mod:`beaconpursuit.theory.orbits.continuation`).

x: the branch's parameter; y: the mean distance of the agents to the beacon. An equilibrium
branch is one line (its orbit radius rho_b); a periodic branch two (the least and the largest
value over the orbit). Stable stretches are solid, unstable ones dashed, and each bifurcation
point is marked and labelled with its kind.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ...errors import InvalidParameterError, show_value

if TYPE_CHECKING:  # pragma: no cover
    from ...theory.orbits import Branch

__all__ = ["plot_bifurcation_diagram"]

_LABELS = {
    "lam": r"$\lambda$ (lam)",
    "mu": r"$\mu$ (mu)",
    "alpha0": r"$\alpha_0$ (alpha0, rad)",
    "alpha": r"$\alpha$ (alpha, rad)",
}
_MARKERS = {
    "hopf": ("o", "tab:red"),
    "real": ("s", "tab:purple"),
    "existence_boundary": ("x", "0.3"),
    "fold": ("D", "tab:green"),
    "branch_point": ("P", "tab:cyan"),
    "period_doubling": ("v", "tab:brown"),
    "torus": ("^", "tab:orange"),
}
_KIND_COLORS = {"equilibrium": "tab:blue", "periodic": "tab:olive"}


def _stretches(stable: np.ndarray) -> list[tuple[int, int, bool]]:
    """Runs of equal stability as (first, last + 1, stable), neighbouring runs sharing a point
    so that the line has no gap."""
    out: list[tuple[int, int, bool]] = []
    start = 0
    for i in range(1, stable.size + 1):
        if i == stable.size or stable[i] != stable[start]:
            out.append((start, min(i + 1, stable.size), bool(stable[start])))
            start = i
    return out


def plot_bifurcation_diagram(branches: Sequence[Branch], ax: Axes | None = None) -> Axes:
    """Draw branches of equilibria and periodic orbits against their common parameter.

    Parameters
    ----------
    branches : sequence of Branch
        From :func:`~beaconpursuit.theory.orbits.continue_equilibria`,
        :func:`~beaconpursuit.theory.orbits.continue_periodic` or
        :func:`~beaconpursuit.theory.orbits.hopf_branch`, all along one parameter.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure when omitted.

    Returns
    -------
    matplotlib.axes.Axes
        Lines labelled "<name> (stable)" or "(unstable)" (solid or dashed), bifurcation markers
        labelled with their kind, whose texts are the axes' texts.

    Raises
    ------
    InvalidParameterError
        If ``branches`` is empty or mixes parameters.

    Examples
    --------
    >>> from beaconpursuit.params import PursuitParams
    >>> from beaconpursuit.theory.orbits import continue_equilibria
    >>> p = PursuitParams.from_common(5, lam=0.6, mu=1.0, alpha0=0.3, alpha=0.0)
    >>> b = continue_equilibria(p, (1, (1,) * 5, 2), "lam", 0.7, points=21)
    >>> ax = plot_bifurcation_diagram([b])
    >>> [t.get_text() for t in ax.texts]
    ['hopf']
    """
    branches = list(branches)
    if not branches:
        raise InvalidParameterError("`branches` must hold at least one Branch, got none")
    names = {b.parameter for b in branches}
    if len(names) != 1:
        raise InvalidParameterError(
            f"`branches` must follow one parameter, got {show_value(sorted(names))}"
        )
    (parameter,) = names
    if ax is None:
        ax = Figure(figsize=(7.0, 4.5), layout="constrained").add_subplot()
    seen: set[str] = set()
    for b in branches:
        if len(b) == 0:
            continue
        x = np.asarray(b.values, dtype=float)
        color = _KIND_COLORS.get(b.kind, "black")
        ys = [b.radius_max] if b.kind == "equilibrium" else [b.radius_max, b.radius_min]
        for y in ys:
            for lo, hi, stable in _stretches(np.asarray(b.stable, dtype=bool)):
                word = "stable" if stable else "unstable"
                label = f"{b.kind} ({word})"
                ax.plot(
                    x[lo:hi], np.asarray(y)[lo:hi], color=color, ls="-" if stable else "--",
                    lw=1.6 if stable else 1.2, label=label if label not in seen else "_" + label,
                )  # fmt: skip
                seen.add(label)
        for point in b.bifurcations:
            marker, mcolor = _MARKERS.get(point.kind, ("*", "black"))
            i = min(point.index, len(b) - 1)
            j = min(i + 1, len(b) - 1)
            span = x[j] - x[i]
            w = float(np.clip((point.value - x[i]) / span, 0.0, 1.0)) if span else 0.0
            y = float(b.radius_max[i] + w * (b.radius_max[j] - b.radius_max[i]))
            ax.plot(
                [point.value], [y], marker, color=mcolor, ms=7, zorder=5, label="_" + point.kind
            )
            ax.annotate(point.kind.replace("_", " "), (point.value, y), textcoords="offset points",
                        xytext=(4, 6), fontsize=8, color=mcolor)  # fmt: skip
    ax.set_xlabel(_LABELS.get(parameter, parameter))
    ax.set_ylabel("mean distance to the beacon")
    ax.set_title("bifurcation diagram: solid stable, dashed unstable")
    ax.legend(loc="best", fontsize=8)
    return ax
