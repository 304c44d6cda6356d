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

One module per part: :mod:`.variables` (1), :mod:`.manifold` (2), :mod:`.reduced` (3),
:mod:`.flow` (4), :mod:`.transverse` (5).
"""

from .flow import (
    FIGURE5_K,
    FIGURE5_STARTS,
    OUTCOMES,
    ManifoldPrediction,
    PhasePortrait,
    ReducedTrajectory,
    figure5_params,
    figure5_portrait,
    integrate_reduced,
    phase_portrait,
    predict_manifold_motion,
    reduced_outcomes,
)
from .manifold import (
    ManifoldMembership,
    manifold_distance,
    manifold_membership,
    manifold_pure_shape,
    manifold_shape,
    manifold_state,
    manifold_values,
)
from .reduced import (
    MARGIN_ATOL,
    Asymptote,
    DeltaRegion,
    ReducedEquilibrium,
    a6_angles,
    asymptote,
    classify_fixed_point,
    delta_region,
    invariance_margin,
    reduced_equilibria,
    reduced_jacobian,
    reduced_rhs,
    reduced_rhs_a6,
)
from .transverse import (
    TransverseExponents,
    attractivity_map,
    constraint_blocks,
    spiral_exponents,
    synchronous_blocks,
    transverse_basis,
    transverse_exponents,
    transverse_matrices,
    transverse_spectrum,
)
from .variables import (
    KAPPA_TILDE,
    PHI_B,
    PSI,
    PURE_SHAPE_NAMES,
    RHO_TILDE,
    RHO_TILDE_B,
    check_manifold_index,
    join_pure_shape,
    kappa_from_kappa_tilde,
    kappa_plus,
    kappa_tilde_residual,
    phi_psi_angles,
    pure_shape_closure_residual,
    pure_shape_consistency_residual,
    pure_shape_constraint_residuals,
    pure_shape_from_shape,
    pure_shape_rhs,
    shape_from_pure_shape,
    split_pure_shape,
)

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
