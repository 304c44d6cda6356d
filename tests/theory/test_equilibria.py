"""Circling equilibria (Theorem `prop:existenceProp`): closed forms against independent numerics.

Routes: fixed points of `CL_dynamics_n_simplified`; relative equilibria of the full-space law
(`full_rhs`) in the plane; the constraints `FINAL_Constraint_1/2`; root finding on the full-space
relative-equilibrium equations from seeded random starts (completeness); Sec. 7 closed forms.
"""

from __future__ import annotations

import itertools
import json
import math
import pathlib
import re

import numpy as np
import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st
from scipy.optimize import root

from beaconpursuit._types import wrap_angle
from beaconpursuit.errors import BeaconPursuitError, InvalidParameterError
from beaconpursuit.params import PursuitParams
from beaconpursuit.system.dynamics import full_rhs, shape_rhs_simplified
from beaconpursuit.system.shape import constraint_residuals, shape_from_state, state_from_shape
from beaconpursuit.theory.equilibria import (
    MAX_FULL_ENUMERATION_N,
    Equilibrium,
    EquilibriumFamily,
    RejectedCandidate,
    alpha_star,
    equilibrium_families,
    equilibrium_values,
    evaluate_candidate,
    existence_conditions,
    find_equilibria,
    identify_equilibrium,
    iter_equilibria,
    leftmost_equilibria,
    m_period,
)

PI = math.pi


def common(n, alpha, *, lam=0.5, mu=1.0, alpha0=PI / 4, speed=1.0, beacon=(0.0, 0.0)):
    return PursuitParams.from_common(
        n, lam=lam, mu=mu, alpha0=alpha0, alpha=alpha, speed=speed, beacon=beacon
    )


FIG2 = common(10, [PI / 6] * 3 + [PI / 7] * 3 + [PI / 8] * 4, lam=0.5, mu=1.0, alpha0=PI / 4)
FIG4 = common(3, 7 * PI / 12, lam=0.5, mu=2.0, alpha0=11 * PI / 12)

# Heterogeneous cases with many equilibria (lam cos alpha0 > 1 - lam: positive_1 always holds).
CASES = [
    common(2, [0.4, -1.0], lam=0.6, alpha0=0.2),
    common(3, [0.3, 1.2, -0.5], lam=0.7, alpha0=0.1, mu=1.7),
    common(3, [2.0, -0.4, 0.9], lam=0.45, alpha0=-0.6, mu=0.8, beacon=(1.0, -2.0)),
    common(4, [0.3, 1.2, -0.5, 0.8], lam=0.7, alpha0=0.0),
    common(4, [-0.2, 0.9, 2.2, -1.4], lam=0.6, alpha0=0.4, mu=2.5, speed=1.7),
]


def assert_relative_equilibrium(eq: Equilibrium, p: PursuitParams, phase: float = 0.3) -> None:
    """Both routes: a fixed point of the shape dynamics, and rigid circling in the plane."""
    with np.errstate(all="raise", under="ignore"):
        scale = 1.0 + p.mu_common + 1.0 / eq.rho_b + 1.0 / float(np.min(eq.rho))
        assert np.abs(shape_rhs_simplified(0.0, eq.shape, p)).max() < 1e-12 * scale
        assert np.abs(constraint_residuals(eq.shape)).max() < 1e-12 * max(1.0, eq.rho_b)
        state = eq.place(p.beacon, phase=phase)
        f = full_rhs(0.0, state, p)
        rel = state[:, :2] - p.beacon
        radius = np.hypot(rel[:, 0], rel[:, 1])
        np.testing.assert_allclose(radius, eq.rho_b, rtol=1e-12)
        radial = np.einsum("ik,ik->i", f[:, :2], rel) / radius
        assert np.abs(radial).max() < 1e-12 * p.speed_common
        nu = p.speed_common
        np.testing.assert_allclose(f[:, 2], eq.angular_speed, rtol=1e-10, atol=1e-12)
        assert eq.angular_speed == pytest.approx(eq.direction * nu / eq.rho_b, rel=1e-14)
        # Rotation about the beacon at the common angular speed: v_i = Omega J (r_i - b).
        v = eq.angular_speed * np.stack([-rel[:, 1], rel[:, 0]], axis=-1)
        np.testing.assert_allclose(f[:, :2], v, atol=1e-12 * nu)
        back = shape_from_state(state, p.beacon)
        diff = back - eq.shape
        diff[:, [1, 2, 4]] = wrap_angle(diff[:, [1, 2, 4]])
        assert np.abs(diff).max() < 1e-10 * max(1.0, eq.rho_b)


def shape_gap(a: Equilibrium, b: Equilibrium) -> float:
    d = a.shape - b.shape
    d[:, [1, 2, 4]] = wrap_angle(d[:, [1, 2, 4]])
    return float(np.abs(d).max())


# -- closed forms ------------------------------------------------------------------------------


def test_alpha_star_soln_and_leftmost_special_case():
    p = CASES[3]
    s = float(np.sum(p.alpha))
    assert alpha_star(p, (1, 1, -1, 1), 3) == pytest.approx(((3 + 3 - 4) * PI - s) / 2)
    assert alpha_star(p, (1,) * 4, 5) == pytest.approx(5 * PI / 4 - s / 4)  # alpha_soln_special
    with pytest.raises(InvalidParameterError, match="2M - n = 0"):
        alpha_star(p, (1, -1, 1, -1), 0)
    with pytest.raises(InvalidParameterError, match="sigma"):
        alpha_star(p, (1, 0, 1, 1), 0)


def test_sec7_closed_forms_under_a4():
    # Leftmost branch under A4: kappa_i = m pi / n, and rho_1 from `eqn:rho1_equilibrium`.
    n, lam, mu, a0, a = 5, 0.4, 1.3, 0.7, 0.35
    p = common(n, a, lam=lam, mu=mu, alpha0=a0)
    eqs = leftmost_equilibria(p)
    ccw = [e for e in eqs if e.direction == 1]
    for e in ccw:
        k = e.m
        np.testing.assert_allclose(e.kappa, k * PI / n, atol=1e-14)
        den = mu * ((1 - lam) * math.sin(k * PI / n - a) + lam * math.cos(a0))
        assert e.rho[0] == pytest.approx(2 * lam * math.sin(k * PI / n) / den, rel=1e-13)
    # m in 1..n-1 ccw, n+1..2n-1 cw (m = 0 and m = n put agents on top of each other).
    assert {e.m for e in ccw} <= set(range(1, n))
    assert {e.m for e in eqs if e.direction == -1} == {e.m + n for e in ccw}


def test_figure2_leftmost_branch():
    eqs = leftmost_equilibria(FIG2)
    ccw = {e.m: e for e in eqs if e.direction == 1}
    assert sorted(ccw) == [1, 2, 3, 4, 6, 7, 8, 9]
    # sum alpha_i = 10 pi / 7, so alpha* = (m pi - 10 pi / 7) / 10 and, with lam = 1/2, mu = 1,
    # rho_b = 1 / (cos(pi/4) + sin(alpha*)).
    for m, e in ccw.items():
        a = (m * PI - 10 * PI / 7) / 10
        assert e.alpha_star == pytest.approx(a, abs=1e-14)
        assert e.rho_b == pytest.approx(1 / (math.cos(PI / 4) + math.sin(a)), rel=1e-13)
    assert ccw[1].rho_b == pytest.approx(1.745586, abs=1e-6)
    # At m = 5 agents 3 and 5 (and 4 and 6) share a point.
    res = find_equilibria(FIG2)
    coincident = [r for r in res.rejected if r.code == "coincident"]
    assert {(r.direction, r.m) for r in coincident} == {(1, 5), (-1, 15)}
    loose = evaluate_candidate(FIG2, (1,) * 10, 5, allow_coincident=True)
    assert isinstance(loose, Equilibrium)
    assert_relative_equilibrium(loose, FIG2)
    for e in eqs:
        assert_relative_equilibrium(e, FIG2)


def test_figure4_has_no_equilibrium_and_says_why():
    for branch in ("leftmost", "all"):
        res = find_equilibria(FIG4, branch=branch)
        assert len(res) == 0 and res.families == () and res.complete
        assert "no circling equilibrium" in res.reason and "boundary" in res.reason
        # alpha* = 75 deg with alpha_0 = 165 deg: exactly rho_b -> infinity and rho_i = 0.
        codes = {(r.direction, r.m): r.code for r in res.rejected if r.M == 3}
        assert codes[(1, 3)] == "rho_b_infinite" and codes[(-1, 0)] == "rho_b_infinite"
    assert list(iter_equilibria(FIG4)) == []
    json.dumps(res.to_dict())


# -- every enumerated equilibrium is one, by two routes ----------------------------------------


@pytest.mark.parametrize("p", CASES, ids=lambda p: f"n{p.n}")
def test_enumerated_are_relative_equilibria_and_distinct(p):
    res = find_equilibria(p, branch="all")
    assert len(res) > 0 and res.reason == ""
    for e in res:
        assert_relative_equilibrium(e, p)
        assert p.n < 2 * e.M and 0 <= e.m < m_period(p.n, e.M)
        check = existence_conditions(p, e.sigma, e.m, direction=e.direction)
        assert check.holds and (check.spacing_margin > 0).all() and check.radius_margin > 0
    for a, b in itertools.combinations(res.equilibria, 2):
        assert a.key != b.key
        assert a.direction != b.direction or shape_gap(a, b) > 1e-6
    assert [e.key for e in res] == [e.key for e in iter_equilibria(p)]
    assert [e.key for e in iter_equilibria(p, limit=3)] == [e.key for e in res][:3]
    json.dumps(res.to_dicts())


def test_common_speed_scales_angular_speed_only():
    slow, fast = CASES[1], CASES[1].replace(speed=3.0)
    pairs = list(zip(leftmost_equilibria(slow), leftmost_equilibria(fast), strict=True))
    assert pairs  # the loop below holds the assertions
    for a, b in pairs:
        np.testing.assert_array_equal(a.shape, b.shape)
        assert b.angular_speed == pytest.approx(3.0 * a.angular_speed)
        assert_relative_equilibrium(b, fast)


def test_place_agrees_with_state_from_shape():
    p = CASES[4]
    found = list(find_equilibria(p, branch="all"))
    assert len(found) >= 2  # the loop below holds the assertions
    for e in found:
        phase = 0.7
        placed = e.place(p.beacon, phase=phase)
        rebuilt = state_from_shape(e.shape, p.beacon, heading0=phase + e.direction * PI / 2)
        np.testing.assert_allclose(placed[:, :2], rebuilt[:, :2], atol=1e-12)
        np.testing.assert_allclose(wrap_angle(placed[:, 2] - rebuilt[:, 2]), 0.0, atol=1e-12)


# -- the clockwise case, the m period and the duplicates ---------------------------------------


@pytest.mark.parametrize("p", CASES, ids=lambda p: f"n{p.n}")
def test_clockwise_is_proposition4_at_m_hat(p):
    # CoNd__2 at (sigma, m)  <=>  Proposition_4 at (sigma, m_hat = m + 2M - n), as the proof says.
    n, held = p.n, 0
    for sigma in itertools.product((1, -1), repeat=n):
        M = sigma.count(1)
        if n == 2 * M:
            continue
        for m in range(-m_period(n, M), m_period(n, M)):
            cw = existence_conditions(p, sigma, m, direction=-1)
            ccw_hat = existence_conditions(p, sigma, m + 2 * M - n, direction=1)
            assert cw.holds == ccw_hat.holds
            if cw.holds:
                held += 1
                # ... but the clockwise values come from m, not m_hat.
                _kappa, rho_b, rho = equilibrium_values(p, sigma, m, direction=-1)
                assert rho_b > 0 and (rho > 0).all()
                _, rho_b_hat, rho_hat = equilibrium_values(p, sigma, m + 2 * M - n, direction=-1)
                assert rho_b_hat != pytest.approx(rho_b) or (rho_hat < 0).any()
    assert held > 0  # the branch above ran


@pytest.mark.parametrize("p", CASES, ids=lambda p: f"n{p.n}")
def test_twins_flips_and_period(p):
    eqs = find_equilibria(p, branch="all").equilibria
    assert eqs  # the loop below holds the assertions
    keys = {e.key for e in eqs}
    for e in eqs:
        q = 2 * e.M - p.n
        # Period 2|2M - n| in m, and (sigma, m) ~ (-sigma, m).
        for sigma, m in ((e.sigma, e.m + 2 * q), (tuple(-v for v in e.sigma), e.m)):
            again = evaluate_candidate(p, sigma, m, direction=e.direction)
            assert isinstance(again, Equilibrium) and again.key == e.key
            assert shape_gap(again, e) < 1e-12
        # The reversed-heading twin: direction -s at m - (2M - n), same radius and positions.
        twin_key = (-e.direction, e.sigma, (e.m - q) % (2 * q))
        assert twin_key in keys
        twin = next(t for t in eqs if t.key == twin_key)
        assert twin.rho_b == pytest.approx(e.rho_b)
        a, b = e.place(phase=0.2), twin.place(phase=0.2)
        np.testing.assert_allclose(a[:, :2], b[:, :2], atol=1e-12)
        np.testing.assert_allclose(wrap_angle(a[:, 2] - b[:, 2] - PI), 0.0, atol=1e-12)


def test_cos_alpha_star_zero_shapes_are_named_once():
    # n = 3, sum alpha = pi / 2: alpha*(leftmost, m=2) = pi / 2 and alpha*(M=2, m=0) = -3 pi / 2,
    # so every sign pattern gives one shape with kappa_i = alpha_i + pi / 2.
    p = common(3, [0.2, 0.5, PI / 2 - 0.7], lam=0.7, alpha0=0.1)
    res = find_equilibria(p, branch="all")
    for a, b in itertools.combinations(res.equilibria, 2):
        assert a.direction != b.direction or shape_gap(a, b) > 1e-6
    named = evaluate_candidate(p, (1, 1, -1), 0, direction=1)
    assert isinstance(named, Equilibrium) and named.key == (1, (1, 1, 1), 2)
    assert named.key in {e.key for e in res}


# -- completeness: root finding on the full-space relative-equilibrium equations ---------------


def _rigid_rotation_roots(p: PursuitParams, starts: int, rng: np.random.Generator):
    """Minimal coordinates: angles about the beacon (phi_0 = 0), radius, tangential headings."""
    n, nu = p.n, p.speed_common

    def place(z, s):
        phi = np.concatenate([[0.0], z[: n - 1]])
        R = math.exp(min(max(z[n - 1], -12.0), 12.0))
        xy = p.beacon + R * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
        return np.concatenate([xy, (phi + s * PI / 2)[:, None]], axis=-1), R

    found = []
    for s in (1, -1):

        def residual(z, s=s):
            state, R = place(z, s)
            try:
                return R * full_rhs(0.0, state, p)[:, 2] / nu - s  # heading rate = s nu / R
            except (ZeroDivisionError, BeaconPursuitError):
                return np.full(n, 1e6)

        for _ in range(starts):
            z0 = np.r_[rng.uniform(0, 2 * PI, n - 1), math.log(p.lam / p.mu_common)]
            z0[-1] += rng.uniform(-1.5, 3.0)
            sol = root(residual, z0, method="lm")
            if sol.success and np.abs(residual(sol.x)).max() < 1e-11:
                found.append(place(sol.x, s)[0])
    return found


def _generic_roots(p: PursuitParams, starts: int, rng: np.random.Generator):
    """Generic coordinates: positions (y_0 = 0 removes the rotation), headings and Omega, with
    every agent moving as v_i = Omega J (r_i - b), heading rate Omega (nothing assumes circles)."""
    n, b = p.n, p.beacon

    def unpack(z):
        xy = np.concatenate([[z[0], 0.0], z[1 : 2 * n - 1]]).reshape(n, 2) + b
        return np.concatenate([xy, z[2 * n - 1 : 3 * n - 1, None]], axis=-1), z[-1]

    def residual(z):
        state, om = unpack(z)
        try:
            f = full_rhs(0.0, state, p)
        except (ZeroDivisionError, BeaconPursuitError):
            return np.full(3 * n, 1e6)
        rel = state[:, :2] - b
        return np.concatenate([f[:, 0] + om * rel[:, 1], f[:, 1] - om * rel[:, 0], f[:, 2] - om])

    found = []
    for _ in range(starts):
        R = p.lam / p.mu_common * math.exp(rng.uniform(-1.0, 3.0))
        z0 = np.concatenate(
            [rng.normal(0.0, R, 2 * n - 1), rng.uniform(-PI, PI, n), [rng.choice([-1, 1]) / R]]
        )
        z0[0] = abs(z0[0])
        sol = root(residual, z0, method="hybr")
        if sol.success and np.abs(residual(sol.x)).max() < 1e-11:
            found.append(unpack(sol.x)[0])
    return found


@pytest.mark.parametrize(
    ("p", "seed_", "generic"),
    [(CASES[0], 1, True), (CASES[1], 2, True), (CASES[2], 3, False), (CASES[3], 4, True),
     (CASES[4], 5, False)],
    ids=["n2", "n3", "n3b", "n4", "n4b"],
)  # fmt: skip
def test_root_finding_finds_nothing_the_enumeration_misses(p, seed_, generic):
    rng = np.random.default_rng(seed_)
    enumerated = {e.key for e in find_equilibria(p, branch="all", allow_coincident=True)}
    roots = _rigid_rotation_roots(p, 100, rng)
    if generic:
        roots += _generic_roots(p, 120, rng)
    assert len(roots) > 20
    hit = set()
    for state in roots:
        match = identify_equilibrium(state, p, tol=1e-7, allow_coincident=True)
        assert match.matched, match.reason
        assert match.equilibrium.key in enumerated
        hit.add(match.equilibrium.key)
    assert hit == enumerated  # and the random search reaches every enumerated one


def test_root_finding_on_a_family():
    # n = 4, sum alpha = pi: a continuum (2M = n) beside the isolated equilibria.
    # The theorem is complete at every distance: the roots include an orbit with rho_3 below
    # the collision distance (7.4e-5), so nothing is left out here (min_distance=0).
    p = common(4, [0.3, 1.2, -0.5, PI - 1.0], lam=0.7, alpha0=0.0)
    res = find_equilibria(p, branch="all", min_distance=0.0)
    assert res.families
    rng = np.random.default_rng(11)
    members = 0
    for state in _rigid_rotation_roots(p, 60, rng):
        match = identify_equilibrium(state, p, tol=1e-7, min_distance=0.0)
        assert match.matched, match.reason
        if match.equilibrium.in_family:
            members += 1
            fam = next(f for f in res.families if f.sigma == match.equilibrium.sigma)
            assert fam.direction_at(match.equilibrium.alpha_star) == match.equilibrium.direction
        else:
            assert match.equilibrium.key in {e.key for e in res}
    assert members > 0


# -- the 2M - n = 0 family ---------------------------------------------------------------------


def test_family_members_are_fixed_points():
    p = common(2, [0.3, -0.3], lam=0.5, mu=1.0, alpha0=0.0)
    fams = list(equilibrium_families(p))
    assert len(fams) == 1
    fam = fams[0]
    assert isinstance(fam, EquilibriumFamily) and fam.sigma == (1, -1) and fam.m == 1
    assert {s for _, _, s in fam.arcs} == {1, -1}
    members = fam.members(per_arc=5)
    assert len(members) == 10
    for e in members:
        assert e.in_family and fam.direction_at(e.alpha_star) == e.direction
        assert_relative_equilibrium(e, p)
    # A distinct shape for each alpha*: a genuine continuum.
    assert shape_gap(members[0], members[1]) > 1e-3
    lo, _hi, _ = fam.arcs[0]
    with pytest.raises(InvalidParameterError, match="no member"):
        fam.member(lo)  # the arcs are open: the end point is on the boundary
    res = find_equilibria(p, branch="all")
    assert res.families and res.reason == ""
    json.dumps(res.to_dict())


def test_family_needs_sum_alpha_multiple_of_pi():
    p = common(4, [0.3, 1.2, -0.5, 0.8], lam=0.7, alpha0=0.0)
    assert list(equilibrium_families(p)) == []
    res = find_equilibria(p, branch="all")
    assert any(r.code == "no_closure" and r.M == 2 for r in res.rejected)
    assert list(equilibrium_families(common(3, [1.0, 1.0, PI - 2.0]))) == []  # odd n: none


# -- boundary cases are rejected ---------------------------------------------------------------


def test_boundary_candidates_are_rejected_with_reason():
    p = common(4, 0.3, lam=0.5, alpha0=0.2)  # A4: kappa_i = m pi / 4
    eqs = leftmost_equilibria(p)
    assert {e.m for e in eqs} == {1, 3, 5, 7}  # m = 2, 6 stack agents 0, 2 and 1, 3
    res = find_equilibria(p)
    codes = {(r.direction, r.m): r.code for r in res.rejected}
    assert codes[(1, 0)] == "rho_zero" and codes[(1, 4)] == "rho_zero"  # kappa = 0, pi
    assert codes[(1, 2)] == "coincident" and codes[(-1, 6)] == "coincident"
    assert all(r.boundary for r in res.rejected if r.code in {"rho_zero", "coincident"})
    m2 = evaluate_candidate(p, (1,) * 4, 2)
    assert isinstance(m2, RejectedCandidate) and "agents 1 and 3" in m2.reason
    stacked = evaluate_candidate(p, (1,) * 4, 2, allow_coincident=True)
    assert isinstance(stacked, Equilibrium)
    assert_relative_equilibrium(stacked, p)
    # rho_b -> infinity: lam cos(alpha_0) + (1 - lam) sin(alpha*) = 0 exactly.
    a = 0.4
    edge = common(3, a, lam=0.5, alpha0=PI / 2 + math.asin(math.sin(2 * PI / 3 - a)))
    check = existence_conditions(edge, (1, 1, 1), 2, direction=1)
    assert not check.holds and check.code == "rho_b_infinite"
    assert 2 not in {e.m for e in leftmost_equilibria(edge) if e.direction == 1}
    # A mixed branch on the boundary: M = 2, alpha*(m=0) = -pi - 0.2, so sigma_0 = +1 gives
    # sin(alpha* + alpha_0) = 0.
    mixed = find_equilibria(common(3, [0.2, 0.5, -0.5], lam=0.7, alpha0=0.1), branch="all")
    zero = [r for r in mixed.rejected if r.M == 2 and r.code == "rho_zero"]
    assert zero and all(r.boundary and r.sigma is not None and r.sigma[0] == 1 for r in zero)
    assert all(e.M == 3 for e in mixed)
    # An empty family: sum alpha_i = 0 but positive_1 needs s sin(alpha*) > 1.
    empty = find_equilibria(common(2, [0.3, -0.3], alpha0=PI), branch="all")
    assert len(empty) == 0 and empty.families == ()
    assert any(r.code == "family_empty" for r in empty.rejected) and empty.reason


def test_validation_errors():
    with pytest.raises(InvalidParameterError, match="A2"):
        find_equilibria(PursuitParams(3, 0.5, mu=1.0, mu_b=2.0, alpha=0.1, alpha_b=0.2))
    with pytest.raises(InvalidParameterError, match="A1"):
        leftmost_equilibria(PursuitParams(3, 0.5, 1.0, 1.0, 0.1, 0.2, speed=[1, 2, 1]))
    with pytest.raises(InvalidParameterError, match="branch"):
        find_equilibria(CASES[0], branch="middle")
    with pytest.raises(InvalidParameterError, match="direction"):
        existence_conditions(CASES[0], (1, 1), 1, direction=0)
    big = common(MAX_FULL_ENUMERATION_N + 1, 0.1)
    with pytest.raises(InvalidParameterError, match="leftmost"):
        find_equilibria(big, branch="all")
    with pytest.raises(InvalidParameterError, match="limit"):
        next(iter_equilibria(big))
    with pytest.raises(InvalidParameterError, match="shape"):
        identify_equilibrium(np.zeros((2, 3)), big)


def test_large_n_leftmost_and_limited_full_enumeration():
    rng = np.random.default_rng(7)
    p = common(400, rng.uniform(-0.3, 0.3, 400), lam=0.5, alpha0=0.3)
    eqs = leftmost_equilibria(p)
    assert len(eqs) > 100
    assert_relative_equilibrium(eqs[len(eqs) // 2], p)
    res = find_equilibria(p, branch="all", limit=25)
    assert len(res) == 25 and not res.complete
    assert [e.M for e in res] == sorted((e.M for e in res), reverse=True)  # grouped by M
    lower = list(iter_equilibria(common(25, rng.uniform(-2, 2, 25)), limit=40))
    assert len(lower) == 40 and lower[-1].M < 25


# -- identify_equilibrium ----------------------------------------------------------------------


def test_identify_round_trip_and_perturbation():
    p = CASES[3]
    rng = np.random.default_rng(3)
    for e in find_equilibria(p, branch="all"):
        state = e.place(p.beacon, phase=rng.uniform(-PI, PI))
        match = identify_equilibrium(state, p)
        assert match and match.equilibrium.key == e.key and match.distance < 1e-10
        noisy = state + rng.normal(0.0, 1e-4, state.shape)
        near = identify_equilibrium(noisy, p, tol=1e-2)
        assert near.matched and near.equilibrium.key == e.key and 1e-6 < near.distance < 1e-2
        far = identify_equilibrium(noisy, p, tol=1e-7)
        assert not far.matched and far.equilibrium.key == e.key and "away" in far.reason
    random_state = np.c_[rng.normal(0, 3, (4, 2)), rng.uniform(-PI, PI, 4)]
    assert not identify_equilibrium(random_state, p).matched


def test_identify_large_n_without_enumeration():
    rng = np.random.default_rng(9)
    n = 64
    p = common(n, rng.uniform(-0.4, 0.4, n), lam=0.6, alpha0=0.1)
    e = leftmost_equilibria(p)[3]
    match = identify_equilibrium(e.place(p.beacon, phase=2.0), p)
    assert match.matched and match.equilibrium.key == e.key
    q = common(n, rng.uniform(-2, 2, n), lam=0.7, alpha0=0.0)
    for mixed in iter_equilibria(q, limit=20):
        assert n > mixed.M
        match = identify_equilibrium(mixed.place(q.beacon, phase=-1.0), q)
        assert match.matched and match.equilibrium.key == mixed.key


# -- property tests ----------------------------------------------------------------------------


@st.composite
def parameters(draw):
    n = draw(st.integers(2, 5))
    alpha = draw(st.lists(st.floats(-PI, PI, allow_subnormal=False), min_size=n, max_size=n))
    return common(
        n,
        alpha,
        lam=draw(st.floats(0.05, 0.95)),
        mu=draw(st.floats(0.2, 3.0)),
        alpha0=draw(st.floats(-PI, PI)),
    )


@seed(20240611)
@settings(max_examples=40, deadline=None)
@given(parameters())
def test_property_every_equilibrium_is_a_relative_equilibrium(p):
    res = find_equilibria(p, branch="all")
    assert bool(res.equilibria or res.families) == (res.reason == "")
    for e in res:
        assert_relative_equilibrium(e, p)
        assert identify_equilibrium(e.place(p.beacon, phase=1.1), p).equilibrium.key == e.key
    for a, b in itertools.combinations(res.equilibria, 2):
        assert a.direction != b.direction or shape_gap(a, b) > 1e-6
    ccw = sum(e.direction == 1 for e in res)
    assert 2 * ccw == len(res)  # every equilibrium has its reversed-heading twin


@seed(424242)
@settings(max_examples=30, deadline=None)
@given(parameters(), st.integers(1, 4))
def test_property_cyclic_relabelling(p, k):
    k %= p.n
    rolled = p.replace(alpha=np.roll(p.alpha, -k))
    a = {(e.direction, e.sigma[k:] + e.sigma[:k], e.m) for e in find_equilibria(p, branch="all")}
    b = {e.key for e in find_equilibria(rolled, branch="all")}
    assert a == b


@seed(777)
@settings(max_examples=30, deadline=None)
@given(parameters())
def test_property_mirror_swaps_directions(p):
    mirror = p.replace(alpha=-p.alpha, alpha_b=-p.alpha_b)
    ours = find_equilibria(p, branch="all").equilibria
    theirs = {e.key: e for e in find_equilibria(mirror, branch="all")}
    assert len(ours) == len(theirs)
    for e in ours:
        q = 2 * e.M - p.n
        twin = theirs[(-e.direction, e.sigma, (2 * (p.n - e.M) - e.m) % (2 * q))]
        np.testing.assert_allclose(wrap_angle(twin.kappa + e.kappa), 0.0, atol=1e-9)
        assert twin.rho_b == pytest.approx(e.rho_b)


def test_user_guide_example_runs():
    guide = pathlib.Path(__file__).resolve().parents[2] / "docs" / "equilibria.md"
    blocks = re.findall(r"```python\n(.*?)```", guide.read_text(), flags=re.S)
    assert blocks
    for block in blocks:
        exec(compile(block, str(guide), "exec"), {})


# -- plain names: named_equilibrium, include_coincident ------------------------------------------


def test_plain_aliases_of_evaluate_candidate_and_allow_coincident():
    import beaconpursuit as bp
    from beaconpursuit.errors import InvalidParameterError as Invalid

    assert bp.named_equilibrium is bp.evaluate_candidate
    p = PursuitParams.from_common(6, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    plain = find_equilibria(p, branch="all")
    both = find_equilibria(p, branch="all", allow_coincident=True)
    alias = find_equilibria(p, branch="all", include_coincident=True)
    assert len(both) > len(plain)  # n = 6 has orbits where non-neighbours share a point
    assert [e.label for e in alias] == [e.label for e in both]
    extra = next(e for e in both if e.label not in {q.label for q in plain})
    got = bp.named_equilibrium(p, extra.sigma, extra.m, include_coincident=True)
    assert got.label == extra.label
    assert not isinstance(bp.named_equilibrium(p, extra.sigma, extra.m), type(extra))
    with pytest.raises(Invalid, match="alias of `allow_coincident`"):
        find_equilibria(p, allow_coincident=True, include_coincident=False)
    with pytest.raises(Invalid, match="`include_coincident` must be True or False"):
        find_equilibria(p, include_coincident="yes")
