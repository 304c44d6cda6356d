"""The paper's figures by name: the table of contents.

* :mod:`.registry` - :data:`FIGURES`, the names, and :func:`build_figure`.
* :mod:`.circling`, :mod:`.pure_shape`, :mod:`.stability`, :mod:`.tree` - the figures.
* :mod:`.result` - the :class:`FigureResult` every figure returns; :mod:`.scenarios` the shipped
  scenarios they run; :mod:`.claims` and :mod:`.document` the report's claims and pages.
"""

from .circling import circling_figure, shape_variables_figure
from .pure_shape import phase_portrait_figure, pure_shape_trajectories_figure
from .registry import FIGURES, build_all, build_figure, figure_names
from .result import FIGURE_FORMATS, FigureResult, FigureSpec, format_value
from .scenarios import SHIPPED_SCENARIOS, shipped_scenario
from .stability import stability_map_figure
from .tree import TreeLeaf, binary_tree_figure, solution_tree, tree_params

__all__ = [
    "FIGURES",
    "FIGURE_FORMATS",
    "SHIPPED_SCENARIOS",
    "FigureResult",
    "FigureSpec",
    "TreeLeaf",
    "binary_tree_figure",
    "build_all",
    "build_figure",
    "circling_figure",
    "figure_names",
    "format_value",
    "phase_portrait_figure",
    "pure_shape_trajectories_figure",
    "shape_variables_figure",
    "shipped_scenario",
    "solution_tree",
    "stability_map_figure",
    "tree_params",
]
