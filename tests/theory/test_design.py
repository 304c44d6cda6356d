"""Design of a circling orbit (theory.design): radius, stability, limits, scenario round trip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from beaconpursuit.errors import BeaconPursuitError, InvalidParameterError
from beaconpursuit.theory import stability as st
from beaconpursuit.theory.design import Design, InfeasibleDesignError, design_orbit


@pytest.fixture(scope="module")
def design5() -> Design:
    return design_orbit(5, 2.0, lam=0.5)


def test_design_has_the_radius_and_is_stable(design5):
    d = design5
    p = d.params
    assert p.is_homogeneous() and p.lam == 0.5
    assert d.equilibrium.rho_b == pytest.approx(2.0, rel=1e-12)
    a = float(st.abd_coefficients(p.lam, p.alpha[0], p.alpha0, d.m, p.n).a)
    assert p.mu_common == pytest.approx(1 / (a * 2.0), rel=1e-12)
    assert d.report.verdict == "stable" and d.margin < 0
    # The optimum of a spectral abscissa sits where eigenvalues coalesce (non-smooth), so the
    # finite-difference spectrum is only good to ~sqrt(eps) there.
    numeric = st.stability_report(p, m=d.m, method="minimal")
    assert numeric.verdict == "stable" and d.margin == pytest.approx(numeric.margin, abs=1e-4)
    assert d.turn_rate == pytest.approx(0.5) and 0 < d.decay_per_orbit < 1


def test_design_margin_beats_a_random_search(design5):
    """No random admissible (alpha, alpha0) with lam = 0.5 and any m does better."""
    rng = np.random.default_rng(21)
    N = 200_000
    al, a0 = rng.uniform(-np.pi, np.pi, (2, N))
    best = np.inf
    for m in (1, 2, 3, 4):
        r = st.stability_margin(0.5, 1.0, al, a0, m, 5)
        a = st.abd_coefficients(0.5, al, a0, m, 5).a
        val = np.where(r.exists, r.margin / (a * 2.0), np.inf)
        best = min(best, float(np.nanmin(val)))
    assert design5.margin <= best + 1e-9


def test_fixed_parameters_are_kept_and_speed_scales_the_margin():
    d = design_orbit(6, 3.0, alpha0=0.8, m=1)
    assert d.params.alpha0 == pytest.approx(0.8) and d.m == 1
    fast = design_orbit(6, 3.0, alpha0=0.8, m=1, speed=2.0)
    assert fast.margin == pytest.approx(2 * d.margin, rel=1e-6)
    assert fast.equilibrium.rho_b == pytest.approx(3.0, rel=1e-12)
    assert fast.params.lam == pytest.approx(d.params.lam, rel=1e-6)


def test_clockwise_design_is_the_mirror_image():
    ccw = design_orbit(5, 2.0, lam=0.5, m=1)
    cw = design_orbit(5, 2.0, lam=0.5, direction=-1, m=9)
    assert cw.direction == -1 and ccw.direction == 1
    assert cw.margin == pytest.approx(ccw.margin, rel=1e-6)
    assert cw.params.alpha[0] == pytest.approx(-ccw.params.alpha[0], abs=1e-5)
    assert cw.params.alpha0 == pytest.approx(-ccw.params.alpha0, abs=1e-5)


def test_limits_are_respected_or_explained():
    with pytest.raises(InfeasibleDesignError, match="max_turn_rate") as err:
        design_orbit(5, 2.0, speed=2.0, max_turn_rate=0.5)
    assert "radius >= speed / max_turn_rate = 4" in str(err.value)
    assert isinstance(err.value, BeaconPursuitError) and isinstance(err.value, ValueError)
    d = design_orbit(5, 2.0, lam=0.5, max_gain=0.4)
    assert d.params.mu_common <= 0.4 + 1e-12 and d.report.stable
    with pytest.raises(InfeasibleDesignError, match="translation"):
        design_orbit(5, 2.0, alpha0=0.0)


def test_bad_requests_name_the_argument():
    with pytest.raises(InvalidParameterError, match="`radius`"):
        design_orbit(5, -1.0)
    with pytest.raises(InvalidParameterError, match="gcd"):
        design_orbit(6, 1.0, m=2)
    with pytest.raises(InvalidParameterError, match="`m`"):
        design_orbit(6, 1.0, m=6)
    with pytest.raises(InvalidParameterError, match="`direction`"):
        design_orbit(6, 1.0, m=1, direction=-1)
    with pytest.raises(InvalidParameterError, match="`lam`"):
        design_orbit(6, 1.0, lam=1.0)


@pytest.mark.parametrize(
    ("n", "radius", "kwargs"),
    [(5, 2.0, {"lam": 0.5}), (4, 1.5, {"direction": -1, "alpha0": -1.0}), (7, 3.0, {"m": 2})],
)
def test_designed_scenario_reaches_the_radius(n, radius, kwargs):
    from beaconpursuit.files.scenario import parse_scenario
    from beaconpursuit.simulation.simulate import simulate

    d = design_orbit(n, radius, **kwargs)
    text = d.to_scenario_toml(name=f"design-{n}")
    sc = parse_scenario(text, source="design")
    assert sc.params == d.params
    traj = simulate(**sc.simulate_arguments())
    assert traj.status == "success"
    final = traj.states[-1]
    r = np.hypot(*(final[:, :2] - d.params.beacon).T)
    assert np.abs(r / radius - 1).max() < 1e-6
    # ... on the designed formation: successive agents 2 m pi / n apart about the beacon
    phi = np.arctan2(final[:, 1], final[:, 0])
    gaps = np.mod(np.diff(np.append(phi, phi[0])), 2 * math.pi)
    assert np.allclose(gaps, np.mod(2 * d.m * math.pi / n, 2 * math.pi), atol=1e-5)


def test_design_to_dict_is_json_ready(design5):
    import json

    out = json.loads(json.dumps(design5.to_dict()))
    assert out["radius"] == 2.0 and out["m"] == design5.m


def test_design_with_every_angle_fixed_only_solves_for_mu():
    """lam, alpha and alpha0 fixed: mu alone sets the radius (rho_b is proportional to 1/mu)."""
    d = design_orbit(5, 2.0, lam=0.5, alpha=0.1, alpha0=0.3)
    assert d.equilibrium.rho_b == pytest.approx(2.0, rel=1e-12)
    assert d.params.lam == 0.5
    assert d.margin < 0
