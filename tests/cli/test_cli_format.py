"""``--format csv|tsv``: every printed table for other programs, header row first."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from beaconpursuit.cli import EXIT_BAD_INPUT, EXIT_OK, cli
from beaconpursuit.cli.common import COMMANDS
from beaconpursuit.cli.options import FORMAT_HELP
from sweeps import small_sweep

ROOT = Path(__file__).resolve().parents[2]
CIRCLING = ROOT / "examples" / "circling.toml"
SPIRAL = ROOT / "examples" / "spiral.toml"

TABLES = (
    "run",
    "equilibria",
    "stability",
    "stability-path",
    "stability-map",
    "robustness",
    "sweep",
    "basins",
)

SMALL = """
name = "few"
[params]
n = 3
lam = 0.5
mu = 1.0
alpha = "pi/6"
alpha0 = "pi/4"
[initial]
kind = "random"
seed = 3
radius = 2.0
[time]
t_end = 20.0
[integrator]
dt = 0.05
[output]
png = false
netcdf = false
"""


def _parse(text, fmt):
    return list(csv.DictReader(io.StringIO(text), delimiter="\t" if fmt == "tsv" else ","))


@pytest.mark.parametrize("name", TABLES)
def test_every_table_command_takes_the_shared_format(name):
    options = [p for p in COMMANDS[name].params if "--format" in getattr(p, "opts", ())]
    assert len(options) == 1 and options[0].help is FORMAT_HELP
    assert list(options[0].type.choices) == ["table", "csv", "tsv"]


@pytest.mark.parametrize("fmt", ["csv", "tsv"])
def test_stability_rows_agree_with_its_json(fmt):
    runner = CliRunner()
    rows = _parse(runner.invoke(cli, ["stability", str(CIRCLING), "--format", fmt]).stdout, fmt)
    document = json.loads(runner.invoke(cli, ["stability", str(CIRCLING), "--json"]).stdout)
    assert len(rows) == len(document["equilibria"]) == 16
    for row, eq in zip(rows, document["equilibria"], strict=True):
        assert float(row["spectral_abscissa"]) == eq["spectral_abscissa"]
        assert row["verdict"] == eq["verdict"]


def test_run_rows_agree_with_its_json(tmp_path):
    scenario = tmp_path / "few.toml"
    scenario.write_text(SMALL)
    runner = CliRunner()
    out = runner.invoke(cli, ["run", str(scenario), "--format", "csv"])
    assert out.exit_code == EXIT_OK, out.output
    rows = _parse(out.stdout, "csv")
    summary = json.loads(runner.invoke(cli, ["run", str(scenario), "--json"]).stdout)
    assert [int(r["agent"]) for r in rows] == [0, 1, 2]
    assert [float(r["beacon_distance"]) for r in rows] == [
        a["beacon_distance"] for a in summary["agents"]
    ]


def test_basins_and_stability_map_rows(tmp_path):
    scenario = tmp_path / "few.toml"
    scenario.write_text(SMALL)
    runner = CliRunner()
    args = ["basins", str(scenario), "--replicates", "6", "--out", str(tmp_path)]
    out = runner.invoke(cli, [*args, "--format", "tsv"])
    assert out.exit_code == EXIT_OK, out.output
    rows = _parse(out.stdout, "tsv")
    assert sum(int(r["count"]) for r in rows) == 6
    assert sum(float(r["fraction"]) for r in rows) == pytest.approx(1.0)
    grid = ["--x", "alpha=-3:3:20", "--y", "alpha0=-3:3:10", "--n", "10", "--m", "1"]
    grid += ["--lam", "0.5", "--out", str(tmp_path / "map.png")]
    out = runner.invoke(cli, ["stability-map", *grid, "--format", "csv"])
    assert out.exit_code == EXIT_OK, out.output
    (row,) = _parse(out.stdout, "csv")
    assert (row["x"], row["y"], int(row["points"])) == ("alpha", "alpha0", 200)
    assert float(row["stable"]) + float(row["marginal"]) + float(row["unstable"]) == (
        pytest.approx(float(row["exists"]))
    )


def test_sweep_rows_cover_every_point_and_basin(tmp_path):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(small_sweep("format-test"))
    out = CliRunner().invoke(
        cli, ["sweep", str(sweep), "--out", str(tmp_path / "s.zarr"), "--format", "csv"]
    )
    assert out.exit_code == EXIT_OK, out.output
    rows = _parse(out.stdout, "csv")
    points = {_point(r) for r in rows}
    basins = {r["basin"] for r in rows}
    assert len(points) > 1 and len(rows) == len(points) * len(basins)
    for point in points:
        mine = [r for r in rows if _point(r) == point]
        assert sum(int(r["count"]) for r in mine) == int(mine[0]["runs"])


_BASIN_KEYS = {"basin", "count", "fraction", "ci_low", "ci_high"}


def _point(row):
    return tuple(v for k, v in row.items() if k not in _BASIN_KEYS)


def test_json_and_csv_together_are_refused():
    out = CliRunner().invoke(cli, ["stability", str(SPIRAL), "--json", "--format", "csv"])
    assert out.exit_code == EXIT_BAD_INPUT
    assert out.stderr == "error: --json and --format csv both print on stdout: give one\n"


def test_no_equilibrium_is_a_header_alone():
    out = CliRunner().invoke(cli, ["stability", str(SPIRAL), "--format", "csv"])
    assert out.exit_code == EXIT_OK
    assert out.stdout.splitlines() == [
        "direction,sigma,m,rho_b,verdict,spectral_abscissa,mode,frequency,method"
    ]
