"""``--quiet``: the one shared option on every command that prints more than its result."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from beaconpursuit.cli import EXIT_OK, cli
from beaconpursuit.cli.common import COMMANDS
from beaconpursuit.cli.options import QUIET_HELP
from scenarios import small_scenario

ROOT = Path(__file__).resolve().parents[2]
CIRCLING = ROOT / "examples" / "circling.toml"

SMALL = small_scenario(t_end=2.0, png=False)

# Every command with a progress bar, a note on stderr or a line that explains its result.
TALKATIVE = (
    "run",
    "equilibria",
    "stability",
    "stability-map",
    "robustness",
    "reproduce",
    "report",
    "animate",
    "sweep",
    "basins",
    "validate",
)


@pytest.mark.parametrize("name", TALKATIVE)
def test_talkative_commands_take_the_shared_quiet(name):
    options = [p for p in COMMANDS[name].params if "--quiet" in getattr(p, "opts", ())]
    assert len(options) == 1 and options[0].help is QUIET_HELP
    assert "-q" in options[0].opts


def test_run_quiet_drops_the_theorem_line(tmp_path):
    scenario = tmp_path / "small.toml"
    scenario.write_text(SMALL.replace("t_end = 2.0", "t_end = 60.0"))
    loud = CliRunner().invoke(cli, ["run", str(scenario), "--out", str(tmp_path / "a")])
    assert loud.exit_code == EXIT_OK, loud.output
    assert "Theorem 1" in loud.stdout
    quiet = CliRunner().invoke(cli, ["run", str(scenario), "--out", str(tmp_path / "b"), "-q"])
    assert quiet.exit_code == EXIT_OK, quiet.output
    assert "Theorem 1" not in quiet.output and "status: success" in quiet.stdout
    assert quiet.stderr == ""


def test_equilibria_quiet_has_no_note():
    args = ["equilibria", str(CIRCLING), "--branch", "all", "--format", "csv"]
    assert CliRunner().invoke(cli, args).stderr.startswith("note: left out 260")
    quiet = CliRunner().invoke(cli, [*args, "--quiet"])
    assert quiet.exit_code == EXIT_OK and quiet.stderr == ""
    assert len(quiet.stdout.splitlines()) == 1 + 2 * 783


def test_animate_and_report_take_quiet(tmp_path):
    scenario = tmp_path / "small.toml"
    scenario.write_text(SMALL)
    ran = CliRunner().invoke(cli, ["run", str(scenario), "--out", str(tmp_path), "--json"])
    assert ran.exit_code == EXIT_OK, ran.output
    movie = tmp_path / "small.gif"
    args = ["animate", str(tmp_path / "small.nc"), "--out", str(movie), "--max-frames", "3"]
    quiet = CliRunner().invoke(cli, [*args, "--quiet"])
    assert quiet.exit_code == EXIT_OK, quiet.output
    assert quiet.output == f"wrote movie: {movie}\n" and movie.is_file()
    report = CliRunner().invoke(
        cli, ["report", str(scenario), "--out", str(tmp_path / "r"), "--quiet"]
    )
    assert report.exit_code == EXIT_OK, report.output
    assert report.stderr == "" and (tmp_path / "r" / "small-report.md").is_file()
