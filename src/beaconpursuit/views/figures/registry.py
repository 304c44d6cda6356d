r"""The paper's figures by name: a registry from figure names to functions that rebuild them.

Each figure is rebuilt from a shipped scenario (``examples/circling.toml`` for Figure 2,
``examples/spiral.toml`` for Figure 4) and returns a frozen :class:`FigureResult`: the
:class:`matplotlib.figure.Figure` (made without pyplot, so it works headless) and every number it
shows, with what each one is.

* ``circling`` (``fig:circling``, Figure 2): the paths, the beacon and Theorem 1's orbit;
  rho_ib(t) converging to its radius rho_b.
* ``shape-variables`` (Figure 2's run): the shape variables against time, with the equilibrium
  values.
* ``binary-tree`` (``fig:tree_1``): the solution tree of Theorem 1, each branch that gives an
  equilibrium marked with its (sigma, m).
* ``pure-shape-trajectories`` (``fig:pureShapeTrajectories``, Figure 4): n = 3 spiralling out
  on M_2.
* ``phase-portrait`` (``fig:phasePortrait``, Figure 5): the reduced flow, Delta, the asymptote
  and the spiral's trajectory.
* ``stability-map`` (Theorem 2; the paper has no such figure): stability and existence over
  (alpha, alpha_0).

Examples
--------
>>> from beaconpursuit.views.figures import FIGURES, build_figure
>>> list(FIGURES)[:3]
['circling', 'shape-variables', 'binary-tree']
>>> result = build_figure("binary-tree", n=3)
>>> result.label, result.numbers["equilibria"] == result.numbers["find_equilibria"]
('fig:tree_1', True)
"""

from __future__ import annotations

import inspect
import types
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from ...errors import InvalidParameterError, show_value
from .circling import circling_figure, shape_variables_figure
from .pure_shape import phase_portrait_figure, pure_shape_trajectories_figure
from .result import FigureResult, FigureSpec
from .scenarios import run_scenario, shipped_scenario
from .stability import stability_map_figure
from .tree import binary_tree_figure

if TYPE_CHECKING:  # pragma: no cover
    from ...files.scenario import Scenario
    from ...simulation.trajectory import Trajectory

__all__ = [
    "FIGURES",
    "build_all",
    "build_figure",
    "figure_names",
]

_SPECS = (
    FigureSpec(
        "circling", "fig:circling",
        "Figure 2: ten agents converge to the circling equilibrium of Theorem 1",
        "circling", True, circling_figure,
    ),
    FigureSpec(
        "shape-variables", "",
        "The shape variables of the Figure 2 run, with Theorem 1's equilibrium values",
        "circling", True, shape_variables_figure,
    ),
    FigureSpec(
        "binary-tree", "fig:tree_1",
        "The solution tree of Theorem 1; the branches that give an equilibrium",
        "circling", False, binary_tree_figure,
    ),
    FigureSpec(
        "pure-shape-trajectories", "fig:pureShapeTrajectories",
        "Figure 4: three agents spiral out on the pure-shape manifold M_2",
        "spiral", True, pure_shape_trajectories_figure,
    ),
    FigureSpec(
        "phase-portrait", "fig:phasePortrait",
        "Figure 5: the reduced flow on M_2 with Delta, the asymptote and the spiral",
        "spiral", True, phase_portrait_figure,
    ),
    FigureSpec(
        "stability-map", "",
        "Stability and existence of the circling equilibrium over (alpha, alpha_0)",
        "circling", True, stability_map_figure,
    ),
)  # fmt: skip

FIGURES: Mapping[str, FigureSpec] = types.MappingProxyType({s.name: s for s in _SPECS})
"""The registry: figure name -> :class:`FigureSpec`, in the paper's order."""


_COMMON = ("scenario", "trajectory")


def figure_names() -> tuple[str, ...]:
    """The registered figure names, in the paper's order.

    Examples
    --------
    >>> figure_names()[-1]
    'stability-map'
    """
    return tuple(FIGURES)


def _spec(name: str) -> FigureSpec:
    try:
        return FIGURES[name]
    except (KeyError, TypeError):
        raise InvalidParameterError(
            f"`name` must be one of the paper figures {', '.join(FIGURES)}, got {show_value(name)}"
        ) from None


def build_figure(
    name: str,
    *,
    scenario: Scenario | str | None = None,
    trajectory: Trajectory | None = None,
    **options: Any,
) -> FigureResult:
    """Rebuild one paper figure by name.

    Parameters
    ----------
    name : str
        A key of :data:`FIGURES`.
    scenario : Scenario, path or shipped scenario name, optional
        Another scenario to rebuild it from; default the figure's shipped scenario
        (``FIGURES[name].scenario``).
    trajectory : Trajectory, optional
        A run of that scenario, so several figures can share one run (only for figures with
        ``uses_run``); simulated if omitted.
    **options
        Passed to the builder (``n`` for ``binary-tree``, ``resolution`` for ``stability-map``,
        ``grid`` and ``rho1_max`` for ``phase-portrait``).

    Returns
    -------
    FigureResult

    Raises
    ------
    InvalidParameterError
        For an unknown name or option, a trajectory given to a figure that draws no run, or a
        scenario the figure cannot be drawn from.
    """
    spec = _spec(name)
    if trajectory is not None and not spec.uses_run:
        raise InvalidParameterError(
            f"figure {show_value(name)} draws no simulation; do not pass `trajectory`"
        )
    allowed = [p for p in inspect.signature(spec.build).parameters if p not in _COMMON]
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise InvalidParameterError(
            f"figure {show_value(name)} takes the options {allowed or 'none'}, got {unknown}"
        )
    kwargs: dict[str, Any] = dict(options, scenario=scenario)
    if spec.uses_run:
        kwargs["trajectory"] = trajectory
    return spec.build(**kwargs)


def build_all(names: tuple[str, ...] | None = None) -> dict[str, FigureResult]:
    """Rebuild several figures (default: all), simulating each shipped scenario only once.

    Returns
    -------
    dict
        name -> FigureResult, in the order asked for.
    """
    chosen = figure_names() if names is None else tuple(names)
    specs = [_spec(n) for n in chosen]
    runs: dict[str, Trajectory] = {}
    out: dict[str, FigureResult] = {}
    for spec in specs:
        trajectory = None
        if spec.uses_run:
            if spec.scenario not in runs:
                runs[spec.scenario] = run_scenario(shipped_scenario(spec.scenario))
            trajectory = runs[spec.scenario]
        out[spec.name] = build_figure(spec.name, trajectory=trajectory)
    return out
