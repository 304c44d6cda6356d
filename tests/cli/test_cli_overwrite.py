"""One overwrite rule for every command that writes: an existing output is refused unless --force.

The refusal comes before the work, names the file and says how to go on, in one line with
exit status 2, and leaves the file as it was (docs/cli.md, "Output files").
"""

from __future__ import annotations

from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from beaconpursuit.cli import cli
from beaconpursuit.cli.common import COMMANDS, EXIT_BAD_INPUT, EXIT_OK

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
MAP = "--x alpha=-pi:pi:4 --y alpha0=-pi:pi:4 --n 4 --m 1 --lam 0.5"

# command line (D/: the output folder, EX/: examples/) -> the output file that is there already
WRITERS = {
    "run": ("run EX/circling.toml --out D", "circling.nc"),
    "run --animate": ("run EX/circling.toml --out D --animate D/movie.gif", "movie.gif"),
    "design": ("design --n 4 --radius 1.5 --out D/orbit.toml", "orbit.toml"),
    "export robotarium": ("export robotarium --robots 4 --out D", "main.py"),
    "robustness": (
        "robustness EX/robotarium.toml --delay 0,1 --out D",
        "robotarium-robustness-delay.png",
    ),
    "sweep --nc": ("sweep EX/sweep.toml --out D/s.zarr --nc D/s.nc", "s.nc"),
    "basins": ("basins EX/circling.toml --replicates 2 --out D", "circling-basins.png"),
    "sweep-plot": ("sweep-plot D/s.zarr --out D/map.png", "map.png"),
    "figure": ("figure circling --out D/fig.svg", "fig.svg"),
    "reproduce": ("reproduce --out D", "numbers.json"),
    "report": ("report EX/circling.toml --out D", "circling-report.html"),
    "animate": ("animate D/run.nc --out D/run.gif", "run.gif"),
    "portrait": ("portrait --n 3 --k 2 --alpha0 11pi/12 --alpha 7pi/12 --out D/p.png", "p.png"),
    "stability-path": (
        "stability-path EX/circling.toml --vary lam=0.1:0.9:5 --out D/path.pdf",
        "path.pdf",
    ),
    "continue": (
        "continue EX/circling.toml --param lam=0.1:0.9 --out D/diagram.png",
        "diagram.png",
    ),
    "stability-map": (f"stability-map {MAP} --out D/m.png", "m.png"),
    "stability-map --nc": (f"stability-map {MAP} --out D/m.png --nc D/m.nc", "m.nc"),
}


def _line(args, folder):
    """The command line of WRITERS with its folders filled in."""
    out = []
    for word in args.split():
        if word == "D" or word.startswith("D/"):
            word = str(folder) + word[1:]
        elif word.startswith("EX/"):
            word = str(EXAMPLES / word[3:])
        out.append(word)
    return out


@pytest.mark.parametrize("name", list(WRITERS))
def test_an_existing_output_is_refused_without_force(name, tmp_path):
    args, existing = WRITERS[name]
    target = tmp_path / existing
    target.write_bytes(b"an earlier result")
    before = sorted(p.name for p in tmp_path.iterdir())
    result = CliRunner().invoke(cli, _line(args, tmp_path))
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert lines == [
        f"error: output file {str(target)!r} exists already: pass --force to replace it, or "
        f"choose another {'--nc' if '--nc' in name else '--out'}"
    ]
    assert target.read_bytes() == b"an earlier result"
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing begun


def test_force_replaces_the_output(tmp_path):
    args = _line(WRITERS["design"][0], tmp_path)
    target = tmp_path / "orbit.toml"
    target.write_text("an earlier result")
    assert CliRunner().invoke(cli, [*args, "--force"]).exit_code == EXIT_OK
    assert "[params]" in target.read_text()
    assert CliRunner().invoke(cli, args).exit_code == EXIT_BAD_INPUT
    assert sorted(p.name for p in tmp_path.iterdir()) == ["orbit.toml"]


def _commands():
    for name, command in COMMANDS.items():
        if isinstance(command, click.Group):
            for sub, subcommand in command.commands.items():
                yield f"{name} {sub}", subcommand
        else:
            yield name, command


def test_every_command_that_writes_takes_force_and_is_covered():
    """A command with an output option (--out, --nc, --animate) has --force, and a test above."""
    writing = set()
    for name, command in _commands():
        options = {opt for p in command.params for opt in getattr(p, "opts", ())}
        if options & {"--out", "--nc", "--animate"}:
            writing.add(name)
            assert "--force" in options, name
    covered = {name.split(" --")[0] for name in WRITERS}
    assert writing == covered
