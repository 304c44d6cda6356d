"""beaconpursuit: beacon-referenced cyclic constant-bearing pursuit (Galloway and Dey).

This module is the table of contents of the public API: every public name is listed in
``_EXPORTS`` with the module that defines it. Names load on first use (PEP 562), so that
``import beaconpursuit`` and ``beaconpursuit --help`` do not pay for numba, scipy or xarray.
The first name whose module brings numba in seeds numba's cache from the shipped files
(:func:`.numba_cache.seed_shipped`) before it is returned.
"""

from __future__ import annotations

import importlib
import sys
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
    "closed_loop_rhs": ".system.field",
    "PAPER_LAW": ".system.laws",
    "Law": ".system.laws",
    "LawSetup": ".system.laws",
    "PursuitGraph": ".system.model",
    "BeaconMotion": ".system.beacons",
    "Circle": ".system.beacons",
    "ConstantVelocity": ".system.beacons",
    "Custom": ".system.beacons",
    "Fixed": ".system.beacons",
    "Waypoints": ".system.beacons",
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
    "Equilibrium": ".theory.equilibria.existence",
    "EquilibriumFamily": ".theory.equilibria.families",
    "EquilibriumMatch": ".theory.equilibria.identify",
    "EquilibriumSet": ".theory.equilibria.enumeration",
    "alpha_star": ".theory.equilibria.existence",
    "equilibrium_values": ".theory.equilibria.existence",
    "evaluate_candidate": ".theory.equilibria.existence",
    "existence_conditions": ".theory.equilibria.existence",
    "find_equilibria": ".theory.equilibria.enumeration",
    "identify_equilibrium": ".theory.equilibria.identify",
    "iter_equilibria": ".theory.equilibria.enumeration",
    "leftmost_equilibria": ".theory.equilibria.enumeration",
    "named_equilibrium": ".theory.equilibria.existence",
    "NumericEquilibrium": ".theory.equilibria.numeric",
    "NumericStability": ".theory.equilibria.numeric",
    "numeric_stability": ".theory.equilibria.numeric",
    "relative_equilibrium": ".theory.equilibria.numeric",
    # theory: relative periodic orbits and continuation
    "Branch": ".theory.orbits.continuation",
    "continue_equilibria": ".theory.orbits.continuation",
    "continue_periodic": ".theory.orbits.continuation",
    "hopf_branch": ".theory.orbits.continuation",
    "Floquet": ".theory.orbits.floquet",
    "floquet_multipliers": ".theory.orbits.floquet",
    "PeriodicOrbit": ".theory.orbits.shooting",
    "find_periodic_orbit": ".theory.orbits.shooting",
    "orbit_seed": ".theory.orbits.seeds",
    # theory: local stability (Theorem 2) and design
    "StabilityPath": ".theory.stability.paths",
    "StabilityReport": ".theory.stability.report",
    "block_spectrum": ".theory.stability.closed_forms",
    "linearization_blocks": ".theory.stability.closed_forms",
    "spectral_abscissa": ".theory.stability.closed_forms",
    "stability_along_path": ".theory.stability.paths",
    "stability_map": ".theory.stability.maps",
    "stability_margin": ".theory.stability.closed_forms",
    "stability_report": ".theory.stability.report",
    "theorem_holds": ".theory.stability.closed_forms",
    "Design": ".theory.design",
    "design_orbit": ".theory.design",
    # theory: pure-shape manifolds and the reduced flow
    "PhasePortrait": ".theory.pure_shape.flow",
    "attractivity_map": ".theory.pure_shape.transverse",
    "manifold_membership": ".theory.pure_shape.manifold",
    "manifold_state": ".theory.pure_shape.manifold",
    "phase_portrait": ".theory.pure_shape.flow",
    "predict_manifold_motion": ".theory.pure_shape.flow",
    "pure_shape_from_shape": ".theory.pure_shape.variables",
    "pure_shape_rhs": ".theory.pure_shape.variables",
    "invariance_margin": ".theory.pure_shape.reduced",
    "reduced_equilibria": ".theory.pure_shape.reduced",
    "reduced_rhs": ".theory.pure_shape.reduced",
    "shape_from_pure_shape": ".theory.pure_shape.variables",
    # files
    "Scenario": ".files.scenario",
    "load_scenario": ".files.scenario",
    "parse_scenario": ".files.scenario",
    "read_netcdf": ".files.store",
    "read_trajectory": ".files.store",
    "write_csv": ".files.store",
    "write_netcdf": ".files.store",
    # views (matplotlib loads on first use; the explorer needs the [explore] extra)
    "plot_phase_portrait": ".views.plots.portrait",
    "plot_run": ".views.plots.run",
    "plot_shape_variables": ".views.plots.run",
    "plot_trajectories": ".views.plots.run",
    "save_figure": ".views.plots.run",
    "explore": ".views.explore",
}

__all__ = ["__version__", *sorted(_EXPORTS)]


def __getattr__(name: str) -> Any:
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'beaconpursuit' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module, __name__), name)
    if "numba" in sys.modules:  # compiled functions may run next: their cache first
        from .numba_cache import seed_shipped

        seed_shipped()
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .errors import (  # noqa: F401
        BeaconPursuitError,
        CoincidentAgentsError,
        CollisionError,
        DistributedError,
        InfeasibleDesignError,
        IntegrationError,
        InvalidParameterError,
        MissingDependencyError,
        ResourceError,
        RunInterrupted,
        ScenarioError,
        ShapeError,
        StepTooLargeError,
        SweepStoreError,
    )
    from .files.scenario import (  # noqa: F401
        Scenario,
        load_scenario,
        parse_scenario,
    )
    from .files.store import (  # noqa: F401
        read_netcdf,
        read_trajectory,
        write_csv,
        write_netcdf,
    )
    from .params import (  # noqa: F401
        PursuitParams,
        PursuitParamsBatch,
    )
    from .simulation.initial import (  # noqa: F401
        InitialCondition,
        initial_from_spec,
        random_state,
        ring_state,
    )
    from .simulation.integrate import (  # noqa: F401
        METHODS,
    )
    from .simulation.simulate import (  # noqa: F401
        simulate,
        simulate_batch,
    )
    from .simulation.trajectory import (  # noqa: F401
        BatchResult,
        CollisionInfo,
        Trajectory,
    )
    from .system.beacons import (  # noqa: F401
        BeaconMotion,
        Circle,
        ConstantVelocity,
        Custom,
        Fixed,
        Waypoints,
    )
    from .system.control import (  # noqa: F401
        u_beacon,
        u_cb,
        u_shape,
        u_top_level,
    )
    from .system.dynamics import (  # noqa: F401
        full_rhs,
        shape_rhs,
        shape_rhs_simplified,
    )
    from .system.field import (  # noqa: F401
        closed_loop_rhs,
    )
    from .system.laws import (  # noqa: F401
        PAPER_LAW,
        Law,
        LawSetup,
    )
    from .system.model import (  # noqa: F401
        PursuitGraph,
    )
    from .system.shape import (  # noqa: F401
        closure_residual,
        consistency_residual,
        constraint_residuals,
        shape_from_state,
        state_from_shape,
    )
    from .theory.design import (  # noqa: F401
        Design,
        design_orbit,
    )
    from .theory.equilibria.enumeration import (  # noqa: F401
        EquilibriumSet,
        find_equilibria,
        iter_equilibria,
        leftmost_equilibria,
    )
    from .theory.equilibria.existence import (  # noqa: F401
        Equilibrium,
        alpha_star,
        equilibrium_values,
        evaluate_candidate,
        existence_conditions,
        named_equilibrium,
    )
    from .theory.equilibria.families import (  # noqa: F401
        EquilibriumFamily,
    )
    from .theory.equilibria.identify import (  # noqa: F401
        EquilibriumMatch,
        identify_equilibrium,
    )
    from .theory.equilibria.numeric import (  # noqa: F401
        NumericEquilibrium,
        NumericStability,
        numeric_stability,
        relative_equilibrium,
    )
    from .theory.orbits.continuation import (  # noqa: F401
        Branch,
        continue_equilibria,
        continue_periodic,
        hopf_branch,
    )
    from .theory.orbits.floquet import (  # noqa: F401
        Floquet,
        floquet_multipliers,
    )
    from .theory.orbits.seeds import (  # noqa: F401
        orbit_seed,
    )
    from .theory.orbits.shooting import (  # noqa: F401
        PeriodicOrbit,
        find_periodic_orbit,
    )
    from .theory.pure_shape.flow import (  # noqa: F401
        PhasePortrait,
        phase_portrait,
        predict_manifold_motion,
    )
    from .theory.pure_shape.manifold import (  # noqa: F401
        manifold_membership,
        manifold_state,
    )
    from .theory.pure_shape.reduced import (  # noqa: F401
        invariance_margin,
        reduced_equilibria,
        reduced_rhs,
    )
    from .theory.pure_shape.transverse import (  # noqa: F401
        attractivity_map,
    )
    from .theory.pure_shape.variables import (  # noqa: F401
        pure_shape_from_shape,
        pure_shape_rhs,
        shape_from_pure_shape,
    )
    from .theory.stability.closed_forms import (  # noqa: F401
        block_spectrum,
        linearization_blocks,
        spectral_abscissa,
        stability_margin,
        theorem_holds,
    )
    from .theory.stability.maps import (  # noqa: F401
        stability_map,
    )
    from .theory.stability.paths import (  # noqa: F401
        StabilityPath,
        stability_along_path,
    )
    from .theory.stability.report import (  # noqa: F401
        StabilityReport,
        stability_report,
    )
    from .views.explore import (  # noqa: F401
        explore,
    )
    from .views.plots.portrait import (  # noqa: F401
        plot_phase_portrait,
    )
    from .views.plots.run import (  # noqa: F401
        plot_run,
        plot_shape_variables,
        plot_trajectories,
        save_figure,
    )
