"""The orbit code's own field, Jacobian, flows and symmetry action, against independent routes."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from beaconpursuit import IntegrationError, PursuitParams, random_state
from beaconpursuit.theory.orbits import (
    act,
    act_inverse,
    check_index_shift,
    field_jacobian,
    flow,
    flow_with_monodromy,
    rotation_generator,
    shift_allowed,
    tangent_act_inverse,
)
from reference import BatchParams, field

HETERO = PursuitParams(
    n=5, lam=0.4, mu=[1.0, 1.2, 0.8, 1.1, 0.9], mu_b=[0.7, 1.0, 1.3, 0.9, 1.1],
    alpha=[0.2, 0.5, -0.3, 0.1, 0.4], alpha_b=[0.6, 0.9, 0.7, 0.8, 0.5],
    speed=[1.0, 1.3, 0.9, 1.1, 1.2], beacon=[0.3, -0.2],
)  # fmt: skip


def ref_field(params, state):
    return field(np.asarray(state)[None], BatchParams.of(params, 1))[0]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_field_and_jacobian_match_the_reference_field(seed):
    x = random_state(HETERO.n, seed=seed, radius=3.0, beacon=HETERO.beacon)
    f, jac = field_jacobian(HETERO, x)
    assert np.abs(f - ref_field(HETERO, x)).max() < 1e-12
    h = 1e-6
    fd = np.empty_like(jac)
    for c in range(x.size):
        e = np.zeros(x.size)
        e[c] = h
        e = e.reshape(x.shape)
        fd[:, c] = (ref_field(HETERO, x + e) - ref_field(HETERO, x - e)).ravel() / (2 * h)
    assert np.abs(fd - jac).max() < 1e-7 * max(1.0, np.abs(jac).max())


def test_flow_and_monodromy_match_an_independent_integration():
    x = random_state(HETERO.n, seed=4, radius=3.0, beacon=HETERO.beacon)
    bp = BatchParams.of(HETERO, 1)

    def ref(y0, t):
        sol = solve_ivp(lambda s, y: field(y.reshape(1, -1, 3), bp).ravel(), (0.0, t),
                        np.ravel(y0), method="DOP853", rtol=1e-12, atol=1e-12)  # fmt: skip
        return sol.y[:, -1].reshape(-1, 3)

    end, mono = flow_with_monodromy(HETERO, x, 2.0)
    assert np.abs(end - ref(x, 2.0)).max() < 1e-9
    assert np.abs(flow(HETERO, x, 2.0) - end).max() < 1e-9
    h = 1e-6
    for c in (0, 4, 8, 14):
        e = np.zeros(x.size)
        e[c] = h
        e = e.reshape(x.shape)
        col = (ref(x + e, 2.0) - ref(x - e, 2.0)).ravel() / (2 * h)
        assert np.abs(col - mono[:, c]).max() < 1e-5 * max(1.0, np.abs(mono).max())
    both = flow(HETERO, np.stack([x, x + 0.01]), 2.0)
    assert np.abs(both[0] - end).max() < 1e-9


def test_a_flow_whose_step_collapses_stops_with_an_error(monkeypatch):
    """The evaluation budget (what stops an integration into a near collision) raises."""
    from beaconpursuit.theory.orbits import variational

    monkeypatch.setattr(variational, "EVALUATIONS_FLOOR", 50)
    monkeypatch.setattr(variational, "EVALUATIONS_PER_TIME", 1)
    x = random_state(HETERO.n, seed=4, radius=3.0, beacon=HETERO.beacon)
    with pytest.raises(IntegrationError, match="field evaluations"):
        flow(HETERO, x, 10.0)


def test_rotation_and_relabelling_are_symmetries_of_the_field():
    p = PursuitParams.from_common(6, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.3, beacon=(1.0, 2.0))
    x = random_state(6, seed=7, radius=3.0, beacon=p.beacon)
    for angle, k in ((0.7, 0), (-2.0, 2), (3.0, 5)):
        g = act(x, angle, k, p.beacon)
        assert np.abs(act_inverse(g, angle, k, p.beacon) - x).max() < 1e-12
        # f(g x) = Dg f(x): compare through the inverse's linear part
        back = tangent_act_inverse(ref_field(p, g)[:, :, None], angle, k)[:, :, 0]
        assert np.abs(back - ref_field(p, x)).max() < 1e-12
    h = 1e-6
    fd = (act(x, h, 0, p.beacon) - act(x, -h, 0, p.beacon)) / (2 * h)
    assert np.abs(fd - rotation_generator(x, p.beacon)).max() < 1e-8


def test_only_shifts_that_keep_the_parameters_are_allowed():
    p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.7, alpha=[0.1, 0.2, 0.1, 0.2])
    assert shift_allowed(p, 2) and shift_allowed(p, 0) and not shift_allowed(p, 1)
    assert check_index_shift(p, -2) == 2
    from beaconpursuit import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="index_shift"):
        check_index_shift(p, 1)
    with pytest.raises(InvalidParameterError, match="index_shift"):
        check_index_shift(p, 1.5)
