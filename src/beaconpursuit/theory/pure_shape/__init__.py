r"""Pure-shape manifolds (Secs. `sec:Pure_Shape` and `sec:reducedDynamics`), executable.

Three parts:

1. **The change of variables** `eqn:PhiPsiDefn` (first display of Sec. `sec:Pure_Shape`),

   .. math::
       \phi_{ib} = \kappa_{ib} - \kappa_i, \quad \psi_i = \theta_i - \kappa_i, \quad
       \tilde\rho_i = \rho_i/\rho_1, \quad \tilde\rho_{ib} = \rho_{ib}/\rho_1, \quad
       \tilde\kappa_i = \kappa_i - \kappa_{i+1},

   both ways, its constraints (`FINAL_Constraint_NewVars_1`, `FINAL_Constraint_NewVars_2`,
   `eqn:kappaTildeConstraint`) and the transformed vector field `CL_dynamics_n_shape3`.
2. **The invariant manifolds** M_k of `prop:invariantManifold` (`eqn:invariantManifoldDefn`):
   membership with a distance, and their points as shapes and as physical states.
3. **The reduced flow** `eqn:dynamics_on_manifold` on M_k: its equilibria
   (`eqn:rho1_equilibrium`) with their stability, the condition `eqn:invarianceCondition`, the
   region Delta of `prop:invariantRegionReducedDynamics`, the A6 forms
   (`eqn:kappa1_dynamics_on_manifold_reformulated`, `eqn:gammaAlphaDefns`) and the asymptote of
   kappa_1 with its limiting spiral speed.

Pure-shape layout
-----------------
A pure-shape vector ``z`` has shape (..., 5n + 2)::

    z[..., 0] = kappa_1        z[..., 1] = rho_1
    z[..., 2 + 5*i + j]        variable j of agent i, j in PURE_SHAPE_NAMES =
                               (kappa_tilde, psi, phi_b, rho_tilde, rho_tilde_b)

Agents are 0-based in code: the paper's agent 1 (the reference of kappa_1, rho_1 and of the
ratios) is agent 0 here, and ``kappa_tilde[i] = kappa[i] - kappa[i+1]`` with i+1 taken mod n.
:func:`split_pure_shape` and :func:`join_pure_shape` convert between ``z`` and the triple
``(kappa1 (...), rho1 (...), agents (..., n, 5))``.

Everything here assumes A1-A4 (one speed, mu_i = mu_i^b = mu, alpha_ib = alpha_0, alpha_i =
alpha), like the paper's Secs. 6-7; a common speed nu != 1 only rescales time, so rates are
multiplied by nu (as in :func:`beaconpursuit.system.dynamics.shape_rhs_simplified`).
Deviations from the paper are recorded in ``docs/errata.md`` (section "Pure-shape manifolds");
the user guide is ``docs/pure_shape.md``.

4. **Integrated trajectories** of the reduced flow with their outcome, phase-portrait data
   (Figure 5 rebuilt) and a prediction for a given physical state.
5. **Attractivity of M_k** (beyond the paper): finite-time transverse exponents of the full shape
   dynamics along trajectories on M_k, their limits at circling equilibria and on the asymptotic
   spiral, and maps of them over parameter grids.

The implementation lives in private modules, one concept each: ``_pure_shape_variables``
(1), ``_pure_shape_manifold`` (2), ``_pure_shape_reduced`` (3), ``_pure_shape_flow`` (4),
``_pure_shape_transverse`` (5). This module is the table of contents.
"""

from __future__ import annotations

from ._pure_shape_flow import FIGURE5_K as FIGURE5_K
from ._pure_shape_flow import FIGURE5_STARTS as FIGURE5_STARTS
from ._pure_shape_flow import OUTCOMES as OUTCOMES
from ._pure_shape_flow import ManifoldPrediction as ManifoldPrediction
from ._pure_shape_flow import PhasePortrait as PhasePortrait
from ._pure_shape_flow import ReducedTrajectory as ReducedTrajectory
from ._pure_shape_flow import figure5_params as figure5_params
from ._pure_shape_flow import figure5_portrait as figure5_portrait
from ._pure_shape_flow import integrate_reduced as integrate_reduced
from ._pure_shape_flow import phase_portrait as phase_portrait
from ._pure_shape_flow import predict_manifold_motion as predict_manifold_motion
from ._pure_shape_flow import reduced_outcomes as reduced_outcomes
from ._pure_shape_manifold import ManifoldMembership as ManifoldMembership
from ._pure_shape_manifold import manifold_distance as manifold_distance
from ._pure_shape_manifold import manifold_membership as manifold_membership
from ._pure_shape_manifold import manifold_pure_shape as manifold_pure_shape
from ._pure_shape_manifold import manifold_shape as manifold_shape
from ._pure_shape_manifold import manifold_state as manifold_state
from ._pure_shape_manifold import manifold_values as manifold_values
from ._pure_shape_reduced import MARGIN_ATOL as MARGIN_ATOL
from ._pure_shape_reduced import Asymptote as Asymptote
from ._pure_shape_reduced import DeltaRegion as DeltaRegion
from ._pure_shape_reduced import ReducedEquilibrium as ReducedEquilibrium
from ._pure_shape_reduced import a6_angles as a6_angles
from ._pure_shape_reduced import asymptote as asymptote
from ._pure_shape_reduced import classify_fixed_point as classify_fixed_point
from ._pure_shape_reduced import delta_region as delta_region
from ._pure_shape_reduced import invariance_margin as invariance_margin
from ._pure_shape_reduced import reduced_equilibria as reduced_equilibria
from ._pure_shape_reduced import reduced_jacobian as reduced_jacobian
from ._pure_shape_reduced import reduced_rhs as reduced_rhs
from ._pure_shape_reduced import reduced_rhs_a6 as reduced_rhs_a6
from ._pure_shape_transverse import TransverseExponents as TransverseExponents
from ._pure_shape_transverse import attractivity_map as attractivity_map
from ._pure_shape_transverse import constraint_blocks as constraint_blocks
from ._pure_shape_transverse import spiral_exponents as spiral_exponents
from ._pure_shape_transverse import synchronous_blocks as synchronous_blocks
from ._pure_shape_transverse import transverse_basis as transverse_basis
from ._pure_shape_transverse import transverse_exponents as transverse_exponents
from ._pure_shape_transverse import transverse_matrices as transverse_matrices
from ._pure_shape_transverse import transverse_spectrum as transverse_spectrum
from ._pure_shape_variables import KAPPA_TILDE as KAPPA_TILDE
from ._pure_shape_variables import PHI_B as PHI_B
from ._pure_shape_variables import PSI as PSI
from ._pure_shape_variables import PURE_SHAPE_NAMES as PURE_SHAPE_NAMES
from ._pure_shape_variables import RHO_TILDE as RHO_TILDE
from ._pure_shape_variables import RHO_TILDE_B as RHO_TILDE_B
from ._pure_shape_variables import check_manifold_index as check_manifold_index
from ._pure_shape_variables import join_pure_shape as join_pure_shape
from ._pure_shape_variables import kappa_from_kappa_tilde as kappa_from_kappa_tilde
from ._pure_shape_variables import kappa_plus as kappa_plus
from ._pure_shape_variables import kappa_tilde_residual as kappa_tilde_residual
from ._pure_shape_variables import phi_psi_angles as phi_psi_angles
from ._pure_shape_variables import pure_shape_closure_residual as pure_shape_closure_residual
from ._pure_shape_variables import (
    pure_shape_consistency_residual as pure_shape_consistency_residual,
)
from ._pure_shape_variables import (
    pure_shape_constraint_residuals as pure_shape_constraint_residuals,
)
from ._pure_shape_variables import pure_shape_from_shape as pure_shape_from_shape
from ._pure_shape_variables import pure_shape_rhs as pure_shape_rhs
from ._pure_shape_variables import shape_from_pure_shape as shape_from_pure_shape
from ._pure_shape_variables import split_pure_shape as split_pure_shape

__all__ = [
    "FIGURE5_K",
    "FIGURE5_STARTS",
    "KAPPA_TILDE",
    "MARGIN_ATOL",
    "OUTCOMES",
    "PHI_B",
    "PSI",
    "PURE_SHAPE_NAMES",
    "RHO_TILDE",
    "RHO_TILDE_B",
    "Asymptote",
    "DeltaRegion",
    "ManifoldMembership",
    "ManifoldPrediction",
    "PhasePortrait",
    "ReducedEquilibrium",
    "ReducedTrajectory",
    "TransverseExponents",
    "a6_angles",
    "asymptote",
    "attractivity_map",
    "check_manifold_index",
    "classify_fixed_point",
    "constraint_blocks",
    "delta_region",
    "figure5_params",
    "figure5_portrait",
    "integrate_reduced",
    "invariance_margin",
    "join_pure_shape",
    "kappa_from_kappa_tilde",
    "kappa_plus",
    "kappa_tilde_residual",
    "manifold_distance",
    "manifold_membership",
    "manifold_pure_shape",
    "manifold_shape",
    "manifold_state",
    "manifold_values",
    "phase_portrait",
    "phi_psi_angles",
    "predict_manifold_motion",
    "pure_shape_closure_residual",
    "pure_shape_consistency_residual",
    "pure_shape_constraint_residuals",
    "pure_shape_from_shape",
    "pure_shape_rhs",
    "reduced_equilibria",
    "reduced_jacobian",
    "reduced_outcomes",
    "reduced_rhs",
    "reduced_rhs_a6",
    "shape_from_pure_shape",
    "spiral_exponents",
    "split_pure_shape",
    "synchronous_blocks",
    "transverse_basis",
    "transverse_exponents",
    "transverse_matrices",
    "transverse_spectrum",
]
