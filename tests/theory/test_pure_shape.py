"""Pure-shape manifolds (Secs. `sec:Pure_Shape`, `sec:reducedDynamics`) and their attractivity.

Every fact is checked twice where possible: against the paper's closed form and against an
independent numeric route (the chain rule on `CL_dynamics_n_simplified`, finite differences,
full-space simulation, Theorem 1's equilibrium values computed here from
`eqn:equilibriumValuesFromTheorem`).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import null_space
from scipy.optimize import linear_sum_assignment

from beaconpursuit import (
    CoincidentAgentsError,
    InvalidParameterError,
    PursuitParams,
    ShapeError,
    constraint_residuals,
    full_rhs,
    shape_from_state,
    shape_rhs_simplified,
)
from beaconpursuit._types import wrap_angle
from beaconpursuit.theory import pure_shape as ps

PI = math.pi
FIG5 = {"lam": 0.5, "mu": 2.0, "alpha0": 11 * PI / 12, "alpha": 7 * PI / 12}


def random_params(rng, n, **fixed):
    kw = {
        "lam": rng.uniform(0.05, 0.95),
        "mu": rng.uniform(0.3, 3.0),
        "alpha0": rng.uniform(-PI, PI),
        "alpha": rng.uniform(-PI, PI),
        "speed": rng.uniform(0.5, 2.0),
        "beacon": rng.normal(size=2),
    }
    kw.update(fixed)
    return PursuitParams.from_common(n, **kw)


def random_state(rng, n, scale=3.0):
    r = rng.normal(size=(n, 2)) * scale
    return np.concatenate([r, rng.uniform(-PI, PI, (n, 1))], axis=-1)


def pushforward(shape, rate):
    """The chain rule: d/dt of the pure-shape variables from the shape rate (independent route)."""
    d = [rate[..., j] for j in range(5)]
    rho, rho_b = shape[..., 0], shape[..., 3]
    r1, dr1 = rho[..., :1], d[0][..., :1]
    agents = np.stack(
        [
            d[1] - np.roll(d[1], -1, axis=-1),  # kappa_tilde
            d[2] - d[1],  # psi
            d[4] - d[1],  # phi_b
            d[0] / r1 - rho * dr1 / r1**2,  # rho_tilde
            d[3] / r1 - rho_b * dr1 / r1**2,  # rho_tilde_b
        ],
        axis=-1,
    )
    return ps.join_pure_shape(d[1][..., 0], dr1[..., 0], agents)


def shape_diff(a, b):
    d = np.asarray(a) - np.asarray(b)
    d[..., [1, 2, 4]] = wrap_angle(d[..., [1, 2, 4]])
    return np.abs(d).max()


def theorem1_values(params, k, direction):
    """Theorem 1 (`eqn:equilibriumValuesFromTheorem`), sigma = (1, ..., 1), m = k or k + n."""
    n, lam, mu = params.n, params.lam, params.mu_common
    alpha, alpha0 = float(params.alpha[0]), params.alpha0
    m = k if direction > 0 else k + n
    a_star = m * PI / n - alpha  # alpha_star_soln with M = n
    kappa = a_star + alpha
    rho_b = lam / (mu * lam * math.cos(alpha0) + mu * (1 - lam) * direction * math.sin(a_star))
    return kappa, 2 * rho_b * direction * math.sin(kappa), rho_b


def full_flow(params, state, t_end, t_eval):
    def f(t, y):
        return full_rhs(t, y.reshape(params.n, 3), params).ravel()

    sol = solve_ivp(
        f, (0, t_end), state.ravel(), method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t_eval
    )
    assert sol.status == 0
    return sol.y.T.reshape(-1, params.n, 3)


# -- the change of variables ---------------------------------------------------------------------


@pytest.mark.parametrize("lam", [None, 0.0, 1.0])
@pytest.mark.parametrize("n", [2, 3, 5, 8])
def test_transformed_field_is_the_chain_rule(n, lam):
    """Also at the endpoints lambda = 0 and 1, where pure_shape_rhs is documented valid."""
    rng = np.random.default_rng(100 + n)
    for _ in range(15):
        p = random_params(rng, n, **({} if lam is None else {"lam": lam}))
        sh = shape_from_state(random_state(rng, n), p.beacon)
        z = ps.pure_shape_from_shape(sh)
        expected = pushforward(sh, shape_rhs_simplified(0.0, sh, p))
        got = ps.pure_shape_rhs(0.0, z, p)
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
        # docs/pure_shape.md: equal to within 1e-14 relative (roundoff: the field has no error).
        assert np.abs(got - expected).max() <= 1e-14 * np.abs(expected).max()


def test_transformed_field_matches_finite_differences_along_the_flow():
    rng = np.random.default_rng(7)
    p = random_params(rng, 4)
    st = random_state(rng, 4)
    h = 1e-6
    f = full_rhs(0.0, st, p)
    zp = ps.pure_shape_from_shape(shape_from_state(st + h * f, p.beacon))
    zm = ps.pure_shape_from_shape(shape_from_state(st - h * f, p.beacon))
    fd = zp - zm
    angles = np.r_[0, 2 + np.add.outer(5 * np.arange(4), [0, 1, 2]).ravel()]
    fd[angles] = wrap_angle(fd[angles])
    z = ps.pure_shape_from_shape(shape_from_state(st, p.beacon))
    np.testing.assert_allclose(ps.pure_shape_rhs(0.0, z, p), fd / (2 * h), atol=1e-6)


@pytest.mark.parametrize("n", [2, 3, 6])
def test_change_of_variables_round_trips_and_satisfies_the_constraints(n):
    rng = np.random.default_rng(n)
    states = np.stack([random_state(rng, n) for _ in range(20)])
    sh = shape_from_state(states)
    z = ps.pure_shape_from_shape(sh)
    assert z.shape == (20, 5 * n + 2)
    assert shape_diff(ps.shape_from_pure_shape(z), sh) < 1e-12
    # FINAL_Constraint_NewVars_1/2, kappaTildeConstraint and rho_tilde_1 = 1 hold exactly.
    assert np.abs(ps.pure_shape_constraint_residuals(z)).max() < 1e-12
    # ...and fail off the shape space.
    bad = z.copy()
    bad[:, 2 + ps.PSI] += 0.1
    assert np.abs(ps.pure_shape_closure_residual(bad)).min() > 0.09


def test_kappa_identities_and_phi_psi():
    rng = np.random.default_rng(3)
    n = 5
    sh = shape_from_state(random_state(rng, n))
    z = ps.pure_shape_from_shape(sh)
    kappa1, _, a = ps.split_pure_shape(z)
    kappa, theta = sh[:, 1], sh[:, 2]
    # eqn:Kappa_Tilde_to_Kappa and eqn:kappaPlusInTermsOfKappaTilde
    k_back = ps.kappa_from_kappa_tilde(kappa1, a[:, ps.KAPPA_TILDE])
    assert np.abs(wrap_angle(k_back - kappa)).max() < 1e-12
    kp = ps.kappa_plus(kappa1, a[:, ps.KAPPA_TILDE])
    assert np.abs(wrap_angle(kp - (kappa + np.roll(kappa, -1)))).max() < 1e-12
    # eqn:PhiPsiDefn: the sum-to-product identities the transformed field rests on.
    Phi, Psi = ps.phi_psi_angles(z)
    tn = np.roll(theta, -1)
    np.testing.assert_allclose(
        2 * np.sin(Phi / 2) * np.cos(Psi / 2), np.sin(kappa) + np.sin(tn), atol=1e-12
    )
    np.testing.assert_allclose(
        2 * np.cos(Phi / 2) * np.cos(Psi / 2), np.cos(kappa) + np.cos(tn), atol=1e-12
    )


def test_pure_shape_layout_and_errors():
    z = np.arange(17.0)
    k1, r1, a = ps.split_pure_shape(z)
    np.testing.assert_array_equal(ps.join_pure_shape(k1, r1, a), z)
    with pytest.raises(ShapeError, match="5n \\+ 2"):
        ps.split_pure_shape(np.zeros(8))
    p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=0.2, alpha=0.1)
    with pytest.raises(ShapeError, match="17"):
        ps.pure_shape_rhs(0.0, np.zeros(12), p)
    bad = ps.manifold_pure_shape(3, 1, 0.0, 1.0).copy()
    bad[2 + 5 + ps.RHO_TILDE_B] = -1.0
    with pytest.raises(CoincidentAgentsError, match="rho_tilde_b\\[1\\]"):
        ps.pure_shape_rhs(0.0, bad, p)
    het = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=0.2, alpha=[0.1, 0.2, 0.3])
    with pytest.raises(InvalidParameterError, match="A1-A4"):
        ps.pure_shape_rhs(0.0, ps.manifold_pure_shape(3, 1, 0.0, 1.0), het)


def test_user_guide_example_runs(capsys):
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "docs" / "pure_shape.md").read_text()
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    exec(compile(code, "docs/pure_shape.md", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "2 True spiral-in-then-out"
    # The printed asymptote against the paper's closed forms: kappa_inf = gamma pi + alpha0^+
    # = 5 pi/6, and rho_1' -> 2 sin(kappa_inf - 2 pi/3) sin(2 pi/3) = sqrt(3)/2.
    kinf, rate = map(float, out[2].split())
    assert kinf == pytest.approx(5 / 6, abs=5e-5) and rate == pytest.approx(0.8660, abs=5e-5)
    assert rate == pytest.approx(math.sqrt(3) / 2, abs=1e-12)
    assert float(out[-1]) < 0


# -- the manifolds M_k ------------------------------------------------------------------------


@pytest.mark.parametrize(("n", "k"), [(2, 1), (3, 1), (3, 2), (4, 2), (6, 2), (7, 3)])
def test_manifold_construction_round_trips(n, k):
    rng = np.random.default_rng(10 * n + k)
    beacon = rng.normal(size=2)
    kappa1, rho1 = rng.uniform(-PI, PI), rng.uniform(0.2, 5.0)
    state = ps.manifold_state(n, k, kappa1, rho1, beacon=beacon, angle0=rng.uniform(-PI, PI))
    sh = shape_from_state(state, beacon)
    assert shape_diff(sh, ps.manifold_shape(n, k, kappa1, rho1)) < 1e-12
    assert np.abs(constraint_residuals(sh)).max() < 1e-12
    z = ps.pure_shape_from_shape(sh)
    np.testing.assert_allclose(z, ps.manifold_pure_shape(n, k, kappa1, rho1), atol=1e-12)
    m = ps.manifold_membership(sh)
    assert (m.k, m.on_manifold) == (k, True)
    assert m.distance < 1e-12
    assert np.all(np.delete(m.distances, k - 1) > 0.1)
    assert m.rho1 == pytest.approx(rho1) and m.kappa1 == pytest.approx(wrap_angle(kappa1))
    json.dumps(m.to_dict())
    # The geometry: a regular star polygon {n/k} about the beacon, successor 2 pi k/n ahead.
    rel = state[:, :2] - beacon
    radius = rho1 / (2 * math.sin(k * PI / n))
    np.testing.assert_allclose(np.hypot(rel[:, 0], rel[:, 1]), radius)
    step = np.angle((rel[:, 0] + 1j * rel[:, 1])[np.r_[1:n, 0]] / (rel[:, 0] + 1j * rel[:, 1]))
    np.testing.assert_allclose(wrap_angle(step - 2 * PI * k / n), 0.0, atol=1e-12)
    g = math.gcd(n, k)
    if g > 1:  # g-fold covered: agents i and i + n/g coincide
        np.testing.assert_allclose(state[0, :2], state[n // g, :2], atol=1e-12)


def test_manifold_distance_is_scale_free_and_detects_perturbations():
    rng = np.random.default_rng(2)
    sh = ps.manifold_shape(5, 2, 0.4, 1.0)
    big = sh.copy()
    big[:, [0, 3]] *= 1e3
    assert ps.manifold_distance(big, 2) < 1e-12
    st = ps.manifold_state(5, 2, 0.4, 1.0)
    st = st + 1e-5 * rng.normal(size=st.shape)
    d = ps.manifold_distance(shape_from_state(st), 2)
    assert 1e-6 < d < 1e-3
    m = ps.manifold_membership(shape_from_state(st), atol=1e-8)
    assert m.k == 2 and not m.on_manifold
    with pytest.raises(InvalidParameterError, match=r"1\.\.4"):
        ps.manifold_distance(sh, 5)
    with pytest.raises(InvalidParameterError, match="`k`"):
        ps.manifold_state(3, 0, 0.0, 1.0)
    with pytest.raises(InvalidParameterError, match="rho1"):
        ps.manifold_state(3, 1, 0.0, -1.0)


@pytest.mark.parametrize("n", [2, 3, 4, 5, 7])
def test_manifold_is_invariant_and_carries_the_reduced_flow(n):
    rng = np.random.default_rng(n)
    for k in range(1, n):
        p = random_params(rng, n)
        kappa1, rho1 = rng.uniform(-PI, PI, 6), rng.uniform(0.1, 5.0, 6)
        z = ps.manifold_pure_shape(n, k, kappa1, rho1)
        rate = ps.pure_shape_rhs(0.0, z, p)
        assert np.abs(rate[:, 2:]).max() < 1e-12  # prop:invariantManifold
        y = np.stack([kappa1, rho1], axis=-1)
        np.testing.assert_allclose(rate[:, :2], ps.reduced_rhs(0.0, y, p, k), atol=1e-12)
        # Independent route: CL_dynamics_n_simplified moves every agent alike (synchronous).
        sh_rate = shape_rhs_simplified(0.0, ps.manifold_shape(n, k, kappa1, rho1), p)
        assert np.abs(sh_rate - sh_rate[:, :1, :]).max() < 1e-12
        np.testing.assert_allclose(sh_rate[:, 0, [1, 0]], ps.reduced_rhs(0.0, y, p, k), atol=1e-12)


def test_invariance_holds_where_a5_fails():
    """A5 (cos(Phi/2), sin(Phi/2) != 0) fails on M_k at kappa_1 = k pi/n + j pi/2, including
    both circling equilibria; M_k is invariant there all the same."""
    p = PursuitParams.from_common(5, lam=0.3, mu=1.7, alpha0=0.4, alpha=-0.9)
    for k in range(1, 5):
        for j in range(4):
            z = ps.manifold_pure_shape(5, k, k * PI / 5 + j * PI / 2, 1.3)
            Phi, _ = ps.phi_psi_angles(z)
            half = np.cos(Phi[0] / 2) if j % 2 == 0 else np.sin(Phi[0] / 2)
            assert abs(half) < 1e-15
            assert np.abs(ps.pure_shape_rhs(0.0, z, p)[2:]).max() < 1e-14


def test_paper_intermediate_equations_hold_on_the_manifold():
    n, k = 5, 2
    kappa1 = 0.7
    z = ps.manifold_pure_shape(n, k, kappa1, 1.3)
    _, _, a = ps.split_pure_shape(z)
    Phi, Psi = ps.phi_psi_angles(z)
    np.testing.assert_allclose(Phi, 2 * kappa1 + (n - 2 * k) * PI / n)  # eqn:PhiFinal
    np.testing.assert_allclose(Psi, (2 * k - n) * PI / n)
    beta = a[:, ps.PHI_B] + kappa1
    # eqn:rhoBDotZero and eqn:phiDotZero (rho_tilde_i = 1)
    np.testing.assert_allclose(
        a[:, ps.RHO_TILDE_B], np.cos(beta) / (2 * np.cos(Phi / 2) * np.cos(Psi[0] / 2))
    )
    np.testing.assert_allclose(
        a[:, ps.RHO_TILDE_B], np.sin(beta) / (2 * np.sin(Phi / 2) * np.cos(Psi / 2))
    )


def test_manifold_dimension_is_two_not_3n_minus_3():
    """The paper calls M_k (3n-3)-dimensional; it is 2-dimensional, of codimension 3n-3."""
    n, k = 4, 1
    eps = 1e-6
    z0 = ps.manifold_pure_shape(n, k, 0.3, 1.2)
    # Pure-shape space: 5n + 2 variables, 2n + 3 independent constraints -> 3n - 1.
    J = np.stack(
        [
            (
                ps.pure_shape_constraint_residuals(z0 + eps * e)
                - ps.pure_shape_constraint_residuals(z0 - eps * e)
            )
            / (2 * eps)
            for e in np.eye(5 * n + 2)
        ],
        axis=-1,
    )
    assert np.linalg.matrix_rank(J, tol=1e-6) == 2 * n + 3
    assert 5 * n + 2 - (2 * n + 3) == 3 * n - 1
    # M_k inside it: the map (kappa1, rho1) -> shape has rank 2.
    T = np.stack(
        [
            (
                (
                    ps.manifold_shape(n, k, 0.3 + eps * d[0], 1.2 + eps * d[1])
                    - ps.manifold_shape(n, k, 0.3 - eps * d[0], 1.2 - eps * d[1])
                )
                / (2 * eps)
            ).ravel()
            for d in np.eye(2)
        ],
        axis=-1,
    )
    assert np.linalg.matrix_rank(T, tol=1e-6) == 2
    assert ps.transverse_basis(n, k).shape == (n - 1, 5, 3)  # 3n - 3 transverse directions


# -- full-space simulation on M_k ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("params", "k", "start"),
    [
        (FIG5, 2, (PI, 0.5)),
        (FIG5, 2, (0.0, 3.0)),
        ({"lam": 0.4, "mu": 1.5, "alpha0": 0.9, "alpha": 0.3}, 2, (1.0, 2.0)),
    ],
)
def test_full_simulation_stays_on_manifold_and_follows_reduced_flow(params, k, start):
    n = 3 if params is FIG5 else 5
    p = PursuitParams.from_common(n, beacon=(0.7, -1.2), **params)
    state0 = ps.manifold_state(n, k, *start, beacon=p.beacon, angle0=0.4)
    t = np.linspace(0, 12, 25)
    states = full_flow(p, state0, 12.0, t)
    shapes = shape_from_state(states, p.beacon)
    assert ps.manifold_distance(shapes, k).max() < 1e-11  # rounding level
    red = solve_ivp(
        lambda t, y: ps.reduced_rhs(t, y, p, k),
        (0, 12),
        start,
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        t_eval=t,
    )
    assert np.abs(wrap_angle(shapes[:, 0, 1] - red.y[0])).max() < 1e-8
    np.testing.assert_allclose(shapes[:, 0, 0], red.y[1], rtol=1e-8)


def test_simulate_entry_point_on_manifold():
    from beaconpursuit.simulation.simulate import simulate

    p = PursuitParams.from_common(3, **FIG5)
    traj = simulate(p, ps.manifold_state(3, 2, PI, 0.5), 10.0, dt=0.01)
    shapes = traj.shape_variables()
    assert ps.manifold_distance(shapes, 2).max() < 1e-9
    red = ps.integrate_reduced(p, 2, (PI, 0.5), t_max=10.0)
    assert shapes[-1, 0, 0] == pytest.approx(red.rho1[-1], rel=1e-6)


# -- Figures 4-5 and the reduced flow ---------------------------------------------------------


def test_figure5_asymptote_and_spiral_speed():
    p = ps.figure5_params()
    g, ap, am = ps.a6_angles(p, 2)
    assert (g, ap, am) == pytest.approx((1 / 12, 3 * PI / 4, PI / 6))
    asym = ps.asymptote(p, 2)
    assert asym.kappa1 == pytest.approx(g * PI + ap) == pytest.approx(5 * PI / 6)
    assert asym.rho1_rate == pytest.approx(math.sqrt(3) / 2)
    assert asym.radial_speed == pytest.approx(0.5)
    assert asym.pitch == pytest.approx(PI / 6) and asym.escapes and asym.in_delta
    # Simulation: kappa_1 approaches 5 pi/6 (like 1/rho_1) while rho_1 grows like sqrt(3)/2 t.
    tr = ps.integrate_reduced(p, 2, (PI, 0.5), t_max=2000.0, rho1_max=1e9)
    assert tr.outcome == "spiral-out"
    assert np.all(np.diff(tr.rho1) > 0)
    assert abs(tr.kappa1[-1] - 5 * PI / 6) < 2e-3
    late = tr.t > 1000
    slope = np.polyfit(tr.t[late], tr.rho1[late], 1)[0]
    assert slope == pytest.approx(math.sqrt(3) / 2, rel=1e-3)
    # ...and the rate at which kappa_1 closes in: kappa_1 - 5pi/6 ~ c / rho_1.
    gap = (tr.kappa1 - 5 * PI / 6) * tr.rho1
    assert np.ptp(gap[late]) < 0.01 * abs(gap[-1])


def test_figure5_delta_is_invariant_and_outside_starts_spiral_in_then_out():
    p = ps.figure5_params()
    delta = ps.delta_region(p, 2)
    assert delta.positively_invariant and delta.margin == pytest.approx(
        0.5 * (math.sin(PI / 12) + math.cos(11 * PI / 12))
    )
    assert ps.reduced_equilibria(p, 2) == ()
    for start in [(2.2, 0.05), (PI, 0.5), (4.0, 2.0), (5.2, 0.3), (2.1, 5.0)]:
        tr = ps.integrate_reduced(p, 2, start, t_max=40.0)
        assert delta.contains(tr.kappa1, tr.rho1).all()
        assert tr.outcome == "spiral-out"
    tr = ps.integrate_reduced(p, 2, (0.0, 3.0), t_max=40.0)
    assert tr.outcome == "spiral-in-then-out"
    i = int(np.argmin(tr.rho1))
    assert tr.rho1[i] < 0.5 * tr.rho1[0] and tr.rho1[-1] > 5 * tr.rho1[0]
    assert not delta.contains(tr.kappa1[0], tr.rho1[0]) and delta.contains(tr.kappa1[-1], 1.0)


def test_delta_boundaries_point_inward_under_the_invariance_condition():
    rng = np.random.default_rng(11)
    found = 0
    while found < 20:
        n = int(rng.integers(2, 8))
        k = int(rng.integers(1, n))
        p = random_params(rng, n)
        if ps.invariance_margin(p, k) > 0:
            continue
        found += 1
        c = k * PI / n
        rho = rng.uniform(0.01, 100.0, 50)
        assert np.all(ps.reduced_rhs(0.0, np.stack([np.full(50, c), rho], -1), p, k)[:, 0] > 0)
        lo = ps.reduced_rhs(0.0, np.stack([np.full(50, c + PI), rho], -1), p, k)
        assert np.all(lo[:, 0] < 0)
        kap = rng.uniform(c, c + PI, 50)
        assert np.all(ps.reduced_rhs(0.0, np.stack([kap, rho], -1), p, k)[:, 1] > 0)


@pytest.mark.parametrize("n", [3, 4, 6])
def test_equilibria_match_theorem1_and_are_shape_equilibria(n):
    rng = np.random.default_rng(40 + n)
    done = 0
    while done < 4:
        k = int(rng.integers(1, n))
        p = random_params(rng, n, speed=1.0)
        eqs = ps.reduced_equilibria(p, k)
        if not eqs:
            continue
        done += 1
        for e in eqs:
            kappa, rho_i, rho_ib = theorem1_values(p, k, e.direction)
            assert e.m == (k if e.direction > 0 else k + n)
            assert e.kappa1 == pytest.approx(wrap_angle(kappa))
            assert e.rho1 == pytest.approx(rho_i, rel=1e-12)  # rho_1* is Theorem 1's rho_i
            assert e.rho_b == pytest.approx(rho_ib, rel=1e-12)
            sh = ps.manifold_shape(n, k, e.kappa1, e.rho1)
            np.testing.assert_allclose(sh[:, 4], e.direction * PI / 2, atol=1e-12)
            assert np.abs(shape_rhs_simplified(0.0, sh, p)).max() < 1e-12
            assert np.abs(ps.reduced_rhs(0.0, [e.kappa1, e.rho1], p, k)).max() < 1e-12


def test_reduced_jacobian_and_stability_classification():
    rng = np.random.default_rng(5)
    checked = 0
    while checked < 30:
        n = int(rng.integers(2, 8))
        k = int(rng.integers(1, n))
        p = random_params(rng, n)
        for e in ps.reduced_equilibria(p, k):
            checked += 1
            h = 1e-6 * max(1.0, e.rho1)
            fd = np.stack(
                [
                    (
                        ps.reduced_rhs(0, [e.kappa1 + h * d[0], e.rho1 + h * d[1]], p, k)
                        - ps.reduced_rhs(0, [e.kappa1 - h * d[0], e.rho1 - h * d[1]], p, k)
                    )
                    / (2 * h)
                    for d in np.eye(2)
                ],
                axis=-1,
            )
            np.testing.assert_allclose(e.jacobian, fd, atol=1e-7 * (1 + np.abs(fd).max()))
            # det > 0 always; trace -eps mu b_k nu (docstring of reduced_equilibria).
            s, nu, lam = math.sin(k * PI / n), p.speed_common, p.lam
            assert np.linalg.det(e.jacobian) == pytest.approx(4 * lam * s**2 / e.rho1**2 * nu**2)
            b = lam * math.sin(p.alpha0) + (1 - lam) * math.cos(k * PI / n - p.alpha[0])
            assert np.trace(e.jacobian) == pytest.approx(-e.direction * p.mu_common * b * nu)
            assert e.stable == (e.direction * b > 0)
            assert "saddle" not in e.kind
            assert e.kind.startswith("stable") == e.stable
            json.dumps(e.to_dict())


def test_a6_forms_and_criteria():
    rng = np.random.default_rng(6)
    checked = expected = 0
    for _ in range(30):
        n = int(rng.integers(2, 8))
        k = int(rng.integers(1, n))
        p = random_params(rng, n, lam=0.5, mu=2.0)
        y = np.stack([rng.uniform(-PI, PI, 20), rng.uniform(0.05, 10, 20)], -1)
        np.testing.assert_allclose(
            ps.reduced_rhs_a6(0, y, p, k), ps.reduced_rhs(0, y, p, k), atol=1e-12
        )
        g, ap, am = ps.a6_angles(p, k)
        # The denominator of eqn:rho1_equilibrium as 2 cos(g pi - ap) cos(g pi + am).
        assert p.mu_common * ps.invariance_margin(p, k) == pytest.approx(
            2 * math.cos(g * PI - ap) * math.cos(g * PI + am), abs=1e-12
        )
        # Stability of kappa_1 = k pi/n iff sin(g pi - ap) cos(g pi + am) < 0.
        crit = math.sin(g * PI - ap) * math.cos(g * PI + am)
        for e in ps.reduced_equilibria(p, k):
            if abs(crit) > 1e-9:
                assert e.stable == ((crit < 0) == (e.direction > 0))
                checked += 1
        # Both equilibria exist iff the denominator of eqn:rho1_equilibrium is positive.
        if math.cos(g * PI - ap) * math.cos(g * PI + am) > 0 and abs(crit) > 1e-9:
            expected += 2
        # The asymptote gamma pi + alpha0^+ (+ pi when cos(gamma pi + alpha0^-) < 0).
        shift = 0.0 if math.cos(g * PI + am) > 0 else PI
        assert abs(wrap_angle(ps.asymptote(p, k).kappa1 - (g * PI + ap + shift))) < 1e-12
    # The criterion was checked on every equilibrium of the 30 draws (16 draws have two).
    assert checked == expected == 32
    with pytest.raises(InvalidParameterError, match="A6"):
        ps.reduced_rhs_a6(0, [0.0, 1.0], random_params(rng, 3, lam=0.3), 1)


def test_general_asymptote_against_integration():
    p = PursuitParams.from_common(4, lam=0.3, mu=1.2, alpha0=2.6, alpha=1.9, speed=1.4)
    k = 1
    asym = ps.asymptote(p, k)
    assert asym.escapes
    c = k * PI / 4
    tr = ps.integrate_reduced(p, k, (c + PI / 2, 1.0), t_max=3000.0, rho1_max=1e9)
    assert tr.outcome == "spiral-out"
    assert abs(wrap_angle(tr.kappa1[-1] - asym.kappa1)) < 1e-2
    late = tr.t > 1500
    slope = np.polyfit(tr.t[late], tr.rho1[late], 1)[0]
    assert slope == pytest.approx(asym.rho1_rate, rel=2e-3)


def test_reduced_flow_errors():
    p = ps.figure5_params()
    with pytest.raises(InvalidParameterError, match=r"`k` must be an integer in 1\.\.n-1"):
        ps.reduced_rhs(0, [0.0, 1.0], p, 3)
    with pytest.raises(InvalidParameterError, match="`k` must be an integer"):
        ps.reduced_equilibria(p, 1.5)
    with pytest.raises(ShapeError, match="kappa_1, rho_1"):
        ps.reduced_rhs(0, [0.0, 1.0, 2.0], p, 1)
    with pytest.raises(InvalidParameterError, match="start"):
        ps.integrate_reduced(p, 2, (0.0, -1.0))
    # Z = 0: only the 1/rho_1 term steers kappa_1, towards k pi/n + pi/2.
    zero = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=-PI, alpha=-PI / 6)
    asym = ps.asymptote(zero, 1)
    assert asym.rate == 0.0 and asym.kappa1 == pytest.approx(PI / 3 + PI / 2) and asym.escapes
    tr = ps.integrate_reduced(zero, 1, (1.5, 1.0), t_max=400.0)
    assert tr.outcome == "spiral-out" and abs(tr.kappa1[-1] - 5 * PI / 6) < 0.05
    with pytest.raises(InvalidParameterError, match="Z = 0"):
        ps.spiral_exponents(zero, 1)


# -- phase portrait and prediction -------------------------------------------------------------


def test_phase_portrait_data():
    pp = ps.figure5_portrait(grid=(61, 41), starts=((PI, 0.5), (0.0, 3.0)), t_max=20.0)
    assert pp.d_kappa1.shape == pp.d_rho1.shape == pp.delta_mask.shape == (41, 61)
    assert pp.asymptote_kappa1 == pytest.approx(5 * PI / 6)
    np.testing.assert_allclose(pp.rho1_nullcline, [2 * PI / 3, 5 * PI / 3])
    assert [t.outcome for t in pp.trajectories] == ["spiral-out", "spiral-in-then-out"]
    # The kappa_1-nullcline curve zeroes the field; Delta is where rho_1 grows.
    ok = np.isfinite(pp.kappa1_nullcline)
    assert ok.sum() > 10
    y = np.stack([pp.kappa1[ok], pp.kappa1_nullcline[ok]], -1)
    assert np.abs(ps.reduced_rhs(0, y, pp.params, 2)[:, 0]).max() < 1e-10
    assert np.all(pp.d_rho1[pp.delta_mask] > 0)
    p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=PI / 4, alpha=PI / 6)
    pp = ps.phase_portrait(p, 1, grid=(8, 6))
    assert len(pp.equilibria) == 2 and not pp.delta.positively_invariant
    for e in pp.equilibria:
        assert pp.kappa1[0] <= e.kappa1 < pp.kappa1[0] + 2 * PI


def test_prediction_for_states():
    p = ps.figure5_params()
    pred = ps.predict_manifold_motion(p, ps.manifold_state(3, 2, PI, 0.5))
    assert (pred.k, pred.on_manifold, pred.outcome) == (2, True, "spiral-out")
    assert (
        pred.in_delta
        and pred.delta_invariant
        and pred.asymptote.kappa1 == pytest.approx(5 * PI / 6)
    )
    json.dumps(pred.to_dict())
    q = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=PI / 4, alpha=0.1, beacon=(1, 1))
    ccw, _ = ps.reduced_equilibria(q, 2)
    assert ccw.stable
    pred = ps.predict_manifold_motion(
        q, ps.manifold_state(5, 2, ccw.kappa1, ccw.rho1, beacon=q.beacon)
    )
    assert pred.outcome == "circling" and "on the counter-clockwise" in pred.message
    pred = ps.predict_manifold_motion(q, ps.manifold_state(5, 2, 0.5, 3.0, beacon=q.beacon))
    assert pred.outcome == "circling" and pred.rho1_final == pytest.approx(ccw.rho1, rel=1e-5)
    off = ps.manifold_state(5, 2, 0.5, 3.0, beacon=q.beacon) + 0.01
    pred = ps.predict_manifold_motion(q, off)
    assert not pred.on_manifold and pred.message.startswith("not on any M_k")
    # Collapse (rho_1 -> 0) is reached only along a separatrix into (k pi/n - pi/2, 0): find a
    # point on it by integrating backwards from there.
    back = solve_ivp(
        lambda t, y: -ps.reduced_rhs(t, y, q, 2),
        (0, 2.0),
        [2 * PI / 5 - PI / 2, 2e-3],
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
    )
    collapse = ps.integrate_reduced(q, 2, back.y[:, -1], t_max=3.0, rho1_min=1e-3)
    assert collapse.outcome == "collapse" and collapse.t[-1] < 2.1


# -- attractivity (beyond the paper) ------------------------------------------------------------


def fd_shape_jacobian(p, sh, h=1e-6):
    n = sh.shape[0]
    x = sh.ravel()
    cols = []
    for e in np.eye(5 * n):
        cols.append(
            (
                shape_rhs_simplified(0, (x + h * e).reshape(n, 5), p)
                - shape_rhs_simplified(0, (x - h * e).reshape(n, 5), p)
            ).ravel()
            / (2 * h)
        )
    return np.stack(cols, axis=-1)


def fd_constraint_jacobian(sh, h=1e-6):
    n = sh.shape[0]
    x = sh.ravel()
    return np.stack(
        [
            (
                constraint_residuals((x + h * e).reshape(n, 5))
                - constraint_residuals((x - h * e).reshape(n, 5))
            )
            / (2 * h)
            for e in np.eye(5 * n)
        ],
        axis=-1,
    )


def test_synchronous_blocks_are_the_shape_jacobian():
    rng = np.random.default_rng(8)
    for n, k in [(3, 1), (4, 3), (5, 2)]:
        p = random_params(rng, n)
        k1, r1 = rng.uniform(-PI, PI), rng.uniform(0.5, 3)
        J = fd_shape_jacobian(p, ps.manifold_shape(n, k, k1, r1))
        A0, A1, Am = ps.synchronous_blocks(p, k, k1, r1)
        for blk, col in ((A0, 1), (A1, 2), (Am, 0)):
            np.testing.assert_allclose(J[5:10, 5 * col : 5 * col + 5], blk, atol=1e-8)


@pytest.mark.parametrize(("n", "k"), [(3, 1), (4, 2), (5, 2), (6, 1)])
def test_spectrum_splits_into_reduced_and_transverse_at_equilibria(n, k):
    """Reduced (2) + transverse (3n - 3) eigenvalues = the 3n - 1 on the shape space."""
    rng = np.random.default_rng(n * 7 + k)
    while True:
        p = random_params(rng, n)
        eqs = ps.reduced_equilibria(p, k)
        if eqs:
            break
    for e in eqs:
        sh = ps.manifold_shape(n, k, e.kappa1, e.rho1)
        T = null_space(fd_constraint_jacobian(sh))
        assert T.shape[1] == 3 * n - 1
        full = np.linalg.eigvals(np.linalg.pinv(T) @ fd_shape_jacobian(p, sh) @ T)
        ours = np.concatenate(
            [e.eigenvalues, ps.transverse_spectrum(p, k, e.kappa1, e.rho1).ravel()]
        )
        cost = np.abs(full[:, None] - ours[None, :])
        r, c = linear_sum_assignment(cost)
        assert cost[r, c].max() < 1e-9 * (1 + np.abs(full).max())


def test_transverse_subspace_is_invariant_along_the_manifold():
    rng = np.random.default_rng(9)
    p = random_params(rng, 5)
    N = ps.transverse_basis(5, 2)
    np.testing.assert_allclose(
        np.conj(np.swapaxes(N, -1, -2)) @ N, np.broadcast_to(np.eye(3), (4, 3, 3)), atol=1e-12
    )
    from beaconpursuit.theory.pure_shape.transverse import _coefficients, _scaled_modes

    D = _scaled_modes(5, 2, _coefficients(p), np.array(0.8), np.array(2.0))
    leak = (np.eye(5) - N @ np.conj(np.swapaxes(N, -1, -2))) @ D @ N
    assert np.abs(leak).max() < 1e-14 * np.abs(D).max()
    G0, G1 = ps.constraint_blocks(5, 2)
    w = np.exp(2j * PI * np.arange(1, 5) / 5)[:, None, None]
    assert np.abs((G0 + w * G1) @ N).max() < 1e-12


def test_mirror_symmetry_of_transverse_spectra():
    """Reflection maps M_k at (alpha0, alpha) to M_{n-k} at (-alpha0, -alpha)."""
    rng = np.random.default_rng(12)
    for _ in range(5):
        n = int(rng.integers(3, 7))
        k = int(rng.integers(1, n))
        p = random_params(rng, n)
        q = p.replace(alpha=-p.alpha, alpha_b=-p.alpha_b)
        k1, r1 = rng.uniform(-PI, PI), rng.uniform(0.3, 3)
        a = np.sort_complex(ps.transverse_spectrum(p, k, k1, r1).ravel())
        b = np.sort_complex(ps.transverse_spectrum(q, n - k, -k1, r1).ravel())
        cost = np.abs(a[:, None] - np.conj(b)[None, :])
        r, c = linear_sum_assignment(cost)
        assert cost[r, c].max() < 1e-9


def test_finite_time_exponents_converge_to_the_equilibrium_spectrum():
    p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=PI / 4, alpha=PI / 6)
    ccw = ps.reduced_equilibria(p, 1)[0]
    spec = ps.transverse_spectrum(p, 1, ccw.kappa1, ccw.rho1)
    r = ps.transverse_exponents(p, 1, 1.2, 1.0, s_final=120.0, ds=0.04)
    assert r.verdict == "attractive" and r.status == "horizon"
    assert r.rho1_final == pytest.approx(ccw.rho1, rel=1e-6)
    # Late exponent per unit tau = (largest real part per unit time) * rho_1* / nu.
    assert r.max_exponent == pytest.approx(spec.real.max() * ccw.rho1, rel=2e-2)
    json.dumps(r.to_dict())


@pytest.mark.parametrize(
    ("params", "k", "attractive"),
    [
        ({"lam": 0.5, "mu": 1.0, "alpha0": PI / 4, "alpha": PI / 6}, 1, True),
        ({"lam": 0.5, "mu": 1.0, "alpha0": PI / 4, "alpha": PI / 6}, 2, False),
    ],
)
def test_transverse_spectrum_predicts_full_simulation_near_equilibria(params, k, attractive):
    """A deviation off M_k near its stable equilibrium grows at the predicted transverse rate."""
    p = PursuitParams.from_common(3, **params)
    eq = next(e for e in ps.reduced_equilibria(p, k) if e.stable)
    rate = ps.transverse_spectrum(p, k, eq.kappa1, eq.rho1).real.max()
    assert (rate < 0) == attractive
    rng = np.random.default_rng(13)
    state = ps.manifold_state(3, k, eq.kappa1, eq.rho1) + 1e-7 * rng.normal(size=(3, 3))
    t = np.linspace(0, 30, 61)
    d = ps.manifold_distance(shape_from_state(full_flow(p, state, 30.0, t)), k)
    fit = np.polyfit(t[20:], np.log(d[20:]), 1)[0]
    assert fit == pytest.approx(rate, rel=0.05, abs=5e-3)


def simulated_tau_exponent(p, k, start, t_end, t_fit, seed):
    """Fit of log(distance to M_k) against tau = int dt / rho_1 from a full simulation."""
    from scipy.integrate import cumulative_trapezoid

    rng = np.random.default_rng(seed)
    state = ps.manifold_state(p.n, k, *start) + 1e-9 * rng.normal(size=(p.n, 3))
    t = np.linspace(0, t_end, 201)
    sh = shape_from_state(full_flow(p, state, t_end, t))
    tau = cumulative_trapezoid(1 / sh[:, 0, 0], t, initial=0)
    late = t > t_fit
    return np.polyfit(tau[late], np.log(ps.manifold_distance(sh, k)[late]), 1)[0]


def test_repelling_spiral_against_full_simulation():
    """A spiral whose slow transverse exponent is positive: the pure shape drifts off M_k."""
    p = PursuitParams.from_common(
        3, lam=0.75, mu=2.0, alpha0=1.6362461737446838, alpha=-2.0289452554434084
    )
    asym = ps.asymptote(p, 1)
    limit = ps.spiral_exponents(p, 1).real.max()
    assert asym.escapes and limit == pytest.approx(1.2604, abs=1e-3)
    r = ps.transverse_exponents(p, 1, asym.kappa1, 1.0, s_final=600.0, ds=0.05)
    assert r.verdict == "repelling"
    fit = simulated_tau_exponent(p, 1, (asym.kappa1, 1.0), 300.0, 100.0, seed=1)
    assert fit == pytest.approx(r.max_exponent, rel=0.05)
    assert 0.9 * limit < fit < limit
    # The figures docs/pure_shape.md quotes: 1.196 (simulation), 1.19 (finite-time), 1.26.
    assert fit == pytest.approx(1.196, abs=1e-3)
    assert r.max_exponent == pytest.approx(1.19, abs=5e-3)


def test_collapse_example_of_the_docs():
    """n = 3, k = 1, lam = 1/4: rho_1 reaches 1e-6 at t = 9.8, then turns back at ~1e-8."""
    p = PursuitParams.from_common(3, lam=0.25, mu=2.0, alpha0=-1.767, alpha=-0.196)
    k, n, lam, mu, a0, al = 1, 3, 0.25, 2.0, -1.767, -0.196
    c, s = k * PI / n, math.sin(k * PI / n)

    def field(_t, y):  # eqn:dynamics_on_manifold, written out
        return [
            -mu * ((1 - lam) * math.sin(y[0] - al) + lam * math.cos(y[0] - c - a0))
            + 2 * lam / y[1] * math.cos(y[0] - c) * s,
            2 * math.sin(y[0] - c) * s,
        ]

    def hit(_t, y):
        return y[1] - 1e-6

    hit.terminal = True
    start = (c + PI / 2, 0.5)
    sol = solve_ivp(field, (0, 20), start, method="DOP853", rtol=1e-12, atol=1e-15, events=hit)
    assert sol.status == 1 and sol.t_events[0][0] == pytest.approx(9.8, abs=0.05)
    tr = ps.integrate_reduced(p, k, start, t_max=50.0, rho1_min=1e-6)
    assert tr.outcome == "collapse" and tr.t[-1] == pytest.approx(sol.t_events[0][0], abs=1e-3)
    # Without the threshold: the minimum is about 1e-8, and rho_1 grows again afterwards.
    free = solve_ivp(field, (0, 20), start, method="DOP853", rtol=1e-12, atol=1e-18)
    low = int(np.argmin(free.y[1]))
    assert 5e-9 < free.y[1, low] < 2e-8 and free.y[1, -1] > 1e3 * free.y[1, low]
    assert ps.integrate_reduced(p, k, start, t_max=50.0, rho1_min=1e-8).outcome != "collapse"


def test_figure5_finite_time_exponent_approaches_the_limit():
    """-0.099 late in s = 200 (limit -0.114), by an own QR of the fundamental matrix."""
    p, k = ps.figure5_params(), 2
    r100 = ps.transverse_exponents(p, k, PI, 0.5, s_final=100.0, ds=0.05)
    r200 = ps.transverse_exponents(p, k, PI, 0.5, s_final=200.0, ds=0.05)
    limit = ps.spiral_exponents(p, k).real.max()
    assert limit < r200.max_exponent < r100.max_exponent < 0
    assert r200.max_exponent == pytest.approx(-0.099, abs=1e-3)

    # Independent integration (scipy, clock s with ds/dt = mu + 1/rho_1) of the reduced flow,
    # tau and the fundamental matrix Phi of mode 1 (mode 2 is its conjugate).
    def f(_s, y):
        kap, rho = y[0], y[1]
        h = rho / (p.mu_common * rho + 1)
        B = ps.transverse_matrices(p, k, kap, rho)[0]
        Phi = (y[3:12] + 1j * y[12:]).reshape(3, 3)
        dPhi = (h * B @ Phi).ravel()
        dk, dr = ps.reduced_rhs(0.0, [kap, rho], p, k)
        return np.concatenate([[dk * h, dr * h, h / rho], dPhi.real, dPhi.imag])

    y0 = np.concatenate([[PI, 0.5, 0.0], np.eye(3).ravel(), np.zeros(9)])
    sol = solve_ivp(f, (0, 200), y0, method="DOP853", rtol=1e-10, atol=1e-14, t_eval=[100, 200])
    logs, taus = [], []
    for y in sol.y.T:
        R = np.linalg.qr((y[3:12] + 1j * y[12:]).reshape(3, 3))[1]
        logs.append(np.log(np.abs(np.diag(R))))
        taus.append(y[2])
    late = (logs[1] - logs[0]) / (taus[1] - taus[0])
    # The third column is the fast direction, ~e^-200 smaller: its R entry is only roundoff.
    assert late[:2].max() == pytest.approx(r200.max_exponent, abs=1e-6)


def test_spiral_exponents_and_fig5_attractivity():
    p = ps.figure5_params()
    slow = ps.spiral_exponents(p, 2)
    assert slow.shape == (2, 2)
    np.testing.assert_allclose(
        np.sort(slow.real.ravel()), [-0.75162, -0.75162, -0.11441, -0.11441], atol=1e-5
    )
    r = ps.transverse_exponents(p, 2, PI, 0.5, s_final=100.0, ds=0.05)
    assert r.verdict == "attractive"
    # Full simulation: after the fast transient the relative deviation keeps shrinking, slowly
    # (like rho_1^(-0.13): the slow exponent over the spiral speed).
    fit = simulated_tau_exponent(p, 2, (PI, 0.5), 200.0, 20.0, seed=14)
    assert -0.3 < fit < -0.05


def test_attractivity_map_dataset():
    ds = ps.attractivity_map(
        3,
        1,
        [PI / 4, 11 * PI / 12],
        [PI / 6],
        lam=[0.5],
        mu=1.0,
        s_final=20.0,
        ds=0.1,
        s_long=400.0,
    )
    assert dict(ds.sizes) == {"lam": 1, "alpha0": 2, "alpha": 1, "mode": 2, "exponent": 3}
    assert set(ds.data_vars) >= {"margin", "outcome", "limit_exponent", "ftle", "attractive"}
    assert ds.outcome.values[0, 0, 0] == "circling" and bool(ds.attractive.values[0, 0, 0])
    with pytest.raises(InvalidParameterError, match="alpha0"):
        ps.attractivity_map(3, 1, [[0.1]], [0.2])


# -- invariance_margin is D_k, the paper's denominator without mu ------------------------------


@pytest.mark.parametrize(("n", "k", "mu"), [(3, 1, 1.0), (5, 2, 2.5), (8, 3, 0.4)])
def test_invariance_margin_times_mu_is_the_denominator_of_rho1(n, k, mu):
    from beaconpursuit.theory.pure_shape.reduced import (
        invariance_margin,
        reduced_equilibria,
        reduced_rhs,
    )

    p = PursuitParams.from_common(n, lam=0.5, mu=mu, alpha0=np.pi / 4, alpha=np.pi / 6)
    d_k = invariance_margin(p, k)
    paper = (1 - 0.5) * np.sin(k * np.pi / n - np.pi / 6) + 0.5 * np.cos(np.pi / 4)
    assert d_k == pytest.approx(paper, rel=1e-15) and d_k > 0  # no factor mu
    rho1 = 2 * 0.5 * np.sin(k * np.pi / n) / (mu * d_k)  # eqn:rho1_equilibrium, mu D_k below
    eq = reduced_equilibria(p, k)[0]
    assert eq.rho1 == pytest.approx(rho1, rel=1e-12)
    # the independent route: that rho1 is a fixed point of the reduced flow
    np.testing.assert_allclose(reduced_rhs(0.0, [k * np.pi / n, rho1], p, k), 0.0, atol=1e-12)
