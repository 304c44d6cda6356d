"""What the commands share: exit codes, the registry, one-line errors, option types, output.

Nothing heavy (numpy, numba, scipy, matplotlib, xarray, rich) is imported at module level here
or in any command module, so ``beaconpursuit --help`` stays fast: each helper and each command
imports what it needs when it runs.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from typing import Any

import click

from ..errors import SHOWN_CHARACTERS, show_value

EXIT_OK = 0
"""The command did what was asked (for ``run``: the run reached t_end)."""
EXIT_STOPPED = 1
"""``run``: the run stopped early (collision or solver failure); its results were written."""
EXIT_BAD_INPUT = 2
"""Bad input: missing file, malformed TOML, unknown key, bad value, usage error."""
EXIT_UNFINISHED = 3
"""The work could not finish for a reason outside the input (a lost Dask scheduler, a worker
that died again and again); what was finished is stored and can be resumed."""
EXIT_INTERRUPTED = 130
"""Stopped by Ctrl-C (SIGINT), as shells report it (128 + 2); what was finished is kept."""

COMMANDS: dict[str, click.Command] = {}
"""The subcommands of ``beaconpursuit``: name -> click command."""

_CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}
"""The ``context_settings`` of every command."""


def command(name: str) -> Callable[[click.Command], click.Command]:
    """Register a click command as the subcommand ``name`` (a decorator)."""

    def register(cmd: click.Command) -> click.Command:
        if name in COMMANDS:
            raise ValueError(f"a subcommand named {name!r} is already registered")
        COMMANDS[name] = cmd
        return cmd

    return register


_LONG_TOKEN = 120
"""A word of an error line longer than this is cut (a value that no message cut before)."""


def _cut_token(token: str) -> str:
    if len(token) <= _LONG_TOKEN:
        return token
    return f"{token[:SHOWN_CHARACTERS]}... ({len(token)} characters)"


def error_line(message: str) -> None:
    """Print ``error: MESSAGE`` on one line of stderr, every over-long word cut."""
    click.echo(f"error: {' '.join(map(_cut_token, str(message).split()))}", err=True)


def _fail(ctx: click.Context, error: BaseException) -> None:
    error_line(str(error))
    ctx.exit(EXIT_BAD_INPUT)


class _Group(click.Group):
    """A group whose usage errors are one ``error:`` line on stderr, like every other error.

    Called with no arguments at all it prints its help on stdout and exits with 0: click
    raises that as a usage error (``NoArgsIsHelpError``), which would otherwise be squashed
    into one ``error:`` line. Ctrl-C (``KeyboardInterrupt``) in any command that does not
    handle it itself is one line ``error: interrupted`` and exit status 130.
    """

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt:
            # caught here, before click's main turns it into Abort after an empty line
            error_line("interrupted")
            raise click.exceptions.Exit(EXIT_INTERRUPTED) from None

    def main(  # type: ignore[override]
        self,
        args: list[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        **extra: Any,
    ) -> Any:
        try:
            result = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except click.exceptions.NoArgsIsHelpError as err:
            click.echo(err.ctx.get_help(), color=err.ctx.color)
            code = EXIT_OK
        except click.ClickException as err:
            message = err.format_message()
            ctx = getattr(err, "ctx", None)
            if isinstance(err, click.UsageError) and ctx is not None:
                message = f"{message} (see '{ctx.command_path} --help')"
            error_line(message)
            code = err.exit_code
        except click.Abort as err:
            # Ctrl-C while click parses (the commands' own are caught in invoke); an end of
            # input at a prompt
            eof = isinstance(err.__cause__, EOFError)
            error_line("aborted: end of input" if eof else "interrupted")
            code = EXIT_BAD_INPUT if eof else EXIT_INTERRUPTED
        except KeyboardInterrupt:
            error_line("interrupted")
            code = EXIT_INTERRUPTED
        else:
            code = result if isinstance(result, int) else EXIT_OK
        if standalone_mode:
            sys.exit(code)
        return code


class _Angle(click.ParamType):
    """An angle in radians: a number or an expression in pi such as ``7pi/12``."""

    name = "ANGLE"

    def convert(self, value: Any, param: Any, ctx: Any) -> float:
        if isinstance(value, float):
            return value
        from ..files.toml import eval_angle

        try:
            angle = eval_angle(str(value))
        except ValueError as err:
            self.fail(f"{show_value(value)} is not an angle ({err})", param, ctx)
        bound = _angle_bound_error(angle, angle)
        if bound:
            self.fail(f"{show_value(value)} {bound}", param, ctx)
        return angle


def _angle_bound_error(low: float, high: float) -> str:
    """Why angles from ``low`` to ``high`` break the rule of ``PursuitParams`` (magnitude at
    most ``ANGLE_MAX``), or ""."""
    from ..params import ANGLE_MAX

    if max(abs(low), abs(high)) <= ANGLE_MAX:
        return ""
    return f"must be an angle within +-{ANGLE_MAX:g} rad (it is used modulo 2 pi)"


# A map's grid is held in memory several times over (margin, mode, frequency, verdict, ...).
_MAX_MAP_POINTS = 10_000_000


def _options_named(message: str, names: Mapping[str, str]) -> str:
    """The message with the backticked argument names of the theory replaced by options."""
    for arg, option in names.items():
        message = message.replace(f"`{arg}`", option)
    return message


class _Axis(click.ParamType):
    """A parameter axis ``NAME=LO:HI:COUNT``: COUNT values from LO to HI, both included.

    LO and HI are numbers or angle expressions (``-pi``, ``7pi/12``). On an integer axis (m, n)
    ``NAME=LO:HI`` is every integer from LO to HI, and a COUNT must land on integers.
    Converts to (name, values as a numpy array).
    """

    name = "NAME=LO:HI:COUNT"

    def __init__(self, names: tuple[str, ...], integers: tuple[str, ...] = ()) -> None:
        self.names = names
        self.integers = integers

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        if isinstance(value, tuple):
            return value
        text = str(value)
        name, sep, spec = (part.strip() for part in text.partition("="))
        if not sep or not name:
            self.fail(f"expected NAME=LO:HI:COUNT, got {show_value(text)}", param, ctx)
        if name not in self.names:
            self.fail(
                f"unknown parameter {show_value(name)} in {show_value(text)}: choose one of "
                f"{', '.join(self.names)}",
                param,
                ctx,
            )
        integer = name in self.integers
        parts = spec.split(":")
        if len(parts) not in ((2, 3) if integer else (3,)):
            form = "LO:HI or LO:HI:COUNT" if integer else "LO:HI:COUNT"
            self.fail(f"{name}: expected {name}={form}, got {show_value(text)}", param, ctx)
        from ..files.toml import eval_angle

        try:
            lo, hi = eval_angle(parts[0]), eval_angle(parts[1])
        except ValueError as err:
            self.fail(f"{name}: LO and HI must be numbers or angles like -pi ({err})", param, ctx)
        count = None
        if len(parts) == 3:
            try:
                count = int(parts[2])
            except ValueError:
                self.fail(
                    f"{name}: COUNT must be an integer, got {show_value(parts[2])}", param, ctx
                )
        import numpy as np

        if integer:
            if not (lo.is_integer() and hi.is_integer()):
                self.fail(f"{name} takes integers, got {show_value(text)}", param, ctx)
            if count is None:
                count = int(hi - lo) + 1 if hi >= lo else 0
        if count is None or count < 2 or lo == hi:
            self.fail(
                f"{show_value(text)} is an empty range: it needs LO != HI and at least 2 values",
                param,
                ctx,
            )
        if count > _MAX_MAP_POINTS:
            self.fail(f"{show_value(text)}: COUNT must be at most {_MAX_MAP_POINTS}", param, ctx)
        values = np.linspace(lo, hi, count)
        if integer:
            if not np.all(values == np.round(values)):
                self.fail(f"{show_value(text)} gives values that are not integers", param, ctx)
            values = np.round(values).astype(np.int64)
        low, high = float(min(lo, hi)), float(max(lo, hi))
        rule = {
            "lam": (low > 0.0 and high < 1.0, "must lie in the open interval (0, 1)"),
            "mu": (low > 0.0, "must be > 0"),
            "n": (low >= 2, "must be >= 2"),
            "alpha": (not _angle_bound_error(low, high), _angle_bound_error(low, high)),
            "alpha0": (not _angle_bound_error(low, high), _angle_bound_error(low, high)),
        }.get(name, (True, ""))
        if not rule[0]:
            self.fail(f"{name} {rule[1]}, got the range {show_value(text)}", param, ctx)
        return name, values


_FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def _figure_suffix_error(option: str, file: str | None) -> str | None:
    """Why FILE cannot take a figure (checked before the work, not after it), or None."""
    import os.path

    if file is None or os.path.splitext(file)[1].lower() in _FIGURE_SUFFIXES:
        return None
    return f"{option} must end in {', '.join(_FIGURE_SUFFIXES)}, got {show_value(file)}"


def force_option(func: Callable[..., Any]) -> Callable[..., Any]:
    """The ``--force`` flag of every command that writes files (parameter ``force``)."""
    return click.option(
        "--force",
        is_flag=True,
        help="Replace output files that exist already (without it, they are refused).",
    )(func)


def refuse_existing(ctx: click.Context, paths: Any, force: bool, option: str = "--out") -> bool:
    """Fail with one line (exit 2) if an output file exists and ``--force`` is not given.

    Called before the work, so that a rerun is refused at once, not after it has computed.
    ``paths`` are the files the command will write; ``option`` the option that moves them.
    Returns True when the command was refused (the caller then returns).
    """
    if force:
        return False
    import os

    for path in paths:
        if path is not None and os.path.lexists(path):
            _fail(
                ctx,
                f"output file {str(path)!r} exists already: pass --force to replace it, or "
                f"choose another {option}",
            )
            return True
    return False


_FLOAT_OPEN_UNIT = click.FloatRange(0.0, 1.0, min_open=True, max_open=True)
_FLOAT_POSITIVE = click.FloatRange(min=0.0, min_open=True)


def _console() -> Any:
    from rich.console import Console

    # Off a terminal rich assumes 80 columns and would fold the numbers; give it room.
    return Console(highlight=False, width=None if sys.stdout.isatty() else 120)


def _finite_or_none(value: float) -> float | None:
    import math

    return float(value) if math.isfinite(value) else None


def _echo_json(document: Any, **kwargs: Any) -> None:
    """Print ``document`` as indented JSON on stdout (``kwargs`` go to :func:`json.dumps`)."""
    import json

    click.echo(json.dumps(document, indent=2, **kwargs))
