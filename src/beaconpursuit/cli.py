"""The ``beaconpursuit`` command line.

Subcommands live in the registry :data:`COMMANDS` (name -> :class:`click.Command`), which the
group :func:`cli` is built from; add a command by defining it and registering it with
:func:`command`. This is the only module that parses arguments, prints for the user or exits.

Bad input of any kind (a missing file, malformed TOML, an unknown key, a value that breaks a
rule, a usage error) gives one line ``error: ...`` on stderr and exit status 2, never a
traceback. Nothing heavy (numpy, numba, scipy, matplotlib, xarray, rich) is imported at module
level, so ``beaconpursuit --help`` stays fast: each command imports what it needs.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import click

from . import __version__

if TYPE_CHECKING:  # pragma: no cover
    from pathlib import Path

    from .files.scenario import Scenario
    from .simulation.trajectory import Trajectory

__all__ = ["COMMANDS", "EXIT_BAD_INPUT", "EXIT_OK", "EXIT_STOPPED", "cli", "command", "main"]

EXIT_OK = 0
"""The command did what was asked (for ``run``: the run reached t_end)."""
EXIT_STOPPED = 1
"""``run``: the run stopped early (collision or solver failure); its results were written."""
EXIT_BAD_INPUT = 2
"""Bad input: missing file, malformed TOML, unknown key, bad value, usage error."""

COMMANDS: dict[str, click.Command] = {}
"""The subcommands of ``beaconpursuit``: name -> click command."""

_CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}


def command(name: str) -> Callable[[click.Command], click.Command]:
    """Register a click command as the subcommand ``name`` (a decorator)."""

    def register(cmd: click.Command) -> click.Command:
        if name in COMMANDS:
            raise ValueError(f"a subcommand named {name!r} is already registered")
        COMMANDS[name] = cmd
        return cmd

    return register


def _error_line(message: str) -> None:
    click.echo(f"error: {' '.join(str(message).split())}", err=True)


def _fail(ctx: click.Context, error: BaseException) -> None:
    _error_line(str(error))
    ctx.exit(EXIT_BAD_INPUT)


class _Group(click.Group):
    """A group whose usage errors are one ``error:`` line on stderr, like every other error."""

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
        except click.ClickException as err:
            message = err.format_message()
            ctx = getattr(err, "ctx", None)
            if isinstance(err, click.UsageError) and ctx is not None:
                message = f"{message} (see '{ctx.command_path} --help')"
            _error_line(message)
            code = err.exit_code
        except click.Abort:
            _error_line("aborted")
            code = EXIT_STOPPED
        else:
            code = result if isinstance(result, int) else EXIT_OK
        if standalone_mode:
            sys.exit(code)
        return code


# -- beaconpursuit run ---------------------------------------------------------------------------


def _write_netcdf(traj: Trajectory, path: Path) -> None:
    from .files.store import write_netcdf

    write_netcdf(traj, path)


def _write_csv(traj: Trajectory, path: Path) -> None:
    from .files.store import write_csv

    write_csv(traj, path)


def _write_figure(traj: Trajectory, path: Path) -> None:
    from .views.plot import plot_run, save_figure

    save_figure(plot_run(traj), path)


# [output] switch -> (file suffix, writer); the order is the order of writing and reporting.
_WRITERS: Mapping[str, tuple[str, Callable[[Trajectory, Path], None]]] = {
    "netcdf": (".nc", _write_netcdf),
    "csv": (".csv", _write_csv),
    "png": (".png", _write_figure),
    "svg": (".svg", _write_figure),
}


def _finite_or_none(value: float) -> float | None:
    import math

    return float(value) if math.isfinite(value) else None


def _summary(scenario: Scenario, traj: Trajectory, files: Mapping[str, str]) -> dict[str, Any]:
    """The run's outcome as plain Python: what the table shows and ``--json`` prints."""
    distances = traj.beacon_distances()[-1]
    rho = traj.shape_variables()[-1, :, 0]
    radii = traj.orbit_radii()[-1]
    return {
        "scenario": scenario.name,
        "source": scenario.source,
        "status": traj.status,
        "message": traj.message,
        "t_final": traj.t_final,
        "t_span": list(scenario.t_span),
        "n": traj.n,
        "seed": scenario.seed,
        "frames": int(traj.times.size),
        "agents": [
            {
                "agent": i,
                "beacon_distance": float(distances[i]),
                "rho": float(rho[i]),
                "orbit_radius": _finite_or_none(radii[i]),
            }
            for i in range(traj.n)
        ],
        "beacon_distance": {
            "min": float(distances.min()),
            "max": float(distances.max()),
            "spread": float(distances.max() - distances.min()),
        },
        "collision": traj.collision.to_dict() if traj.collision else None,
        "equilibrium": _theorem1_prediction(traj),
        "files": dict(files),
    }


def _theorem1_prediction(traj: Trajectory) -> dict[str, Any] | None:
    """Theorem 1 beside the simulation: the circling equilibrium nearest the final state.

    ``None`` when Theorem 1 does not apply (A1-A3 fail) or the run did not end normally.
    """
    if not (traj.success and traj.params.satisfies_a1_a3()):
        return None
    from .theory.equilibria import identify_equilibrium

    match = identify_equilibrium(traj.final_state, traj.params)
    eq = match.equilibrium
    distances = traj.beacon_distances()[-1]
    return {
        "reached": bool(match.matched),
        "label": eq.label if eq is not None else None,
        "predicted": eq.to_dict() if eq is not None else None,
        "simulated_rho_b": float(distances.mean()),
        "shape_distance": _finite_or_none(match.distance),
        "reason": match.reason,
    }


def _print_summary(summary: Mapping[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(highlight=False)
    table = Table(title=f"{summary['scenario']}: final state at t = {summary['t_final']:g}")
    table.add_column("agent", justify="right")
    table.add_column("beacon distance rho_ib", justify="right")
    table.add_column("rho_i (to agent i+1)", justify="right")
    table.add_column("orbit radius 1/|u_i|", justify="right")
    for row in summary["agents"]:
        radius = row["orbit_radius"]
        table.add_row(
            str(row["agent"]),
            f"{row['beacon_distance']:.9g}",
            f"{row['rho']:.9g}",
            "inf" if radius is None else f"{radius:.9g}",
        )
    console.print(table)
    spread = summary["beacon_distance"]["spread"]
    console.print(f"beacon distances: spread max - min = {spread:.3g}", soft_wrap=True)
    style = "green" if summary["status"] == "success" else "bold red"
    console.print(
        f"status: [{style}]{summary['status']}[/] at t = {summary['t_final']:g}: "
        f"{summary['message']}",
        soft_wrap=True,
    )
    eq = summary.get("equilibrium")
    if eq is not None:
        if eq["reached"]:
            pred = eq["predicted"]
            console.print(
                f"Theorem 1: reached the circling equilibrium {eq['label']}: predicted "
                f"rho_b = {pred['rho_b']:.9g}, simulated {eq['simulated_rho_b']:.9g} "
                f"(shape distance {eq['shape_distance']:.2g})",
                soft_wrap=True,
            )
        else:
            console.print(
                f"Theorem 1: no circling equilibrium reached: {eq['reason']}", soft_wrap=True
            )
    for kind, path in summary["files"].items():
        console.print(f"wrote {kind}: {path}", soft_wrap=True)


@command("run")
@click.command(context_settings=_CONTEXT)
@click.argument("scenario", metavar="SCENARIO")
@click.option(
    "--out",
    "out_dir",
    metavar="DIR",
    default=None,
    help="Folder for the result files [default: output.dir of the scenario, else ./out/NAME].",
)
@click.option(
    "--json",
    "as_json",
    is_flag=True,
    help="Print the summary as JSON on stdout (and nothing else on stdout).",
)
@click.pass_context
def run_command(ctx: click.Context, scenario: str, out_dir: str | None, as_json: bool) -> None:
    """Simulate the TOML scenario file SCENARIO and write its results.

    Prints a table of the final state (each agent's distance to the beacon, its distance
    rho_i to the agent it pursues, its orbit radius 1/|u_i|) and a status line, and writes
    the NetCDF file NAME.nc and the figure NAME.png (as set in [output]) into the output
    folder. See docs/scenario.md for the file format.

    \b
    Exit status:
      0  the run reached t_end
      1  the run stopped early (a collision, or a solver failure); the table, the JSON and
         the files still report it, with status "collision" or "failed"
      2  bad input: missing or unreadable file, malformed TOML, unknown key, bad value,
         coincident agents in an explicit start; one line "error: ..." on stderr
    """
    from .errors import BeaconPursuitError
    from .files.scenario import load_scenario, scenario_error

    try:
        loaded = load_scenario(scenario)
    except BeaconPursuitError as err:
        _fail(ctx, err)
        return
    from pathlib import Path

    from .simulation.simulate import simulate

    try:
        traj = simulate(**loaded.simulate_arguments())
    except BeaconPursuitError as err:
        _fail(ctx, scenario_error(err, "integrator"))
        return
    folder = Path(out_dir or loaded.output["dir"] or Path("out") / loaded.name)
    files: dict[str, str] = {}
    try:
        for switch, (suffix, write) in _WRITERS.items():
            if loaded.output[switch]:
                path = folder / f"{loaded.output['name']}{suffix}"
                write(traj, path)
                files[switch] = str(path)
    except OSError as err:
        _fail(ctx, f"cannot write results to {str(folder)!r}: {err.strerror or err}")
        return
    summary = _summary(loaded, traj, files)
    if as_json:
        import json

        click.echo(json.dumps(summary, indent=2))
    else:
        _print_summary(summary)
    ctx.exit(EXIT_OK if traj.success else EXIT_STOPPED)


# -- beaconpursuit equilibria ------------------------------------------------------------------


def _print_equilibria(title: str, found: Any) -> None:
    from rich.console import Console
    from rich.table import Table

    # Off a terminal rich assumes 80 columns and would fold the numbers; give it room.
    console = Console(highlight=False, width=None if sys.stdout.isatty() else 120)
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
        console.print(table)
    for family in found.families:
        console.print(f"continuum (2M = n): {family.to_dict()}", soft_wrap=True)
    if not found.equilibria and not found.families:
        console.print(f"no circling equilibrium: {found.reason}", soft_wrap=True)
    elif not found.complete:
        console.print(f"incomplete: {found.reason}", soft_wrap=True)


@command("equilibria")
@click.command(context_settings=_CONTEXT)
@click.argument("scenario", metavar="SCENARIO")
@click.option("--json", "as_json", is_flag=True, help="Print a JSON list on stdout.")
@click.option(
    "--branch",
    type=click.Choice(["leftmost", "all"]),
    default="leftmost",
    show_default=True,
    help="leftmost: sigma all +1 (Remark leftbranch, any n); all: every sigma (2^n, lazily).",
)
@click.option(
    "--limit",
    type=click.IntRange(min=1),
    default=None,
    help="Stop after this many equilibria (needed with --branch all for n > 20).",
)
@click.pass_context
def equilibria_command(
    ctx: click.Context, scenario: str, as_json: bool, branch: str, limit: int | None
) -> None:
    """List the circling equilibria of SCENARIO's parameters (Theorem 1).

    Each row: direction (ccw: kappa_ib = +pi/2, cw: -pi/2), sign pattern sigma, integer m,
    alpha*, the orbit radius rho_b, the inter-agent distances rho_i and the angular speed.
    Needs assumptions A1-A3 (common speed, mu_i = mu_i^b, common alpha_0).
    """
    from .errors import BeaconPursuitError
    from .files.scenario import load_scenario
    from .theory.equilibria import find_equilibria

    try:
        loaded = load_scenario(scenario)
        found = find_equilibria(loaded.params, branch=branch, limit=limit)
    except BeaconPursuitError as err:
        _fail(ctx, err)
        return
    if as_json:
        import json

        click.echo(json.dumps(found.to_dicts(), indent=2))
    else:
        _print_equilibria(f"{loaded.name}: circling equilibria ({branch} branch)", found)


# -- pure-shape manifolds: beaconpursuit portrait / manifold -------------------------------------


class _Angle(click.ParamType):
    """An angle in radians: a number or an expression in pi such as ``7pi/12``."""

    name = "ANGLE"

    def convert(self, value: Any, param: Any, ctx: Any) -> float:
        if isinstance(value, float):
            return value
        from .files._toml_values import eval_angle

        try:
            return eval_angle(str(value))
        except ValueError as err:
            self.fail(f"{value!r} is not an angle ({err})", param, ctx)


def _parse_pair(text: str, what: str) -> tuple[float, float]:
    from .files._toml_values import eval_angle

    parts = text.split(",")
    if len(parts) != 2:
        raise click.BadParameter(f"{what} must be two values 'A,B', got {text!r}")
    try:
        return eval_angle(parts[0]), eval_angle(parts[1])
    except ValueError as err:
        raise click.BadParameter(f"{what}: {err}") from None


@command("portrait")
@click.command(context_settings=_CONTEXT)
@click.option("--n", "n", type=click.IntRange(min=2), required=True, help="Number of agents.")
@click.option("--k", "k", type=int, required=True, help="The manifold M_k, 1 <= k <= n-1.")
@click.option("--mu", type=float, default=2.0, show_default=True, help="Gain mu (A2).")
@click.option("--lam", type=float, default=0.5, show_default=True, help="lambda in (0, 1).")
@click.option("--alpha0", type=_Angle(), required=True, help="Beacon offset, e.g. 11pi/12.")
@click.option("--alpha", type=_Angle(), required=True, help="Neighbour offset, e.g. 7pi/12.")
@click.option(
    "--start",
    "starts",
    multiple=True,
    metavar="KAPPA1,RHO1",
    help="Start of a trajectory to draw (repeatable), e.g. --start 3.14,0.5.",
)
@click.option("--kappa-range", metavar="LO,HI", default=None, help="kappa_1 window [radians].")
@click.option("--rho-range", metavar="LO,HI", default=None, help="rho_1 window.")
@click.option(
    "--out",
    "out_file",
    metavar="FILE",
    default="portrait.png",
    show_default=True,
    help="Figure file (.png, .svg or .pdf).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the portrait's summary as JSON.")
@click.pass_context
def portrait_command(
    ctx: click.Context,
    n: int,
    k: int,
    mu: float,
    lam: float,
    alpha0: float,
    alpha: float,
    starts: tuple[str, ...],
    kappa_range: str | None,
    rho_range: str | None,
    out_file: str,
    as_json: bool,
) -> None:
    """Draw the (kappa_1, rho_1) phase portrait of the reduced flow on M_k (Figure 5).

    Streamlines, nullclines, equilibria with their type, the region Delta, the asymptote of
    kappa_1 and trajectories from the given starts. Example (Figure 5):

    \b
      beaconpursuit portrait --n 3 --k 2 --mu 2 --lam 0.5 --alpha0 11pi/12 --alpha 7pi/12
    """
    from .errors import BeaconPursuitError
    from .params import PursuitParams
    from .theory.pure_shape import phase_portrait

    try:
        params = PursuitParams.from_common(n, lam=lam, mu=mu, alpha0=alpha0, alpha=alpha)
        kwargs: dict[str, Any] = {}
        if kappa_range:
            kwargs["kappa1_range"] = _parse_pair(kappa_range, "--kappa-range")
        if rho_range:
            kwargs["rho1_range"] = _parse_pair(rho_range, "--rho-range")
        start_points = [_parse_pair(s, "--start") for s in starts]
        portrait = phase_portrait(params, k, starts=start_points, **kwargs)
    except (BeaconPursuitError, click.BadParameter) as err:
        _fail(ctx, err.format_message() if isinstance(err, click.BadParameter) else err)
        return
    from pathlib import Path

    from .views.plot import plot_phase_portrait, save_figure

    try:
        path = save_figure(plot_phase_portrait(portrait).figure, Path(out_file))
    except (OSError, BeaconPursuitError) as err:
        _fail(ctx, f"cannot write {out_file!r}: {err}")
        return
    summary = {
        "k": k,
        "params": params.to_dict(),
        "equilibria": [eq.to_dict() for eq in portrait.equilibria],
        "delta": portrait.delta.to_dict(),
        "asymptote_kappa1": _finite_or_none(portrait.asymptote_kappa1),
        "trajectories": [
            {
                "start": [float(t.kappa1[0]), float(t.rho1[0])],
                "outcome": t.outcome,
                "message": t.message,
            }
            for t in portrait.trajectories
        ],
        "file": str(path),
    }
    if as_json:
        import json

        click.echo(json.dumps(summary, indent=2, default=float))
        return
    for eq in portrait.equilibria:
        click.echo(f"equilibrium kappa_1 = {eq.kappa1:.6g}, rho_1 = {eq.rho1:.6g}: {eq.kind}")
    if not portrait.equilibria:
        click.echo("no equilibrium on M_k (no circling orbit for these parameters)")
    invariant = "positively invariant" if portrait.delta.positively_invariant else "not invariant"
    click.echo(
        f"Delta = ({portrait.delta.kappa1_low:.6g}, {portrait.delta.kappa1_high:.6g}) "
        f"x (0, inf): {invariant}"
    )
    click.echo(f"asymptote kappa_1 = {portrait.asymptote_kappa1:.6g}")
    for row in summary["trajectories"]:
        click.echo(f"trajectory from {tuple(round(v, 6) for v in row['start'])}: {row['outcome']}")
    click.echo(f"wrote {path}")


@command("manifold")
@click.command(context_settings=_CONTEXT)
@click.argument("scenario", metavar="SCENARIO")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
@click.pass_context
def manifold_command(ctx: click.Context, scenario: str, as_json: bool) -> None:
    """Is SCENARIO's initial state on a pure-shape manifold M_k, and what happens on it?

    Reports the nearest M_k and the distance to every M_k, and what the reduced flow
    (`eqn:dynamics_on_manifold`) predicts from the state: circling at rho_1*, spiral out,
    spiral in then out. Needs A1-A4 (one speed, gain, alpha_0 and alpha).
    """
    from .errors import BeaconPursuitError
    from .files.scenario import load_scenario
    from .theory.pure_shape import predict_manifold_motion

    try:
        loaded = load_scenario(scenario)
        result = predict_manifold_motion(loaded.params, loaded.initial.state)
    except BeaconPursuitError as err:
        _fail(ctx, err)
        return
    if as_json:
        import json

        click.echo(json.dumps(result.to_dict(), indent=2, default=float))
        return
    where = "on" if result.on_manifold else "not on"
    click.echo(
        f"{loaded.name}: the initial state is {where} M_{result.k} (distance {result.distance:.3g})"
    )
    click.echo(f"kappa_1 = {result.kappa1:.6g}, rho_1 = {result.rho1:.6g}")
    click.echo(f"reduced flow: {result.outcome}: {result.message}")


# -- the group -----------------------------------------------------------------------------------


@click.group(cls=_Group, context_settings=_CONTEXT)
@click.version_option(__version__, "-V", "--version", prog_name="beaconpursuit")
def cli() -> None:
    """Beacon-referenced cyclic pursuit (Galloway and Dey): simulate, store and plot.

    \b
    Example:
      beaconpursuit run examples/circling.toml

    Bad input gives one line "error: ..." on stderr and exit status 2; a run that stops early
    (collision) exits with 1. Run "beaconpursuit COMMAND --help" for a command's options.
    """


for _name, _command in COMMANDS.items():
    cli.add_command(_command, _name)


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``beaconpursuit`` console script and of ``python -m beaconpursuit``."""
    cli.main(args=argv, prog_name="beaconpursuit")
