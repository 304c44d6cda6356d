"""The law family's objects: pursuit graphs, beacon motions, LawSetup and closed_loop_rhs.

closed_loop_rhs is checked against a field written here from the vector form of the law
(`u_CB_i`, `u_Beacon_i`, `u_i_top_level`), with the target s(i) and each agent's own beacon
at time t; it shares no code with the package's field.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pytest

from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.params import PursuitParams
from beaconpursuit.system.beacons import (
    Circle,
    ConstantVelocity,
    Custom,
    Fixed,
    Waypoints,
    as_beacons,
    encode,
    position_at,
)
from beaconpursuit.system.dynamics import full_rhs, kernel_coefficients
from beaconpursuit.system.field import closed_loop_rhs
from beaconpursuit.system.laws import PAPER_LAW, Law, LawSetup, folded_coefficients
from beaconpursuit.system.model import NO_TARGET, PursuitGraph, as_graph


def _rot(v, a):
    c, s = np.cos(a), np.sin(a)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def vector_field(state, p, succ, beacons_xy, of):
    """The law in vector form for any successor map and per-agent beacons (n, 3) -> (n, 3);
    r_{i,j} = r_i - r_j."""
    n = p.n
    r, h = state[:, :2], state[:, 2]
    x = np.stack([np.cos(h), np.sin(h)], axis=-1)
    y = np.stack([-np.sin(h), np.cos(h)], axis=-1)
    nu = p.speed
    u = np.zeros(n)
    for i in range(n):
        w_b = r[i] - beacons_xy[of[i]]  # r_{i,b}
        ub = -p.mu_b[i] * (_rot(y[i], p.alpha_b[i]) @ (w_b / np.linalg.norm(w_b)))
        j = succ[i]
        if j < 0:
            u[i] = ub
            continue
        w = r[i] - r[j]  # r_{i,s(i)}
        dist = np.linalg.norm(w)
        w = w / dist
        r_dot = nu[i] * x[i] - nu[j] * x[j]
        ucb = -p.mu[i] * (_rot(y[i], p.alpha[i]) @ w) - (w @ _rot(r_dot, np.pi / 2)) / (
            nu[i] * dist
        )
        u[i] = (1 - p.lam) * ucb + p.lam * ub
    return np.column_stack([nu * x[:, 0], nu * x[:, 1], nu * u])


@pytest.fixture
def params5():
    return PursuitParams(
        n=5, lam=0.35, mu=[1.0, 1.3, 0.8, 1.1, 0.9], mu_b=[0.7, 1.2, 1.0, 0.9, 1.4],
        alpha=[0.3, 0.5, 0.2, 0.4, 0.6], alpha_b=[0.9, 0.7, 0.8, 1.0, 0.6],
        speed=[1.0, 1.2, 0.9, 1.1, 1.05],
    )  # fmt: skip


def _state(n, seed):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-4, 4, (n, 2)), rng.uniform(-np.pi, np.pi, n)])


# -- pursuit graphs --------------------------------------------------------------------------


def test_graph_constructors_and_orders():
    assert PursuitGraph.cyclic(5, 2).successor == (2, 3, 4, 0, 1)
    assert PursuitGraph.cyclic(4).is_ring()
    assert not PursuitGraph.cyclic(4, 3).is_ring()
    assert PursuitGraph.chain(3).successor == (1, 2, NO_TARGET)
    assert PursuitGraph.cycles([2, 3]).successor == (1, 0, 3, 4, 2)
    # one cycle through all agents is the ring in pursuit order; others are not
    assert PursuitGraph.cyclic(5, 2).ring_order() == (0, 2, 4, 1, 3)
    assert PursuitGraph.cyclic(6, 2).ring_order() is None  # two cycles of 3
    assert PursuitGraph.chain(4).ring_order() is None
    assert PursuitGraph.cyclic(5, 2).pairs().tolist() == [[0, 2], [1, 3], [2, 4], [3, 0], [4, 1]]
    assert PursuitGraph.chain(3).pairs().tolist() == [[0, 1], [1, 2]]
    assert PursuitGraph.chain(3).describe() == "the successor map 1->2, 2->3, 3->beacon only"
    assert PursuitGraph.cyclic(5, 2).describe() == "the cycle i -> i + 2"


@pytest.mark.parametrize(
    ("succ", "words"),
    [
        ([1, 1, 0], "agent 2 cannot pursue itself"),
        ([1, 5, 0], r"`successor\[1\]` must be an agent index in 0 \.\. 2"),
        ([1], "at least 2 agents"),
        ("12", "must be a sequence"),
        ([1.5, 0], r"`successor\[0\]` must be an integer"),
    ],
)
def test_graph_refuses_bad_maps(succ, words):
    with pytest.raises(InvalidParameterError, match=words):
        PursuitGraph(succ)


def test_as_graph_checks_n():
    assert as_graph(None, 4).is_ring()
    with pytest.raises(InvalidParameterError, match="n = 4"):
        as_graph([1, 2, 0], 4)
    with pytest.raises(InvalidParameterError, match="multiple of n"):
        PursuitGraph.cyclic(4, 8)


# -- beacon motions --------------------------------------------------------------------------

MOTIONS = [
    Fixed((1.0, -2.0)),
    ConstantVelocity((0.5, 0.0), (0.1, -0.05)),
    Circle((1.0, 2.0), 3.0, 0.2, 0.4),
    Waypoints([(0, 0), (3, 0), (3, 4)], speed=0.5),
    Waypoints([(0, 0), (3, 0), (3, 4)], speed=0.5, loop=True),
]


@pytest.mark.parametrize("motion", MOTIONS, ids=lambda m: m.kind)
def test_compiled_position_equals_numpy(motion):
    enc = encode([motion])
    times = np.linspace(-1.0, 40.0, 333)
    want = motion.position(times)
    got = np.array(
        [position_at(enc.kinds[0], enc.params[0], enc.table[0], enc.rows[0], t) for t in times]
    )
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def test_waypoints_move_at_their_speed():
    w = Waypoints([(0, 0), (3, 0), (3, 4)], speed=0.5)
    np.testing.assert_allclose(w.position([0.0, 6.0, 10.0, 14.0, 99.0]),
                               [[0, 0], [3, 0], [3, 2], [3, 4], [3, 4]])  # fmt: skip
    loop = Waypoints([(0, 0), (3, 0), (3, 4)], speed=0.5, loop=True)  # perimeter 12: 24 s
    np.testing.assert_allclose(loop.position([24.0 + 6.0]), [[3, 0]], atol=1e-12)
    # finite differences of the path never exceed the speed bound
    t = np.linspace(0, 30, 3001)
    v = np.linalg.norm(np.diff(loop.position(t), axis=0), axis=1) / np.diff(t)
    assert v.max() <= loop.velocity_bound() * (1 + 1e-9)


@nb.njit
def _circle_path(t, cx, cy, r, w, ph, unused):
    return cx + r * math.cos(w * t + ph), cy + r * math.sin(w * t + ph)


def test_custom_path_position_and_errors():
    c = Custom(_circle_path, (1.0, 2.0, 3.0, 0.2, 0.4))
    np.testing.assert_allclose(c.position([0.0, 5.0]), MOTIONS[2].position([0.0, 5.0]), atol=1e-14)
    assert c.to_dict()["path"].endswith(":_circle_path")
    with pytest.raises(InvalidParameterError, match="numba-compiled"):
        Custom(lambda t: (t, t))
    with pytest.raises(InvalidParameterError, match="at most 6"):
        Custom(_circle_path, (0.0,) * 7)


def test_motion_validation():
    with pytest.raises(InvalidParameterError, match="`radius`"):
        Circle(radius=-1.0)
    with pytest.raises(InvalidParameterError, match="`speed`"):
        Waypoints([(0, 0), (1, 0)], speed=0.0)
    with pytest.raises(InvalidParameterError, match="same point"):
        Waypoints([(1, 1), (1, 1)])
    with pytest.raises(InvalidParameterError, match="`beacons`"):
        as_beacons("circle")
    assert as_beacons([(1.0, 2.0), Circle()])[0] == Fixed((1.0, 2.0))
    assert as_beacons((3.0, 4.0)) == (Fixed((3.0, 4.0)),)


# -- LawSetup --------------------------------------------------------------------------------


def test_setup_resolve_and_fast_path(params5):
    r = LawSetup().resolve(params5)
    assert r.fixed_beacon is not None and r.successor.tolist() == [1, 2, 3, 4, 0]
    r2 = LawSetup(graph=PursuitGraph.cyclic(5, 2)).resolve(params5)
    assert r2.fixed_beacon is None
    r3 = LawSetup(beacons=[Circle(), Fixed((2.0, 0.0))], beacon_of=[0, 0, 1, 1, 1]).resolve(params5)
    assert r3.agent_beacons([0.0]).shape == (1, 5, 2)
    np.testing.assert_allclose(r3.agent_beacons([0.0])[0, 3], [2.0, 0.0])


def test_setup_errors(params5):
    with pytest.raises(InvalidParameterError, match="give `beacon_of`"):
        LawSetup(beacons=[Circle(), Fixed()])
    with pytest.raises(InvalidParameterError, match="only 1"):
        LawSetup(beacon_of=[0, 1, 0, 0, 0])
    with pytest.raises(InvalidParameterError, match="n = 5 agents"):
        LawSetup(beacons=[Circle(), Fixed()], beacon_of=[0, 1]).resolve(params5)
    with pytest.raises(InvalidParameterError, match="not both"):
        LawSetup(beacons=Circle()).resolve(params5.replace(beacon=(1.0, 0.0)))
    with pytest.raises(InvalidParameterError, match="`law` must be a Law"):
        LawSetup(law="paper")


def test_closed_forms_apply_says_why(params5):
    assert LawSetup().closed_forms_apply(params5) is None
    assert LawSetup(graph=PursuitGraph.cyclic(5, 2)).closed_forms_apply(params5) is None
    assert "not one cycle" in LawSetup(graph=PursuitGraph.chain(5)).closed_forms_apply(params5)
    assert "moves (circle)" in LawSetup(beacons=Circle()).closed_forms_apply(params5)
    two = LawSetup(beacons=[Fixed(), Fixed((1, 1))], beacon_of=[0, 0, 0, 1, 1])
    assert two.closed_forms_apply(params5) == "there are 2 beacons"
    other = Law("copy", PAPER_LAW.field, 7, folded_coefficients)
    assert "not the paper's" in LawSetup(law=other).closed_forms_apply(params5)


# -- coefficient tables and the field --------------------------------------------------------


def test_kernel_coefficients_for_a_graph(params5):
    ring = kernel_coefficients(params5)
    assert np.array_equal(kernel_coefficients(params5, successor=[1, 2, 3, 4, 0]), ring)
    t = kernel_coefficients(params5, successor=PursuitGraph.chain(5).array())
    nu = params5.speed
    np.testing.assert_array_equal(t[:4, 1], nu[1:] / nu[:4])
    assert t[4, 1] == 1.0 and t[4, 5] == 0.0 and t[4, 8] == 0.0
    assert t[4, 2] == params5.mu_b[4]  # lambda = 1 for the head
    np.testing.assert_array_equal(t[:4], np.where(np.arange(9) == 1, t[:4], ring[:4]))


def test_closed_loop_rhs_default_is_the_paper_field(params5):
    y = _state(5, 3)
    np.testing.assert_allclose(closed_loop_rhs(0.0, y, params5), full_rhs(0.0, y, params5),
                               rtol=1e-13, atol=1e-13)  # fmt: skip


@pytest.mark.parametrize(
    "setup",
    [
        LawSetup(graph=PursuitGraph.cyclic(5, 2)),
        LawSetup(graph=PursuitGraph.chain(5)),
        LawSetup(
            graph=[1, 0, 3, 4, 2],
            beacons=[Circle((1, 0), 2.0, 0.3), Fixed((-3, 1))],
            beacon_of=[0, 0, 1, 1, 1],
        ),
        LawSetup(beacons=ConstantVelocity((0.2, 0.1), (0.3, -0.2))),
    ],
    ids=["step2", "chain", "two-beacons", "drift"],
)
def test_closed_loop_rhs_against_the_vector_form(params5, setup):
    r = setup.resolve(params5)
    for seed, t in ((1, 0.0), (2, 3.7), (3, 11.0)):
        y = _state(5, seed)
        want = vector_field(y, params5, r.successor, r.beacon_path([t])[0], r.beacon_of)
        np.testing.assert_allclose(closed_loop_rhs(t, y, params5, setup), want,
                                   rtol=1e-12, atol=1e-12)  # fmt: skip


def test_a_copied_law_gives_the_same_bits(params5):
    copy = Law("copy", nb.njit(PAPER_LAW.field.py_func), 7, folded_coefficients)
    setup = LawSetup(law=copy, graph=PursuitGraph.cyclic(5, 2))
    y = _state(5, 9)
    paper = closed_loop_rhs(1.0, y, params5, LawSetup(graph=PursuitGraph.cyclic(5, 2)))
    assert np.array_equal(closed_loop_rhs(1.0, y, params5, setup), paper)
