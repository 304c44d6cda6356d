"""`beaconpursuit stability`, `stability-map`, `stability-path` and `design`.

The numbers the commands print are the theory's: each happy path is held against a direct call
of stability_report / stability_map / stability_along_path / design_orbit.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from beaconpursuit.cli import COMMANDS, EXIT_BAD_INPUT, EXIT_OK, cli
from beaconpursuit.cli.stability import _PATH_AXES
from beaconpursuit.cli.stability_map import _MAP_AXES
from beaconpursuit.files.scenario import load_scenario
from beaconpursuit.theory.design import design_orbit
from beaconpursuit.theory.equilibria import find_equilibria
from beaconpursuit.theory.stability import (
    MAP_PARAMETERS,
    PATH_PARAMETERS,
    stability_along_path,
    stability_map,
    stability_report,
)

ROOT = Path(__file__).resolve().parents[2]
CIRCLING = ROOT / "examples" / "circling.toml"  # heterogeneous alpha_i
SPIRAL = ROOT / "examples" / "spiral.toml"  # no equilibrium at its own values

HOMOGENEOUS = """
name = "ring10"
[params]
n = 10
lam = 0.5
mu = 1.0
alpha = "pi/6"
alpha0 = "pi/4"
[initial]
kind = "ring"
radius = 1.0
[time]
t_end = 1.0
"""
MAP = ["stability-map", "--n", "10", "--m", "1", "--lam", "0.5"]
MAP_AXES = ["--x", "alpha=-pi:pi:41", "--y", "alpha0=-3.14:3.14:31"]


@pytest.fixture
def runner():
    return CliRunner()


@pytest.fixture
def homogeneous(tmp_path):
    path = tmp_path / "ring10.toml"
    path.write_text(HOMOGENEOUS)
    return path


def one_error_line(result, *fragments):
    """Exit 2 and exactly one line `error: ...` on stderr holding every fragment."""
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    assert "Traceback" not in result.output


def test_commands_are_registered_and_axes_match_the_theory():
    for name in ("stability", "stability-map", "stability-path", "design"):
        assert name in COMMANDS and name in cli.commands
    assert _MAP_AXES == MAP_PARAMETERS
    assert _PATH_AXES == PATH_PARAMETERS


def test_command_help_imports_nothing_heavy():
    code = (
        "import sys; from beaconpursuit.cli import main\n"
        "for name in ('stability', 'stability-map', 'stability-path', 'design'):\n"
        "    try:\n        main([name, '--help'])\n    except SystemExit:\n        pass\n"
        "heavy = ('numpy', 'numba', 'scipy', 'matplotlib', 'xarray', 'rich')\n"
        "print(sorted(m for m in heavy if m in sys.modules), file=sys.stderr)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.count("Usage: beaconpursuit") == 4
    assert proc.stderr.strip() == "[]"


# -- beaconpursuit stability -------------------------------------------------------------------


def test_stability_json_equals_the_reports_heterogeneous(runner):
    result = runner.invoke(cli, ["stability", str(CIRCLING), "--json"])
    assert result.exit_code == EXIT_OK, result.output
    doc = json.loads(result.stdout)
    params = load_scenario(CIRCLING).params
    found = find_equilibria(params)
    assert [row["label"] for row in doc["equilibria"]] == [eq.label for eq in found]
    directions = {row["equilibrium"]["direction"] for row in doc["equilibria"]}
    assert directions == {1, -1}
    for row, eq in zip(doc["equilibria"], found, strict=True):
        report = stability_report(params, eq)
        assert row["method"] == "minimal"  # alpha_i differ: the numeric route
        assert row["verdict"] == report.verdict
        assert row["spectral_abscissa"] == report.spectral_abscissa
        assert row["margin"] == row["spectral_abscissa"]  # the deprecated alias
        assert row["frequency"] == report.frequency
    # Figure 2's run ends on m = 2 (radius 1.129): it must be stable.
    m2 = next(r for r in doc["equilibria"] if r["label"].startswith("ccw") and "m=2" in r["label"])
    assert m2["verdict"] == "stable"


def test_stability_table_closed_form(runner, homogeneous):
    result = runner.invoke(cli, ["stability", str(homogeneous)])
    assert result.exit_code == EXIT_OK, result.output
    params = load_scenario(homogeneous).params
    reports = [stability_report(params, eq) for eq in find_equilibria(params)]
    out = result.stdout
    assert "closed_form" in out and "sigma" not in out
    assert "spectral abscissa" in out and "margin =" not in out
    for r in reports:
        assert f"{r.margin:.6g}" in out and f"{r.frequency:.6g}" in out
    stable = sum(r.verdict == "stable" for r in reports)
    assert f"{len(reports)} equilibria: {stable} stable" in out


def test_stability_all_branches_with_limit(runner, homogeneous):
    result = runner.invoke(
        cli, ["stability", str(homogeneous), "--branch", "all", "--limit", "3", "--json"]
    )
    assert result.exit_code == EXIT_OK, result.output
    doc = json.loads(result.stdout)
    assert len(doc["equilibria"]) == 3 and doc["complete"] is False
    text = runner.invoke(cli, ["stability", str(homogeneous), "--branch", "all", "--limit", "3"])
    assert "sigma" in text.stdout and "incomplete: stopped after --limit 3" in text.stdout


def test_stability_bad_input(runner, tmp_path, homogeneous):
    a2 = tmp_path / "a2.toml"
    a2.write_text(HOMOGENEOUS.replace("mu = 1.0", "mu = 1.0\nmu_b = 2.0"))
    one_error_line(runner.invoke(cli, ["stability", str(a2)]), "A1-A3", "A2")
    one_error_line(
        runner.invoke(cli, ["stability", str(CIRCLING), "--method", "closed_form"]),
        "--method",
        "A1-A4",
    )
    one_error_line(runner.invoke(cli, ["stability", str(tmp_path / "nope.toml")]), "not found")


# -- beaconpursuit stability-map -------------------------------------------------------------


def test_stability_map_fractions_equal_the_dataset(runner, tmp_path):
    png, nc = tmp_path / "map.png", tmp_path / "map.nc"
    result = runner.invoke(cli, [*MAP, *MAP_AXES, "--out", str(png), "--nc", str(nc), "--json"])
    assert result.exit_code == EXIT_OK, result.output
    summary = json.loads(result.stdout)
    ds = stability_map(
        ("alpha", np.linspace(-np.pi, np.pi, 41)),
        ("alpha0", np.linspace(-3.14, 3.14, 31)),
        n=10,
        m=1,
        lam=0.5,
    )
    assert summary["points"] == 41 * 31
    assert summary["exists"] == float(ds.exists.mean())
    assert summary["stable"] == float((ds.verdict == 1).mean())
    assert summary["unstable"] == float((ds.verdict == -1).mean())
    assert 0 < summary["stable"] < summary["exists"] < 1
    assert summary["points_per_second"] > 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    back = xr.load_dataset(nc, engine="h5netcdf")
    np.testing.assert_array_equal(back.spectral_abscissa.values, ds.spectral_abscissa.values)
    assert "margin" not in back
    np.testing.assert_array_equal(back.exists.values, ds.exists.values)
    assert back.attrs["beaconpursuit_version"] and back.attrs["lam"] == 0.5
    text = runner.invoke(cli, [*MAP, *MAP_AXES, "--out", str(tmp_path / "map.svg")])
    assert text.exit_code == EXIT_OK, text.output
    assert f"equilibrium exists: {float(ds.exists.mean()):.6g} of the grid" in text.stdout
    assert f"stable: {float((ds.verdict == 1).mean()):.6g} of the grid" in text.stdout
    assert "grid points per second" in text.stdout


def test_stability_map_integer_axes(runner, tmp_path):
    args = ["stability-map", "--x", "m=1:9", "--y", "n=2:12:6", "--lam", "0.5"]
    args += ["--alpha", "0.1", "--alpha0", "0.3", "--out", str(tmp_path / "mn.png"), "--json"]
    result = runner.invoke(cli, [*args, "--variable", "verdict"])
    assert result.exit_code == EXIT_OK, result.output
    summary = json.loads(result.stdout)
    ds = stability_map(
        ("m", np.arange(1, 10)), ("n", np.arange(2, 13, 2)), lam=0.5, alpha=0.1, alpha0=0.3
    )
    assert summary["x"]["count"] == 9 and summary["y"]["count"] == 6
    assert summary["stable"] == float((ds.verdict == 1).mean())


FIXED = ["--n", "10", "--m", "1", "--lam", "0.5"]
Y = MAP_AXES[2:]


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        ([*FIXED, "--x", "beta=0:1:3", *Y], ["--x", "unknown parameter 'beta'"]),
        ([*FIXED, *MAP_AXES[:2], "--y", "alpha0"], ["--y", "NAME=LO:HI:COUNT"]),
        ([*FIXED, "--x", "alpha=0:1", *Y], ["--x", "alpha=LO:HI:COUNT"]),
        ([*FIXED, "--x", "alpha=0:pie:4", *Y], ["--x", "pie"]),
        ([*FIXED, "--x", "alpha=0:1:x", *Y], ["--x", "COUNT"]),
        ([*FIXED, "--x", "alpha=0:1:0", *Y], ["--x", "empty range"]),
        ([*FIXED, "--x", "alpha=1:1:5", *Y], ["--x", "empty range"]),
        ([*FIXED[:4], "--alpha", "0", "--x", "lam=0:1:5", *Y], ["--x", "open interval (0, 1)"]),
        (["--lam", "0.5", "--alpha", "0", "--x", "mu=2:3:5", "--y", "m=5:3"],
         ["--y", "empty range"]),
        (["--lam", "0.5", "--alpha", "0", "--x", "n=2:5", "--y", "m=1:4:3"],
         ["--y", "not integers"]),
        (["--lam", "0.5", "--alpha", "0", "--x", "n=1:5", "--y", "m=1:4"], ["--x", ">= 2"]),
        ([*FIXED, *MAP_AXES[:2], "--y", "alpha=0:1:3"], ["--x and --y"]),
        ([*FIXED, *MAP_AXES, "--alpha", "0.3"], ["--alpha", "--x axis"]),
        ([*FIXED[:4], "--lam", "1.5", *MAP_AXES], ["--lam"]),
        ([*FIXED[:4], *MAP_AXES], ["--lam is required"]),
        ([*FIXED, *MAP_AXES, "--out", "map.jpg"], ["--out", ".png"]),
    ],
)  # fmt: skip
def test_stability_map_bad_input(runner, tmp_path, args, fragments):
    out = [] if "--out" in args else ["--out", str(tmp_path / "map.png")]
    one_error_line(runner.invoke(cli, ["stability-map", *args, *out]), *fragments)
    assert not (tmp_path / "map.png").exists()


# -- beaconpursuit stability-path ------------------------------------------------------------


def test_stability_path_changes_equal_the_theory(runner, homogeneous, tmp_path):
    png = tmp_path / "path.png"
    args = ["stability-path", str(homogeneous), "--vary", "lam=0.05:0.95:200"]
    result = runner.invoke(cli, [*args, "--out", str(png), "--json"])
    assert result.exit_code == EXIT_OK, result.output
    doc = json.loads(result.stdout)
    params = load_scenario(homogeneous).params
    assert doc["m"] == 1  # the default: the smallest m with a ccw equilibrium there
    path = stability_along_path(params, "lam", np.linspace(0.05, 0.95, 200), m=1)
    assert doc["changes"] == [c.to_dict() for c in path.changes]
    assert doc["existence_boundaries"] == list(path.existence_boundaries)
    assert [(c["kind"], c["mode"]) for c in doc["changes"]] == [("hopf", 1)]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = runner.invoke(cli, [*args])
    assert text.exit_code == EXIT_OK, text.output
    change = path.changes[0]
    assert f"{change.value:.9g}" in text.stdout and change.transition in text.stdout
    assert f"existence boundary: lam = {path.existence_boundaries[0]:.9g}" in text.stdout


def test_stability_path_given_m_and_no_change(runner):
    args = ["stability-path", str(SPIRAL), "--vary", "alpha0=-pi:pi:101", "--m", "1", "--json"]
    result = runner.invoke(cli, args)
    assert result.exit_code == EXIT_OK, result.output
    doc = json.loads(result.stdout)
    params = load_scenario(SPIRAL).params
    path = stability_along_path(params, "alpha0", np.linspace(-np.pi, np.pi, 101), m=1)
    assert doc["m"] == 1 and doc["changes"] == [c.to_dict() for c in path.changes]


@pytest.mark.parametrize(
    ("scenario", "args", "fragments"),
    [
        (CIRCLING, ["--vary", "lam=0.1:0.9:5"], ["A1-A4", "A4"]),
        (SPIRAL, ["--vary", "lam=0.1:0.9:5"], ["--m is needed"]),
        (SPIRAL, ["--vary", "lam=0.1:0.9:5", "--m", "3"], ["--m 3", "sin(m pi / n) = 0"]),
        (SPIRAL, ["--vary", "n=2:5", "--m", "1"], ["--vary", "unknown parameter 'n'"]),
        (SPIRAL, ["--vary", "lam=0.1:0.9", "--m", "1"], ["--vary", "LO:HI:COUNT"]),
        (SPIRAL, ["--vary", "alpha=0:0:9", "--m", "1"], ["--vary", "empty range"]),
        (SPIRAL, ["--vary", "mu=-1:1:9", "--m", "1"], ["--vary", "must be > 0"]),
        (SPIRAL, ["--vary", "mu=1:2:9", "--m", "1", "--out", "p.gif"], ["--out"]),
    ],
)
def test_stability_path_bad_input(runner, scenario, args, fragments):
    one_error_line(runner.invoke(cli, ["stability-path", str(scenario), *args]), *fragments)


# -- beaconpursuit design --------------------------------------------------------------------


def test_design_then_run_reaches_the_radius(runner, tmp_path):
    toml = tmp_path / "orbit.toml"
    result = runner.invoke(cli, ["design", "--n", "8", "--radius", "1.5", "--out", str(toml)])
    assert result.exit_code == EXIT_OK, result.output
    design = design_orbit(8, 1.5)
    assert f"spectral abscissa = {design.spectral_abscissa:.6g}" in result.stdout
    assert f"mu = {design.params.mu_common:.9g}" in result.stdout
    assert "predicted radius rho_b = 1.5" in result.stdout
    assert load_scenario(toml).name == "orbit"
    run = runner.invoke(cli, ["run", str(toml), "--out", str(tmp_path / "out"), "--json"])
    assert run.exit_code == EXIT_OK, run.output
    distances = json.loads(run.stdout)["beacon_distance"]
    assert distances["min"] == pytest.approx(1.5, rel=1e-6)
    assert distances["max"] == pytest.approx(1.5, rel=1e-6)


def test_design_json_with_limits(runner, tmp_path):
    toml = tmp_path / "d.toml"
    args = ["design", "--n", "5", "--radius", "2", "--lam", "0.5", "--direction", "cw"]
    result = runner.invoke(cli, [*args, "--max-turn-rate", "1", "--out", str(toml), "--json"])
    assert result.exit_code == EXIT_OK, result.output
    doc = json.loads(result.stdout)
    design = design_orbit(5, 2.0, lam=0.5, direction=-1, max_turn_rate=1.0)
    assert doc["spectral_abscissa"] == design.spectral_abscissa and doc["m"] == design.m
    assert doc["margin"] == doc["spectral_abscissa"]  # the deprecated alias
    assert doc["direction"] == -1 and doc["predicted_radius"] == pytest.approx(2.0, rel=1e-12)
    assert doc["file"] == str(toml) and load_scenario(toml).params == design.params


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["--max-turn-rate", "0.5"], ["--max-turn-rate", "turn rate"]),
        (["--max-gain", "0.01"], ["no stable circling equilibrium", "gain limit"]),
        (["--m", "2"], ["--m = 2", "collision"]),
        (["--m", "3", "--direction", "cw"], ["--m = 3", "--direction cw"]),
        (["--radius", "-1"], ["--radius"]),
        (["--name", "bad name"], ["--name"]),
    ],
)
def test_design_infeasible_and_bad_input(runner, tmp_path, args, fragments):
    toml = tmp_path / "x.toml"
    base = ["design", "--n", "8"] + ([] if "--radius" in args else ["--radius", "1.5"])
    one_error_line(runner.invoke(cli, [*base, *args, "--out", str(toml)]), *fragments)
    assert not toml.exists()


def test_stability_map_variable_margin_is_an_alias(runner, tmp_path, monkeypatch):
    """``--variable margin`` draws what ``--variable spectral-abscissa`` (the default) draws."""
    import beaconpursuit.views.plots as plots

    drawn = []
    real = plots.plot_stability_map

    def spy(ds, ax=None, *, variable):
        out = real(ds, ax, variable=variable)
        (mesh,) = [c for c in out.collections if c.get_array() is not None
                   and c.get_array().ndim == 2]  # fmt: skip
        legend = [t.get_text() for t in out.get_legend().get_texts()]
        drawn.append((np.ma.filled(mesh.get_array(), np.nan), legend, variable))
        return out

    monkeypatch.setattr(plots, "plot_stability_map", spy)
    for k, extra in enumerate(([], ["--variable", "spectral-abscissa"], ["--variable", "margin"])):
        out = tmp_path / f"map{k}.png"
        result = runner.invoke(cli, [*MAP, *MAP_AXES, "--out", str(out), "--quiet", *extra])
        assert result.exit_code == EXIT_OK, result.output
    assert len(drawn) == 3 and {d[2] for d in drawn} == {"spectral_abscissa"}
    for values, legend, _ in drawn[1:]:
        np.testing.assert_array_equal(values, drawn[0][0])
        assert legend == drawn[0][1] and "spectral abscissa = 0" in legend
    assert np.isfinite(drawn[0][0]).any()
    helptext = " ".join(runner.invoke(cli, ["stability-map", "--help"]).output.split())
    assert "spectral-abscissa" in helptext and "deprecated alias" in helptext
