"""Sec. `sec:Local_Stability`: closed forms against independent numerics.

Every closed form is held against a route that does not use it: finite-difference Jacobians of
the shape dynamics and of the full dynamics in minimal coordinates, ``np.poly``/``eigvals`` of
the blocks, and simulations from perturbed equilibria.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from beaconpursuit.errors import InvalidParameterError, ShapeError
from beaconpursuit.params import PursuitParams
from beaconpursuit.system.dynamics import shape_rhs_simplified
from beaconpursuit.system.shape import constraint_residuals
from beaconpursuit.theory import stability as st
from beaconpursuit.theory.equilibria import Equilibrium, evaluate_candidate, find_equilibria

TWO_PI = 2 * math.pi


def draws(seed, count, n_max=10, *, ccw_only=False, collision_free=False):
    """Seeded random (n, m, lam, mu, alpha, alpha0) whose leftmost equilibrium exists."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        n = int(rng.integers(2, n_max + 1))
        m = int(rng.integers(1, n)) if ccw_only else int(rng.integers(1, 2 * n))
        if m == n or (collision_free and math.gcd(m, n) != 1):
            continue
        lam, mu = rng.uniform(0.05, 0.95), rng.uniform(0.3, 3.0)
        alpha, alpha0 = rng.uniform(-np.pi, np.pi, 2)
        if st.equilibrium_exists(lam, alpha, alpha0, m, n):
            out.append((n, m, lam, mu, alpha, alpha0))
    return out


def equilibrium(n, m, lam, mu, alpha, alpha0):
    p = PursuitParams.from_common(n, lam=lam, mu=mu, alpha0=alpha0, alpha=alpha)
    eq = evaluate_candidate(p, (1,) * n, m, allow_coincident=True)
    assert isinstance(eq, Equilibrium), eq
    return p, eq


def fd_jacobian(f, x, h=1e-6):
    x = np.asarray(x, dtype=float).ravel()
    cols = []
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h
        cols.append((f(x + e) - f(x - e)) / (2 * h))
    return np.array(cols).T


def match(a, b):
    """Largest distance of the best one-to-one pairing of two multisets of eigenvalues."""
    a, b = np.asarray(a).ravel(), np.asarray(b).ravel()
    assert a.shape == b.shape
    cost = np.abs(a[:, None] - b[None, :])
    i, j = linear_sum_assignment(cost)
    return float(cost[i, j].max())


# -- blocks and the Jacobian ----------------------------------------------------------------------


@pytest.mark.parametrize("case", draws(1, 12))
def test_blocks_equal_finite_difference_jacobian(case):
    n, m, lam, mu, alpha, alpha0 = case
    p, eq = equilibrium(*case)
    with np.errstate(all="raise"):
        J = fd_jacobian(lambda x: shape_rhs_simplified(0, x.reshape(n, 5), p).ravel(), eq.shape)
    B = st.linearization_blocks(lam, mu, alpha, alpha0, m, n)
    A_hat = st.block_circulant(B, n)
    assert np.abs(J - A_hat).max() < 1e-7 * max(1.0, np.abs(J).max())
    if n >= 3:
        i = 1
        blk = lambda r, c: J[5 * r : 5 * r + 5, 5 * c : 5 * c + 5]  # noqa: E731
        assert np.allclose(blk(i, i), B.A0, atol=1e-7)
        assert np.allclose(blk(i, i + 1), B.A1, atol=1e-7)
        assert np.allclose(blk(i, i - 1), B.Am1, atol=1e-7)
        # The printed row of A1 is its third column (the transpose is meant): untransposed it
        # would not be the Jacobian block.
        assert np.abs(blk(i, i + 1) - B.A1.T).max() > 0.1


def test_q_coefficients_are_the_orbit_geometry():
    for case in draws(2, 20, ccw_only=True):
        n, m, lam, mu, alpha, alpha0 = case
        _, eq = equilibrium(*case)
        q1, q2, q3, q4, q5 = st.q_coefficients(lam, mu, alpha, alpha0, m, n)
        rho, rho_b, kappa = eq.rho[0], eq.rho_b, eq.kappa[0]
        a = st.abd_coefficients(lam, alpha, alpha0, m, n).a
        assert rho_b == pytest.approx(1 / (mu * a), rel=1e-12)
        assert q1 == pytest.approx(1 / (rho_b * rho), rel=1e-10)
        assert q2 == pytest.approx(math.cos(kappa) / rho, rel=1e-10, abs=1e-12)
        assert q3 == pytest.approx(mu * (1 - lam) * math.cos(m * math.pi / n - alpha), abs=1e-12)
        assert q4 == pytest.approx(-1 / rho_b**2, rel=1e-10)
        assert q5 == pytest.approx(-mu * lam * math.sin(alpha0), abs=1e-12)


def test_circulant_spectrum_is_the_union_of_the_d_blocks():
    for n, m, lam, mu, alpha, alpha0 in draws(3, 8):
        B = st.linearization_blocks(lam, mu, alpha, alpha0, m, n)
        dense = np.linalg.eigvals(st.block_circulant(B, n))
        by_k = np.linalg.eigvals(st.d_blocks(B, n))
        assert match(dense, by_k) < 1e-6
        eig = st.block_spectrum(lam, mu, alpha, alpha0, m, n, method="eig")
        fac = st.block_spectrum(lam, mu, alpha, alpha0, m, n, method="factor")
        assert match(eig.eigenvalues, fac.eigenvalues) < 1e-6
        assert match(eig.shape_space, fac.shape_space) < 1e-6
        assert eig.shape_space.size == 3 * n - 1 and eig.constraint_values.size == 2 * n + 1


def test_roots_of_p_k_are_the_eigenvalues_of_d_k_and_the_factorisation_holds():
    for n, m, lam, mu, alpha, alpha0 in draws(4, 10):
        B = st.linearization_blocks(lam, mu, alpha, alpha0, m, n)
        k = np.arange(n)
        D = st.d_blocks(B, n)
        P = st.characteristic_polynomials(lam, mu, alpha, alpha0, m, n, k)
        fac = st.factor_polynomials(lam, mu, alpha, alpha0, m, n, k)
        scale = np.abs(P).max()
        for kk in k:
            assert np.abs(np.poly(D[kk]) - P[kk]).max() < 1e-9 * scale
            assert match(np.roots(P[kk]), np.linalg.eigvals(D[kk])) < 1e-6
            prod = np.polymul(fac.quadratic[kk], fac.cubic[kk])
            assert np.abs(prod - P[kk]).max() < 1e-12 * scale
        vals, constraint = st.mode_eigenvalues(lam, mu, alpha, alpha0, m, n, k)
        assert constraint.sum() == 2 * n + 1
        assert match(vals, np.linalg.eigvals(D)) < 1e-6


# -- the theorem ----------------------------------------------------------------------------------


def test_theorem_as_printed_cannot_hold_at_k0():
    """Erratum: at k = 0 the third value is exactly 0 and the cubic has the root 0."""
    cases = draws(5, 200)
    n, m, lam, mu, alpha, alpha0 = (np.array(c) for c in zip(*cases, strict=True))
    vals = st.theorem_conditions(lam, alpha, alpha0, m, n, 0)
    assert np.all(vals[:, 2] == 0.0)
    cubic = st.factor_polynomials(lam, mu, alpha, alpha0, m, n, 0).cubic
    assert np.all(cubic[:, 3] == 0)  # x = 0 is a root
    # ... so the printed theorem (all three, every k) is never satisfied ...
    printed = np.all(vals > 0, axis=-1)
    assert not printed.any()
    # ... while the corrected rule at k = 0 is Corollary 1, b > 0.
    hold0 = st.mode_conditions_hold(lam, alpha, alpha0, m, n, 0)
    assert np.array_equal(hold0, st.corollary_one(lam, alpha, alpha0, m, n) > 0)


def test_routh_conditions_are_exactly_the_cubic_being_hurwitz():
    rng = np.random.default_rng(6)
    N = 40_000
    n = rng.integers(2, 16, N)
    m = rng.integers(1, 2 * n)
    k = rng.integers(1, n)
    lam, alpha, alpha0 = rng.uniform(0.02, 0.98, N), *rng.uniform(-np.pi, np.pi, (2, N))
    ok = st.equilibrium_exists(lam, alpha, alpha0, m, n)
    n, m, k, lam, alpha, alpha0 = (v[ok] for v in (n, m, k, lam, alpha, alpha0))
    cubic = st.factor_polynomials(lam, 1.0, alpha, alpha0, m, n, k).cubic
    lead = np.array([np.roots(c).real.max() for c in cubic])
    holds = st.mode_conditions_hold(lam, alpha, alpha0, m, n, k)
    clear = np.abs(lead) > 1e-7
    assert clear.sum() > 15_000
    assert np.array_equal(holds[clear], lead[clear] < 0)


def test_corollary_two_is_the_real_cubic_at_k_half():
    cases = [c for c in draws(7, 400) if c[0] % 2 == 0]
    n, m, lam, _, alpha, alpha0 = (np.array(c) for c in zip(*cases, strict=True))
    c2 = st.corollary_two(lam, alpha, alpha0, m, n)
    cc = st.cubic_coefficients(lam, alpha, alpha0, m, n, n // 2)
    a = st.abd_coefficients(lam, alpha, alpha0, m, n).a
    assert np.allclose(cc.c_hat, 0, atol=1e-12) and np.allclose(cc.d_hat, 0, atol=1e-12)
    assert np.allclose(c2[:, 0] * (1 - lam), cc.e_tilde)
    assert np.allclose(c2[:, 1], cc.c_tilde)
    assert np.allclose(c2[:, 2], cc.c_tilde * cc.d_tilde - a * cc.e_tilde)
    holds = st.mode_conditions_hold(lam, alpha, alpha0, m, n, n // 2)
    assert np.array_equal(holds, np.all(c2 > 0, axis=-1))
    odd = st.corollary_two(0.5, 0.1, 0.3, 1, 5)
    assert np.isnan(odd).all()


def test_margin_kernel_matches_roots_and_theorem():
    cases = draws(8, 300)
    n, m, lam, mu, alpha, alpha0 = (np.array(c) for c in zip(*cases, strict=True))
    r = st.stability_margin(lam, mu, alpha, alpha0, m, n)
    for i, (nn, mm, L, u, al, a0) in enumerate(cases):
        sp = st.block_spectrum(L, u, al, a0, mm, nn, method="eig")
        assert r.margin[i] == pytest.approx(sp.margin, abs=1e-8 * max(1.0, u))
    clear = np.abs(r.margin) > 1e-7
    assert np.array_equal(r.holds[clear], r.margin[clear] < 0)
    assert np.array_equal(st.theorem_holds(lam, alpha, alpha0, m, n), r.holds)


def test_mu_only_scales_the_spectrum():
    for n, m, lam, _, alpha, alpha0 in draws(9, 30):
        r1 = st.stability_margin(lam, 1.0, alpha, alpha0, m, n)
        r3 = st.stability_margin(lam, 3.0, alpha, alpha0, m, n)
        assert r3.margin == pytest.approx(3 * r1.margin, abs=1e-12)
        assert r3.holds == r1.holds


# -- the constraint eigenvalues -------------------------------------------------------------------


@pytest.mark.parametrize("case", draws(10, 6))
def test_constraint_eigenvalues_come_from_the_constraints(case):
    """+-j mu a for every k and 0 at k = 0: their eigenvectors leave the manifold (Dg v != 0);
    every other eigenvector is tangent to it (Dg v = 0)."""
    n, m, lam, mu, alpha, alpha0 = case
    p, eq = equilibrium(*case)
    A_hat = st.block_circulant(st.linearization_blocks(lam, mu, alpha, alpha0, m, n), n)
    G = st.constraint_jacobian(eq.shape)
    with np.errstate(all="raise"):
        Gfd = fd_jacobian(lambda x: _unwrapped_residuals(x, n), eq.shape)
    assert np.abs(G - Gfd).max() < 1e-7
    assert np.linalg.matrix_rank(G) == 2 * n + 1
    w, V = np.linalg.eig(A_hat)
    transverse = np.linalg.norm(G @ V, axis=0) > 1e-6
    assert transverse.sum() == 2 * n + 1
    a = float(st.abd_coefficients(lam, alpha, alpha0, m, n).a)
    targets = np.concatenate([np.full(n, 1j * mu * a), np.full(n, -1j * mu * a), [0]])
    assert match(w[transverse], targets) < 1e-6
    ts = st.tangent_spectrum(p, eq.shape)
    assert ts.invariance_residual < 1e-7
    assert match(ts.constraint, targets) < 1e-6
    sp = st.block_spectrum(lam, mu, alpha, alpha0, m, n)
    assert match(ts.shape_space, sp.shape_space) < 1e-6


def _unwrapped_residuals(x, n):
    r = constraint_residuals(x.reshape(n, 5))
    r[0] = np.angle(np.exp(1j * r[0]))
    return r


# -- minimal coordinates: necessary and sufficient ------------------------------------------------


def test_minimal_coordinates_round_trip():
    p, eq = equilibrium(5, 2, 0.4, 1.3, 0.2, 0.7)
    s = eq.place(p.beacon, phase=0.0)
    z = st.minimal_coordinates(s, p.beacon)
    assert z.shape == (14,)
    assert np.allclose(st.state_from_minimal(z, p.beacon), s, atol=1e-12)


@pytest.mark.parametrize("case", draws(11, 10))
def test_minimal_spectrum_is_the_corrected_closed_form(case):
    n, m, lam, mu, alpha, alpha0 = case
    p, eq = equilibrium(*case)
    with np.errstate(all="raise"):
        J = st.minimal_jacobian(p, eq)
    sp = st.block_spectrum(lam, mu, alpha, alpha0, m, n)
    assert match(np.linalg.eigvals(J), sp.shape_space) < 1e-6


def _verdict_agreement(cases):
    agree = compared = 0
    for case in cases:
        n, m, lam, _, alpha, alpha0 = case
        p, eq = equilibrium(*case)
        numeric = float(np.linalg.eigvals(st.minimal_jacobian(p, eq)).real.max())
        if abs(numeric) < 1e-6:  # marginal: neither verdict is decided
            continue
        compared += 1
        agree += bool(st.theorem_holds(lam, alpha, alpha0, m, n)) == (numeric < 0)
    return agree, compared


def test_corrected_theorem_is_necessary_and_sufficient():
    cases = draws(12, 3000, n_max=10)
    agree, compared = _verdict_agreement(cases)
    assert compared > 2900
    assert agree == compared


@pytest.mark.slow
def test_corrected_theorem_is_necessary_and_sufficient_large_sample():
    cases = draws(13, 20000, n_max=16)
    agree, compared = _verdict_agreement(cases)
    assert compared > 19000
    assert agree == compared


def test_numeric_routes_agree_off_the_leftmost_branch():
    """Heterogeneous alpha_i, every branch sigma, both directions: tangent vs minimal."""
    p = PursuitParams.from_common(5, lam=0.6, mu=1.4, alpha0=0.4, alpha=[0.1, 0.3, -0.2, 0.25, 0.0])
    eqs = find_equilibria(p, branch="all").equilibria
    assert {e.direction for e in eqs} == {1, -1} and len({e.sigma for e in eqs}) > 2
    for eq in eqs:
        ts = st.tangent_spectrum(p, eq.shape)
        with np.errstate(all="raise"):
            Jm = st.minimal_jacobian(p, eq)
        assert match(ts.shape_space, np.linalg.eigvals(Jm)) < 1e-6
        w = 1 / eq.rho_b
        targets = np.concatenate([np.full(5, 1j * w), np.full(5, -1j * w), [0]])
        assert match(ts.constraint, targets) < 1e-6
        rep = st.stability_report(p, eq)
        assert rep.method == "minimal" and rep.spectrum.size == 14


def test_minimal_jacobians_are_minimal_jacobian_at_once():
    """The batched route gives minimal_jacobian's matrix for each point, in any of its forms,
    and the tangent-space spectrum (an independent route) for each."""
    p = PursuitParams.from_common(5, lam=0.6, mu=1.4, alpha0=0.4, alpha=[0.1, 0.3, -0.2, 0.25, 0.0])
    eqs = find_equilibria(p, branch="all").equilibria[:6]
    points = [eqs[0], eqs[1].place(p.beacon), np.asarray(eqs[2].shape), *eqs[3:]]
    with np.errstate(all="raise"):
        batched = st.minimal_jacobians(p, points)
    assert batched.shape == (6, 14, 14)
    for eq, point, J in zip(eqs, points, batched, strict=True):
        np.testing.assert_allclose(J, st.minimal_jacobian(p, point), rtol=0, atol=1e-12)
        assert match(st.tangent_spectrum(p, eq.shape).shape_space, np.linalg.eigvals(J)) < 1e-6
    assert st.minimal_jacobians(p, []).shape == (0, 14, 14)
    with pytest.raises(ShapeError, match="`equilibrium` must be"):
        st.minimal_jacobians(p, [np.zeros((4, 3))])


def test_translation_mode_is_neutral_at_sin_alpha0_zero():
    """alpha_0 = 0: the beacon term is stationary to first order, so translating the formation
    is neutral: a k = 1 eigenvalue sits at +-j mu a in minimal coordinates."""
    for n, m, alpha in ((3, 1, -0.4), (6, 1, -0.9), (7, 1, -1.0)):
        p, eq = equilibrium(n, m, 0.5, 1.0, alpha, 0.0)
        ev = np.linalg.eigvals(st.minimal_jacobian(p, eq))
        wa = 1 / eq.rho_b
        assert np.abs(ev - 1j * wa).min() < 1e-7
        rep = st.stability_report(p, eq)
        assert rep.verdict == "marginal" and rep.leading_mode == 1
        # on either side of alpha_0 = 0 that mode decides: stable for alpha_0 > 0 here
        r = st.stability_margin(0.5, 1.0, alpha, [-0.01, 0.01], m, n)
        assert r.margin[0] > 0 > r.margin[1] and (r.mode == 1).all()


# -- simulation from perturbed equilibria ---------------------------------------------------------

SIM_CASES = [
    # (n, m, lam, mu, alpha, alpha0): stable and unstable, both directions
    (5, 1, 0.5, 1.0, -0.6, 2.05),
    (5, 9, 0.5, 1.0, 0.6, -2.05),
    (6, 1, 0.5, 1.5, 0.3, 1.2),
    (4, 1, 0.5, 1.0, 0.1, -0.5),
    (4, 7, 0.5, 1.0, -0.1, 0.5),
    (7, 3, 0.4, 1.0, 1.2, 0.8),
]


@pytest.mark.parametrize("case", SIM_CASES)
def test_simulation_confirms_the_verdict(case):
    from beaconpursuit.simulation.simulate import simulate

    p, eq = equilibrium(*case)
    rep = st.stability_report(p, eq)
    assert rep.verdict in ("stable", "unstable") and abs(rep.margin) > 0.02
    rng = np.random.default_rng(14)
    s0 = eq.place(p.beacon) + 1e-5 * rng.normal(size=(p.n, 3))
    z_eq = st.minimal_coordinates(eq.place(p.beacon), p.beacon)
    T = 25.0 / abs(rep.margin)
    dt = 0.01
    T = dt * math.ceil(T / dt)
    traj = simulate(p, s0, T, dt=dt, save_every=100)

    def dist(s):
        d = st.minimal_coordinates(s, p.beacon) - z_eq
        d[p.n :] = np.angle(np.exp(1j * d[p.n :]))  # angle differences, wrapped
        return float(np.abs(d).max())

    d0 = dist(s0)
    if rep.verdict == "stable":
        assert traj.status == "success"
        assert dist(traj.states[-1]) < 1e-4 * d0
    else:
        far = traj.status != "success" or max(dist(s) for s in traj.states) > 1e3 * d0
        assert far


# -- paths and maps -------------------------------------------------------------------------------


def test_path_finds_the_known_crossings():
    p = PursuitParams.from_common(6, lam=0.5, mu=1.3, alpha0=0.3, alpha=0.1)
    path = st.stability_along_path(p, "alpha0", np.linspace(-1.0, 1.0, 41), m=1)
    hopf = [c for c in path.changes if abs(c.value) < 1e-3]
    assert len(hopf) == 1
    c = hopf[0]
    assert c.value == pytest.approx(0.0, abs=1e-9)
    assert (c.kind, c.mode, c.transition) == ("hopf", 1, "unstable->stable")
    a = float(st.abd_coefficients(0.5, 0.1, 0.0, 1, 6).a)
    assert c.frequency == pytest.approx(1.3 * a, rel=1e-6)
    # cos(alpha*) = 0 is a real crossing (the branches of Fig. tree_1 meet there).
    p2 = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.1)
    path2 = st.stability_along_path(p2, "alpha", np.linspace(-3, 3, 61), m=1)
    real = [c for c in path2.changes if c.kind == "real"]
    assert real[0].value == pytest.approx(math.pi / 4 - math.pi / 2, abs=1e-9)
    # margin and verdict agree along the path; the equilibrium vanishes where a -> 0
    ok = path2.exists
    assert np.array_equal(path2.verdict[ok] == 1, path2.margin[ok] < -st.DEFAULT_TOL)
    assert path2.existence_boundaries
    for b in path2.existence_boundaries:
        ex = st.equilibrium_exists(0.5, [b - 1e-7, b + 1e-7], 0.3, 1, 4)
        assert ex[0] != ex[1]
    json.dumps(path2.to_dict())
    ds = path2.to_xarray()
    assert ds.margin.dims == ("alpha",)


def test_path_in_lam_and_mu():
    p = PursuitParams.from_common(6, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.1)
    path = st.stability_along_path(p, "lam", np.linspace(0.05, 0.95, 19), m=2)
    for c in path.changes:
        r = st.stability_margin(c.value, 1.0, 0.1, 0.3, 2, 6)
        assert abs(float(r.margin)) < 1e-9
    mu_path = st.stability_along_path(p, "mu", np.linspace(0.5, 2, 4), m=1)
    assert mu_path.changes == () and len(set(mu_path.verdict.tolist())) == 1


def test_map_is_the_closed_form_over_a_grid():
    al = np.linspace(-np.pi, np.pi, 41)
    a0 = np.linspace(-np.pi, np.pi, 37)
    ds = st.stability_map(("alpha", al), ("alpha0", a0), n=7, m=2, lam=0.4, mu=1.5)
    g = ds.spectral_abscissa
    assert g.dims == ("alpha0", "alpha") and g.shape == (37, 41) and "margin" not in ds
    A, A0 = np.meshgrid(al, a0)
    assert np.array_equal(ds.exists.values, st.equilibrium_exists(0.4, A, A0, 2, 7))
    r = st.stability_margin(0.4, 1.5, A, A0, 2, 7)
    assert np.array_equal(ds.spectral_abscissa.values, r.margin, equal_nan=True)
    v = ds.verdict.values
    assert np.array_equal(v == -2, ~ds.exists.values)
    # the grid kernel carries the leading mode and root from point to point: check it against
    # the eigenvalues of the D_k blocks, on the serial path and on the parallel one (> 4096)
    big = st.stability_map(("alpha", np.linspace(-3, 3, 80)), ("lam", np.linspace(0.05, 0.95, 80)),
                           n=9, m=4, alpha0=1.1, mu=0.7)  # fmt: skip
    rng = np.random.default_rng(15)
    for grid, fixed in ((ds, {"lam": 0.4, "mu": 1.5}), (big, {"alpha0": 1.1, "mu": 0.7})):
        mn = (2, 7) if grid is ds else (4, 9)  # (m, n)
        ys, xs = np.nonzero(grid.exists.values)
        for j in rng.choice(ys.size, 40, replace=False):
            gd = grid.spectral_abscissa
            pt = {**fixed, gd.dims[0]: float(grid[gd.dims[0]][ys[j]]),
                  gd.dims[1]: float(grid[gd.dims[1]][xs[j]])}  # fmt: skip
            sp = st.block_spectrum(pt["lam"], pt["mu"], pt["alpha"], pt["alpha0"], *mn)
            assert float(gd.values[ys[j], xs[j]]) == pytest.approx(sp.margin, abs=1e-9)
    assert np.array_equal(v == 1, ds.exists.values & (r.margin < -st.DEFAULT_TOL))
    fast = st.stability_map(
        ("alpha", al), ("alpha0", a0), n=7, m=2, lam=0.4, spectral_abscissa=False
    )
    clear = ds.verdict.values != 0
    assert np.array_equal(fast.verdict.values[clear], v[clear])
    # axes over the integers, with the collision flag
    dm = st.stability_map(("m", np.arange(1, 12)), ("n", np.arange(2, 13)), lam=0.5,
                          alpha=0.1, alpha0=0.4)  # fmt: skip
    assert dm.verdict.shape == (11, 11)
    assert not dm.collision_free.sel(n=6, m=2) and dm.collision_free.sel(n=7, m=2)
    assert dm.verdict.sel(n=4, m=4) == -2  # m = n: no equilibrium


def test_report_closed_form_and_json():
    p = PursuitParams.from_common(6, lam=0.5, mu=1.2, alpha0=1.0, alpha=0.2)
    rep = st.stability_report(p, m=1)
    assert rep.method == "closed_form"
    assert rep.spectrum.size == 17 and rep.constraint_eigenvalues.size == 13
    assert rep.conditions.shape == (6, 3) and rep.conditions_hold.shape == (6,)
    assert rep.conditions[0, 2] == 0.0
    assert rep.stable == bool(rep.conditions_hold.all())
    num = st.stability_report(p, m=1, method="minimal")
    assert num.margin == pytest.approx(rep.margin, abs=1e-7)
    assert num.verdict == rep.verdict
    d = json.loads(json.dumps(rep.to_dict()))
    assert d["verdict"] == rep.verdict and len(d["spectrum"]) == 17


def test_errors_name_the_argument():
    p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.1)
    with pytest.raises(InvalidParameterError, match="`lam`"):
        st.abd_coefficients(1.5, 0.1, 0.3, 1, 4)
    with pytest.raises(InvalidParameterError, match="`m`"):
        st.stability_report(p, m=4)
    with pytest.raises(InvalidParameterError, match="`equilibrium`"):
        st.stability_report(p)
    with pytest.raises(InvalidParameterError, match="`parameter`"):
        st.stability_along_path(p, "n", [1, 2], m=1)
    q = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.3, alpha=[0.1, 0.2, 0.1, 0.0])
    with pytest.raises(InvalidParameterError, match="closed_form"):
        st.stability_report(q, m=1, method="closed_form")
    with pytest.raises(InvalidParameterError, match="not a circling equilibrium"):
        st.minimal_jacobian(p, np.array([[1.0, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]]))
    with pytest.raises(InvalidParameterError, match="fixed parameter"):
        st.stability_map(("alpha", [0.0]), ("alpha0", [0.0]), n=4, m=1)
    with pytest.raises(InvalidParameterError, match="no leftmost"):
        st.block_spectrum(0.5, 1.0, 0.1, 3.0, 1, 4)


# -- the spectral abscissa by its name --------------------------------------------------------


@pytest.mark.parametrize("case", draws(21, 4, n_max=6))
def test_spectral_abscissa_is_the_largest_real_part_of_the_jacobian(case):
    """The closed form, the report and its alias against the eigenvalues of a finite-difference
    Jacobian of the shape dynamics in minimal coordinates (the independent route)."""
    n, m, lam, mu, alpha, alpha0 = case
    p, eq = equilibrium(*case)
    closed = st.spectral_abscissa(lam, mu, alpha, alpha0, m, n)
    numeric = st.stability_report(p, eq, method="minimal")
    report = st.stability_report(p, eq, method="closed_form")
    assert float(closed.spectral_abscissa) == pytest.approx(numeric.spectral_abscissa, abs=1e-5)
    assert report.spectral_abscissa == pytest.approx(float(np.max(numeric.spectrum.real)),
                                                     abs=1e-5)  # fmt: skip
    assert report.margin == report.spectral_abscissa and closed.margin is closed[0]
    assert st.stability_margin is st.spectral_abscissa
    d = report.to_dict()
    assert d["spectral_abscissa"] == d["margin"] == report.spectral_abscissa


def test_map_carries_the_spectral_abscissa_under_its_name():
    """The map's ``spectral_abscissa`` is ``spectral_abscissa()`` of the closed form, point by
    point (speed scales it); ``margin=`` is an alias of the keyword, refused when it disagrees."""
    al, lam = np.linspace(-2.5, 2.5, 9), np.linspace(0.1, 0.9, 5)
    ds = st.stability_map(("alpha", al), ("lam", lam), n=6, m=1, alpha0=0.7, mu=1.2, speed=2.0)
    assert "spectral_abscissa" in ds and "margin" not in ds
    for j, i in ((0, 0), (2, 4), (4, 8), (1, 6), (3, 2)):
        one = st.spectral_abscissa(lam[j], 1.2, al[i], 0.7, 1, 6)
        want = 2.0 * float(one.spectral_abscissa)
        got = float(ds.spectral_abscissa.values[j, i])
        assert (np.isnan(got) and np.isnan(want)) or got == pytest.approx(want, rel=1e-12)
    assert np.isfinite(ds.spectral_abscissa.values).any()
    kw = {"n": 6, "m": 1, "alpha0": 0.7}
    fast = st.stability_map(("alpha", al), ("lam", lam), spectral_abscissa=False, **kw)
    alias = st.stability_map(("alpha", al), ("lam", lam), margin=False, **kw)
    assert "spectral_abscissa" not in fast and fast.identical(alias)
    both = st.stability_map(("alpha", al), ("lam", lam), margin=True, spectral_abscissa=True, **kw)
    assert "spectral_abscissa" in both
    with pytest.raises(InvalidParameterError, match="alias of `spectral_abscissa`"):
        st.stability_map(("alpha", al), ("lam", lam), margin=True, spectral_abscissa=False, **kw)
