"""beaconpursuit: beacon-referenced cyclic constant-bearing pursuit (Galloway and Dey).

This module is the table of contents of the public API: every public name is listed in
``_EXPORTS`` with the module that defines it. Names load on first use (PEP 562), so that
``import beaconpursuit`` and ``beaconpursuit --help`` do not pay for numba, scipy or xarray.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_EXPORTS: dict[str, str] = {
    # errors
    "BeaconPursuitError": ".errors",
    "CoincidentAgentsError": ".errors",
    "CollisionError": ".errors",
    "DistributedError": ".errors",
    "InfeasibleDesignError": ".errors",
    "IntegrationError": ".errors",
    "InvalidParameterError": ".errors",
    "MissingDependencyError": ".errors",
    "ResourceError": ".errors",
    "RunInterrupted": ".errors",
    "StepTooLargeError": ".errors",
    "SweepStoreError": ".errors",
    "ScenarioError": ".errors",
    "ShapeError": ".errors",
    # parameters
    "PursuitParams": ".params",
    "PursuitParamsBatch": ".params",
    # the system
    "u_beacon": ".system.control",
    "u_cb": ".system.control",
    "u_shape": ".system.control",
    "u_top_level": ".system.control",
    "full_rhs": ".system.dynamics",
    "shape_rhs": ".system.dynamics",
    "shape_rhs_simplified": ".system.dynamics",
    "closure_residual": ".system.shape",
    "consistency_residual": ".system.shape",
    "constraint_residuals": ".system.shape",
    "shape_from_state": ".system.shape",
    "state_from_shape": ".system.shape",
    # simulation
    "METHODS": ".simulation.integrate",
    "InitialCondition": ".simulation.initial",
    "initial_from_spec": ".simulation.initial",
    "random_state": ".simulation.initial",
    "ring_state": ".simulation.initial",
    "simulate": ".simulation.simulate",
    "simulate_batch": ".simulation.simulate",
    "BatchResult": ".simulation.trajectory",
    "CollisionInfo": ".simulation.trajectory",
    "Trajectory": ".simulation.trajectory",
    # theory: circling equilibria (Theorem 1)
    "Equilibrium": ".theory.equilibria",
    "EquilibriumFamily": ".theory.equilibria",
    "EquilibriumMatch": ".theory.equilibria",
    "EquilibriumSet": ".theory.equilibria",
    "alpha_star": ".theory.equilibria",
    "equilibrium_values": ".theory.equilibria",
    "existence_conditions": ".theory.equilibria",
    "find_equilibria": ".theory.equilibria",
    "identify_equilibrium": ".theory.equilibria",
    "iter_equilibria": ".theory.equilibria",
    "leftmost_equilibria": ".theory.equilibria",
    # theory: local stability (Theorem 2) and design
    "StabilityPath": ".theory.stability",
    "StabilityReport": ".theory.stability",
    "block_spectrum": ".theory.stability",
    "linearization_blocks": ".theory.stability",
    "stability_along_path": ".theory.stability",
    "stability_map": ".theory.stability",
    "stability_margin": ".theory.stability",
    "stability_report": ".theory.stability",
    "theorem_holds": ".theory.stability",
    "Design": ".theory.design",
    "design_orbit": ".theory.design",
    # theory: pure-shape manifolds and the reduced flow
    "PhasePortrait": ".theory.pure_shape",
    "attractivity_map": ".theory.pure_shape",
    "manifold_membership": ".theory.pure_shape",
    "manifold_state": ".theory.pure_shape",
    "phase_portrait": ".theory.pure_shape",
    "predict_manifold_motion": ".theory.pure_shape",
    "pure_shape_from_shape": ".theory.pure_shape",
    "pure_shape_rhs": ".theory.pure_shape",
    "reduced_equilibria": ".theory.pure_shape",
    "reduced_rhs": ".theory.pure_shape",
    "shape_from_pure_shape": ".theory.pure_shape",
    # files
    "Scenario": ".files.scenario",
    "load_scenario": ".files.scenario",
    "parse_scenario": ".files.scenario",
    "read_netcdf": ".files.store",
    "read_trajectory": ".files.store",
    "write_csv": ".files.store",
    "write_netcdf": ".files.store",
    # views (matplotlib loads on first use)
    "plot_phase_portrait": ".views.plot",
    "plot_run": ".views.plot",
    "plot_shape_variables": ".views.plot",
    "plot_trajectories": ".views.plot",
    "save_figure": ".views.plot",
}

__all__ = ["__version__", *sorted(_EXPORTS)]


def __getattr__(name: str) -> Any:
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'beaconpursuit' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .errors import (  # noqa: F401  # noqa: F401
        BeaconPursuitError,
        CoincidentAgentsError,
        CollisionError,
        IntegrationError,
        InvalidParameterError,
        ScenarioError,
        ShapeError,
        StepTooLargeError,
    )
    from .params import PursuitParams, PursuitParamsBatch  # noqa: F401
    from .system.control import u_beacon, u_cb, u_shape, u_top_level  # noqa: F401
    from .system.dynamics import full_rhs, shape_rhs, shape_rhs_simplified  # noqa: F401
    from .system.shape import (  # noqa: F401  # noqa: F401
        closure_residual,
        consistency_residual,
        constraint_residuals,
        shape_from_state,
        state_from_shape,
    )
