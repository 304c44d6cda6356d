"""``beaconpursuit continue``: branches of equilibria and periodic orbits along one parameter."""

from __future__ import annotations

import re
from typing import Any

import click

from ..errors import BeaconPursuitError, show_value
from .common import (
    Failure,
    cannot_write,
    command,
    console,
    echo_json,
    figure_suffix_error,
    refuse_existing,
    reworded,
)
from .options import force_option, json_option, scenario_argument

# theory.orbits.CONTINUATION_PARAMETERS, spelled out so that --help imports nothing heavy
_NAMES = ("lam", "mu", "alpha0", "alpha")
_ALPHA_I = re.compile(r"alpha\[(\d+)\]")


class _Range(click.ParamType):
    """``NAME=LO:HI`` or ``NAME=LO:HI:POINTS``; NAME one of lam, mu, alpha0, alpha or alpha[I]
    (I = 1..n, agent I alone). Converts to (name as the library spells it, lo, hi, points)."""

    name = "NAME=LO:HI[:POINTS]"

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        if isinstance(value, tuple):
            return value
        text = str(value)
        name, sep, spec = (part.strip() for part in text.partition("="))
        match = _ALPHA_I.fullmatch(name)
        if not sep or not (name in _NAMES or match):
            self.fail(
                f"expected NAME=LO:HI[:POINTS] with NAME one of {', '.join(_NAMES)} or "
                f"alpha[I] (agent I = 1..n), got {show_value(text)}",
                param,
                ctx,
            )
        if match:
            if int(match.group(1)) < 1:
                self.fail(f"agents are numbered 1..n, got {show_value(name)}", param, ctx)
            name = f"alpha[{int(match.group(1)) - 1}]"  # the library's index is 0-based
        parts = spec.split(":")
        if len(parts) not in (2, 3):
            self.fail(f"expected {name}=LO:HI[:POINTS], got {show_value(text)}", param, ctx)
        from ..files.toml import eval_angle

        try:
            lo, hi = eval_angle(parts[0]), eval_angle(parts[1])
        except ValueError as err:
            self.fail(f"LO and HI must be numbers or angles like -pi ({err})", param, ctx)
        points = 200
        if len(parts) == 3:
            try:
                points = int(parts[2])
            except ValueError:
                self.fail(f"POINTS must be an integer, got {show_value(parts[2])}", param, ctx)
        if lo == hi or points < 2:
            self.fail(f"{show_value(text)} is empty: it needs LO != HI and POINTS >= 2", param, ctx)
        return name, float(lo), float(hi), points


def _screen_name(name: str) -> str:
    match = _ALPHA_I.fullmatch(name)
    return f"alpha[{int(match.group(1)) + 1}]" if match else name


@command("continue")
@scenario_argument
@click.option(
    "--param",
    "span",
    type=_Range(),
    required=True,
    help="The parameter and its range, e.g. lam=0.1:0.9 (POINTS: points of each equilibrium "
    "branch, default 200).",
)
@click.option(
    "--m",
    "m",
    type=click.IntRange(min=0),
    default=None,
    help="Follow only the leftmost equilibrium with this m [default: every one that exists at LO].",
)
@click.option(
    "--periodic/--no-periodic",
    default=True,
    show_default=True,
    help="Start a periodic branch at every Hopf point found.",
)
@click.option(
    "--max-points",
    type=click.IntRange(min=1),
    default=100,
    show_default=True,
    help="Largest number of points of a periodic branch.",
)
@click.option(
    "--step",
    type=click.FloatRange(min=0.0, min_open=True),
    default=0.02,
    show_default=True,
    help="First pseudo-arclength step of a periodic branch.",
)
@click.option(
    "--out",
    "out_file",
    metavar="FILE",
    default=None,
    help="Write the bifurcation diagram to FILE (.png, .svg or .pdf).",
)
@json_option("Print the branches as JSON.")
@force_option
def continue_command(
    scenario: str,
    span: tuple[str, float, float, int],
    m: int | None,
    periodic: bool,
    max_points: int,
    step: float,
    out_file: str | None,
    as_json: bool,
    force: bool,
) -> None:
    """Continue SCENARIO's circling equilibria and periodic orbits along one parameter.

    Each leftmost-branch equilibrium (sigma all +1) that exists at LO is followed to HI in
    closed form, with its stability from the 3n - 1 eigenvalues in the frame rotating about
    the beacon; at every Hopf point found (a pair of eigenvalues crossing the imaginary axis)
    a branch of periodic orbits starts and is continued by pseudo-arclength, with its Floquet
    multipliers: folds, period doublings and torus bifurcations are located on it. Each
    branch ends with a status (the range's end, an equilibrium that ceases to exist, a
    Newton failure, a near collision). Needs A1-A3.
    """
    from ..files.scenario import load_scenario

    bad_out = figure_suffix_error("--out", out_file)
    if bad_out:
        raise Failure(bad_out)
    refuse_existing([out_file], force)
    name, lo, hi, points = span
    loaded = load_scenario(scenario)
    params = loaded.params
    agent = _ALPHA_I.fullmatch(name)
    if agent and int(agent.group(1)) >= params.n:
        raise Failure(f"--param {_screen_name(name)}: {scenario} has agents 1..{params.n} only")
    from ..theory.equilibria import leftmost_equilibria
    from ..theory.orbits import continue_equilibria, hopf_branch, with_parameter

    words = {"parameter": "--param", "stop": "--param", "points": "--param", "step": "--step"}
    words.update(dict.fromkeys(("lam", "mu", "mu_b", "alpha", "alpha_b"), "--param"))
    with reworded(words):
        start = with_parameter(params, name, lo)
        found = [eq for eq in leftmost_equilibria(start) if m is None or eq.m == m]
    if not found:
        which = f"with --m {m} " if m is not None else ""
        raise Failure(
            f"{scenario}: no leftmost-branch equilibrium {which}exists at "
            f"{_screen_name(name)} = {lo:.6g}"
        )
    branches = []
    with reworded(words):
        for eq in found:
            eb = continue_equilibria(start, eq, name, hi, points=points)
            branches.append(eb)
            if not periodic:
                continue
            for point in eb.bifurcations:
                if point.kind == "hopf":
                    far = lo if abs(lo - point.value) > abs(hi - point.value) else hi
                    branches.append(
                        hopf_branch(
                            start, point, stop=far, step=step, max_points=max_points,
                            bounds=(lo, hi),
                        )
                    )  # fmt: skip
    files: dict[str, str] = {}
    if out_file:
        from pathlib import Path

        from ..views.plots import save_figure
        from ..views.plots.bifurcation import plot_bifurcation_diagram

        with cannot_write(f"cannot write {show_value(out_file)}", BeaconPursuitError):
            ax = plot_bifurcation_diagram(branches)
            files["figure"] = str(save_figure(ax.figure, Path(out_file)))
    if as_json:
        echo_json(
            {
                "scenario": loaded.name,
                "source": loaded.source,
                "parameter": name,
                "range": [lo, hi],
                "branches": [b.to_dict() for b in branches],
                "files": files,
            },
            allow_nan=False,
        )
        return
    _print(branches, name, loaded.name)
    for kind, file in files.items():
        click.echo(f"wrote {kind}: {file}")


def _print(branches: list[Any], name: str, scenario: str) -> None:
    from rich.table import Table

    shown = _screen_name(name)
    table = Table(title=f"{scenario}: branches along {shown}")
    for col in ("kind", "name", f"{shown} from", "to", "points", "stable", "status"):
        table.add_column(col, justify="right" if col in ("points", "stable") else "left")
    for b in branches:
        span = (f"{b.values[0]:.6g}", f"{b.values[-1]:.6g}") if len(b) else ("-", "-")
        table.add_row(b.kind, b.name, *span, str(len(b)), str(int(b.stable.sum())), b.status)
    out = console()
    out.print(table)
    special = Table(title="bifurcation points")
    for col in ("branch", "kind", shown, "frequency", "transition"):
        special.add_column(col, justify="left" if col in ("kind", "transition") else "right")
    rows = 0
    for k, b in enumerate(branches, start=1):
        for p in b.bifurcations:
            special.add_row(str(k), p.kind, f"{p.value:.9g}", f"{p.frequency:.6g}",
                            p.transition or "-")  # fmt: skip
            rows += 1
    if rows:
        out.print(special)
    else:
        click.echo("no bifurcation point on these branches")
    for k, b in enumerate(branches, start=1):
        if b.status not in ("completed",):
            click.echo(f"branch {k} ended: {b.message.replace('`', '')}")
