"""lambda = 0 and lambda = 1: the law is defined there, the paper's analysis is not.

PursuitParams accepts the closed interval [0, 1]; every theory function whose formulas need
0 < lambda < 1 (Theorem 1, Theorem 2's closed forms, maps, paths and report, the pure-shape
reduction, the orbit design) refuses the endpoints in one line, never returning NaN.
"""

from __future__ import annotations

import numpy as np
import pytest

import beaconpursuit.theory.equilibria as eq
import beaconpursuit.theory.pure_shape as ps
import beaconpursuit.theory.stability as st
from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.params import PursuitParams
from beaconpursuit.theory.assumptions import open_lambda
from beaconpursuit.theory.design import design_orbit

PI = np.pi


def params(lam):
    return PursuitParams.from_common(4, lam=lam, mu=1.0, alpha0=0.3, alpha=0.1)


def a6(lam):
    return PursuitParams.from_common(3, lam=lam, mu=2.0, alpha0=11 * PI / 12, alpha=7 * PI / 12)


def _state():
    # A circle of radius 1 about the beacon, headings tangent: a valid state for any lambda.
    phi = 2 * PI * np.arange(4) / 4
    return np.stack([np.cos(phi), np.sin(phi), phi + PI / 2], axis=-1)


# (name, call(lam)): each public theory function that needs lambda in (0, 1).
CALLS = {
    # Theorem 1
    "alpha_star": lambda L: eq.alpha_star(params(L), (1, 1, 1, 1), 1),
    "equilibrium_values": lambda L: eq.equilibrium_values(params(L), (1, 1, 1, 1), 1),
    "existence_conditions": lambda L: eq.existence_conditions(params(L), (1, 1, 1, 1), 1),
    "evaluate_candidate": lambda L: eq.evaluate_candidate(params(L), (1, 1, 1, 1), 1),
    "named_equilibrium": lambda L: eq.named_equilibrium(params(L), (1, 1, 1, 1), 1),
    "find_equilibria": lambda L: eq.find_equilibria(params(L)),
    "find_equilibria(all)": lambda L: eq.find_equilibria(params(L), branch="all"),
    "iter_equilibria": lambda L: list(eq.iter_equilibria(params(L))),
    "leftmost_equilibria": lambda L: eq.leftmost_equilibria(params(L)),
    "equilibrium_families": lambda L: list(eq.equilibrium_families(params(L))),
    "identify_equilibrium": lambda L: eq.identify_equilibrium(_state(), params(L)),
    # Theorem 2: closed forms (arrays of lambda), maps, paths, report
    "equilibrium_exists": lambda L: st.equilibrium_exists(L, 0.1, 0.3, 1, 4),
    "abd_coefficients": lambda L: st.abd_coefficients(L, 0.1, 0.3, 1, 4),
    "q_coefficients": lambda L: st.q_coefficients(L, 1.0, 0.1, 0.3, 1, 4),
    "linearization_blocks": lambda L: st.linearization_blocks(L, 1.0, 0.1, 0.3, 1, 4),
    "characteristic_polynomials": lambda L: st.characteristic_polynomials(
        L, 1.0, 0.1, 0.3, 1, 4, 1
    ),
    "cubic_coefficients": lambda L: st.cubic_coefficients(L, 0.1, 0.3, 1, 4, 1),
    "factor_polynomials": lambda L: st.factor_polynomials(L, 1.0, 0.1, 0.3, 1, 4, 1),
    "theorem_conditions": lambda L: st.theorem_conditions(L, 0.1, 0.3, 1, 4, 1),
    "mode_conditions_hold": lambda L: st.mode_conditions_hold(L, 0.1, 0.3, 1, 4, 1),
    "corollary_one": lambda L: st.corollary_one(L, 0.1, 0.3, 1, 4),
    "corollary_two": lambda L: st.corollary_two(L, 0.1, 0.3, 1, 4),
    "spectral_abscissa": lambda L: st.spectral_abscissa(L, 1.0, 0.1, 0.3, 1, 4),
    "stability_margin": lambda L: st.stability_margin(L, 1.0, 0.1, 0.3, 1, 4),
    "theorem_holds": lambda L: st.theorem_holds(L, 0.1, 0.3, 1, 4),
    "mode_eigenvalues": lambda L: st.mode_eigenvalues(L, 1.0, 0.1, 0.3, 1, 4, 1),
    "block_spectrum": lambda L: st.block_spectrum(L, 1.0, 0.1, 0.3, 1, 4),
    "lambda in an array": lambda L: st.stability_margin([0.5, L], 1.0, 0.1, 0.3, 1, 4),
    "stability_map(lam)": lambda L: st.stability_map(
        ("alpha", [0.1, 0.2]), ("alpha0", [0.3, 0.4]), n=4, m=1, lam=L
    ),
    "stability_map(lam axis)": lambda L: st.stability_map(
        ("lam", [0.5, L]), ("alpha0", [0.3, 0.4]), n=4, m=1, alpha=0.1
    ),
    "stability_along_path": lambda L: st.stability_along_path(params(L), "mu", [1.0, 2.0], m=1),
    "stability_along_path(lam)": lambda L: st.stability_along_path(
        params(0.5), "lam", [0.5, L], m=1
    ),
    "stability_report": lambda L: st.stability_report(params(L), m=1),
    "stability_report(minimal)": lambda L: st.stability_report(
        params(L), eq.leftmost_equilibria(params(0.5))[0].place(), method="minimal"
    ),
    # the pure-shape reduction (Secs. 6-7)
    "reduced_rhs": lambda L: ps.reduced_rhs(0.0, [0.5, 1.0], a6(L), 1),
    "reduced_jacobian": lambda L: ps.reduced_jacobian(a6(L), 1, 0.5, 1.0),
    "reduced_equilibria": lambda L: ps.reduced_equilibria(a6(L), 1),
    "invariance_margin": lambda L: ps.invariance_margin(a6(L), 1),
    "delta_region": lambda L: ps.delta_region(a6(L), 1),
    "asymptote": lambda L: ps.asymptote(a6(L), 1),
    "integrate_reduced": lambda L: ps.integrate_reduced(a6(L), 1, (0.5, 1.0), t_max=1.0),
    "reduced_outcomes": lambda L: ps.reduced_outcomes([a6(0.5), a6(L)], 1, (0.5, 1.0)),
    "phase_portrait": lambda L: ps.phase_portrait(a6(L), 1, grid=(5, 5)),
    "predict_manifold_motion": lambda L: ps.predict_manifold_motion(
        a6(L), ps.manifold_state(3, 1, 0.5, 1.0)
    ),
    "synchronous_blocks": lambda L: ps.synchronous_blocks(a6(L), 1, 0.5, 1.0),
    "transverse_matrices": lambda L: ps.transverse_matrices(a6(L), 1, 0.5, 1.0),
    "transverse_spectrum": lambda L: ps.transverse_spectrum(a6(L), 1, 0.5, 1.0),
    "spiral_exponents": lambda L: ps.spiral_exponents(a6(L), 1),
    "transverse_exponents": lambda L: ps.transverse_exponents(a6(L), 1, 0.5, 1.0, s_final=1.0),
    "attractivity_map": lambda L: ps.attractivity_map(3, 1, [0.3], [0.2], lam=L, s_final=1.0),
    # the orbit design
    "design_orbit": lambda L: design_orbit(4, 2.0, lam=L),
}


@pytest.mark.parametrize("lam", [0.0, 1.0])
@pytest.mark.parametrize("name", sorted(CALLS))
def test_theory_refuses_the_endpoints_in_one_line(name, lam):
    with pytest.raises(InvalidParameterError) as info:
        CALLS[name](lam)
    text = str(info.value)
    assert "\n" not in text
    assert "needs lambda (`lam`) in the open interval (0, 1)" in text
    assert f"got {lam!r}" in text


@pytest.mark.parametrize("name", sorted(CALLS))
def test_the_same_calls_run_inside_the_interval(name):
    """The refusal comes from lambda alone: at lambda = 0.5 every call above runs."""
    CALLS[name](0.5)


def test_the_checker_names_the_analysis_and_the_index():
    assert open_lambda("Theorem 1", 0.25) == 0.25
    np.testing.assert_array_equal(open_lambda("Theorem 2", [0.1, 0.9]), [0.1, 0.9])
    at = r"^Theorem 2 needs lambda .* got 1.0 at index \(1, 0\)$"
    with pytest.raises(InvalidParameterError, match=at):
        open_lambda("Theorem 2", [[0.5, 0.5], [1.0, 0.2]])
    with pytest.raises(InvalidParameterError, match="`lam` must be finite"):
        open_lambda("Theorem 1", float("nan"))


@pytest.mark.parametrize("n", [3, 5])
def test_design_never_proposes_lambda_outside_the_open_interval(n):
    """With lambda searched, the design stays inside lam_bounds, itself inside (0, 1), even when
    the bounds come within 1e-3 of the endpoints (the logistic map of the refinement)."""
    for bounds in ((0.05, 0.95), (1e-3, 1.0 - 1e-3)):
        d = design_orbit(n, 1.5, lam_bounds=bounds)
        assert bounds[0] <= d.params.lam <= bounds[1]
        assert 0.0 < d.params.lam < 1.0
    for bad in ((0.0, 0.5), (0.5, 1.0), (-0.1, 0.5)):
        with pytest.raises(InvalidParameterError, match="lam_bounds"):
            design_orbit(n, 1.5, lam_bounds=bad)
