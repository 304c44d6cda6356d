"""Continuation of circling equilibria and relative periodic orbits, against independent routes.

The Hopf case of the docs: n = 5, A4 with mu = 1, alpha_0 = 0.3, alpha = 0, the leftmost
equilibrium m = 2 (ccw) followed in lam: stability_along_path finds its Hopf point at
lam ~ 0.6374 (unstable below, stable above); the periodic branch born there is stable near it
(a supercritical Hopf bifurcation) on the side where the equilibrium is unstable.

Independent routes: the closed forms of Theorem 2 (stability_along_path, stability_margin),
scipy DOP853 at rtol 1e-12 on the full-space field full_rhs in the plane (not the minimal
coordinates of the continuation), finite differences of that flow for the monodromy.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.params import PursuitParams
from beaconpursuit.system.dynamics import full_rhs
from beaconpursuit.theory.equilibria import named_equilibrium
from beaconpursuit.theory.orbits.continuation import (
    Branch,
    continue_equilibria,
    continue_periodic,
    hopf_branch,
    with_parameter,
)
from beaconpursuit.theory.stability import (
    minimal_coordinates,
    stability_along_path,
    state_from_minimal,
)

N_AGENTS = 5
NAME = (1, (1,) * N_AGENTS, 2)
BASE = PursuitParams.from_common(N_AGENTS, lam=0.6, mu=1.0, alpha0=0.3, alpha=0.0)


def wrap(a):
    return np.mod(np.asarray(a) + np.pi, 2 * np.pi) - np.pi


def flow(params, state, t_end, *, t_eval=None):
    """The plane's flow by scipy DOP853 at rtol 1e-12 on full_rhs; states (k, n, 3)."""
    n = params.n
    sol = solve_ivp(
        lambda t, y: full_rhs(t, y.reshape(n, 3), params).ravel(),
        (0.0, t_end), np.asarray(state, float).ravel(), method="DOP853", rtol=1e-12,
        atol=1e-12, t_eval=t_eval,
    )  # fmt: skip
    assert sol.success
    return sol.y.T.reshape(-1, n, 3)


def rotated(state, phi, beacon=(0.0, 0.0)):
    """``state`` rotated by ``phi`` about the beacon."""
    c, s = math.cos(phi), math.sin(phi)
    out = np.array(state, dtype=float)
    rel = out[:, :2] - beacon
    out[:, 0] = beacon[0] + c * rel[:, 0] - s * rel[:, 1]
    out[:, 1] = beacon[1] + s * rel[:, 0] + c * rel[:, 1]
    out[:, 2] = wrap(out[:, 2] + phi)
    return out


def plane_error(a, b):
    """Largest difference of two states (n, 3), headings compared modulo 2 pi."""
    err = np.abs(np.asarray(a) - np.asarray(b))
    err[:, 2] = np.abs(wrap(np.asarray(a)[:, 2] - np.asarray(b)[:, 2]))
    return float(err.max())


def minimal_distance(a, b):
    d = np.asarray(a) - np.asarray(b)
    d[..., N_AGENTS:] = wrap(d[..., N_AGENTS:])
    return np.max(np.abs(d), axis=-1)


@pytest.fixture(scope="module")
def path():
    return stability_along_path(BASE, "lam", np.linspace(0.55, 0.75, 41), m=2)


@pytest.fixture(scope="module")
def equilibria():
    return continue_equilibria(BASE, NAME, "lam", 0.7, points=41)


@pytest.fixture(scope="module")
def hopf(equilibria):
    (h,) = [b for b in equilibria.bifurcations if b.kind == "hopf"]
    return h


@pytest.fixture(scope="module")
def near_branch(hopf):
    """The first points of the branch from the Hopf point, small and fixed steps."""
    return hopf_branch(BASE, hopf, stop=0.55, epsilon=0.005, step=0.005, max_step=0.005,
                       max_points=12)  # fmt: skip


@pytest.fixture(scope="module")
def far_branch(hopf):
    """The branch with the default steps, until it loses stability and beyond."""
    return hopf_branch(BASE, hopf, stop=0.55, epsilon=0.01, step=0.02, max_points=40)


# -- equilibria ----------------------------------------------------------------------------------


def test_equilibrium_branch_matches_closed_forms(equilibria, path):
    assert equilibria.status == "completed"
    assert equilibria.kind == "equilibrium" and len(equilibria) == 41
    lams = np.linspace(0.6, 0.7, 41)
    np.testing.assert_allclose(equilibria.values, lams)
    closed = stability_along_path(BASE, "lam", lams, m=2)
    np.testing.assert_allclose(equilibria.margin, closed.margin, atol=1e-6)
    keep = np.abs(closed.margin) > 1e-6
    assert np.array_equal(equilibria.stable[keep], closed.margin[keep] < 0)
    for lam, r in zip(lams, equilibria.radius_max, strict=True):
        eq = named_equilibrium(with_parameter(BASE, "lam", lam), NAME[1], NAME[2])
        assert r == pytest.approx(eq.rho_b, rel=1e-12)


def test_equilibrium_states_are_fixed_points_in_the_plane(equilibria):
    for lam, state in zip(equilibria.values[::10], equilibria.states[::10], strict=True):
        p = with_parameter(BASE, "lam", lam)
        eq = named_equilibrium(p, NAME[1], NAME[2])
        end = flow(p, state, 3.0)[-1]
        # circling: the state turns about the beacon at the angular speed nu / rho_b
        assert plane_error(end, rotated(state, 3.0 / eq.rho_b)) < 1e-9


def test_hopf_point_agrees_with_stability_along_path(hopf, path):
    (change,) = [c for c in path.changes if c.kind == "hopf"]
    assert hopf.value == pytest.approx(change.value, abs=1e-8)
    assert hopf.frequency == pytest.approx(change.frequency, rel=1e-6)
    assert hopf.transition == change.transition == "unstable->stable"
    assert hopf.equilibrium == NAME


def test_equilibrium_branch_ends_where_it_ceases_to_exist(path):
    b = continue_equilibria(BASE, NAME, "alpha0", 3.0, points=30)
    bounds = stability_along_path(BASE, "alpha0", np.linspace(0.3, 3.0, 30), m=2)
    assert b.status == "ceased_to_exist"
    (edge,) = [x for x in b.bifurcations if x.kind == "existence_boundary"]
    assert edge.value == pytest.approx(bounds.existence_boundaries[0], abs=1e-8)
    assert b.values[-1] < edge.value and np.isfinite(b.margin).all()


# -- the periodic branch from the Hopf point -----------------------------------------------------


def test_amplitude_grows_like_the_square_root(near_branch, path):
    (change,) = [c for c in path.changes if c.kind == "hopf"]
    dp = np.abs(near_branch.values - change.value)
    amp = near_branch.amplitude
    pick = slice(2, 10)
    slope = np.polyfit(np.log(dp[pick]), np.log(amp[pick]), 1)[0]
    assert slope == pytest.approx(0.5, abs=0.05)
    # the branch lies on the side where the equilibrium is unstable, and the period tends to
    # 2 pi / omega_H
    assert (near_branch.values < change.value).all()
    assert near_branch.period[0] == pytest.approx(2 * np.pi / change.frequency, rel=1e-4)


def test_orbits_return_rotated_in_the_plane(near_branch, far_branch):
    for b in (near_branch, far_branch):
        assert b.residual.max() < 1e-9
        for i in (0, len(b) // 2, len(b) - 1):
            p = with_parameter(BASE, "lam", b.values[i])
            end = flow(p, b.states[i], b.period[i])[-1]
            assert plane_error(end, rotated(b.states[i], b.precession[i])) < 1e-7


def test_multipliers_agree_with_a_finite_difference_monodromy(far_branch):
    i = len(far_branch) // 3
    p = with_parameter(BASE, "lam", far_branch.values[i])
    z0 = far_branch.minimal[i]
    T = far_branch.period[i]
    N = z0.size
    h = 1e-5
    M = np.empty((N, N))
    for j in range(N):
        ends = []
        for sgn in (1, -1):
            z = z0.copy()
            z[j] += sgn * h
            ends.append(minimal_coordinates(flow(p, state_from_minimal(z), T)[-1]))
        d = ends[0] - ends[1]
        d[N_AGENTS:] = wrap(d[N_AGENTS:])
        M[:, j] = d / (2 * h)
    fd = np.sort_complex(np.linalg.eigvals(M))
    mine = np.sort_complex(far_branch.spectrum[i])
    np.testing.assert_allclose(np.sort(np.abs(mine)), np.sort(np.abs(fd)), atol=1e-5)
    assert np.min(np.abs(mine - 1.0)) < 1e-6  # the trivial multiplier of the flow direction


def section_distances(params, orbit_state, start, T, periods):
    """Distance (minimal coordinates, largest entry) of a run from ``start`` to the orbit's
    start, where the run crosses the orbit's Poincare section (the hyperplane through z0
    normal to the flow) near each of ``periods``."""
    n = params.n
    z0 = minimal_coordinates(orbit_state)
    ahead = minimal_coordinates(flow(params, orbit_state, 1e-4)[-1])
    normal = ahead - z0
    normal[n:] = wrap(normal[n:])
    sol = solve_ivp(
        lambda t, y: full_rhs(t, y.reshape(n, 3), params).ravel(),
        (0.0, (max(periods) + 0.5) * T), np.asarray(start, float).ravel(), method="DOP853",
        rtol=1e-12, atol=1e-12, dense_output=True,
    )  # fmt: skip

    def offset(t):
        d = minimal_coordinates(sol.sol(t).reshape(n, 3)) - z0
        d[n:] = wrap(d[n:])
        return d

    out = []
    for k in periods:
        ts = np.linspace((k - 0.25) * T, (k + 0.25) * T, 41)
        g = [offset(t) @ normal for t in ts]
        j = int(np.argmin([abs(x) for x in g]))
        lo, hi = ts[max(j - 1, 0)], ts[min(j + 1, 40)]
        if (offset(lo) @ normal) * (offset(hi) @ normal) > 0:
            out.append(np.inf)
            continue
        t = brentq(lambda x: offset(x) @ normal, lo, hi, xtol=1e-12)
        out.append(float(np.max(np.abs(offset(t)))))
    return np.array(out)


@pytest.mark.slow
def test_stability_agrees_with_runs_on_both_sides(far_branch, hopf):
    b = far_branch
    assert b.stable[0] and not b.stable[-1]
    assert any(x.kind == "torus" for x in b.bifurcations)
    rng = np.random.default_rng(21)
    # the unstable side of the equilibrium: a stable orbit there
    i = int(np.argmin(b.margin))
    assert b.stable[i] and b.values[i] < hopf.value
    p = with_parameter(BASE, "lam", b.values[i])
    T = b.period[i]
    start = b.states[i].copy()
    start[:, :2] += 1e-3 * rng.standard_normal((N_AGENTS, 2))
    d = section_distances(p, b.states[i], start, T, range(1, 61))
    # it persists, and comes back slowly: the leading multipliers 0.98 and a pair 0.96 at an
    # angle of 0.27 rad make the distance oscillate over some 20 periods as it decays
    assert d.max() < 5e-3
    assert d[40:].max() < 0.6 * d[:20].max()
    # the equilibrium at that parameter leaves (towards the orbit)
    eq = named_equilibrium(p, NAME[1], NAME[2])
    ze = minimal_coordinates(eq.place())
    pert = state_from_minimal(ze + 1e-4 * rng.standard_normal(ze.size))
    runs = flow(p, pert, 60 * T, t_eval=[0.0, 30 * T, 60 * T])
    far = [minimal_distance(minimal_coordinates(s), ze) for s in runs]
    assert far[2] > far[1] > 1e-4
    # an unstable orbit further on: a perturbed run leaves it
    j = len(b) - 1
    p2 = with_parameter(BASE, "lam", b.values[j])
    start2 = b.states[j].copy()
    start2[:, :2] += 1e-6 * rng.standard_normal((N_AGENTS, 2))
    d2 = section_distances(p2, b.states[j], start2, b.period[j], [1, 6])
    # it leaves, at about the rate of its largest multiplier (|mu|^5 ~ 76 here)
    assert d2[1] > 0.2 * (1.0 + b.margin[j]) ** 5 * d2[0] > 10 * d2[0]
    # the stable side: the equilibrium's perturbations decay (no orbit there)
    p3 = with_parameter(BASE, "lam", hopf.value + 0.02)
    eq3 = named_equilibrium(p3, NAME[1], NAME[2])
    z3 = minimal_coordinates(eq3.place())
    runs3 = flow(p3, state_from_minimal(z3 + 1e-3 * rng.standard_normal(z3.size)), 200.0,
                 t_eval=[0.0, 100.0, 200.0])  # fmt: skip
    gone = [minimal_distance(minimal_coordinates(s), z3) for s in runs3]
    assert gone[2] < gone[1] < gone[0]


def test_continue_periodic_from_a_point_of_the_hopf_branch(far_branch):
    i = len(far_branch) // 4
    p = with_parameter(BASE, "lam", far_branch.values[i])
    b = continue_periodic(p, (far_branch.states[i], far_branch.period[i] * 1.001), "lam", 0.62,
                          max_points=4)  # fmt: skip
    assert b.status in ("max_points", "completed") and len(b) >= 2
    assert b.values[0] == pytest.approx(far_branch.values[i], abs=1e-12)
    assert b.period[0] == pytest.approx(far_branch.period[i], rel=1e-8)
    assert (np.diff(b.values) < 0).all()  # towards stop


# -- failures and outputs ------------------------------------------------------------------------


def test_failures_end_the_branch_with_a_status(far_branch):
    z = far_branch.states[5].copy()
    z[:, 2] += 1.0
    b = continue_periodic(BASE, (z, 1.0), "lam", 0.5, max_iter=3)
    assert b.status == "newton_failed" and len(b) == 0 and b.message
    with pytest.raises(InvalidParameterError, match="parameter"):
        continue_equilibria(BASE, NAME, "gamma", 0.7)
    with pytest.raises(InvalidParameterError, match="agent 7"):
        continue_equilibria(BASE, NAME, "alpha[7]", 0.7)
    with pytest.raises(InvalidParameterError, match="no equilibrium"):
        continue_equilibria(BASE, (1, (1,) * N_AGENTS, 0), "lam", 0.7)
    with pytest.raises(InvalidParameterError, match="Hopf"):
        hopf_branch(BASE, far_branch.bifurcations[0], stop=0.5)


def test_one_alpha_i_moves_alone():
    b = continue_equilibria(BASE, NAME, "alpha[1]", 0.2, points=5)
    assert b.status == "completed"
    assert np.ptp(b.radius_max) > 0 and b.stable.dtype == bool


def test_branch_to_dict_is_strict_json(far_branch, equilibria):
    for b in (far_branch, equilibria):
        assert isinstance(b, Branch)
        text = json.dumps(b.to_dict(), allow_nan=False)
        back = json.loads(text)
        assert len(back["values"]) == len(b) and back["status"] == b.status
    assert "torus" in repr(far_branch)


# -- the numbers docs/stability.md quotes ("Continuation and Hopf points") ------------------------


def test_doc_hopf_case(equilibria, hopf, near_branch, far_branch):
    assert f"{hopf.value:.6f}" == "0.637389"
    assert f"{hopf.frequency:.5f}" == "1.32179"
    assert hopf.transition == "unstable->stable"
    assert f"{2 * np.pi / hopf.frequency:.4f}" == "4.7535"
    assert near_branch.period[0] == pytest.approx(4.7535, abs=1e-4)
    (torus, *_) = [b for b in far_branch.bifurcations if b.kind == "torus"]
    assert f"{torus.value:.5f}" == "0.63456" and torus.transition == "stable->unstable"


def test_fold_of_a_subcritical_branch():
    """n = 5, alpha_0 = 1, alpha = 0, m = 2 along lam: a subcritical Hopf point; the unstable
    orbits born on the stable side turn back at a fold, where a multiplier passes +1."""
    p = PursuitParams.from_common(5, lam=0.4, mu=1.0, alpha0=1.0, alpha=0.0)
    eqs = continue_equilibria(p, NAME, "lam", 0.5, points=21)
    (h,) = [b for b in eqs.bifurcations if b.kind == "hopf"]
    b = hopf_branch(p, h, stop=0.6, epsilon=0.01, step=0.02, max_points=30)
    assert (b.values[:5] > h.value).all() and not b.stable[:5].any()  # subcritical
    (fold,) = [x for x in b.bifurcations if x.kind == "fold"]
    i = fold.index
    # the turning point of the parameter, between the two points it names
    assert int(np.argmax(b.values)) in (i, i + 1)
    assert b.values.max() <= fold.value < b.values.max() + 1e-4
    # a nontrivial real multiplier crosses +1 there (the trivial one stays at 1)

    def second(k):
        mult = b.spectrum[k]
        others = np.delete(mult, np.argmin(np.abs(mult - 1.0)))
        real = others[np.abs(others.imag) < 1e-9].real
        return real[np.argmin(np.abs(real - 1.0))]

    assert (second(i) - 1.0) * (second(i + 1) - 1.0) < 0
    assert fold.transition == "unstable->stable"


def test_heterogeneous_branch_against_the_numpy_minimal_jacobian():
    """Figure 2's parameters (alpha_i differ; no closed form of Theorem 2): the spectrum along
    one alpha_i against theory.stability.minimal_jacobian (numpy central differences of
    full_rhs, written apart from the compiled one here)."""
    from beaconpursuit.theory.equilibria import leftmost_equilibria
    from beaconpursuit.theory.stability import minimal_jacobian

    alpha = [np.pi / 6] * 3 + [np.pi / 7] * 3 + [np.pi / 8] * 4
    p = PursuitParams.from_common(10, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=alpha)
    eq = leftmost_equilibria(p)[0]
    b = continue_equilibria(p, eq, "alpha[3]", 1.2, points=6)
    assert b.status == "completed" and np.isfinite(b.spectrum).all()
    for value, spec in zip(b.values, b.spectrum, strict=True):
        q = with_parameter(p, "alpha[3]", value)
        assert q.alpha[3] == value and q.alpha[4] == np.pi / 7
        e = named_equilibrium(q, eq.sigma, eq.m, direction=eq.direction)
        ref = np.linalg.eigvals(minimal_jacobian(q, e))
        assert spec[0].real == pytest.approx(ref.real.max(), abs=1e-6)
        np.testing.assert_allclose(np.sort(np.abs(spec)), np.sort(np.abs(ref)), atol=1e-5)


def test_continue_periodic_takes_an_orbit_object_and_stops_at_the_hopf_point(far_branch, hopf):
    from types import SimpleNamespace

    i = 8
    p = with_parameter(BASE, "lam", far_branch.values[i])
    orbit = SimpleNamespace(state0=far_branch.states[i], period=far_branch.period[i],
                            index_shift=0)  # fmt: skip
    b = continue_periodic(p, orbit, "lam", 0.7, step=0.02, max_points=60)
    # back along the branch towards the Hopf point, where the orbits shrink onto the equilibrium
    assert b.status == "collapsed", b.message
    assert (np.diff(b.amplitude) < 0).all()
    assert b.values[-1] == pytest.approx(hopf.value, abs=1e-4)
    with pytest.raises(InvalidParameterError, match="index_shift"):
        continue_periodic(p, SimpleNamespace(state0=orbit.state0, period=1.0, index_shift=1),
                          "lam", 0.7)  # fmt: skip
