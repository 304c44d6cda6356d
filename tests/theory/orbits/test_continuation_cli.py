"""`beaconpursuit continue`: the branches it prints are the library's, its errors one line."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from beaconpursuit.cli import COMMANDS, EXIT_BAD_INPUT, EXIT_OK, cli
from beaconpursuit.cli.continuation import _NAMES
from beaconpursuit.params import PursuitParams
from beaconpursuit.theory.orbits import CONTINUATION_PARAMETERS, continue_equilibria
from beaconpursuit.views.plots.bifurcation import plot_bifurcation_diagram
from scenarios import hopf_scenario

HOPF = hopf_scenario("hopf", lam=0.6)


@pytest.fixture
def scenario(tmp_path):
    path = tmp_path / "hopf.toml"
    path.write_text(HOPF)
    return path


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def test_registered_and_names_match_the_library():
    assert "continue" in COMMANDS
    assert (*_NAMES, "alpha[i]") == CONTINUATION_PARAMETERS


def test_json_branches_are_the_library_s(scenario, tmp_path):
    out = tmp_path / "diagram.png"
    res = invoke("continue", scenario, "--param", "lam=0.6:0.66:31", "--m", "2",
                 "--max-points", "6", "--json", "--out", out)  # fmt: skip
    assert res.exit_code == EXIT_OK, res.output
    doc = json.loads(res.output)
    assert [b["kind"] for b in doc["branches"]] == ["equilibrium", "periodic"]
    eq, po = doc["branches"]
    p = PursuitParams.from_common(5, lam=0.6, mu=1.0, alpha0=0.3, alpha=0.0)
    want = continue_equilibria(p, (1, (1,) * 5, 2), "lam", 0.66, points=31)
    np.testing.assert_allclose(eq["radius_max"], want.radius_max, rtol=1e-12)
    assert [x["kind"] for x in eq["bifurcations"]] == ["hopf"]
    assert eq["bifurcations"][0]["value"] == pytest.approx(want.bifurcations[0].value)
    assert len(po["values"]) == 6 and max(po["residual"]) < 1e-9
    assert all(v < eq["bifurcations"][0]["value"] for v in po["values"])
    assert out.stat().st_size > 0 and doc["files"]["figure"] == str(out)


def test_table_names_agents_from_one(scenario):
    res = invoke("continue", scenario, "--param", "alpha[2]=0:0.1:3", "--m", "1",
                 "--no-periodic")  # fmt: skip
    assert res.exit_code == EXIT_OK, res.output
    assert "alpha[2]" in res.output and "completed" in res.output


@pytest.mark.parametrize(
    ("param", "words"),
    [
        ("gamma=0:1", "expected NAME=LO:HI"),
        ("lam=0.5:0.5", "empty"),
        ("alpha[9]=0:1", "agents 1..5 only"),
        ("alpha[0]=0:1", "numbered 1..n"),
        ("lam=a:b", "numbers or angles"),
    ],
)
def test_bad_input_is_one_line(scenario, param, words):
    res = CliRunner().invoke(cli, ["continue", str(scenario), "--param", param])
    assert res.exit_code == EXIT_BAD_INPUT
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0]


def test_bad_out_and_missing_equilibrium(scenario, tmp_path):
    res = CliRunner().invoke(cli, ["continue", str(scenario), "--param", "lam=0.6:0.7",
                                   "--out", str(tmp_path / "x.txt")])  # fmt: skip
    assert res.exit_code == EXIT_BAD_INPUT and "--out must end in" in res.output
    res = CliRunner().invoke(cli, ["continue", str(scenario), "--param", "lam=0.6:0.7",
                                   "--m", "5"])  # fmt: skip
    assert res.exit_code == EXIT_BAD_INPUT and "no leftmost-branch equilibrium" in res.output


def test_diagram_draws_solid_and_dashed():
    p = PursuitParams.from_common(5, lam=0.6, mu=1.0, alpha0=0.3, alpha=0.0)
    b = continue_equilibria(p, (1, (1,) * 5, 2), "lam", 0.7, points=21)
    ax = plot_bifurcation_diagram([b])
    styles = {line.get_label(): line.get_linestyle() for line in ax.lines}
    assert styles["equilibrium (stable)"] == "-" and styles["equilibrium (unstable)"] == "--"
    assert [t.get_text() for t in ax.texts] == ["hopf"]
    with pytest.raises(ValueError, match="at least one"):
        plot_bifurcation_diagram([])
