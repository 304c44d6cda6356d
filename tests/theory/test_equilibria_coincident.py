"""``Equilibrium.coincident_pairs``: which agents share a point of the orbit."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from beaconpursuit.files.scenario import load_scenario
from beaconpursuit.theory.equilibria import evaluate_candidate, find_equilibria

CIRCLING = Path(__file__).resolve().parents[2] / "examples" / "circling.toml"


def test_pairs_of_the_leftmost_m5_of_figure_2_from_the_plane():
    params = load_scenario(CIRCLING).params
    eq = evaluate_candidate(params, (1,) * 10, 5, allow_coincident=True)
    xy = eq.place()[:, :2]
    distance = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    i, j = np.nonzero(np.triu(distance < 1e-9 * eq.rho_b, k=1))
    assert eq.coincident_pairs() == tuple(zip(i.tolist(), j.tolist(), strict=True))
    assert eq.coincident_pairs() == ((3, 5), (4, 6))


def test_listed_equilibria_have_none_unless_allowed():
    params = load_scenario(CIRCLING).params
    assert all(not eq.coincident_pairs() for eq in find_equilibria(params))
    loose = find_equilibria(params, allow_coincident=True)
    assert sum(bool(eq.coincident_pairs()) for eq in loose) == 2  # m = 5 ccw and m = 15 cw
