"""Plots, one module per kind of result: the table of contents.

* :mod:`.run` - one run (paths, shape variables) and :func:`save_figure`.
* :mod:`.stability` - stability maps, paths and spectra.
* :mod:`.ensembles` - outcome maps and basin bars.
* :mod:`.portrait` - phase portraits of the reduced flow.
* :mod:`.robots` - robot runs and robustness sweeps.
* :mod:`.bifurcation` - bifurcation diagrams of continued branches.
"""

from .bifurcation import plot_bifurcation_diagram
from .ensembles import plot_basins, plot_outcome_map
from .portrait import plot_phase_portrait
from .robots import plot_robot_run, plot_robustness
from .run import plot_run, plot_shape_variables, plot_trajectories, save_figure
from .stability import plot_spectrum, plot_stability_map, plot_stability_path

__all__ = [
    "plot_basins",
    "plot_bifurcation_diagram",
    "plot_outcome_map",
    "plot_phase_portrait",
    "plot_robot_run",
    "plot_robustness",
    "plot_run",
    "plot_shape_variables",
    "plot_spectrum",
    "plot_stability_map",
    "plot_stability_path",
    "plot_trajectories",
    "save_figure",
]
