"""The options that several commands share, each defined once, and their value types.

A shared option is one decorator (:func:`force_option`, :func:`quiet_option`, ...); a stack that
several commands share is one decorator too (:func:`quiet_force_options`). The value types
:class:`Angle` (``7pi/12``) and :class:`Axis` (``NAME=LO:HI:COUNT``) check their values as
click parses them, so a bad value is a usage error naming its option.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import click

from ..errors import show_value

Decorator = Callable[[Callable[..., Any]], Callable[..., Any]]

FLOAT_OPEN_UNIT = click.FloatRange(0.0, 1.0, min_open=True, max_open=True)
FLOAT_POSITIVE = click.FloatRange(min=0.0, min_open=True)

FORCE_HELP = "Replace output files that exist already (without it, they are refused)."
QUIET_HELP = (
    "Print the result only: no progress bar (none is drawn off a terminal either), no note "
    "on stderr, no line that explains the result."
)
SCHEDULER_HELP = (
    "Where the chunks run: local:N (a Dask cluster of N worker processes on this machine, N at "
    "most its CPU cores) or "
    "tcp://HOST:PORT (a running Dask scheduler); needs the [distributed] extra "
    "[default: in this process, on every core]."
)

force_option: Decorator = click.option("--force", is_flag=True, help=FORCE_HELP)
"""``--force`` (parameter ``force``) of every command that writes files."""

quiet_option: Decorator = click.option("--quiet", "-q", is_flag=True, help=QUIET_HELP)
"""``--quiet`` (parameter ``quiet``) of every command that prints more than its result."""


def quiet_force_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """``--quiet`` then ``--force``: the stack of every long command that writes files."""
    return quiet_option(force_option(func))


scenario_argument: Decorator = click.argument("scenario", metavar="SCENARIO")
"""The argument SCENARIO (a TOML scenario file) of the commands that read one."""

scheduler_option: Decorator = click.option(
    "--scheduler", metavar="SCHEDULER", default=None, help=SCHEDULER_HELP
)
"""``--scheduler`` (parameter ``scheduler``) of the commands that may run on Dask."""

limit_option: Decorator = click.option(
    "--limit",
    type=click.IntRange(min=1),
    default=None,
    help="Stop after this many equilibria (needed with --branch all for n > 20).",
)
"""``--limit`` (parameter ``limit``) of the commands that enumerate equilibria."""

agents_option: Decorator = click.option(
    "--n", "n", type=click.IntRange(min=2), required=True, help="Number of agents."
)
"""``--n`` (parameter ``n``), required, of the commands without a scenario."""

speed_option: Decorator = click.option(
    "--speed", type=FLOAT_POSITIVE, default=1.0, show_default=True, help="Speed nu."
)
"""``--speed`` (parameter ``speed``), default 1, of the commands without a scenario."""


def json_option(
    help: str = "Print the summary as JSON on stdout (and nothing else on stdout).",
) -> Decorator:
    """``--json`` (parameter ``as_json``): print the command's result as JSON on stdout."""
    return click.option("--json", "as_json", is_flag=True, help=help)


def out_dir_option(what: str) -> Decorator:
    """``--out DIR`` (parameter ``out_dir``) for ``what``, by default beside the scenario."""
    return click.option(
        "--out",
        "out_dir",
        metavar="DIR",
        default=None,
        help=f"Folder for {what} [default: output.dir of the scenario, else ./out/NAME].",
    )


def figure_option(default: str | None) -> Decorator:
    """``--out FILE`` (parameter ``out_file``): the figure file, .png, .svg or .pdf."""
    return click.option(
        "--out",
        "out_file",
        metavar="FILE",
        default=default,
        show_default=default is not None,
        help="Figure file (.png, .svg or .pdf).",
    )


class Angle(click.ParamType):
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
        bound = angle_bound_error(angle, angle)
        if bound:
            self.fail(f"{show_value(value)} {bound}", param, ctx)
        return angle


def angle_bound_error(low: float, high: float) -> str:
    """Why angles from ``low`` to ``high`` break the rule of ``PursuitParams`` (magnitude at
    most ``ANGLE_MAX``), or ""."""
    from ..params import ANGLE_MAX

    if max(abs(low), abs(high)) <= ANGLE_MAX:
        return ""
    return f"must be an angle within +-{ANGLE_MAX:g} rad (it is used modulo 2 pi)"


# A map's grid is held in memory several times over (margin, mode, frequency, verdict, ...).
MAX_MAP_POINTS = 10_000_000


class Axis(click.ParamType):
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
        if count > MAX_MAP_POINTS:
            self.fail(f"{show_value(text)}: COUNT must be at most {MAX_MAP_POINTS}", param, ctx)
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
            "alpha": (not angle_bound_error(low, high), angle_bound_error(low, high)),
            "alpha0": (not angle_bound_error(low, high), angle_bound_error(low, high)),
        }.get(name, (True, ""))
        if not rule[0]:
            self.fail(f"{name} {rule[1]}, got the range {show_value(text)}", param, ctx)
        return name, values


FORMAT_HELP = (
    "How the table is printed: table (for the screen), or csv / tsv on stdout for other "
    "programs (a header row, then one row per line; nothing else on stdout)."
)

format_option: Decorator = click.option(
    "--format",
    "table_format",
    type=click.Choice(["table", "csv", "tsv"]),
    default="table",
    show_default=True,
    help=FORMAT_HELP,
)
"""``--format table|csv|tsv`` (parameter ``table_format``) of every command that prints a
table (:func:`~.common.echo_rows` prints csv and tsv)."""
