"""The numbers of docs/errata.md, each recomputed by a route that does not use the library.

Two routes stand in for the code here:

* **the paper's blocks**: A0, A1 (transposed) and A_{-1} of Sec. `sec:Local_Stability`, written
  out below in plain numpy from the printed q1..q5, assembled into
  D_k = A0 + omega^k A1 + omega^-k A_{-1} (`D_i_defn`); the characteristic polynomial comes from
  ``np.poly`` and the constraint factor x^2 + mu^2 a^2 (and x at k = 0) is divided out with
  ``np.polydiv``, or, for large batches, the eigenvalues nearest the constraint values are
  removed;
* **the plane**: the vector form of the law in ``tests/reference.py``, agents placed on a circle
  about the beacon, the radius found by root finding (the turning rate the law commands must be
  the orbit's), and a central finite-difference Jacobian of the field in the frame that turns with
  the orbit. Its 3n eigenvalues are the 3n - 1 shape-space eigenvalues and one 0 (the rotation
  about the beacon).

The library is called only where the claim is about what it returns (the design of
``design_orbit``, the margins of ``stability_margin``), and then compared with these routes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from beaconpursuit.params import PursuitParams
from beaconpursuit.system.dynamics import shape_rhs_simplified
from beaconpursuit.theory import stability as st
from beaconpursuit.theory.design import design_orbit
from beaconpursuit.theory.equilibria import equilibrium_families, find_equilibria
from beaconpursuit.theory.stability.kernels import hurwitz3
from reference import BatchParams, field

PI = math.pi


# -- the paper's formulas, plain numpy -------------------------------------------------------------


def paper_abd(lam, alpha, alpha0, m, n):
    """a, b, d of `abcd_DEFN` and alpha* = m pi/n - alpha (leftmost branch, counter-clockwise)."""
    beta = m * PI / n
    astar = beta - alpha
    a = np.cos(alpha0) + (1 / lam - 1) * np.sin(astar)
    b = lam * np.sin(alpha0) + (1 - lam) * np.cos(astar)
    d = a + (1 - lam) * np.cos(astar) / np.tan(beta)
    return a, b, d, astar


def paper_blocks(lam, mu, alpha, alpha0, m, n):
    """A0, A1, A_{-1} as printed (A1 is the transpose of the printed matrix), shape (..., 5, 5)."""
    lam, mu, alpha, alpha0, m, n = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (lam, mu, alpha, alpha0, m, n))
    )
    beta = m * PI / n
    a, _, _, astar = paper_abd(lam, alpha, alpha0, m, n)
    s = np.sin(beta)
    q1 = mu**2 / 2 * a**2 / s
    q2 = mu / 2 * a / np.tan(beta)
    q3 = mu * (1 - lam) * np.cos(astar)
    q4 = -2 * q1 * s
    q5 = -mu * lam * np.sin(alpha0)
    z = np.zeros_like(q1)
    one = np.ones_like(q1)
    L = lam
    A0 = np.stack(
        [
            np.stack([z, s, z, z, z], -1),
            np.stack([-L * q1, L * q2 - q3, z, z, q5], -1),
            np.stack([(1 - L) * q1, -(1 - L) * q2 - q3, -q2, z, q5], -1),
            np.stack([z, z, z, z, one], -1),
            np.stack([(1 - L) * q1, -(1 - L) * q2 - q3, z, q4, q5], -1),
        ],
        -2,
    )
    row = np.stack([s, -L * q2, (1 - L) * q2, z, (1 - L) * q2], -1)
    A1 = np.zeros(A0.shape)
    A1[..., 2, :] = row
    A1 = np.swapaxes(A1, -1, -2)
    Am1 = np.zeros(A0.shape)
    Am1[..., 2, :] = np.stack([-q1, q2, z, z, z], -1)
    return A0, A1, Am1


def d_block(blocks, n, k):
    A0, A1, Am1 = blocks
    w = np.exp(2j * PI * k / n)
    return A0 + w * A1 + Am1 / w


def motion_polynomial(lam, mu, alpha, alpha0, m, n, k):
    """np.poly(D_k) with the constraint factor x^2 + mu^2 a^2 (and x at k = 0) divided out."""
    a = paper_abd(lam, alpha, alpha0, m, n)[0]
    P = np.poly(d_block(paper_blocks(lam, mu, alpha, alpha0, m, n), n, k))
    factor = np.array([1.0, 0.0, (mu * a) ** 2])
    if k % n == 0:
        factor = np.polymul(factor, [1.0, 0.0])
    q, r = np.polydiv(P, factor)
    assert np.abs(r).max() < 1e-10 * np.abs(P).max()
    return q


def motion_spectrum(lam, mu, alpha, alpha0, m, n):
    """The 3n - 1 shape-space eigenvalues from the deflated np.poly(D_k), k = 0..n-1."""
    return np.concatenate(
        [np.roots(motion_polynomial(lam, mu, alpha, alpha0, m, n, k)) for k in range(n)]
    )


def batch_margin(lam, mu, alpha, alpha0, m, n):
    """Largest real part of the shape-space spectrum for a batch with one n: np.linalg.eigvals of
    every D_k, the eigenvalue nearest each constraint value (+-j mu a each k, 0 at k = 0)
    removed."""
    blocks = paper_blocks(lam, mu, alpha, alpha0, m, n)
    a = paper_abd(lam, alpha, alpha0, m, n)[0]
    best = np.full(np.shape(lam), -np.inf)
    for k in range(n):
        ev = np.linalg.eigvals(d_block(blocks, n, k))
        targets = [1j * mu * a, -1j * mu * a] + ([0 * a] if k == 0 else [])
        for t in targets:
            i = np.argmin(np.abs(ev - np.asarray(t)[..., None]), axis=-1)
            np.put_along_axis(ev, i[..., None], np.inf, axis=-1)  # removed
        best = np.maximum(best, np.where(np.isinf(ev), -np.inf, ev.real).max(axis=-1))
    return best


# -- the plane: the vector law of tests/reference.py -----------------------------------------------


def circle_state(n, radius, delta, direction):
    """Agents on a circle about the origin, agent i+1 at angle delta further round, each moving
    along the circle (counter-clockwise for direction +1); (n, 3) = (x, y, heading)."""
    phi = delta * np.arange(n)
    h = phi + direction * PI / 2
    return np.stack([radius * np.cos(phi), radius * np.sin(phi), h], -1)


def bearings(state):
    """kappa_i (to agent i+1) and kappa_ib (to the beacon at 0) from positions, in [0, 2 pi)."""
    r, h = state[:, :2], state[:, 2]
    d = np.roll(r, -1, axis=0) - r
    kappa = np.arctan2(d[:, 1], d[:, 0]) - h
    kappa_b = np.arctan2(-r[:, 1], -r[:, 0]) - h
    return np.mod(kappa, 2 * PI), np.mod(kappa_b, 2 * PI)


def turn_mismatch(p, n, radius, delta, direction):
    """Commanded turning rate minus the orbit's (direction / radius), agent 0 (all agents agree)."""
    s = circle_state(n, radius, delta, direction)
    f = field(s[None], BatchParams.of(p, 1))[0]
    assert np.ptp(f[:, 2]) < 1e-12
    return f[0, 2] - direction / radius


def circling_radius(p, n, delta, direction):
    """The one radius at which the law turns every agent at the orbit's rate (root finding)."""
    return brentq(lambda r: turn_mismatch(p, n, r, delta, direction), 1e-3, 1e3, xtol=1e-15)


def plane_spectrum(p, n, delta, direction, h=1e-6):
    """3n - 1 eigenvalues: the finite-difference Jacobian in the frame turning with the orbit,
    less its eigenvalue nearest 0 (the rotation about the beacon)."""
    radius = circling_radius(p, n, delta, direction)
    omega = direction / radius
    bp = BatchParams.of(p, 1)

    def g(z):
        s = z.reshape(n, 3)
        f = field(s[None], bp)[0]
        f[:, 0] += omega * s[:, 1]
        f[:, 1] -= omega * s[:, 0]
        f[:, 2] -= omega
        return f.ravel()

    z0 = circle_state(n, radius, delta, direction).ravel()
    assert np.abs(g(z0)).max() < 1e-12
    J = np.empty((3 * n, 3 * n))
    for j in range(3 * n):
        e = np.zeros(3 * n)
        e[j] = h
        J[:, j] = (g(z0 + e) - g(z0 - e)) / (2 * h)
    ev = np.linalg.eigvals(J)
    return np.delete(ev, np.argmin(np.abs(ev)))


def ccw(n, lam, mu, alpha, alpha0, m):
    p = PursuitParams.from_common(n, lam=lam, mu=mu, alpha0=alpha0, alpha=alpha)
    return p, 2 * m * PI / n


# -- Theorem 1: the clockwise example --------------------------------------------------------------


def test_clockwise_example_needs_the_clockwise_m():
    n, lam, mu, alpha0 = 3, 0.5, 1.0, PI / 4
    p = PursuitParams.from_common(n, lam=lam, mu=mu, alpha0=alpha0, alpha=0.0)
    delta = 2 * PI / 3
    # The plane: agents 120 degrees apart, counter-clockwise and clockwise, same circle.
    r_ccw = circling_radius(p, n, delta, +1)
    r_cw = circling_radius(p, n, delta, -1)
    assert r_ccw == pytest.approx(0.635674, abs=5e-7)
    assert r_cw == pytest.approx(0.635674, abs=5e-7)
    s_ccw, s_cw = circle_state(n, r_ccw, delta, +1), circle_state(n, r_cw, delta, -1)
    k_ccw, kb_ccw = bearings(s_ccw)
    k_cw, kb_cw = bearings(s_cw)
    assert np.allclose(k_ccw, PI / 3) and np.allclose(kb_ccw, PI / 2)
    assert np.allclose(k_cw, 4 * PI / 3) and np.allclose(kb_cw, 3 * PI / 2)
    chord = np.linalg.norm(s_ccw[1, :2] - s_ccw[0, :2])
    assert chord == pytest.approx(1.101021, abs=5e-7)

    # eqn:equilibriumValuesFromTheorem, sigma = (+,+,+), M = 3.
    def values(m, sin_kib):
        astar = (m + 3 - n) / (2 * 3 - n) * PI  # alpha_star_soln with alpha_i = 0
        rho_b = lam / (mu * lam * math.cos(alpha0) + mu * (1 - lam) * sin_kib * math.sin(astar))
        return astar, rho_b, 2 * rho_b * sin_kib * math.sin(astar)

    astar, rho_b, rho_i = values(1, +1)  # Proposition_4 holds at m = 1: counter-clockwise
    assert astar == pytest.approx(PI / 3) and (rho_b, rho_i) == pytest.approx((r_ccw, chord))
    astar, rho_b, rho_i = values(4, -1)  # the clockwise m, where CoNd__2 holds
    assert astar == pytest.approx(4 * PI / 3) and (rho_b, rho_i) == pytest.approx((r_cw, chord))
    m_hat = 4 + 2 * 3 - n  # = 7, the same alpha* as 1 (period 2|2M - n| = 6)
    astar, rho_b, rho_i = values(m_hat, -1)
    assert astar == pytest.approx(PI / 3 + 2 * PI)
    assert rho_b == pytest.approx(-6.292529, abs=5e-7)
    assert rho_i == pytest.approx(10.898979, abs=5e-7)
    assert rho_b < 0  # a negative radius: not an equilibrium, and not the plane's 0.635674


def test_even_n_family_arcs():
    """n = 4, sum alpha_i = pi: the 2M = n family sigma = (+,-,+,-), m = 3, exists for alpha* in
    (-1.0, -0.3) clockwise and (pi - 1, pi - 0.3) counter-clockwise (Proposition_4 and CoNd__2
    on a grid of alpha*)."""
    alpha, lam, alpha0 = np.array([0.3, 1.2, -0.5, PI - 1]), 0.7, 0.0
    sigma = np.array([1, -1, 1, -1])
    # closure: sum kappa_i = pi #(sigma_i = -1) + sum alpha_i + (2M - n) alpha* = m pi
    assert (2 * PI + alpha.sum()) / PI == pytest.approx(3)
    x = np.linspace(-PI, PI, 200_001)
    for s, lo, hi in ((-1, -1.0, -0.3), (1, PI - 1, PI - 0.3)):
        ok = lam * np.cos(alpha0) + (1 - lam) * s * np.sin(x) > 0
        ok &= np.all(s * np.sin(x[:, None] + sigma * alpha) > 0, axis=1)
        assert x[ok].min() == pytest.approx(lo, abs=1e-4)
        assert x[ok].max() == pytest.approx(hi, abs=1e-4)
        assert np.all(ok[(x > lo + 1e-4) & (x < hi - 1e-4)])
    p = PursuitParams.from_common(4, lam=lam, mu=1.0, alpha0=alpha0, alpha=alpha)
    (fam,) = equilibrium_families(p)
    assert (fam.sigma, fam.m) == ((1, -1, 1, -1), 3)
    arcs = sorted(fam.arcs, key=lambda arc: arc[2])
    assert arcs == [
        (pytest.approx(-1.0), pytest.approx(-0.3), -1),
        (pytest.approx(PI - 1), pytest.approx(PI - 0.3), 1),
    ]


def test_figure4_boundary_in_floating_point():
    """Figure 4's parameters: the margins that vanish exactly come out of floating point as
    +5.6e-17 and +1.2e-16, and would give rho_b = 4.5e15, rho_i = 1.1; the library rejects it."""
    lam, mu, alpha0, alpha, n, m = 0.5, 2.0, 11 * PI / 12, 7 * PI / 12, 3, 3
    astar = m * PI / n - alpha  # leftmost branch, counter-clockwise m = 3
    radius_margin = lam * np.cos(alpha0) + (1 - lam) * np.sin(astar)
    sin_i = np.sin(astar + alpha)
    assert radius_margin == pytest.approx(5.6e-17, rel=0.01)
    assert sin_i == pytest.approx(1.2e-16, rel=0.03)
    rho_b = lam / (mu * radius_margin)
    assert rho_b == pytest.approx(4.5e15, rel=0.01)
    assert 2 * rho_b * sin_i == pytest.approx(1.1, rel=0.01)
    p = PursuitParams.from_common(n, lam=lam, mu=mu, alpha0=alpha0, alpha=alpha)
    assert len(find_equilibria(p, branch="all")) == 0


# -- Theorem 2: the k = 0 erratum --------------------------------------------------------------


def test_k0_worked_example():
    n, m, lam, mu, alpha, alpha0 = 5, 1, 0.5, 1.0, 0.1, 0.3
    a, b, d, _ = paper_abd(lam, alpha, alpha0, m, n)
    assert (a, b, d) == pytest.approx((1.459418, 0.579588, 2.053779), abs=5e-7)
    # poly_CoEff_Defn at k = 0 and the three quantities of NeCeSSaRy_CONDn_MAIN.
    ct, ch, dt, dh, et, eh = b, 0.0, lam * a, 0.0, 0.0, 0.0
    gam = ct * (ct * dt - ch * dh) - a * (dh * dh + ct * et)
    lmb = ct * (ch * et - ct * eh) + a * dh * et
    printed = (ct, ct * (ct * dt - a * et) - dh * (ct * ch + a * dh),
               gam**2 * et + gam * lmb * dh - lmb**2 * ct)  # fmt: skip
    assert printed[:2] == pytest.approx((0.579588, 0.245126), abs=5e-7)
    assert printed[2] == 0.0
    # The k = 0 cubic from np.poly(D_0) with x^2 + mu^2 a^2 divided out: root 0, no x^0 term.
    P = np.poly(d_block(paper_blocks(lam, mu, alpha, alpha0, m, n), n, 0))
    cubic, rem = np.polydiv(P, [1.0, 0.0, (mu * a) ** 2])
    assert np.abs(rem).max() < 1e-12
    assert cubic == pytest.approx([1.0, 0.579588, 1.064951, 0.0], abs=5e-7)
    # ... yet the equilibrium is stable: the same margin from the blocks and from the plane.
    blocks = motion_spectrum(lam, mu, alpha, alpha0, m, n)
    p, delta = ccw(n, lam, mu, alpha, alpha0, m)
    plane = plane_spectrum(p, n, delta, +1)
    assert blocks.size == plane.size == 3 * n - 1
    assert blocks.real.max() == pytest.approx(-0.0820107, abs=5e-8)
    assert plane.real.max() == pytest.approx(-0.0820107, abs=5e-8)
    assert st.stability_margin(lam, mu, alpha, alpha0, m, n).margin == pytest.approx(
        -0.0820107, abs=5e-8
    )


def test_k0_third_condition_is_identically_zero():
    """Over 100,000 seeded equilibria the third quantity at k = 0 is exactly 0.0 (e~_0 = e^_0 =
    0, so Lambda_0 = 0), from poly_CoEff_Defn in numpy and from the library."""
    rng = np.random.default_rng(100)
    N = 220_000
    n = rng.integers(2, 16, N)
    m = rng.integers(1, n)
    lam, alpha, alpha0 = rng.uniform(0.05, 0.95, N), *rng.uniform(-PI, PI, (2, N))
    a, b, d, astar = paper_abd(lam, alpha, alpha0, m, n)
    ok = a > 0
    assert ok.sum() > 100_000
    a, b, d, astar, lam = a[ok], b[ok], d[ok], astar[ok], lam[ok]
    s, c = 0.0, 1.0  # k = 0
    ct = b + a * (1 - lam) * s * s / np.tan(m[ok] * PI / n[ok])
    ch = a * (1 - lam) * s * c / np.tan(m[ok] * PI / n[ok])
    dt, dh = d * s * s + lam * a * c * c, (lam * a - d) * s * c
    et, eh = (1 - lam) * np.cos(astar) * s * s, (1 - lam) * np.cos(astar) * s * c
    gam = ct * (ct * dt - ch * dh) - a * (dh * dh + ct * et)
    lmb = ct * (ch * et - ct * eh) + a * dh * et
    third = gam**2 * et + gam * lmb * dh - lmb**2 * ct
    assert np.all(third == 0.0)
    lib = st.theorem_conditions(lam, alpha[ok], alpha0[ok], m[ok], n[ok], 0)
    assert np.all(lib[:, 2] == 0.0)


def test_characteristic_polynomial_and_factorisation_as_printed():
    """P_k_Char_Poly equals np.poly(D_k) to 1e-13 relative, and the product of the factors of
    Char_Poly_k_Factor (poly_CoEff_Defn) equals P_k to 1e-14 relative: 200 draws, every k."""
    rng = np.random.default_rng(3)
    worst_p = worst_f = 0.0
    count = 0
    while count < 200:
        n = int(rng.integers(2, 11))
        m = int(rng.integers(1, n))
        lam, mu = rng.uniform(0.05, 0.95), rng.uniform(0.3, 3.0)
        alpha, alpha0 = rng.uniform(-PI, PI, 2)
        a, b, d, astar = paper_abd(lam, alpha, alpha0, m, n)
        if a <= 0:
            continue
        count += 1
        cot, ca = 1 / math.tan(m * PI / n), math.cos(astar)
        for k in range(n):
            w = np.exp(2j * PI * k / n)
            P = np.array([
                1,
                mu * (b + a / 2 * (1 - lam) * (1 - w) * cot),
                mu**2 * a / 2 * (2 * a + (1 - w) * d + lam * a * (1 + w)),
                mu**3 * a**2 / 2 * (1 - lam) * (1 - w) * (ca + a * cot) + mu**3 * a**2 * b,
                mu**4 * a**3 / 2 * ((1 - w) * d + lam * a * (1 + w)),
                mu**5 * a**4 / 2 * (1 - w) * (1 - lam) * ca,
            ])  # fmt: skip
            sk, ck = math.sin(k * PI / n), math.cos(k * PI / n)
            ct, ch = b + a * (1 - lam) * sk * sk * cot, a * (1 - lam) * sk * ck * cot
            dt, dh = d * sk * sk + lam * a * ck * ck, (lam * a - d) * sk * ck
            et, eh = (1 - lam) * ca * sk * sk, (1 - lam) * ca * sk * ck
            cubic = [1, mu * (ct - 1j * ch), mu**2 * a * (dt + 1j * dh),
                     mu**3 * a**2 * (et - 1j * eh)]  # fmt: skip
            factored = np.polymul([1, 0, (mu * a) ** 2], cubic)
            D = np.poly(d_block(paper_blocks(lam, mu, alpha, alpha0, m, n), n, k))
            scale = np.abs(D).max()
            worst_p = max(worst_p, np.abs(P - D).max() / scale)
            worst_f = max(worst_f, np.abs(factored - P).max() / scale)
    assert worst_p < 1e-13
    assert worst_f < 1e-14


# -- Theorem 2: sin alpha0 = 0 is marginal -------------------------------------------------------


def test_alpha0_margins_change_sign_at_zero():
    n, m, lam, mu, alpha = 6, 1, 0.5, 1.0, -0.9
    margins = {}
    for alpha0 in (-0.01, 0.0, 0.01):
        blocks = motion_spectrum(lam, mu, alpha, alpha0, m, n)
        p, delta = ccw(n, lam, mu, alpha, alpha0, m)
        plane = plane_spectrum(p, n, delta, +1)
        assert plane.real.max() == pytest.approx(blocks.real.max(), abs=1e-7)
        margins[alpha0] = blocks.real.max()
        if alpha0 == 0.0:
            a = paper_abd(lam, alpha, alpha0, m, n)[0]
            # the k = 1 cubic has the root j mu a: a Hopf point with frequency mu a
            k1 = np.roots(motion_polynomial(lam, mu, alpha, alpha0, m, n, 1))
            assert np.abs(k1 - 1j * mu * a).min() < 1e-7
            assert np.abs(plane - 1j * mu * a).min() < 1e-6
    assert abs(margins[0.0]) < 1e-9
    assert margins[-0.01] == pytest.approx(0.00303, abs=5e-6)
    assert margins[0.01] == pytest.approx(-0.00303, abs=5e-6)
    lib = st.stability_margin(lam, mu, alpha, [-0.01, 0.01], m, n).margin
    assert lib == pytest.approx([margins[-0.01], margins[0.01]], abs=1e-9)


# -- cos alpha* > 0 is necessary for every n -----------------------------------------------------


def test_cos_alpha_star_positive_at_every_stable_draw():
    """Seeded draws, n = 2..10, both directions' leftmost branch counted as counter-clockwise
    (m = 1..n-1; the clockwise ones are their mirror images). Every stable equilibrium has
    cos alpha* > 0, and every draw with cos alpha* < 0 is unstable, by the full spectrum."""
    rng = np.random.default_rng(20240)
    stable = stable_odd = violators = against_beacon = 0
    for n in range(2, 11):
        N = 4000
        m = rng.integers(1, n, N)
        lam, mu = rng.uniform(0.05, 0.95, N), rng.uniform(0.3, 3.0, N)
        alpha, alpha0 = rng.uniform(-PI, PI, (2, N))
        a, _, _, astar = paper_abd(lam, alpha, alpha0, m, n)
        exists = (a > 0) & (np.sin(m * PI / n) > 0)  # Proposition_4 on the leftmost branch
        lam, mu, alpha, alpha0, m, astar = (v[exists] for v in (lam, mu, alpha, alpha0, m, astar))
        margin = batch_margin(lam, mu, alpha, alpha0, m, n)
        clear = np.abs(margin) > 1e-6
        cos = np.cos(astar)
        is_stable = clear & (margin < 0)
        assert np.all(cos[is_stable] > 0), n
        bad = clear & (cos < 0)
        assert np.all(margin[bad] > 0), n
        stable += is_stable.sum()
        stable_odd += is_stable.sum() if n % 2 else 0
        violators += bad.sum()
        against_beacon += (is_stable & (np.sin(alpha0) < 0)).sum()
    # enough of each kind that the two loops asserted something
    assert stable > 1500 and stable_odd > 600 and violators > 5000
    # "the sign of sin alpha0 alone does not decide stability": some stable draws turn against it
    assert against_beacon > 5


def test_batch_margin_is_the_deflated_spectrum():
    """The nearest-removal shortcut of the property test against deflation, on its own draws."""
    rng = np.random.default_rng(7)
    for n in (2, 3, 5, 8):
        m = rng.integers(1, n, 40)
        lam, mu, alpha, alpha0 = (rng.uniform(0.05, 0.95, 40), rng.uniform(0.3, 3.0, 40),
                                  *rng.uniform(-PI, PI, (2, 40)))  # fmt: skip
        ok = paper_abd(lam, alpha, alpha0, m, n)[0] > 0
        fast = batch_margin(lam[ok], mu[ok], alpha[ok], alpha0[ok], m[ok], n)
        cases = zip(lam[ok], mu[ok], alpha[ok], alpha0[ok], m[ok], strict=True)
        slow = [motion_spectrum(*c, n).real.max() for c in cases]
        assert ok.sum() > 5
        assert fast == pytest.approx(slow, abs=1e-7)


# -- the design's double root --------------------------------------------------------------------


def test_design_optimum_is_a_double_root_at_k1():
    des = design_orbit(5, 2.0, lam=0.5)
    p = des.params
    n, m = p.n, des.m
    lam, mu, alpha, alpha0 = p.lam, float(p.mu[0]), float(p.alpha[0]), float(p.alpha_b[0])
    assert (m, des.equilibrium.direction) == (1, 1)
    cubic = motion_polynomial(lam, mu, alpha, alpha0, m, n, 1)
    roots = np.roots(cubic)
    lead = roots[np.argsort(-roots.real)[:2]]
    # two roots of the k = 1 cubic coincide (to the optimiser's accuracy), and there P' = 0 too
    assert abs(lead[0] - lead[1]) < 1e-5
    double = lead.mean()
    assert double.real == pytest.approx(-0.200304, abs=5e-7)
    assert double.imag == pytest.approx(0.16161, abs=5e-6)
    assert abs(np.polyval(np.polyder(cubic), double)) < 1e-5
    k4 = np.roots(motion_polynomial(lam, mu, alpha, alpha0, m, n, 4))
    assert np.abs(k4 - double.conj()).min() < 1e-5
    # the design's margin is that root, and it leads the whole spectrum
    spectrum = motion_spectrum(lam, mu, alpha, alpha0, m, n)
    assert spectrum.real.max() == pytest.approx(double.real, abs=1e-8)
    assert des.margin == pytest.approx(double.real, abs=1e-8)
    # finite differences split the double root: accurate only to about 1e-5
    plane = plane_spectrum(p, n, 2 * m * PI / n, +1)
    near = np.sort(np.abs(plane - double))[:2]
    assert 1e-6 < near.max() < 3e-5
    simple = roots[np.argsort(-roots.real)[2]]
    assert np.abs(plane - simple).min() < 1e-8


# -- pure-shape manifolds -------------------------------------------------------------------------


def test_figure5_start_spirals_in_then_out():
    """Figure 5's parameters on M_2 (n = 3), start (kappa_1, rho_1) = (0, 3): the full shape
    dynamics CL_dynamics_n_simplified bring rho_1 down to 0.946, then it grows."""
    n, k, kappa1, rho1 = 3, 2, 0.0, 3.0
    p = PursuitParams.from_common(n, lam=0.5, mu=2.0, alpha0=11 * PI / 12, alpha=7 * PI / 12)
    # eqn:invariantManifoldDefn: every agent alike
    row = [rho1, kappa1, kappa1 + (n - 2 * k) * PI / n, rho1 / (2 * math.sin(k * PI / n)),
           kappa1 + (n - 2 * k) * PI / (2 * n)]  # fmt: skip
    x0 = np.tile(row, n)
    sol = solve_ivp(
        lambda t, x: shape_rhs_simplified(t, x.reshape(n, 5), p).ravel(),
        (0.0, 40.0), x0, method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True,
    )  # fmt: skip
    assert sol.success
    t = np.linspace(0.0, 40.0, 40_001)
    rho = sol.sol(t)[0]
    i = int(np.argmin(rho))
    assert 0 < i < t.size - 1
    assert rho[i] == pytest.approx(0.946, abs=5e-4)
    assert rho[-1] > 5 * rho1


# -- hurwitz3 against np.roots ---------------------------------------------------------------------


def _cubics(rng, count):
    """Random complex cubics y^3 + A y^2 + B y + C: half with random coefficients, half built
    from roots whose leading real part lies within 1e-6..1e-2 of 0, either side."""
    half = count // 2
    A, B, C = (rng.normal(size=(3, half)) + 1j * rng.normal(size=(3, half))) * [[1], [2], [2]]
    r = rng.normal(size=(3, half)) + 1j * rng.normal(size=(3, half))
    r.real = -np.abs(r.real)
    r[0].real = rng.choice([-1.0, 1.0], half) * 10 ** rng.uniform(-6, -2, half)
    A2 = -(r[0] + r[1] + r[2])
    B2 = r[0] * r[1] + r[0] * r[2] + r[1] * r[2]
    C2 = -r[0] * r[1] * r[2]
    return np.concatenate([A, A2]), np.concatenate([B, B2]), np.concatenate([C, C2])


def test_hurwitz3_agrees_with_np_roots_on_random_complex_cubics():
    """200,000 seeded cubics. Roots as np.roots finds them (the eigenvalues of the companion
    matrix, batched; np.roots itself on the first 2,000). A cubic whose leading real part lies
    within 1e-6 of 0 is ambiguous and left out; the rest must agree exactly."""
    rng = np.random.default_rng(2024)
    A, B, C = _cubics(rng, 200_000)
    comp = np.zeros((A.size, 3, 3), dtype=complex)
    comp[:, 0, 0], comp[:, 0, 1], comp[:, 0, 2] = -A, -B, -C
    comp[:, 1, 0] = comp[:, 2, 1] = 1.0
    roots = np.linalg.eigvals(comp)
    for i in range(2000):
        cut = np.roots([1.0, A[i], B[i], C[i]])
        assert np.abs(np.sort_complex(cut) - np.sort_complex(roots[i])).max() < 1e-8
    lead = roots.real.max(axis=1)
    clear = np.abs(lead) > 1e-6
    verdict = np.array([hurwitz3(a, b, c) for a, b, c in zip(A, B, C, strict=True)])
    assert (~clear).sum() < 1000 and clear.sum() > 199_000
    near = clear & (np.abs(lead) < 1e-3)
    assert near.sum() > 40_000 and (verdict[near]).sum() > 15_000
    assert np.array_equal(verdict[clear], lead[clear] < 0)
