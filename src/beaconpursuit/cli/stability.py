"""Local stability (`sec:Local_Stability`): ``beaconpursuit stability`` and ``stability-path``."""

from __future__ import annotations

from typing import Any

import click

from ..errors import BeaconPursuitError, show_value
from .common import (
    Failure,
    cannot_write,
    command,
    console,
    dict_rows,
    echo_json,
    figure_suffix_error,
    one_output,
    refuse_existing,
    reworded,
)
from .options import (
    Axis,
    force_option,
    format_option,
    json_option,
    limit_option,
    quiet_option,
    scenario_argument,
)

# The parameters a path may follow (theory.stability.PATH_PARAMETERS; spelled out here so that
# --help imports nothing heavy, and held equal by a test).
_PATH_AXES = ("lam", "alpha", "alpha0", "mu")
# the columns of --format csv/tsv
_CSV_COLUMNS = ("direction", "sigma", "m", "rho_b", "verdict", "spectral_abscissa", "mode")
_CSV_COLUMNS += ("frequency",)
_CSV_COLUMNS += ("method",)
_VERDICT_STYLE = {"stable": "green", "unstable": "bold red", "marginal": "yellow"}


def _verdict_text(verdict: str) -> str:
    style = _VERDICT_STYLE.get(verdict)
    return f"[{style}]{verdict}[/]" if style else verdict


@command("stability")
@scenario_argument
@json_option("Print the reports as JSON on stdout.")
@click.option(
    "--branch",
    type=click.Choice(["leftmost", "all"]),
    default="leftmost",
    show_default=True,
    help="leftmost: sigma all +1, both directions; all: every branch (2^n, lazily).",
)
@limit_option
@click.option(
    "--method",
    type=click.Choice(["auto", "closed_form", "minimal", "tangent"]),
    default="auto",
    show_default=True,
    help="auto: the closed form under A1-A4 on the leftmost branch, else minimal coordinates.",
)
@format_option
@quiet_option
def stability_command(
    scenario: str,
    as_json: bool,
    branch: str,
    limit: int | None,
    method: str,
    table_format: str,
    quiet: bool,
) -> None:
    """Local stability of every circling equilibrium of SCENARIO's parameters.

    For each equilibrium (Theorem 1; needs A1-A3) its verdict from the 3n - 1 shape-space
    eigenvalues (Section 5, the constraint eigenvalues removed): the spectral
    abscissa (their largest real part, < 0 is stable), the mode k of that eigenvalue (closed form
    only), its frequency |Im| (the Hopf frequency where stability changes) and the method:
    the closed form of Theorem 2 (A1-A4, leftmost branch), or finite
    differences of the full dynamics in minimal coordinates (any alpha_i, any branch).
    Equilibria closer than the scenario's [integrator] collision_distance are left out, as in
    ``equilibria``.
    """
    from ..files.scenario import load_scenario
    from ..theory.equilibria import find_equilibria
    from ..theory.stability import stability_report
    from .equilibria import left_out_line, no_equilibrium_line, scenario_min_distance

    one_output(as_json, table_format)
    with reworded({"method": "--method"}):
        loaded = load_scenario(scenario)
        found = find_equilibria(
            loaded.params, branch=branch, limit=limit, min_distance=scenario_min_distance(loaded)
        )
        reports = [stability_report(loaded.params, eq, method=method) for eq in found]
    if as_json:
        rows = []
        for eq, report in zip(found, reports, strict=True):
            row = {"label": eq.label, **report.to_dict()}
            del row["params"]
            rows.append(row)
        document = {
            "scenario": loaded.name,
            "source": loaded.source,
            "params": loaded.params.to_dict(),
            "branch": branch,
            "complete": found.complete,
            "reason": found.reason,
            "min_distance": found.min_distance,
            "left_out": found.left_out,
            "equilibria": rows,
        }
        echo_json(document)
        return
    if table_format != "table":
        rows = [
            {
                "direction": "ccw" if eq.direction > 0 else "cw",
                "sigma": "".join("+" if s > 0 else "-" for s in eq.sigma),
                "m": eq.m,
                "rho_b": float(eq.rho_b),
                "verdict": r.verdict,
                "spectral_abscissa": float(r.spectral_abscissa),
                "mode": r.leading_mode,
                "frequency": float(r.frequency),
                "method": r.method,
            }
            for eq, r in zip(found, reports, strict=True)
        ]
        dict_rows(_CSV_COLUMNS, rows, table_format)
        return
    from rich.table import Table

    out = console()
    if reports:
        where = "leftmost branch" if branch == "leftmost" else "all branches"
        table = Table(title=f"{loaded.name}: local stability ({where})")
        columns = [
            "direction",
            "sigma",
            "m",
            "rho_b",
            "verdict",
            "spectral abscissa",
            "mode k",
            "frequency",
            "method",
        ]
        if branch == "leftmost":
            columns.remove("sigma")
        for name in columns:
            table.add_column(name, justify="left" if name in ("verdict", "method") else "right")
        for eq, r in zip(found, reports, strict=True):
            cells = {
                "direction": "ccw" if eq.direction > 0 else "cw",
                "sigma": "".join("+" if s > 0 else "-" for s in eq.sigma),
                "m": str(eq.m),
                "rho_b": f"{eq.rho_b:.9g}",
                "verdict": _verdict_text(r.verdict),
                "spectral abscissa": f"{r.spectral_abscissa:.6g}",
                "mode k": "-" if r.leading_mode is None else str(r.leading_mode),
                "frequency": f"{r.frequency:.6g}",
                "method": r.method,
            }
            table.add_row(*(cells[c] for c in columns))
        out.print(table)
        counts = {v: sum(r.verdict == v for r in reports) for v in ("stable", "unstable")}
        counts["marginal"] = len(reports) - counts["stable"] - counts["unstable"]
        out.print(
            f"{len(reports)} equilibria: {counts['stable']} stable, {counts['unstable']} "
            f"unstable, {counts['marginal']} marginal. spectral abscissa = largest real part "
            f"of the {3 * loaded.params.n - 1} shape-space eigenvalues; frequency = |Im| of that "
            "eigenvalue",
            soft_wrap=True,
        )
    for family in found.families:
        out.print(f"continuum (2M = n), not analysed: {family.to_dict()}", soft_wrap=True)
    if not reports and not found.families:
        out.print(no_equilibrium_line(found), soft_wrap=True)
    elif found.too_close and not quiet:
        out.print(left_out_line(found), soft_wrap=True)
    if (reports or found.families) and not found.complete:
        out.print(
            f"incomplete: stopped after --limit {limit} equilibria {found.reason}".rstrip(),
            soft_wrap=True,
        )


def _assumption_failures(params: Any) -> list[str]:
    return [
        name
        for name, holds in (
            ("A1 (common speed)", params.satisfies_a1()),
            ("A2 (mu_i = mu_i^b = mu)", params.satisfies_a2()),
            ("A3 (common alpha_0)", params.satisfies_a3()),
            ("A4 (common alpha)", params.satisfies_a4()),
        )
        if not holds
    ]


@command("stability-path")
@scenario_argument
@click.option(
    "--vary",
    type=Axis(_PATH_AXES),
    required=True,
    help=f"The path, e.g. lam=0.05:0.95:200; NAME one of {', '.join(_PATH_AXES)}.",
)
@click.option(
    "--m",
    "m",
    type=int,
    default=None,
    help="Leftmost-branch equilibrium to follow [default: the smallest m with a "
    "counter-clockwise equilibrium at SCENARIO's values].",
)
@click.option(
    "--out",
    "out_file",
    metavar="FILE",
    default=None,
    help="Write the spectral-abscissa plot to FILE (.png, .svg or .pdf).",
)
@json_option("Print the path as JSON.")
@format_option
@force_option
def stability_path_command(
    scenario: str,
    vary: tuple[str, Any],
    m: int | None,
    out_file: str | None,
    as_json: bool,
    table_format: str,
    force: bool,
) -> None:
    """Follow a leftmost equilibrium of SCENARIO along one parameter; where does stability change?

    SCENARIO's parameters (A1-A4: common speed, gain, alpha_0 and alpha) with the parameter of
    --vary running over its range. Prints each change of stability (the refined value, the
    mode k whose eigenvalue crosses, "hopf" for a complex pair or "real", the crossing
    frequency) and where the equilibrium appears or disappears (rho_b -> infinity). Without
    --m it follows the smallest m with a counter-clockwise equilibrium at SCENARIO's own
    values; give --m to follow another one (m mod 2n in n+1..2n-1 is clockwise), or when
    there is none there.
    """
    from ..files.scenario import load_scenario

    bad_out = figure_suffix_error("--out", out_file)
    if bad_out:
        raise Failure(bad_out)
    one_output(as_json, table_format)
    refuse_existing([out_file], force)
    loaded = load_scenario(scenario)
    params = loaded.params
    failed = _assumption_failures(params)
    if failed:
        raise Failure(
            f"{scenario}: stability-path needs A1-A4 (the closed forms); fails "
            f"{', '.join(failed)}; 'beaconpursuit stability' handles any alpha_i"
        )
    n = params.n
    from ..theory.equilibria import find_equilibria

    if m is None:
        found = find_equilibria(params)
        ccw = sorted(eq.m for eq in found if eq.direction > 0)
        if not ccw:
            cw = [eq.m for eq in found]
            has = f"only clockwise ones, m = {cw}" if cw else "no circling equilibrium at all"
            raise Failure(
                f"--m is needed: {scenario} has no counter-clockwise leftmost-branch "
                f"equilibrium at its own values ({has})"
            )
        m = ccw[0]
    elif m % (2 * n) in (0, n):
        raise Failure(f"--m {m} gives sin(m pi / n) = 0 for n = {n}: no circling equilibrium")
    from ..theory.stability import VERDICTS, stability_along_path

    name, values = vary
    with reworded({"m": "--m", "values": "--vary"}):
        path = stability_along_path(params, name, values, m=m)
    files: dict[str, str] = {}
    if out_file:
        from pathlib import Path

        from ..views.plots import plot_stability_path, save_figure

        with cannot_write(f"cannot write {show_value(out_file)}", BeaconPursuitError):
            files["figure"] = str(save_figure(plot_stability_path(path).figure, Path(out_file)))
    if as_json:
        document = {"scenario": loaded.name, "source": loaded.source, **path.to_dict()}
        document["files"] = files
        echo_json(document)
        return
    if table_format != "table":  # the changes of stability, one row each
        rows = [
            {
                name: float(c.value),
                "transition": c.transition,
                "mode": c.mode,
                "kind": c.kind,
                "frequency": float(c.frequency),
            }
            for c in path.changes
        ]
        dict_rows((name, "transition", "mode", "kind", "frequency"), rows, table_format)
        return
    direction = "ccw" if m % (2 * n) < n else "cw"
    click.echo(
        f"{loaded.name}: leftmost equilibrium m = {m} ({direction}), n = {n}, along {name} "
        f"from {values[0]:.6g} to {values[-1]:.6g} ({values.size} points)"
    )
    counts = {VERDICTS[c]: int((path.verdict == c).sum()) for c in VERDICTS}
    click.echo(
        f"exists at {int(path.exists.sum())} of {values.size} points: {counts['stable']} "
        f"stable, {counts['unstable']} unstable, {counts['marginal']} marginal"
    )
    if path.changes:
        from rich.table import Table

        table = Table(title=f"changes of stability along {name}")
        for col in (name, "transition", "mode k", "kind", "frequency"):
            table.add_column(col, justify="left" if col in ("transition", "kind") else "right")
        for c in path.changes:
            table.add_row(f"{c.value:.9g}", c.transition, str(c.mode), c.kind, f"{c.frequency:.6g}")
        console().print(table)
    else:
        click.echo("no change of stability along the path")
    for b in path.existence_boundaries:
        click.echo(f"existence boundary: {name} = {b:.9g} (rho_b -> infinity)")
    for kind, file in files.items():
        click.echo(f"wrote {kind}: {file}")
