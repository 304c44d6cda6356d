"""``beaconpursuit equilibria``: the circling equilibria of a scenario's parameters (Theorem 1)."""

from __future__ import annotations

from typing import Any

import click

from .common import command, console, echo_json
from .options import json_option, limit_option, scenario_argument


def _print_equilibria(title: str, found: Any) -> None:
    from rich.table import Table

    out = console()
    if found.equilibria:
        table = Table(title=title)
        for name in ("direction", "sigma", "m", "alpha*", "rho_b", "rho_i", "angular speed"):
            table.add_column(name, justify="right")
        for eq in found.equilibria:
            lo, hi = float(min(eq.rho)), float(max(eq.rho))
            table.add_row(
                "ccw" if eq.direction > 0 else "cw",
                "".join("+" if s > 0 else "-" for s in eq.sigma),
                str(eq.m),
                f"{eq.alpha_star:.6g}",
                f"{eq.rho_b:.9g}",
                f"{lo:.6g}" if hi - lo <= 1e-9 * hi else f"{lo:.6g}..{hi:.6g}",
                f"{eq.angular_speed:.6g}",
            )
        out.print(table)
    for family in found.families:
        out.print(f"continuum (2M = n): {family.to_dict()}", soft_wrap=True)
    if not found.equilibria and not found.families:
        out.print(no_equilibrium_line(found), soft_wrap=True)
    else:
        if found.too_close:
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
def equilibria_command(scenario: str, as_json: bool, branch: str, limit: int | None) -> None:
    """List the circling equilibria of SCENARIO's parameters (Theorem 1).

    Each row: direction (ccw: kappa_ib = +pi/2, cw: -pi/2), sign pattern sigma, integer m,
    alpha*, the orbit radius rho_b, the inter-agent distances rho_i and the angular speed.
    Needs assumptions A1-A3 (common speed, mu_i = mu_i^b, common alpha_0). An equilibrium
    whose rho_b or rho_i is below the scenario's [integrator] collision_distance (default
    0.001) is left out, and one line says how many were and why (on stderr with --json).
    """
    from ..files.scenario import load_scenario
    from ..theory.equilibria import find_equilibria

    loaded = load_scenario(scenario)
    found = find_equilibria(
        loaded.params, branch=branch, limit=limit, min_distance=scenario_min_distance(loaded)
    )
    if as_json:
        echo_json(found.to_dicts())
        if found.too_close:
            click.echo(f"note: {left_out_line(found)}", err=True)
    else:
        _print_equilibria(f"{loaded.name}: circling equilibria ({branch} branch)", found)
