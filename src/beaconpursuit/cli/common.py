"""What the commands share: exit codes, the registry, the one error handler, output helpers.

Every failure of a command reaches the user through one handler, :meth:`Group.invoke` and
:meth:`Group.main`: a command body raises and never prints its own error or exits. What it
raises becomes one line on stderr and an exit status:

* :class:`Failure` ``(message, code)``: ``error: MESSAGE``, ``code`` (default 2);
* a ``BeaconPursuitError``: ``error: MESSAGE``, 2 (3 for a ``DistributedError``);
* a usage error of click: ``error: MESSAGE (see 'COMMAND --help')``, 2;
* ``KeyboardInterrupt`` (Ctrl-C): ``error: interrupted``, 130.

:func:`reworded` (library argument names -> options), :func:`cannot_write` (an ``OSError`` of a
write -> ``cannot write ...``) and :func:`refuse_existing` (``--force``) raise :class:`Failure`.
Nothing heavy (numpy, numba, scipy, matplotlib, xarray, rich) is imported at module level here
or in any command module, so ``beaconpursuit --help`` stays fast.
"""

from __future__ import annotations

import contextlib
import functools
import re
import sys
from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import Any

import click

from ..errors import SHOWN_CHARACTERS, BeaconPursuitError, DistributedError, show_value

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

CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}
"""The ``context_settings`` of every command."""


def command(
    name: str, *, group: bool = False, **attrs: Any
) -> Callable[[Callable[..., Any]], click.Command]:
    """Make a function the subcommand ``name`` (a click group with ``group``), and register it.

    ``attrs`` go to :func:`click.command` (:func:`click.group`). A function that is a click
    command already is registered as it is. The command seeds numba's cache from the shipped
    files (:func:`beaconpursuit.numba_cache.seed_shipped`) before its body runs, so that a
    read-only install loads the compiled functions of every wing instead of compiling them.
    """

    def register(func: Callable[..., Any]) -> click.Command:
        if name in COMMANDS:
            raise ValueError(f"a subcommand named {name!r} is already registered")
        cmd = func
        if not isinstance(func, click.Command):
            make = click.group if group else click.command
            cmd = make(context_settings=CONTEXT, **attrs)(func)
        if cmd.callback is not None:
            cmd.callback = _seeding(cmd.callback)
        COMMANDS[name] = cmd
        return cmd

    return register


def _seeding(body: Callable[..., Any]) -> Callable[..., Any]:
    """``body``, run after :func:`~beaconpursuit.numba_cache.seed_shipped`."""

    @functools.wraps(body)
    def run(*args: Any, **kwargs: Any) -> Any:
        from .. import numba_cache

        numba_cache.seed_shipped()
        return body(*args, **kwargs)

    return run


_LONG_TOKEN = 120
"""A word of an error line longer than this is cut (a value that no message cut before)."""


def _cut_token(token: str) -> str:
    if len(token) <= _LONG_TOKEN:
        return token
    return f"{token[:SHOWN_CHARACTERS]}... ({len(token)} characters)"


def error_line(message: str) -> None:
    """Print ``error: MESSAGE`` on one line of stderr, every over-long word cut."""
    click.echo(f"error: {' '.join(map(_cut_token, str(message).split()))}", err=True)


class Failure(click.ClickException):
    """A command's failure: the line ``error: MESSAGE`` on stderr and the exit status ``code``.

    Parameters
    ----------
    message : object
        The line (its ``str``), in the words of the command line.
    code : int
        The exit status [default: :data:`EXIT_BAD_INPUT`].
    """

    def __init__(self, message: object, code: int = EXIT_BAD_INPUT) -> None:
        super().__init__(str(message))
        self.exit_code = code


def exit_code(err: BaseException) -> int:
    """The exit status of a library error: 3 for a lost Dask cluster, else 2 (bad input)."""
    return EXIT_UNFINISHED if isinstance(err, DistributedError) else EXIT_BAD_INPUT


def options_named(message: str, names: Mapping[str, str]) -> str:
    """The message with the backticked argument names of the library replaced by options.

    An element of an argument counts as the argument: with ``{"mu": "--mu"}`` both `` `mu` ``
    and `` `mu[0]` `` become ``--mu``.
    """
    for arg, option in names.items():
        message = re.sub(rf"`{re.escape(arg)}(\[[^`\]]*\])?`", option.replace("\\", r"\\"), message)
    return message


def option_names(cmd: click.Command | None) -> dict[str, str]:
    """The command's options by the name of their Python argument: ``{"lam": "--lam"}``.

    Each option is named by its first long form (``--max-turn-rate``). A group gives the
    options of all its subcommands (the first one wins where two share an argument name).
    """
    names: dict[str, str] = {}
    if cmd is None:
        return names
    for param in cmd.params:
        if isinstance(param, click.Option) and param.name:
            longs = [o for o in param.opts if o.startswith("--")]
            names.setdefault(param.name, (longs or param.opts)[0])
    if isinstance(cmd, click.Group):
        for sub in cmd.commands.values():
            for arg, option in option_names(sub).items():
                names.setdefault(arg, option)
    return names


@contextlib.contextmanager
def reworded(
    names: Mapping[str, str] | Callable[[BeaconPursuitError], str],
) -> Iterator[None]:
    """A library error raised inside becomes a :class:`Failure` in the command line's words.

    ``names`` maps the library's argument names to the options (see :func:`options_named`),
    or is a function from the error to the line.
    """
    try:
        yield
    except BeaconPursuitError as err:
        text = names(err) if callable(names) else options_named(str(err), names)
        raise Failure(text, exit_code(err)) from None


@contextlib.contextmanager
def cannot_write(what: str, *also: type[Exception]) -> Iterator[None]:
    """An ``OSError`` (or one of ``also``) raised inside is the line ``WHAT: why``, exit 2.

    ``why`` is the system's reason (``strerror``), else the error's text.
    """
    try:
        yield
    except (OSError, *also) as err:
        raise Failure(f"{what}: {getattr(err, 'strerror', None) or err}") from None


class Group(click.Group):
    """The group of every command: the one place where an exception becomes an exit status.

    Its :meth:`invoke` turns a library error and Ctrl-C into :class:`Failure` and
    :data:`EXIT_INTERRUPTED`, and names the options the user typed where a message names the
    library's arguments (`` `lam` `` -> ``--lam``, from the command's click parameters, see
    :func:`option_names`); its :meth:`main` prints every failure as one ``error:`` line.
    Called with no arguments at all it prints its help on stdout and exits with 0: click
    raises that as a usage error (``NoArgsIsHelpError``), which would otherwise be squashed
    into one ``error:`` line.
    """

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt:
            # caught here, before click's main turns it into Abort after an empty line
            error_line("interrupted")
            raise click.exceptions.Exit(EXIT_INTERRUPTED) from None
        except BeaconPursuitError as err:
            names = option_names(self._invoked(ctx))
            raise Failure(options_named(str(err), names), exit_code(err)) from None
        except Failure as err:
            err.message = options_named(err.message, option_names(self._invoked(ctx)))
            raise

    def _invoked(self, ctx: click.Context) -> click.Command | None:
        name = ctx.invoked_subcommand
        return self.get_command(ctx, name) if name else None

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


_FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def figure_suffix_error(option: str, file: str | None) -> str | None:
    """Why FILE cannot take a figure (checked before the work, not after it), or None."""
    import os.path

    if file is None or os.path.splitext(file)[1].lower() in _FIGURE_SUFFIXES:
        return None
    return f"{option} must end in {', '.join(_FIGURE_SUFFIXES)}, got {show_value(file)}"


def refuse_existing(paths: Iterable[Any], force: bool, option: str = "--out") -> None:
    """Raise :class:`Failure` if an output file exists and ``--force`` is not given.

    Called before the work, so that a rerun is refused at once, not after it has computed.
    ``paths`` are the files the command will write (None: no file); ``option`` the option
    that moves them.
    """
    if force:
        return
    import os

    for path in paths:
        if path is not None and os.path.lexists(path):
            raise Failure(
                f"output file {str(path)!r} exists already: pass --force to replace it, or "
                f"choose another {option}"
            )


def output_folder(out_dir: str | None, scenario: Any) -> Any:
    """The folder of a scenario's files: ``--out``, else its ``output.dir``, else ./out/NAME."""
    from pathlib import Path

    return Path(out_dir or scenario.output["dir"] or Path("out") / scenario.name)


def console() -> Any:
    """A rich console on stdout that does not fold the numbers off a terminal."""
    from rich.console import Console

    # Off a terminal rich assumes 80 columns and would fold the numbers; give it room.
    return Console(highlight=False, width=None if sys.stdout.isatty() else 120)


def finite_or_none(value: float) -> float | None:
    """``value`` as a float, or None (JSON's null) when it is not finite."""
    import math

    return float(value) if math.isfinite(value) else None


def echo_json(document: Any, **kwargs: Any) -> None:
    """Print ``document`` as indented JSON on stdout (``kwargs`` go to :func:`json.dumps`)."""
    import json

    click.echo(json.dumps(document, indent=2, **kwargs))


TABLE_FORMATS = ("table", "csv", "tsv")
"""The values of ``--format``: the rich table on screen, or comma / tab separated values."""


def echo_rows(columns: Iterable[str], rows: Iterable[Iterable[Any]], fmt: str) -> None:
    """Print a header row then ``rows`` on stdout as CSV (``fmt`` "csv") or TSV ("tsv").

    Cells are written as they are (numbers at full precision, None as an empty cell).
    """
    import csv
    import io

    buffer = io.StringIO()
    writer = csv.writer(buffer, delimiter="\t" if fmt == "tsv" else ",", lineterminator="\n")
    writer.writerow(list(columns))
    for row in rows:
        writer.writerow(["" if cell is None else cell for cell in row])
    click.echo(buffer.getvalue(), nl=False)


def dict_rows(columns: Iterable[str], rows: Iterable[Mapping[str, Any]], fmt: str) -> None:
    """:func:`echo_rows` of dicts: the cells of ``columns`` (the header row) of each.

    Floats are written at full precision (``repr``), a NaN or infinity as ``nan`` / ``inf``.
    """
    columns = list(columns)
    echo_rows(columns, ([_cell(row[c]) for c in columns] for row in rows), fmt)


def _cell(value: Any) -> Any:
    return repr(float(value)) if isinstance(value, float) else value


def one_output(as_json: bool, table_format: str) -> None:
    """Refuse ``--json`` together with ``--format csv`` or ``tsv`` (two outputs on stdout)."""
    if as_json and table_format != "table":
        raise Failure(f"--json and --format {table_format} both print on stdout: give one")
