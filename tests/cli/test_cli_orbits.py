"""``orbits``: the periodic orbits of Figure 2's random starts, checked against the theory."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp

from beaconpursuit.cli import EXIT_BAD_INPUT, EXIT_OK, cli
from beaconpursuit.files.scenario import load_scenario
from beaconpursuit.theory.orbits import act
from reference import BatchParams, field
from scenarios import small_scenario

ROOT = Path(__file__).resolve().parents[2]
CIRCLING = ROOT / "examples" / "circling.toml"
RUNS = 30


@pytest.fixture(scope="module")
def found():
    done = CliRunner().invoke(cli, ["orbits", str(CIRCLING), "--from-runs", str(RUNS), "--json"])
    assert done.exit_code == EXIT_OK, done.output
    return json.loads(done.stdout)


def test_json_lists_refined_orbits_with_their_numbers(found):
    params = load_scenario(CIRCLING).params
    bp = BatchParams.of(params, 1)

    def rhs(t, y):
        return field(y.reshape(1, -1, 3), bp).ravel()

    assert found["runs"] == RUNS and found["seed"] == 19
    assert found["orbits"], "no orbit among the first 30 starts of basins' seed 19"
    for orbit in found["orbits"]:
        assert orbit["residual"] < 1e-9
        state0 = np.array(orbit["state0"])
        assert state0.shape == (params.n, 3)
        assert len(orbit["multipliers"]) == 3 * params.n - 2
        assert all(len(z) == 2 for z in orbit["multipliers"])
        largest = max(np.hypot(*z) for z in orbit["multipliers"])
        assert orbit["stable"] == bool(largest < 1.0)
        assert 0 < orbit["basin_fraction"] <= 1 and orbit["runs"] >= 1
        # the orbit returns, turned by its precession: scipy's DOP853 at rtol 1e-12 on the
        # plain-numpy reference field (not the orbit code's compiled one)
        sol = solve_ivp(rhs, (0.0, orbit["period"]), state0.ravel(), method="DOP853",
                        rtol=1e-12, atol=1e-12)  # fmt: skip
        end = sol.y[:, -1].reshape(-1, 3)
        turned = act(state0, orbit["precession"], orbit["index_shift"], params.beacon)
        gap = end - turned
        gap[:, 2] = np.angle(np.exp(1j * gap[:, 2]))
        assert np.abs(gap).max() < 1e-7
    total = sum(o["runs"] for o in found["orbits"]) + found["unrefined"]
    assert total <= found["candidates"] <= RUNS
    assert sum(found["outcomes"].values()) == RUNS


def test_orbits_are_listed_once(found):
    keys = [(round(o["period"], 6), round(o["precession"], 6)) for o in found["orbits"]]
    assert len(keys) == len(set(keys))


def test_plain_text_numbers_agents_from_one():
    done = CliRunner().invoke(cli, ["orbits", str(CIRCLING), "--from-runs", "12"])
    assert done.exit_code == EXIT_OK, done.output
    assert "orbit P1: period" in done.output
    assert "agent 1:" in done.output and "agent 10:" in done.output
    assert "agent 0:" not in done.output


def test_a_fixed_start_is_refused_in_one_line(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(small_scenario())
    done = CliRunner().invoke(cli, ["orbits", str(path)])
    assert done.exit_code == EXIT_BAD_INPUT
    lines = done.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "random starts" in lines[0]


def test_a_missing_scenario_is_one_line():
    done = CliRunner().invoke(cli, ["orbits", "no-such-file.toml"])
    assert done.exit_code == EXIT_BAD_INPUT
    assert done.output.strip().startswith("error: ") and len(done.output.strip().splitlines()) == 1


def test_t_max_before_the_start_is_refused(tmp_path):
    done = CliRunner().invoke(cli, ["orbits", str(CIRCLING), "--t-max", "0"])
    assert done.exit_code == EXIT_BAD_INPUT
