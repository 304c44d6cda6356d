"""The numbers docs/stability.md quotes, each from a route that is not the closed form's.

The quick start prints closed-form results (margins from the roots of the mode polynomials, the
corrected theorem, the design search); these tests recompute them from the full dynamics in
minimal coordinates (finite differences of ``full_rhs``), from the shape dynamics restricted to
the constraint manifold, or from the corrected conditions instead of the roots.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from beaconpursuit.params import PursuitParams
from beaconpursuit.theory import stability as st
from beaconpursuit.theory.design import design_orbit
from beaconpursuit.theory.equilibria import evaluate_candidate, find_equilibria

# The quick start of docs/stability.md.
P = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.1)
Q = PursuitParams.from_common(5, lam=0.6, mu=1.4, alpha0=0.4, alpha=[0.1, 0.3, -0.2, 0.25, 0.0])


def minimal_margin(params: PursuitParams, eq) -> float:
    """The largest real part of the spectrum of the full dynamics in minimal coordinates."""
    return float(np.linalg.eigvals(st.minimal_jacobian(params, eq)).real.max())


def test_quick_start_report():
    """`stable margin = -0.0820`, `(14,) (11,)`, every mode's condition holding."""
    eq = evaluate_candidate(P, (1,) * 5, 1)
    jm = st.minimal_jacobian(P, eq)
    assert jm.shape == (14, 14)  # 3n - 1 shape-space eigenvalues
    margin = minimal_margin(P, eq)
    assert round(margin, 4) == -0.0820 and margin < -st.DEFAULT_TOL  # stable
    assert st.tangent_spectrum(P, eq.shape).constraint.size == 11  # 2n + 1
    # every mode's condition holds: no eigenvalue of the whole linearisation on the
    # constraint manifold has a non-negative real part
    tangent = st.tangent_spectrum(P, eq.shape).shape_space.real.max()
    assert tangent == pytest.approx(margin, abs=1e-6)


def test_quick_start_equilibria_off_the_leftmost_branch():
    """48 equilibria of the heterogeneous system, two of them stable (m = 1 and 2)."""
    eqs = find_equilibria(Q, branch="all").equilibria
    assert len(eqs) == 48
    stable = [e.label for e in eqs if st.tangent_spectrum(Q, e.shape).shape_space.real.max() < 0]
    assert stable == ["ccw sigma=(+,+,+,+,+) m=1", "ccw sigma=(+,+,+,+,+) m=2"]


def test_quick_start_hopf_change_along_alpha0():
    """`unstable->stable at alpha0 = 0.0 hopf mode 1`: a complex pair crosses at alpha_0 = 0."""
    margins = []
    for alpha0 in (-0.01, 0.0, 0.01):
        p = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=alpha0, alpha=0.1)
        eq = evaluate_candidate(p, (1,) * 5, 1)
        ev = np.linalg.eigvals(st.minimal_jacobian(p, eq))
        margins.append(float(ev.real.max()))
        if alpha0 == 0.0:  # the pair on the imaginary axis: +-j / rho_b, not a real root
            assert np.abs(ev - 1j / eq.rho_b).min() < 1e-7
    assert margins[0] > 0 > margins[2]


def test_quick_start_map_fraction():
    """`0.100`: the share of the (alpha, alpha_0) square where the m = 1 orbit is stable.

    Point by point from the eigenvalues of the 5 x 5 blocks D_k (not the map's compiled roots),
    stable below -DEFAULT_TOL; the corrected conditions agree off the marginal points.
    """
    grid = np.linspace(-np.pi, np.pi, 201)
    stable = 0
    for alpha0 in grid:
        for alpha in grid[st.equilibrium_exists(0.5, grid, alpha0, 1, 5)]:
            sp = st.block_spectrum(0.5, 1.0, float(alpha), float(alpha0), 1, 5, method="eig")
            stable += sp.shape_space.real.max() < -st.DEFAULT_TOL
    assert round(stable / grid.size**2, 3) == 0.100
    alpha, alpha0 = np.meshgrid(grid, grid)
    holds = st.theorem_holds(0.5, alpha, alpha0, 1, 5) & st.equilibrium_exists(0.5, alpha, alpha0,
                                                                               1, 5)  # fmt: skip
    assert 0 <= holds.sum() - stable < 0.05 * stable  # the theorem also counts marginal points


def test_quick_start_design():
    """`mu = 1.051, spectral abscissa = -0.200, rho_b = 2.000`; the closed form agrees to ~1e-5."""
    d = design_orbit(5, 2.0, lam=0.5, speed=1.0, max_turn_rate=1.0)
    p = d.params
    (eq,) = [e for e in find_equilibria(p).equilibria if e.m == d.m]
    assert round(eq.rho_b, 3) == 2.000
    # the radius scales as 1 / mu: at mu = 1 the same angles give the radius 1 / a
    unit = p.replace(mu=1.0, mu_b=1.0)
    (eq1,) = [e for e in find_equilibria(unit).equilibria if e.m == d.m]
    assert round(eq1.rho_b / 2.0, 3) == 1.051 == round(float(p.mu_common), 3)
    numeric = minimal_margin(p, eq)
    assert round(numeric, 3) == -0.200
    # the optimum is a coalescence of two eigenvalues: finite differences resolve it only to ~1e-5
    assert 1e-7 < abs(numeric - d.margin) < 3e-5


def test_the_defaults_the_doc_names():
    assert st.DEFAULT_TOL == 1e-7
    sig = inspect.signature(design_orbit).parameters
    assert sig["speed"].default == 1.0 and sig["lam_bounds"].default == (0.05, 0.95)
