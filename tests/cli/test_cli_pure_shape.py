"""`beaconpursuit portrait` and `beaconpursuit manifold`; the phase-portrait plot."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from beaconpursuit.cli import EXIT_BAD_INPUT, EXIT_OK, cli
from beaconpursuit.files.toml import eval_angle
from beaconpursuit.theory.pure_shape import figure5_portrait
from beaconpursuit.views.plots import plot_phase_portrait

ROOT = Path(__file__).resolve().parents[2]
FIG5 = [
    "--n",
    "3",
    "--k",
    "2",
    "--mu",
    "2",
    "--lam",
    "0.5",
    "--alpha0",
    "11pi/12",
    "--alpha",
    "7pi/12",
]


@pytest.fixture
def runner():
    return CliRunner()


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("7pi/12", 7 * np.pi / 12),
        ("11 pi/12", 11 * np.pi / 12),
        ("(1+1)pi", 2 * np.pi),
        ("-pi/4", -np.pi / 4),
        ("1.5pi", 1.5 * np.pi),
    ],
)
def test_angles_accept_implicit_multiplication(text, value):
    assert eval_angle(text) == pytest.approx(value, rel=1e-15)


def test_portrait_figure_5(runner, tmp_path):
    out = tmp_path / "fig5.png"
    result = runner.invoke(
        cli,
        ["portrait", *FIG5, "--start", "3.14,0.5", "--start", "0,3", "--out", str(out), "--json"],
    )
    assert result.exit_code == EXIT_OK, result.output
    summary = json.loads(result.output)
    assert out.stat().st_size > 10_000
    assert summary["equilibria"] == []  # Figure 5: no circling orbit, Theorem 1 agrees
    assert summary["delta"]["positively_invariant"] is True
    assert summary["asymptote_kappa1"] == pytest.approx(5 * np.pi / 6)  # the caption's value
    outcomes = [t["outcome"] for t in summary["trajectories"]]
    assert outcomes == ["spiral-out", "spiral-in-then-out"]


def test_portrait_text_and_bad_input(runner, tmp_path):
    result = runner.invoke(cli, ["portrait", *FIG5, "--out", str(tmp_path / "p.svg")])
    assert result.exit_code == EXIT_OK
    assert "asymptote kappa_1 = 2.61799" in result.output
    bad = runner.invoke(cli, ["portrait", *FIG5[:2], "--k", "5", *FIG5[4:]])
    assert bad.exit_code == EXIT_BAD_INPUT
    assert bad.output.strip().startswith("error: --k must be an integer in 1..n-1")
    bad = runner.invoke(cli, ["portrait", *FIG5[:-1], "7pie/12"])
    assert bad.exit_code == EXIT_BAD_INPUT
    assert "--alpha" in bad.output and len(bad.output.strip().splitlines()) == 1
    bad = runner.invoke(cli, ["portrait", *FIG5, "--start", "1"])
    assert bad.exit_code == EXIT_BAD_INPUT
    assert "--start must be two values" in bad.output


def test_manifold_command(runner):
    result = runner.invoke(cli, ["manifold", str(ROOT / "examples" / "spiral.toml"), "--json"])
    assert result.exit_code == EXIT_OK, result.output
    data = json.loads(result.output)
    assert data["on_manifold"] is True and data["k"] == 2
    assert data["outcome"] == "spiral-out"
    het = runner.invoke(cli, ["manifold", str(ROOT / "examples" / "circling.toml")])
    assert het.exit_code == EXIT_BAD_INPUT
    assert "fails A4" in het.output and len(het.output.strip().splitlines()) == 1


def test_plot_phase_portrait_draws_every_element():
    portrait = figure5_portrait(starts=[(3.14, 0.5)], grid=(41, 31))
    ax = plot_phase_portrait(portrait)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("asymptote" in t for t in labels)
    assert any("Delta" in t for t in labels)
    # the drawn asymptote sits where the theory puts it
    xs = [line.get_xdata()[0] for line in ax.get_lines() if line.get_linestyle() == "--"]
    assert any(abs(x - 5 * np.pi / 6) < 1e-12 for x in xs)
