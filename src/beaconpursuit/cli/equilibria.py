"""``beaconpursuit equilibria``: the circling equilibria of a scenario's parameters (Theorem 1)."""

from __future__ import annotations

from typing import Any

import click

from .common import command, console, echo_json, echo_rows
from .options import format_option, json_option, limit_option, quiet_option, scenario_argument

_COLUMNS = ("direction", "sigma", "m", "alpha*", "rho_b", "rho_i", "angular speed")
_COINCIDENT_COLUMN = "coincident agents"


def _rows(found: Any, include_coincident: bool) -> list[list[str]]:
    """The table's cells, one row per equilibrium (what the table and --format print)."""
    rows = []
    for eq in found.equilibria:
        lo, hi = float(min(eq.rho)), float(max(eq.rho))
        row = [
            "ccw" if eq.direction > 0 else "cw",
            "".join("+" if s > 0 else "-" for s in eq.sigma),
            str(eq.m),
            f"{eq.alpha_star:.6g}",
            f"{eq.rho_b:.9g}",
            f"{lo:.6g}" if hi - lo <= 1e-9 * hi else f"{lo:.6g}..{hi:.6g}",
            f"{eq.angular_speed:.6g}",
        ]
        if include_coincident:
            # agents numbered 1..n on screen, as in the paper (0-based in the JSON)
            row.append(" ".join(f"{i + 1}={j + 1}" for i, j in eq.coincident_pairs()) or "-")
        rows.append(row)
    return rows


def _columns(include_coincident: bool) -> list[str]:
    return [*_COLUMNS, _COINCIDENT_COLUMN] if include_coincident else list(_COLUMNS)


def _print_equilibria(title: str, found: Any, include_coincident: bool, quiet: bool) -> None:
    from rich.table import Table

    out = console()
    if found.equilibria:
        table = Table(title=title)
        for name in _columns(include_coincident):
            table.add_column(name, justify="right")
        for row in _rows(found, include_coincident):
            table.add_row(*row)
        out.print(table)
    for family in found.families:
        out.print(f"continuum (2M = n): {family.to_dict()}", soft_wrap=True)
    if not found.equilibria and not found.families:
        out.print(no_equilibrium_line(found), soft_wrap=True)
    else:
        if found.too_close and not quiet:
            out.print(left_out_line(found), soft_wrap=True)
        if not found.complete:
            why = found.reason or "stopped after the --limit given"
            out.print(f"incomplete: {why}", soft_wrap=True)


_LIST_THEM = "; set integrator.collision_distance = 0 to list them"


def left_out_line(found: Any) -> str:
    """The line that says how many equilibria were left out as too close, and why."""
    return f"{found.left_out}{_LIST_THEM}" if found.too_close else ""


def no_equilibrium_line(found: Any) -> str:
    """The line that says why there is no equilibrium to list."""
    return f"no circling equilibrium: {found.reason}{_LIST_THEM if found.too_close else ''}"


def scenario_min_distance(loaded: Any) -> float:
    """The scenario's collision distance: equilibria closer than it are left out."""
    from ..theory.equilibria import DEFAULT_MIN_DISTANCE

    return float(loaded.integrator.get("collision_distance", DEFAULT_MIN_DISTANCE))


def coincident_line(found: Any) -> str:
    """The line that says how many equilibria were left out for coincident agents ("" if none)."""
    count = sum(r.code == "coincident" for r in found.rejected)
    if not count:
        return ""
    return (
        f"left out {count} equilibri{'um' if count == 1 else 'a'} of Theorem 1 in which two "
        "non-neighbouring agents share a point (a collision); --include-coincident lists them"
    )


def _machine_rows(found: Any) -> list[list[Any]]:
    """The rows of --format csv/tsv: the table's columns at full precision."""
    rows = []
    for eq in found.equilibria:
        pairs = " ".join(f"{i + 1}={j + 1}" for i, j in eq.coincident_pairs())
        rows.append(
            [
                "ccw" if eq.direction > 0 else "cw",
                "".join("+" if s > 0 else "-" for s in eq.sigma),
                eq.m,
                repr(float(eq.alpha_star)),
                repr(float(eq.rho_b)),
                repr(float(min(eq.rho))),
                repr(float(max(eq.rho))),
                repr(float(eq.angular_speed)),
                pairs,
            ]
        )
    return rows


_MACHINE_COLUMNS = (
    "direction",
    "sigma",
    "m",
    "alpha_star",
    "rho_b",
    "rho_min",
    "rho_max",
    "angular_speed",
    "coincident",
)


@command("equilibria")
@scenario_argument
@json_option("Print a JSON list on stdout.")
@click.option(
    "--branch",
    type=click.Choice(["leftmost", "all"]),
    default="leftmost",
    show_default=True,
    help="leftmost: sigma all +1 (Remark 3, any n); all: every sigma (2^n, lazily).",
)
@limit_option
@click.option(
    "--include-coincident",
    is_flag=True,
    help="Also list the equilibria in which two non-neighbouring agents share a point (a "
    'collision in the plane), with those agents in a column (in JSON: "coincident", pairs of '
    "0-based agent indices).",
)
@format_option
@quiet_option
def equilibria_command(
    scenario: str,
    as_json: bool,
    branch: str,
    limit: int | None,
    include_coincident: bool,
    table_format: str,
    quiet: bool,
) -> None:
    """List the circling equilibria of SCENARIO's parameters (Theorem 1).

    Each row: direction (ccw: kappa_ib = +pi/2, cw: -pi/2), sign pattern sigma, integer m,
    alpha*, the orbit radius rho_b, the inter-agent distances rho_i and the angular speed.
    Needs assumptions A1-A3 (common speed, mu_i = mu_i^b, common alpha_0). An equilibrium
    whose rho_b or rho_i is below the scenario's [integrator] collision_distance (default
    0.001) is left out, and one line says how many were and why (on stderr with --json).
    An equilibrium in which two non-neighbouring agents share a point is left out too (one
    line on stderr counts them), unless --include-coincident is given.
    """
    from ..files.scenario import load_scenario
    from ..theory.equilibria import find_equilibria

    loaded = load_scenario(scenario)
    found = find_equilibria(
        loaded.params,
        branch=branch,
        limit=limit,
        allow_coincident=include_coincident,
        min_distance=scenario_min_distance(loaded),
    )
    left_out = "" if quiet else coincident_line(found)
    if left_out:
        click.echo(f"note: {left_out}", err=True)
    if as_json:
        echo_json(
            [
                {**eq.to_dict(), "coincident": [list(pair) for pair in eq.coincident_pairs()]}
                for eq in found.equilibria
            ]
        )
        if found.too_close and not quiet:
            click.echo(f"note: {left_out_line(found)}", err=True)
    elif table_format != "table":
        columns = list(_MACHINE_COLUMNS if include_coincident else _MACHINE_COLUMNS[:-1])
        rows = [row[: len(columns)] for row in _machine_rows(found)]
        echo_rows(columns, rows, table_format)
        if found.too_close and not quiet:
            click.echo(f"note: {left_out_line(found)}", err=True)
    else:
        title = f"{loaded.name}: circling equilibria ({branch} branch)"
        _print_equilibria(title, found, include_coincident, quiet)
