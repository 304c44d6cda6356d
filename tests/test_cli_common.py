"""One error handler and one definition of each shared option, for every command.

Every registered command (and every subcommand of a registered group) reaches the handler of
``beaconpursuit.cli.common.Group``: whatever its body raises becomes one ``error:`` line on
stderr and the documented exit status (docs/cli.md, "Exit status"), with no traceback.
"""

from __future__ import annotations

import click
import pytest
from click.testing import CliRunner

from beaconpursuit import errors
from beaconpursuit.cli import cli, options
from beaconpursuit.cli.common import (
    COMMANDS,
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    EXIT_UNFINISHED,
    Failure,
)


def _leaves() -> dict[str, click.Command]:
    """Every command a user can run: "run", ..., "export robotarium" (groups walked)."""
    found: dict[str, click.Command] = {}

    def walk(path: str, cmd: click.Command) -> None:
        if isinstance(cmd, click.Group):
            for name, sub in cmd.commands.items():
                walk(f"{path} {name}", sub)
        else:
            found[path] = cmd

    for name, cmd in COMMANDS.items():
        walk(name, cmd)
    return found


LEAVES = _leaves()

RAISED = {
    "library error": (errors.InvalidParameterError("`lam` must be > 0, got -1"), EXIT_BAD_INPUT),
    "scenario error": (errors.ScenarioError("time.t_end: must be > 0, got 0"), EXIT_BAD_INPUT),
    "memory": (errors.ResourceError("saved frames need 9 GiB, 1 GiB free"), EXIT_BAD_INPUT),
    "lost scheduler": (errors.DistributedError("lost the scheduler tcp://x:1"), EXIT_UNFINISHED),
    "failure": (Failure("--x and --y must differ"), EXIT_BAD_INPUT),
    "failure with a code": (Failure("interrupted at t = 1", EXIT_INTERRUPTED), EXIT_INTERRUPTED),
}


def _invoke_raising(monkeypatch, path: str, exc: BaseException):
    """Run the command at ``path`` with its body replaced by one that raises ``exc``."""
    cmd = LEAVES[path]

    def body(*args, **kwargs):
        raise exc

    monkeypatch.setattr(cmd, "callback", body)
    monkeypatch.setattr(cmd, "params", [])  # no required argument stands in the way
    return CliRunner().invoke(cli, path.split())


def test_every_command_is_walked():
    assert {"run", "sweep", "export robotarium", "stability-map", "bench"} <= set(LEAVES)
    assert len(LEAVES) == len(COMMANDS)  # export holds one command, robotarium


@pytest.mark.parametrize("path", sorted(LEAVES))
@pytest.mark.parametrize("kind", sorted(RAISED))
def test_what_a_command_raises_is_one_line_and_its_exit_status(monkeypatch, path, kind):
    exc, code = RAISED[kind]
    result = _invoke_raising(monkeypatch, path, exc)
    assert result.exit_code == code, (result.output, result.exception)
    assert result.stdout == ""
    assert result.stderr == f"error: {exc}\n"
    assert "Traceback" not in result.output


@pytest.mark.parametrize("path", sorted(LEAVES))
@pytest.mark.parametrize(
    "exc", [KeyboardInterrupt(), errors.RunInterrupted("stopped", trajectory=None)]
)
def test_ctrl_c_in_any_command_is_130_and_one_line(monkeypatch, path, exc):
    result = _invoke_raising(monkeypatch, path, exc)
    assert result.exit_code == EXIT_INTERRUPTED
    assert result.stderr == "error: interrupted\n"


@pytest.mark.parametrize(
    "args",
    [
        "run S",
        "equilibria S",
        "stability S",
        "stability-path S --vary lam=0.1:0.9:5",
        "manifold S",
        "robustness S --delay 0,1",
        "report S",
        "basins S --replicates 2",
        "export robotarium S --out D",
    ],
)
def test_a_scenario_that_fails_to_load_is_one_line_in_every_command(monkeypatch, tmp_path, args):
    """The real bodies, with the scenario loader failing: no command catches it on its own."""
    from beaconpursuit.files import scenario

    def fails(path, *args, **kwargs):
        raise errors.ScenarioError(f"{path}: time.t_end must be > 0, got 0")

    monkeypatch.setattr(scenario, "load_scenario", fails)
    where = str(tmp_path / "s.toml")
    argv = [where if a == "S" else str(tmp_path / "out") if a == "D" else a for a in args.split()]
    result = CliRunner().invoke(cli, argv)
    assert result.exit_code == EXIT_BAD_INPUT, (result.output, result.exception)
    assert result.stderr == f"error: {where}: time.t_end must be > 0, got 0\n"


def _options_of(name: str) -> list[tuple[str, click.Option]]:
    return [
        (path, param)
        for path, cmd in LEAVES.items()
        for param in cmd.params
        if isinstance(param, click.Option) and name in param.opts
    ]


@pytest.mark.parametrize(
    ("name", "help_text", "least"),
    [
        ("--force", options.FORCE_HELP, 12),
        ("--quiet", options.QUIET_HELP, 6),
        ("--scheduler", options.SCHEDULER_HELP, 2),
    ],
)
def test_a_shared_option_has_one_definition(name, help_text, least):
    """The same help text object on every command: each option is defined once."""
    found = _options_of(name)
    assert len(found) >= least, [path for path, _ in found]
    for path, option in found:
        assert option.help is help_text, path
        assert option.is_flag == (name != "--scheduler"), path


def test_quiet_comes_with_force_in_one_order():
    """The stack --quiet --force is one decorator: the same order wherever both are."""
    for path, cmd in LEAVES.items():
        names = [p.name for p in cmd.params if p.name in ("quiet", "force")]
        if len(names) == 2:
            assert names == ["quiet", "force"], path
