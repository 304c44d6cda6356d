"""The attractivity survey of ``docs/pure_shape.md`` Sec. 5, on a reduced grid, checked three ways.

The grid: n = 3, k = 1 and 2, lam = 1/4, 1/2, 3/4, mu = 2, and a 6 x 6 grid of (alpha0, alpha),
alpha0_i = -pi + pi/48 + i pi/3 (a sub-grid of the full survey's 24 x 24 grid of
``benchmarks/pure_shape_survey.py``), started in the middle of Delta, s = 60. Each verdict of
:func:`attractivity_map` is checked against a route that does not use
``theory/pure_shape/transverse.py``:

* circling equilibria: the closed-form block spectrum of Sec. `sec:Local_Stability`
  (:func:`~beaconpursuit.theory.stability.block_spectrum`): the equilibrium is stable iff it is
  stable on M_k (mode 0) and transversally (modes 1..n-1);
* spirals: a finite-difference Jacobian of `CL_dynamics_n_simplified` on M_k far out along the
  asymptote, in the scaled variables, restricted to the constraint kernel of modes 1..n-1;
* a few full simulations from small perturbations off M_k.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid, solve_ivp
from scipy.linalg import null_space
from scipy.optimize import linear_sum_assignment

from beaconpursuit import PursuitParams, shape_from_state
from beaconpursuit.system.dynamics import full_rhs, shape_rhs_simplified
from beaconpursuit.theory import pure_shape as ps
from beaconpursuit.theory import stability as st

PI = math.pi
N = 3
LAMS = (0.25, 0.5, 0.75)
MU = 2.0
ANGLES = -PI + PI / 48 + 2 * PI * np.arange(6) / 6
POINTS = len(LAMS) * len(ANGLES) ** 2  # 108 per k
SPIRALS = ("spiral-out", "spiral-in-then-out")


@functools.cache
def survey(k):
    return ps.attractivity_map(N, k, ANGLES, ANGLES, lam=list(LAMS), mu=MU, s_final=60.0)


def grid_params(idx):
    lam, alpha0, alpha = LAMS[idx[0]], ANGLES[idx[1]], ANGLES[idx[2]]
    return PursuitParams.from_common(N, lam=lam, mu=MU, alpha0=alpha0, alpha=alpha)


def margin(lam, alpha0, alpha, k):
    """D_k of `eqn:invarianceCondition`, written out."""
    return (1 - lam) * math.sin(k * PI / N - alpha) + lam * math.cos(alpha0)


def matched(a, b):
    """Largest distance between two sets of eigenvalues after optimal pairing."""
    cost = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :])
    r, c = linear_sum_assignment(cost)
    return cost[r, c].max()


def fd_slow_exponents(p, k, kappa1, rho1):
    """The slow transverse exponents per unit tau at (kappa1, rho1) on M_k, 2(n - 1) of them, by
    finite differences of the shape field in the scaled variables eta = S^-1 delta xi."""
    n = p.n
    sh = ps.manifold_shape(n, k, kappa1, rho1)
    s = np.tile([rho1, 1.0, 1.0, rho1, 1.0], n)
    rate = shape_rhs_simplified(0.0, sh, p)[0, 0]
    J = st.shape_jacobian(p, sh) * s[None, :] / s[:, None]
    J -= rate / rho1 * np.diag(np.tile([1.0, 0.0, 0.0, 1.0, 0.0], n))
    # Modes 1..n-1 (deviations summing to 0 over the agents) within the constraint kernel.
    Q = null_space(np.vstack([st.constraint_jacobian(sh) * s[None, :], np.tile(np.eye(5), n)]))
    assert Q.shape[1] == 3 * n - 3
    M = Q.T @ J @ Q
    assert np.linalg.norm(J @ Q - Q @ M) < 1e-6 * np.linalg.norm(J)
    ev = np.linalg.eigvals(M) * rho1 / p.speed_common  # per unit tau
    # Per mode one fast exponent ~ -mu |Z| rho_1; the 2(n - 1) slow ones stay O(1).
    return ev[np.argsort(np.abs(ev))[: 2 * (n - 1)]]


def fd_slow_exponent(p, k, kappa1, rho1):
    return fd_slow_exponents(p, k, kappa1, rho1).real.max()


def test_figure5_spiral_exponents_by_finite_differences():
    """Figure 5's spiral (n = 3, k = 2): -0.114 +- 1.019i and -0.752 -+ 1.019i per unit tau."""
    p, k = ps.figure5_params(), 2
    kinf = 5 * PI / 6  # the paper's asymptote gamma_{2,3} pi + alpha0^+
    est = 2 * fd_slow_exponents(p, k, kinf, 2e4) - fd_slow_exponents(p, k, kinf, 1e4)
    est = est[np.lexsort((est.imag, est.real))]
    expected = [-0.752 - 1.019j, -0.752 + 1.019j, -0.114 - 1.019j, -0.114 + 1.019j]
    # Rounded to three places, real and imaginary parts each.
    np.testing.assert_allclose(est.real, np.real(expected), atol=5e-4)
    np.testing.assert_allclose(est.imag, np.imag(expected), atol=5e-4)
    assert matched(est, ps.spiral_exponents(p, k).ravel()) < 1e-4
    # Deviations scale like rho_1^(Re / v), v = 2 sin(kinf - 2 pi/3) sin(2 pi/3) = sqrt(3)/2.
    v = 2 * math.sin(kinf - 2 * PI / 3) * math.sin(2 * PI / 3)
    assert v == pytest.approx(0.866, abs=5e-4)
    assert est.real.max() / v == pytest.approx(-0.13, abs=5e-3)


@pytest.mark.parametrize("k", [1, 2])
def test_circling_verdicts_match_the_block_spectrum(k):
    ds = survey(k)
    checked = 0
    for idx in np.ndindex(ds.outcome.shape):
        if ds.outcome.values[idx] != "circling":
            continue
        p = grid_params(idx)
        lam, alpha0, alpha = p.lam, p.alpha0, float(p.alpha[0])
        for e in ps.reduced_equilibria(p, k):
            m = k if e.direction > 0 else k + N  # ccw: m = k, cw: m = k + n
            sp = st.block_spectrum(lam, MU, alpha, alpha0, m, N)
            on_manifold, transverse = sp.shape_space[sp.modes == 0], sp.shape_space[sp.modes > 0]
            assert matched(on_manifold, e.eigenvalues) < 1e-9
            assert (on_manifold.real.max() < 0) == e.stable
            if not e.stable:
                assert sp.margin > 0
                continue
            # The reached equilibrium: the survey's limit exponent is the transverse part ...
            assert ds.limit_exponent.values[idx] == pytest.approx(transverse.real.max(), abs=1e-9)
            # ... and M_k attracts iff the equilibrium is stable in the full shape space.
            assert bool(ds.attractive.values[idx]) == (sp.margin < 0)
            checked += 1
    # Every point with D_k > 0 has circling equilibria and reached the stable one.
    expected = sum(margin(lam, a0, al, k) > 0 for lam in LAMS for a0 in ANGLES for al in ANGLES)
    assert checked == expected == 54


@pytest.mark.parametrize("k", [1, 2])
def test_spiral_verdicts_match_finite_differences(k):
    ds = survey(k)
    checked = 0
    for idx in np.ndindex(ds.outcome.shape):
        if ds.outcome.values[idx] not in SPIRALS:
            continue
        p = grid_params(idx)
        kinf = ps.asymptote(p, k).kappa1
        # B_j = P_j + Q_j / rho_1: Richardson in 1/rho_1 removes the first-order bias.
        est = 2 * fd_slow_exponent(p, k, kinf, 2e3) - fd_slow_exponent(p, k, kinf, 1e3)
        lim = ds.limit_exponent.values[idx]
        assert lim == pytest.approx(est, abs=1e-4 * (1 + abs(est)))
        assert bool(ds.attractive.values[idx]) == (est < 0)
        checked += 1
    expected = sum(margin(lam, a0, al, k) <= 0 for lam in LAMS for a0 in ANGLES for al in ANGLES)
    assert checked == expected == 54


def full_flow(p, state, t):
    def f(_t, y):
        return full_rhs(_t, y.reshape(p.n, 3), p).ravel()

    sol = solve_ivp(f, (0, t[-1]), state.ravel(), method="DOP853", rtol=1e-11, atol=1e-12, t_eval=t)
    assert sol.status == 0
    return sol.y.T.reshape(-1, p.n, 3)


def pick(ds, kind, attractive, target):
    """The grid point of the given kind and verdict whose |limit exponent| is nearest target."""
    outcome, lim = ds.outcome.values, ds.limit_exponent.values
    mask = np.isin(outcome, SPIRALS if kind == "spiral" else ["circling"])
    mask &= ds.attractive.values == attractive
    assert mask.any()
    score = np.where(mask, np.abs(np.abs(lim) - target), np.inf)
    return np.unravel_index(np.argmin(score), outcome.shape)


@pytest.mark.parametrize("attractive", [True, False])
def test_circling_verdicts_against_runs(attractive):
    """Near the stable equilibrium a perturbation off M_k decays or grows at the rate found."""
    k = 1
    ds = survey(k)
    idx = pick(ds, "circling", attractive, 0.2)
    p, rate = grid_params(idx), float(ds.limit_exponent.values[idx])
    e = next(e for e in ps.reduced_equilibria(p, k) if e.stable)
    rng = np.random.default_rng(24)
    state = ps.manifold_state(N, k, e.kappa1, e.rho1) + 1e-7 * rng.normal(size=(N, 3))
    t = np.linspace(0.0, 8.0 / abs(rate), 81)  # a factor e^8 either way
    d = ps.manifold_distance(shape_from_state(full_flow(p, state, t)), k)
    fit = np.polyfit(t[20:], np.log(d[20:]), 1)[0]
    assert (d[-1] < d[0]) == attractive
    assert fit == pytest.approx(rate, rel=0.05)


@pytest.mark.parametrize("attractive", [True, False])
def test_spiral_verdicts_against_runs(attractive):
    """Along the spiral the relative deviation from M_k shrinks or grows (per unit tau)."""
    k = 1
    ds = survey(k)
    idx = pick(ds, "spiral", attractive, 0.5)
    p = grid_params(idx)
    rng = np.random.default_rng(25)
    start = ps.manifold_state(N, k, ps.asymptote(p, k).kappa1, 1.0)
    t = np.linspace(0.0, 200.0, 201)
    sh = shape_from_state(full_flow(p, start + 1e-8 * rng.normal(size=(N, 3)), t))
    tau = cumulative_trapezoid(1 / sh[:, 0, 0], t, initial=0)
    d = ps.manifold_distance(sh, k)
    late = t >= 50  # after the fast direction has died out
    fit = np.polyfit(tau[late], np.log(d[late]), 1)[0]
    assert (fit < 0) == attractive
    assert (d[-1] < d[50]) == attractive
    assert abs(fit) > 0.2


def test_reduced_survey_fractions():
    """The fractions docs/pure_shape.md quotes for the reduced grid (printed with -s)."""
    rows = {}
    for k in (1, 2):
        ds = survey(k)
        outcome, attractive = ds.outcome.values, ds.attractive.values
        lim, ftle = ds.limit_exponent.values, ds.ftle.values
        circling, spiral = outcome == "circling", np.isin(outcome, SPIRALS)
        assert circling.sum() + spiral.sum() == POINTS
        same_sign = np.mean(np.sign(lim) == np.sign(ftle))
        rows[k] = (
            round(100 * attractive[circling].mean()),
            [round(100 * attractive[i][circling[i]].mean()) for i in range(len(LAMS))],
            round(100 * attractive[spiral].mean()),
            [round(100 * attractive[i][spiral[i]].mean()) for i in range(len(LAMS))],
            round(100 * same_sign),
        )
        print(
            f"n = 3, k = {k}: circling {int(circling.sum())}, attracted {rows[k][0]} % "
            f"{rows[k][1]}; spirals {int(spiral.sum())}, attracted {rows[k][2]} % {rows[k][3]}; "
            f"ftle sign = limit sign {rows[k][4]} %"
        )
    assert rows[1] == (35, [28, 33, 44], 76, [83, 83, 61], 95)
    assert rows[2] == (20, [22, 17, 22], 78, [83, 83, 67], 99)
