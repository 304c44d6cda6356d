"""Equilibria closer than the collision distance are left out, with a count and the reason.

Theorem 1 (`eqn:equilibriumValuesFromTheorem`) gives rho_b = lam / (mu lam cos alpha_0 +
mu (1 - lam) sin kappa_ib sin alpha*): lam = 1e-300 puts every agent on the beacon. Such an
orbit exists in the shape dynamics but no run can reach it (it starts in a collision).
"""

from __future__ import annotations

import inspect
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from beaconpursuit.cli import EXIT_BAD_INPUT, EXIT_OK, cli
from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.files.scenario import parse_scenario
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.simulate import simulate
from beaconpursuit.theory.equilibria import (
    DEFAULT_MIN_DISTANCE,
    Equilibrium,
    RejectedCandidate,
    evaluate_candidate,
    find_equilibria,
    identify_equilibrium,
    iter_equilibria,
    leftmost_equilibria,
)
from beaconpursuit.theory.stability import stability_report

TINY = PursuitParams.from_common(3, lam=1e-300, mu=1.0, alpha0=0.5, alpha=0.2)
# rho_b of the leftmost m = 1 and m = 2 orbits straddle 1e-3 (about 1.07e-3 and 8.4e-4).
MIXED = PursuitParams.from_common(3, lam=8e-4, mu=1.0, alpha0=0.5, alpha=0.2)


def _rho_b(p: PursuitParams, eq: Equilibrium | RejectedCandidate) -> float:
    """Theorem 1's orbit radius, from the closed form (not from the Equilibrium object)."""
    s = eq.direction
    return p.lam / (
        p.mu_common * (p.lam * math.cos(p.alpha0) + s * (1 - p.lam) * math.sin(eq.alpha_star))
    )


def test_default_is_the_collision_distance_of_simulate_and_of_scenarios():
    default = inspect.signature(simulate).parameters["collision_distance"].default
    assert default == DEFAULT_MIN_DISTANCE
    scenario = parse_scenario(
        "[params]\nn = 3\nlam = 0.5\nmu = 1.0\nalpha = 0.2\nalpha0 = 0.5\n"
        '[initial]\nkind = "ring"\nradius = 1.0\n[time]\nt_end = 1.0\n'
    )
    assert scenario.integrator["collision_distance"] == DEFAULT_MIN_DISTANCE


def test_lam_1e_300_has_no_reachable_equilibrium_and_says_why():
    everything = find_equilibria(TINY, min_distance=0.0)
    assert len(everything) == 4
    for eq in everything:  # the closed form agrees: an orbit of radius ~1e-300
        assert eq.rho_b == pytest.approx(_rho_b(TINY, eq), rel=1e-12)
        assert 0 < eq.rho_b < 1e-299
    found = find_equilibria(TINY)
    assert len(found) == 0
    assert found.min_distance == DEFAULT_MIN_DISTANCE
    assert sorted((r.direction, r.m) for r in found.too_close) == sorted(
        (eq.direction, eq.m) for eq in everything
    )
    for r in found.too_close:
        assert r.code == "too_close"
        assert f"rho_b = {_rho_b(TINY, r):.3g} < min_distance = 0.001" in r.reason
    assert found.left_out.startswith("left out 4 equilibria closer than min_distance = 0.001")
    assert "that a run can reach" in found.reason and "left out 4" in found.reason
    document = found.to_dict()
    assert document["too_close"] == 4 and document["min_distance"] == 1e-3
    json.dumps(document)
    assert list(iter_equilibria(TINY)) == []
    assert leftmost_equilibria(TINY) == ()
    assert len(leftmost_equilibria(TINY, min_distance=0)) == 4


def test_only_the_equilibria_below_the_threshold_are_left_out():
    everything = find_equilibria(MIXED, branch="all", min_distance=0.0)
    found = find_equilibria(MIXED, branch="all")
    kept = {eq.key for eq in found}
    close = {(r.direction, r.sigma, r.m) for r in found.too_close}
    assert kept and close
    assert kept | close == {eq.key for eq in everything}
    assert not kept & close
    for eq in everything:
        near = min(eq.rho_b, float(np.min(np.abs(eq.rho))))
        assert (eq.key in close) == (near < DEFAULT_MIN_DISTANCE)
    assert found.reason == ""
    assert found.left_out.startswith(f"left out {len(close)} equilibri")
    # A larger threshold leaves out more, a smaller one fewer.
    assert len(find_equilibria(MIXED, branch="all", min_distance=1e-2)) == 0
    assert len(find_equilibria(MIXED, branch="all", min_distance=1e-4)) == len(everything)


def test_an_agent_close_to_its_successor_is_left_out_too():
    # kappa_0 = alpha_0 + alpha* = 1e-4 on the leftmost branch (alpha* = (pi - sum alpha) / 3):
    # rho_0 = 2 rho_b sin(kappa_0) is about 2e-4 rho_b while rho_b is of order 1.
    a0 = (3e-4 - math.pi + 0.6) / 2
    p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=0.3, alpha=[a0, 0.3, 0.3])
    got = evaluate_candidate(p, (1, 1, 1), 1, direction=1)
    assert isinstance(got, RejectedCandidate) and got.code == "too_close"
    assert "rho_1 = " in got.reason and "agents 1 and 2" in got.reason
    eq = evaluate_candidate(p, (1, 1, 1), 1, direction=1, min_distance=0.0)
    assert isinstance(eq, Equilibrium)
    assert eq.rho_b > 0.1 and abs(eq.rho[0]) < DEFAULT_MIN_DISTANCE
    assert abs(eq.rho[0]) == pytest.approx(2 * eq.rho_b * math.sin(1e-4), rel=1e-6)


def test_identify_does_not_match_an_orbit_inside_the_collision_distance():
    eq = find_equilibria(MIXED, min_distance=0.0).equilibria
    small = next(e for e in eq if e.rho_b < DEFAULT_MIN_DISTANCE)
    state = small.place(MIXED.beacon, phase=0.4)
    match = identify_equilibrium(state, MIXED)
    assert not match.matched
    assert f"own candidate m={small.m} is left out" in match.reason
    assert "min_distance = 0.001" in match.reason
    match = identify_equilibrium(state, MIXED, min_distance=0.0)
    assert match.matched and match.equilibrium.key == small.key


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf, "1e-3", True])
def test_min_distance_is_checked(bad):
    for call in (
        lambda: find_equilibria(MIXED, min_distance=bad),
        lambda: evaluate_candidate(MIXED, (1, 1, 1), 1, min_distance=bad),
        lambda: identify_equilibrium(np.zeros((3, 3)), MIXED, min_distance=bad),
        lambda: list(iter_equilibria(MIXED, min_distance=bad)),
    ):
        with pytest.raises(InvalidParameterError, match="`min_distance`"):
            call()


def test_stability_of_a_tiny_orbit_is_refused_not_overflowed():
    with pytest.raises(InvalidParameterError, match="min_distance"):
        stability_report(TINY, m=1)
    eq = find_equilibria(TINY, min_distance=0.0).equilibria[0]
    for method in ("auto", "closed_form", "minimal"):
        with pytest.raises(InvalidParameterError, match="overflows floating point"):
            stability_report(TINY, eq, method=method)
    # Where the orbit is small but representable the report is finite.
    small = find_equilibria(MIXED, min_distance=0.0).equilibria[0]
    report = stability_report(MIXED, small)
    assert np.isfinite(report.spectrum).all() and math.isfinite(report.margin)


SCENARIO = """
name = "tiny"
[params]
n = 3
lam = {lam}
mu = 1.0
alpha = 0.2
alpha0 = 0.5
[initial]
kind = "ring"
radius = 1.0
[time]
t_end = 1.0
[integrator]
collision_distance = {distance}
"""


def _invoke(tmp_path, args, lam, distance=1e-3):
    path = tmp_path / "tiny.toml"
    path.write_text(SCENARIO.format(lam=lam, distance=distance))
    return CliRunner().invoke(cli, [args[0], str(path), *args[1:]])


def test_cli_equilibria_says_how_many_were_left_out_and_why(tmp_path):
    result = _invoke(tmp_path, ["equilibria"], 1e-300)
    assert result.exit_code == EXIT_OK, result.output
    lines = [line for line in result.stdout.splitlines() if "left out" in line]
    assert len(lines) == 1
    assert "left out 4 equilibria closer than min_distance = 0.001" in lines[0]
    assert "rho_b = 1.33e-300" in lines[0]
    assert "collision_distance = 0 to list them" in lines[0]

    result = _invoke(tmp_path, ["equilibria"], 1e-300, distance=0.0)
    assert result.exit_code == EXIT_OK and "left out" not in result.stdout
    assert result.stdout.count("+++") == 4

    result = _invoke(tmp_path, ["equilibria", "--json"], 1e-300)
    assert result.exit_code == EXIT_OK and json.loads(result.stdout) == []
    assert result.stderr.startswith("note: left out 4 equilibria")

    result = _invoke(tmp_path, ["equilibria"], 8e-4)
    assert result.exit_code == EXIT_OK
    assert result.stdout.count("+++") == 2
    assert "left out 2 equilibria" in result.stdout


def test_cli_stability_leaves_them_out_and_refuses_an_unrepresentable_one(tmp_path):
    result = _invoke(tmp_path, ["stability"], 8e-4)
    assert result.exit_code == EXIT_OK, result.output
    assert "2 equilibria:" in result.stdout and "left out 2 equilibria" in result.stdout
    result = _invoke(tmp_path, ["stability", "--json"], 8e-4)
    document = json.loads(result.stdout)
    assert len(document["equilibria"]) == 2
    assert document["left_out"].startswith("left out 2 equilibria")

    result = _invoke(tmp_path, ["stability"], 1e-300)
    assert result.exit_code == EXIT_OK
    assert "no circling equilibrium" in result.stdout and "left out 4" in result.stdout

    result = _invoke(tmp_path, ["stability"], 1e-300, distance=0.0)
    assert result.exit_code == EXIT_BAD_INPUT
    assert result.stderr.splitlines() == [result.stderr.strip()]
    assert "overflows floating point" in result.stderr and "Traceback" not in result.output
