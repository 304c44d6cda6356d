"""Numeric relative equilibria and their stability for the law family.

Each fact two ways: Newton's radius and turning rate against Theorem 1's closed forms, its
spectrum against Theorem 2's (and against the minimal-coordinate Jacobian of
``theory.stability``), the relabelled ring against Theorem 1 for the relabelled parameters, and
every converged state against the definition itself: the field there is a rigid rotation of
each group about its beacon, checked on closed_loop_rhs without the solver's residual.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from beaconpursuit.errors import CoincidentAgentsError, InvalidParameterError, ShapeError
from beaconpursuit.params import PursuitParams
from beaconpursuit.system.beacons import Circle, ConstantVelocity, Fixed
from beaconpursuit.system.field import closed_loop_rhs
from beaconpursuit.system.laws import (
    COEF_SLOTS,
    PAPER_LAW,
    Law,
    LawSetup,
    folded_coefficients,
    paper_field,
)
from beaconpursuit.system.model import PursuitGraph
from beaconpursuit.theory import stability as st
from beaconpursuit.theory.equilibria import (
    Equilibrium,
    evaluate_candidate,
    find_equilibria,
    leftmost_equilibria,
)
from beaconpursuit.theory.equilibria.numeric import (
    NumericEquilibrium,
    numeric_stability,
    relative_equilibrium,
)

PI = np.pi


def common(n, alpha, *, lam=0.5, mu=1.0, alpha0=0.3, speed=1.0, beacon=(0.0, 0.0)):
    return PursuitParams.from_common(
        n, lam=lam, mu=mu, alpha0=alpha0, alpha=alpha, speed=speed, beacon=beacon
    )


def perturbed(state, seed, size=0.02):
    return state + size * np.random.default_rng(seed).normal(size=state.shape)


def rigid_rotation_error(params, found, setup=None):
    """max |f(z) - omega_g J (z - b)| over the agents, from the field alone (the definition)."""
    r = (setup or LawSetup()).resolve(params)
    b = r.beacon_path([0.0])[0][r.beacon_of]
    f = closed_loop_rhs(0.0, found.state, params, setup)
    rel = found.state[:, :2] - b
    rot = np.stack([-rel[:, 1], rel[:, 0]], axis=-1) * found.rates[:, None]
    err = np.abs(f[:, :2] - rot).max()
    for g in found.groups:  # one rate per group
        err = max(err, float(np.ptp(found.rates[list(g)])))
    return float(err)


def match(a, b):
    """Largest distance between the two spectra, paired one to one."""
    cost = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :])
    i, j = linear_sum_assignment(cost)
    return float(cost[i, j].max())


# -- the paper's system against Theorem 1 --------------------------------------------------------

THEOREM1 = [
    common(3, 0.2),
    common(5, 0.1, alpha0=0.3),
    common(4, [0.3, 1.2, -0.5, 0.8], lam=0.7, alpha0=0.0),
    common(3, [2.0, -0.4, 0.9], lam=0.45, alpha0=-0.6, mu=0.8, beacon=(1.0, -2.0)),
    common(6, 0.3, lam=0.3, mu=1.5, alpha0=1.2, speed=1.7),
]


@pytest.mark.parametrize("k", range(len(THEOREM1)))
def test_newton_finds_theorem_one(k):
    """From a perturbed equilibrium of every branch and both directions, Newton returns the
    radius rho_b and the angular speed direction * nu / rho_b of Theorem 1."""
    p = THEOREM1[k]
    eqs = list(find_equilibria(p, branch="all"))
    assert eqs
    for e, eq in enumerate(eqs[:6]):
        size = min(0.02, 0.1 * eq.rho.min())  # within Newton's reach of the nearest agent
        found = relative_equilibrium(p, perturbed(eq.place(p.beacon), 10 * k + e, size))
        assert found.converged, found.message
        assert found.residual <= 1e-10
        np.testing.assert_allclose(found.radius, eq.rho_b, rtol=0, atol=1e-9 * max(1, eq.rho_b))
        assert found.omega == pytest.approx(eq.angular_speed, abs=1e-9)
        assert rigid_rotation_error(p, found) < 1e-9
        assert found.groups == (tuple(range(p.n)),)


def test_result_is_frozen_and_reports():
    p = THEOREM1[1]
    eq = leftmost_equilibria(p)[0]
    found = relative_equilibrium(p, perturbed(eq.place(), 1))
    assert isinstance(found, NumericEquilibrium) and found.n == 5
    assert not found.state.flags.writeable and found.state.shape == (5, 3)
    assert (np.abs(found.state[:, 2]) <= PI).all()
    d = found.to_dict()
    assert d["converged"] is True and len(d["radius"]) == 5
    assert "converged in" in found.message and found.iterations >= 1


# -- stability against Theorem 2 -----------------------------------------------------------------

# (n, m, lam, mu, alpha, alpha0): the first two stable, the last two unstable (margins of
# about -0.17, -0.11, +0.13 and +0.10 in the closed form).
STABILITY = [
    (5, 1, 0.5, 1.0, -0.6, 2.05),
    (6, 1, 0.5, 1.5, 0.3, 1.2),
    (4, 1, 0.5, 1.0, 0.1, -0.5),
    (7, 3, 0.4, 1.0, 1.2, 0.8),
]


@pytest.mark.parametrize("case", STABILITY)
def test_numeric_stability_is_theorem_two(case):
    n, m, lam, mu, alpha, alpha0 = case
    p = PursuitParams.from_common(n, lam=lam, mu=mu, alpha0=alpha0, alpha=alpha)
    eq = evaluate_candidate(p, (1,) * n, m, allow_coincident=True)
    assert isinstance(eq, Equilibrium)
    rep = st.stability_report(p, eq, method="closed_form")
    found = relative_equilibrium(p, perturbed(eq.place(), seed=n))
    assert found.converged, found.message
    s = numeric_stability(p, found)
    assert s.eigenvalues.shape == (3 * n - 1,) and s.symmetry_eigenvalues.shape == (1,)
    assert match(s.eigenvalues, rep.spectrum) < 1e-6
    assert s.spectral_abscissa == pytest.approx(rep.margin, abs=1e-7)
    assert s.verdict == rep.verdict and s.stable == (rep.verdict == "stable")
    assert abs(s.symmetry_eigenvalues[0]) < 1e-7 and s.symmetry_residual < 1e-8
    assert s.jacobian.shape == (3 * n, 3 * n) and s.tol == 1e-7
    assert len(s.to_dict()["eigenvalues"]) == 3 * n - 1


def test_numeric_stability_of_another_branch_is_the_minimal_jacobian():
    """Off the leftmost branch Theorem 2 has no closed form; the minimal-coordinate Jacobian
    of theory.stability (another parametrisation, the paper's field) is the reference."""
    p = common(4, [0.3, 1.2, -0.5, 0.8], lam=0.7, alpha0=0.0)
    others = [e for e in find_equilibria(p, branch="all") if set(e.sigma) != {1}]
    assert others
    eq = others[0]
    found = relative_equilibrium(p, perturbed(eq.place(), 3))
    ref = np.linalg.eigvals(st.minimal_jacobian(p, eq))
    assert match(numeric_stability(p, found).eigenvalues, ref) < 1e-6


# -- other members of the family -----------------------------------------------------------------


def test_successor_two_is_the_relabelled_ring():
    """s(i) = i + 2 with n = 5 is one cycle 0 -> 2 -> 4 -> 1 -> 3: Theorem 1 for the ring of
    the agents in that order (alpha relabelled) gives the radius, the rate and the arrangement."""
    alpha = np.array([0.1, 0.35, -0.2, 0.5, 0.05])
    p = common(5, alpha, lam=0.6, alpha0=0.4)
    graph = PursuitGraph.cyclic(5, 2)
    order = np.array(graph.ring_order())
    assert order.tolist() == [0, 2, 4, 1, 3]
    ring = common(5, alpha[order], lam=0.6, alpha0=0.4)
    setup = LawSetup(graph=graph)
    checked = 0
    for e, eq in enumerate(find_equilibria(ring, branch="all")):
        placed = eq.place()
        state = np.empty_like(placed)
        state[order] = placed  # agent order[k] takes the ring's place k
        found = relative_equilibrium(p, perturbed(state, seed=e), setup=setup)
        assert found.converged, found.message
        np.testing.assert_allclose(found.radius, eq.rho_b, atol=1e-9)
        assert found.omega == pytest.approx(eq.angular_speed, abs=1e-9)
        assert rigid_rotation_error(p, found, setup) < 1e-9
        # the arrangement: the gaps between pursuer and target about the beacon
        phi = np.arctan2(found.state[:, 1], found.state[:, 0])
        gaps = np.mod(phi[order[1:]] - phi[order[:-1]], 2 * PI)
        np.testing.assert_allclose(gaps, np.mod(2 * eq.kappa[:-1], 2 * PI), atol=1e-8)
        checked += 1
    assert checked >= 2


def test_a_user_law_equal_to_the_papers_gives_the_same():
    p = THEOREM1[1]
    eq = leftmost_equilibria(p)[0]
    start = perturbed(eq.place(), 4)
    copy = Law("copy", paper_field, COEF_SLOTS, folded_coefficients)
    assert copy is not PAPER_LAW
    mine = relative_equilibrium(p, start, setup=LawSetup(law=copy))
    paper = relative_equilibrium(p, start)
    assert mine.converged and paper.converged
    np.testing.assert_array_equal(mine.state, paper.state)
    np.testing.assert_array_equal(mine.rates, paper.rates)
    s_mine = numeric_stability(p, mine, setup=LawSetup(law=copy))
    np.testing.assert_array_equal(s_mine.eigenvalues, numeric_stability(p, paper).eigenvalues)


def test_two_cycles_on_two_beacons_turn_each_about_its_own():
    """Two rings of 3, each on its own beacon: each group circles its beacon with Theorem 1's
    radius for n = 3; the two symmetries are both removed from the spectrum."""
    p = common(6, 0.2, lam=0.5, alpha0=0.3)
    three = common(3, 0.2, lam=0.5, alpha0=0.3)
    eq = leftmost_equilibria(three)[0]
    centres = np.array([[-4.0, 0.0], [5.0, 1.0]])
    setup = LawSetup(
        graph=PursuitGraph.cycles([3, 3]),
        beacons=(Fixed(centres[0]), Fixed(centres[1])),
        beacon_of=(0, 0, 0, 1, 1, 1),
    )
    start = np.concatenate([eq.place(centres[0]), eq.place(centres[1], phase=1.0)])
    found = relative_equilibrium(p, perturbed(start, 5), setup=setup)
    assert found.converged, found.message
    assert found.groups == ((0, 1, 2), (3, 4, 5))
    np.testing.assert_allclose(found.radius, eq.rho_b, atol=1e-9)
    assert found.omega == pytest.approx(eq.angular_speed, abs=1e-9)
    assert rigid_rotation_error(p, found, setup) < 1e-9
    s = numeric_stability(p, found, setup=setup)
    ref = st.stability_report(three, eq).spectrum
    assert s.symmetry_eigenvalues.shape == (2,) and s.eigenvalues.shape == (16,)
    assert match(s.eigenvalues, np.concatenate([ref, ref])) < 1e-6


def test_a_chain_whose_head_tracks_the_beacon():
    """The open chain: the head steers by the beacon alone, so it circles at the radius of
    lambda = 1, rho_b = 1 / (mu cos alpha_0); one speed and one turning rate put the followers
    on the same circle."""
    p = common(4, 0.2, lam=0.5, mu=1.2, alpha0=0.3)
    setup = LawSetup(graph=PursuitGraph.chain(4))
    eq = leftmost_equilibria(p)[0]
    found = relative_equilibrium(p, perturbed(eq.place(), 6, size=0.05), setup=setup)
    assert found.converged, found.message
    np.testing.assert_allclose(found.radius, 1.0 / (1.2 * np.cos(0.3)), atol=1e-9)
    assert found.omega == pytest.approx(1.2 * np.cos(0.3), abs=1e-9)
    assert rigid_rotation_error(p, found, setup) < 1e-9
    assert numeric_stability(p, found, setup=setup).eigenvalues.shape == (11,)


def test_lambda_one_circles_at_the_beacon_radius():
    """lambda = 1 (beacon tracking alone): every agent circles at 1 / (mu cos alpha_0); the
    spacing is free, a continuum, so the spectrum has more zeros than the symmetry's."""
    p = common(4, 0.2, lam=1.0, mu=0.8, alpha0=0.4)
    phi = np.array([0.0, 1.0, 2.5, 4.0])
    start = np.stack([1.3 * np.cos(phi), 1.3 * np.sin(phi), phi + PI / 2], axis=-1)
    found = relative_equilibrium(p, start)
    assert found.converged, found.message
    np.testing.assert_allclose(found.radius, 1 / (0.8 * np.cos(0.4)), atol=1e-9)
    assert rigid_rotation_error(p, found) < 1e-9
    s = numeric_stability(p, found)
    assert s.verdict == "marginal"
    assert np.sum(np.abs(s.eigenvalues) < 1e-6) == 3  # the other agents' phases


def test_lambda_zero_circles_only_where_pure_pursuit_can():
    """lambda = 0 (pure CB pursuit): u_CB is -mu sin(kappa_i - alpha) plus the line of sight's
    turning rate over nu, so a rigid rotation needs kappa_i = alpha. The regular polygon
    (kappa_i = pi / n) circles for alpha = pi / n at any radius (a continuum: an eigenvalue 0)
    about any centre (the beacon plays no part: translations turn at +-i omega in the turning
    frame); for another alpha there is no relative equilibrium."""
    n = 5
    p = common(n, PI / n, lam=0.0)
    phi = 2 * PI * np.arange(n) / n
    start = perturbed(np.stack([1.5 * np.cos(phi), 1.5 * np.sin(phi), phi + PI / 2], -1), 7, 0.01)
    found = relative_equilibrium(p, start)
    assert found.converged, found.message
    np.testing.assert_allclose(found.radius, found.radius[0], atol=1e-9)
    np.testing.assert_allclose(found.rates * found.radius, 1.0, atol=1e-9)  # nu = omega r
    gaps = np.mod(np.diff(np.arctan2(found.state[:, 1], found.state[:, 0])), 2 * PI)
    np.testing.assert_allclose(gaps, 2 * PI / n, atol=1e-9)
    assert rigid_rotation_error(p, found) < 1e-9
    s = numeric_stability(p, found)
    assert s.verdict == "marginal"
    for mode in (0.0, 1j * found.omega, -1j * found.omega):
        assert np.abs(s.eigenvalues - mode).min() < 1e-6
    other = relative_equilibrium(common(n, 0.1, lam=0.0), start)
    assert not other.converged and np.isfinite(other.residual)


# -- refusals and failures -----------------------------------------------------------------------


def test_no_relative_equilibrium_across_two_beacons_reports_not_converged():
    """A ring of 4 whose halves reference beacons 6 apart: a link's bearing turns with the
    headings, so no state keeps every shape variable still. Newton says so."""
    p = common(4, 0.2)
    setup = LawSetup(beacons=((-3.0, 0.0), (3.0, 0.0)), beacon_of=(0, 0, 1, 1))
    eq = leftmost_equilibria(p)[0]
    start = np.concatenate([eq.place((-3.0, 0.0))[:2], eq.place((3.0, 0.0))[2:]])
    found = relative_equilibrium(p, start, setup=setup, max_iter=30)
    assert not found.converged
    assert np.isfinite(found.residual) and found.residual > 1e-6
    assert np.isfinite(found.state).all() and np.isfinite(found.rates).all()
    assert found.message.startswith("did not converge")
    with pytest.raises(InvalidParameterError, match="did not converge"):
        numeric_stability(p, found, setup=setup)


@pytest.mark.parametrize(
    ("beacons", "words"),
    [
        (Circle(radius=2.0, omega=0.1), "the beacon moves (circle)"),
        (
            (Fixed((0.0, 0.0)), ConstantVelocity(velocity=(0.1, 0.0))),
            "beacon 2 moves (constant_velocity)",
        ),
    ],
)
def test_a_moving_beacon_is_refused(beacons, words):
    p = common(4, 0.2)
    of = None if isinstance(beacons, Circle) else (0, 0, 1, 1)
    setup = LawSetup(beacons=beacons, beacon_of=of)
    state = leftmost_equilibria(p)[0].place()
    with pytest.raises(InvalidParameterError) as info:
        relative_equilibrium(p, state, setup=setup)
    assert str(info.value) == f"a relative equilibrium needs beacons at rest; {words}"


def test_bad_input():
    p = common(3, 0.2)
    state = leftmost_equilibria(p)[0].place()
    with pytest.raises(ShapeError, match=r"shape \(3, 3\)"):
        relative_equilibrium(p, state[:2])
    with pytest.raises(ShapeError):
        relative_equilibrium(p, np.full((3, 3), np.nan))
    on_beacon = state.copy()
    on_beacon[1, :2] = 0.0
    with pytest.raises(CoincidentAgentsError, match="agent 2 sits on its beacon"):
        relative_equilibrium(p, on_beacon)
    same = state.copy()
    same[1, :2] = same[2, :2]
    with pytest.raises(CoincidentAgentsError, match="agent 2 sits on its target, agent 3"):
        relative_equilibrium(p, same)
    with pytest.raises(InvalidParameterError, match="`tol`"):
        relative_equilibrium(p, state, tol=0.0)
    with pytest.raises(InvalidParameterError, match="`max_iter`"):
        relative_equilibrium(p, state, max_iter=0)
    with pytest.raises(InvalidParameterError, match="`equilibrium` must be a NumericEquilibrium"):
        numeric_stability(p, leftmost_equilibria(p)[0])
    found = relative_equilibrium(p, state)
    with pytest.raises(InvalidParameterError, match="has 3 agents"):
        numeric_stability(common(4, 0.2), found)


def test_the_doc_defaults_are_the_codes():
    """docs/equilibria.md quotes the default tolerance of relative_equilibrium."""
    import inspect

    sig = inspect.signature(relative_equilibrium)
    assert sig.parameters["tol"].default == 1e-10
    assert sig.parameters["max_iter"].default == 50
