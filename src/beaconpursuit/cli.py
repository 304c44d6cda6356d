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


# -- local stability: beaconpursuit stability / stability-map / stability-path / design ---------

# The parameters a map may span and a path may follow (theory.stability.MAP_PARAMETERS and
# PATH_PARAMETERS; spelled out here so that --help imports nothing heavy, and held equal by a
# test).
_MAP_AXES = ("alpha", "alpha0", "lam", "mu", "m", "n")
_PATH_AXES = ("lam", "alpha", "alpha0", "mu")
_INTEGER_AXES = ("m", "n")
# A map's grid is held in memory several times over (margin, mode, frequency, verdict, ...).
_MAX_MAP_POINTS = 10_000_000
_VERDICT_STYLE = {"stable": "green", "unstable": "bold red", "marginal": "yellow"}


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
            self.fail(f"expected NAME=LO:HI:COUNT, got {text!r}", param, ctx)
        if name not in self.names:
            self.fail(
                f"unknown parameter {name!r} in {text!r}: choose one of {', '.join(self.names)}",
                param,
                ctx,
            )
        integer = name in self.integers
        parts = spec.split(":")
        if len(parts) not in ((2, 3) if integer else (3,)):
            form = "LO:HI or LO:HI:COUNT" if integer else "LO:HI:COUNT"
            self.fail(f"{name}: expected {name}={form}, got {text!r}", param, ctx)
        from .files._toml_values import eval_angle

        try:
            lo, hi = eval_angle(parts[0]), eval_angle(parts[1])
        except ValueError as err:
            self.fail(f"{name}: LO and HI must be numbers or angles like -pi ({err})", param, ctx)
        count = None
        if len(parts) == 3:
            try:
                count = int(parts[2])
            except ValueError:
                self.fail(f"{name}: COUNT must be an integer, got {parts[2]!r}", param, ctx)
        import numpy as np

        if integer:
            if not (lo.is_integer() and hi.is_integer()):
                self.fail(f"{name} takes integers, got {text!r}", param, ctx)
            if count is None:
                count = int(hi - lo) + 1 if hi >= lo else 0
        if count is None or count < 2 or lo == hi:
            self.fail(
                f"{text!r} is an empty range: it needs LO != HI and at least 2 values", param, ctx
            )
        if count > _MAX_MAP_POINTS:
            self.fail(f"{text!r}: COUNT must be at most {_MAX_MAP_POINTS}", param, ctx)
        values = np.linspace(lo, hi, count)
        if integer:
            if not np.all(values == np.round(values)):
                self.fail(f"{text!r} gives values that are not integers", param, ctx)
            values = np.round(values).astype(np.int64)
        low, high = float(min(lo, hi)), float(max(lo, hi))
        rule = {
            "lam": (low > 0.0 and high < 1.0, "must lie in the open interval (0, 1)"),
            "mu": (low > 0.0, "must be > 0"),
            "n": (low >= 2, "must be >= 2"),
        }.get(name, (True, ""))
        if not rule[0]:
            self.fail(f"{name} {rule[1]}, got the range {text!r}", param, ctx)
        return name, values


_FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def _figure_suffix_error(option: str, file: str | None) -> str | None:
    """Why FILE cannot take a figure (checked before the work, not after it), or None."""
    import os.path

    if file is None or os.path.splitext(file)[1].lower() in _FIGURE_SUFFIXES:
        return None
    return f"{option} must end in {', '.join(_FIGURE_SUFFIXES)}, got {file!r}"


_FLOAT_OPEN_UNIT = click.FloatRange(0.0, 1.0, min_open=True, max_open=True)
_FLOAT_POSITIVE = click.FloatRange(min=0.0, min_open=True)


def _console() -> Any:
    from rich.console import Console

    # Off a terminal rich assumes 80 columns and would fold the numbers; give it room.
    return Console(highlight=False, width=None if sys.stdout.isatty() else 120)


def _verdict_text(verdict: str) -> str:
    style = _VERDICT_STYLE.get(verdict)
    return f"[{style}]{verdict}[/]" if style else verdict


@command("stability")
@click.command(context_settings=_CONTEXT)
@click.argument("scenario", metavar="SCENARIO")
@click.option("--json", "as_json", is_flag=True, help="Print the reports as JSON on stdout.")
@click.option(
    "--branch",
    type=click.Choice(["leftmost", "all"]),
    default="leftmost",
    show_default=True,
    help="leftmost: sigma all +1, both directions; all: every branch (2^n, lazily).",
)
@click.option(
    "--limit",
    type=click.IntRange(min=1),
    default=None,
    help="Stop after this many equilibria (needed with --branch all for n > 20).",
)
@click.option(
    "--method",
    type=click.Choice(["auto", "closed_form", "minimal", "tangent"]),
    default="auto",
    show_default=True,
    help="auto: the closed form under A1-A4 on the leftmost branch, else minimal coordinates.",
)
@click.pass_context
def stability_command(
    ctx: click.Context,
    scenario: str,
    as_json: bool,
    branch: str,
    limit: int | None,
    method: str,
) -> None:
    """Local stability of every circling equilibrium of SCENARIO's parameters.

    For each equilibrium (Theorem 1; needs A1-A3) its verdict from the 3n - 1 shape-space
    eigenvalues (Sec. sec:Local_Stability, the constraint eigenvalues removed): the margin
    (their largest real part, < 0 is stable), the mode k of that eigenvalue (closed form
    only), its frequency |Im| (the Hopf frequency where stability changes) and the method:
    the closed form of Theorem THM:MAIN_Stability (A1-A4, leftmost branch), or finite
    differences of the full dynamics in minimal coordinates (any alpha_i, any branch).
    """
    from .errors import BeaconPursuitError
    from .files.scenario import load_scenario
    from .theory.equilibria import find_equilibria
    from .theory.stability import stability_report

    try:
        loaded = load_scenario(scenario)
        found = find_equilibria(loaded.params, branch=branch, limit=limit)
        reports = [stability_report(loaded.params, eq, method=method) for eq in found]
    except BeaconPursuitError as err:
        _fail(ctx, _options_named(str(err), {"method": "--method"}))
        return
    if as_json:
        import json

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
            "equilibria": rows,
        }
        click.echo(json.dumps(document, indent=2))
        return
    from rich.table import Table

    console = _console()
    if reports:
        where = "leftmost branch" if branch == "leftmost" else "all branches"
        table = Table(title=f"{loaded.name}: local stability ({where})")
        columns = [
            "direction",
            "sigma",
            "m",
            "rho_b",
            "verdict",
            "margin",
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
                "margin": f"{r.margin:.6g}",
                "mode k": "-" if r.leading_mode is None else str(r.leading_mode),
                "frequency": f"{r.frequency:.6g}",
                "method": r.method,
            }
            table.add_row(*(cells[c] for c in columns))
        console.print(table)
        counts = {v: sum(r.verdict == v for r in reports) for v in ("stable", "unstable")}
        counts["marginal"] = len(reports) - counts["stable"] - counts["unstable"]
        console.print(
            f"{len(reports)} equilibria: {counts['stable']} stable, {counts['unstable']} "
            f"unstable, {counts['marginal']} marginal. margin = largest real part of the "
            f"{3 * loaded.params.n - 1} shape-space eigenvalues; frequency = |Im| of that "
            "eigenvalue",
            soft_wrap=True,
        )
    for family in found.families:
        console.print(f"continuum (2M = n), not analysed: {family.to_dict()}", soft_wrap=True)
    if not reports and not found.families:
        console.print(f"no circling equilibrium: {found.reason}", soft_wrap=True)
    elif not found.complete:
        console.print(
            f"incomplete: stopped after --limit {limit} equilibria {found.reason}".rstrip(),
            soft_wrap=True,
        )


def _write_dataset(ds: Any, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    ds.to_netcdf(path, engine="h5netcdf")


@command("stability-map")
@click.command(context_settings=_CONTEXT)
@click.option(
    "--x",
    "x_axis",
    type=_Axis(_MAP_AXES, _INTEGER_AXES),
    required=True,
    help=f"Horizontal axis, e.g. alpha=-pi:pi:400; NAME one of {', '.join(_MAP_AXES)}.",
)
@click.option(
    "--y",
    "y_axis",
    type=_Axis(_MAP_AXES, _INTEGER_AXES),
    required=True,
    help="Vertical axis, e.g. alpha0=-pi:pi:400, or m=1:9 (every integer).",
)
@click.option(
    "--n", "n", type=click.IntRange(min=2), default=None, help="Number of agents (unless an axis)."
)
@click.option(
    "--m",
    "m",
    type=int,
    default=None,
    help="Leftmost-branch label, kappa = m pi/n (unless an axis).",
)
@click.option(
    "--lam", type=_FLOAT_OPEN_UNIT, default=None, help="lambda in (0, 1) (unless an axis)."
)
@click.option(
    "--alpha", type=_Angle(), default=None, help="Neighbour offset, e.g. pi/6 (unless an axis)."
)
@click.option(
    "--alpha0", type=_Angle(), default=None, help="Beacon offset, e.g. pi/4 (unless an axis)."
)
@click.option(
    "--mu", type=_FLOAT_POSITIVE, default=None, help="Gain mu (unless an axis) [default: 1]."
)
@click.option("--speed", type=_FLOAT_POSITIVE, default=1.0, show_default=True, help="Speed nu.")
@click.option(
    "--tol",
    type=_FLOAT_POSITIVE,
    default=1e-7,
    show_default=True,
    help="Half-width of the marginal band of the margin.",
)
@click.option(
    "--variable",
    type=click.Choice(["margin", "verdict", "frequency", "mode"]),
    default="margin",
    show_default=True,
    help="What the heat map shows.",
)
@click.option(
    "--out",
    "out_file",
    metavar="FILE",
    default="stability-map.png",
    show_default=True,
    help="Figure file (.png, .svg or .pdf).",
)
@click.option("--nc", "nc_file", metavar="FILE", default=None, help="Also write the map (NetCDF).")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@click.pass_context
def stability_map_command(
    ctx: click.Context,
    x_axis: tuple[str, Any],
    y_axis: tuple[str, Any],
    n: int | None,
    m: int | None,
    lam: float | None,
    alpha: float | None,
    alpha0: float | None,
    mu: float | None,
    speed: float,
    tol: float,
    variable: str,
    out_file: str,
    nc_file: str | None,
    as_json: bool,
) -> None:
    """Map the stability of the leftmost equilibrium over two parameters (closed form).

    Each axis is NAME=LO:HI:COUNT (LO, HI may be angles such as -pi or 7pi/12); the other
    parameters are fixed by their options. Draws the margin (blue stable, red unstable, grey:
    no equilibrium) with the existence boundary and the marginal line margin = 0, and prints
    the fractions of the grid where the equilibrium exists and is stable. Example:

    \b
      beaconpursuit stability-map --x alpha=-pi:pi:400 --y alpha0=-pi:pi:400 \\
          --n 10 --m 1 --lam 0.5 --out map.png --nc map.nc
    """
    (xname, xv), (yname, yv) = x_axis, y_axis
    bad_out = _figure_suffix_error("--out", out_file)
    if bad_out:
        _fail(ctx, bad_out)
        return
    if xname == yname:
        _fail(ctx, f"--x and --y must name different parameters, both are {xname!r}")
        return
    fixed = {"n": n, "m": m, "lam": lam, "alpha": alpha, "alpha0": alpha0, "mu": mu}
    for name, value in fixed.items():
        axis = "--x" if name == xname else "--y" if name == yname else None
        if axis and value is not None:
            _fail(ctx, f"--{name} is given, but {name} is the {axis} axis")
            return
        if not axis and value is None and name != "mu":
            _fail(ctx, f"--{name} is required (it is not an axis of --x or --y)")
            return
    if xv.size * yv.size > _MAX_MAP_POINTS:
        _fail(ctx, f"--x and --y span {xv.size * yv.size} points; at most {_MAX_MAP_POINTS}")
        return
    import time

    import numpy as np

    from .errors import BeaconPursuitError
    from .theory.stability import VERDICTS, stability_map

    kwargs = {k: v for k, v in fixed.items() if v is not None and k not in (xname, yname)}
    if "mu" not in (xname, yname):
        kwargs.setdefault("mu", 1.0)
    points = int(xv.size * yv.size)
    # Load the compiled kernels first (from numba's cache, or compile them), so that the rate
    # printed is the map's own; 64 x 64 reaches the kernels' parallel threshold.
    warm = (np.resize(xv, 64), np.resize(yv, 64)) if points >= 64 * 64 else (xv, yv)
    try:
        stability_map((xname, warm[0]), (yname, warm[1]), speed=speed, tol=tol, **kwargs)
        start = time.perf_counter()
        ds = stability_map((xname, xv), (yname, yv), speed=speed, tol=tol, **kwargs)
        seconds = time.perf_counter() - start
    except BeaconPursuitError as err:
        names = {k: f"--{k}" for k in fixed}
        names.update({xname: f"--x {xname}", yname: f"--y {yname}"})
        _fail(ctx, _options_named(str(err), names))
        return
    from pathlib import Path

    from . import __version__
    from .views.plot import plot_stability_map, save_figure

    ds.attrs.update(beaconpursuit_version=__version__, command=ctx.command_path)
    files: dict[str, str] = {}
    targets = [("figure", out_file)] + ([("netcdf", nc_file)] if nc_file else [])
    for kind, file in targets:
        try:
            if kind == "figure":
                save_figure(plot_stability_map(ds, variable=variable).figure, Path(file))
            else:
                _write_dataset(ds, Path(file))
        except (OSError, BeaconPursuitError) as err:
            _fail(ctx, f"cannot write {file!r}: {getattr(err, 'strerror', None) or err}")
            return
        files[kind] = file
    verdict = np.asarray(ds["verdict"].values)
    fractions = {name: float(np.mean(verdict == code)) for code, name in VERDICTS.items()}
    summary = {
        "x": {"name": xname, "low": float(xv[0]), "high": float(xv[-1]), "count": int(xv.size)},
        "y": {"name": yname, "low": float(yv[0]), "high": float(yv[-1]), "count": int(yv.size)},
        "fixed": {k: float(v) for k, v in kwargs.items()},
        "points": points,
        "exists": float(np.mean(ds["exists"].values)),
        "stable": fractions["stable"],
        "marginal": fractions["marginal"],
        "unstable": fractions["unstable"],
        "collision_free_stable": float(np.mean((verdict == 1) & ds["collision_free"].values)),
        "seconds": seconds,
        "points_per_second": points / seconds if seconds > 0 else None,
        "files": files,
    }
    if as_json:
        import json

        click.echo(json.dumps(summary, indent=2))
        return
    fixed_text = ", ".join(f"{k} = {v:g}" for k, v in summary["fixed"].items())
    click.echo(
        f"stability map of the leftmost equilibrium: {yname} x {xname} = "
        f"{yv.size} x {xv.size} points; {fixed_text}"
    )
    exists = summary["exists"]
    click.echo(f"equilibrium exists: {exists:.6g} of the grid")
    for name in ("stable", "marginal", "unstable"):
        share = summary[name] / exists if exists > 0 else 0.0
        click.echo(f"{name}: {summary[name]:.6g} of the grid ({share:.4g} of where it exists)")
    rate = summary["points_per_second"]
    click.echo(
        f"computed in {seconds:.3g} s: "
        + (f"{rate:.3g} grid points per second" if rate else "too fast to time")
    )
    for kind, path in files.items():
        click.echo(f"wrote {kind}: {path}")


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
@click.command(context_settings=_CONTEXT)
@click.argument("scenario", metavar="SCENARIO")
@click.option(
    "--vary",
    type=_Axis(_PATH_AXES),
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
    help="Write the margin plot to FILE (.png, .svg or .pdf).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the path as JSON.")
@click.pass_context
def stability_path_command(
    ctx: click.Context,
    scenario: str,
    vary: tuple[str, Any],
    m: int | None,
    out_file: str | None,
    as_json: bool,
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
    from .errors import BeaconPursuitError
    from .files.scenario import load_scenario

    bad_out = _figure_suffix_error("--out", out_file)
    if bad_out:
        _fail(ctx, bad_out)
        return
    try:
        loaded = load_scenario(scenario)
    except BeaconPursuitError as err:
        _fail(ctx, err)
        return
    params = loaded.params
    failed = _assumption_failures(params)
    if failed:
        _fail(
            ctx,
            f"{scenario}: stability-path needs A1-A4 (the closed forms); fails "
            f"{', '.join(failed)}; 'beaconpursuit stability' handles any alpha_i",
        )
        return
    n = params.n
    from .theory.equilibria import find_equilibria

    if m is None:
        found = find_equilibria(params)
        ccw = sorted(eq.m for eq in found if eq.direction > 0)
        if not ccw:
            cw = [eq.m for eq in found]
            has = f"only clockwise ones, m = {cw}" if cw else "no circling equilibrium at all"
            _fail(
                ctx,
                f"--m is needed: {scenario} has no counter-clockwise leftmost-branch "
                f"equilibrium at its own values ({has})",
            )
            return
        m = ccw[0]
    elif m % (2 * n) in (0, n):
        _fail(ctx, f"--m {m} gives sin(m pi / n) = 0 for n = {n}: no circling equilibrium")
        return
    from .theory.stability import VERDICTS, stability_along_path

    name, values = vary
    try:
        path = stability_along_path(params, name, values, m=m)
    except BeaconPursuitError as err:
        _fail(ctx, _options_named(str(err), {"m": "--m", "values": "--vary"}))
        return
    files: dict[str, str] = {}
    if out_file:
        from pathlib import Path

        from .views.plot import plot_stability_path, save_figure

        try:
            files["figure"] = str(save_figure(plot_stability_path(path).figure, Path(out_file)))
        except (OSError, BeaconPursuitError) as err:
            _fail(ctx, f"cannot write {out_file!r}: {getattr(err, 'strerror', None) or err}")
            return
    if as_json:
        import json

        document = {"scenario": loaded.name, "source": loaded.source, **path.to_dict()}
        document["files"] = files
        click.echo(json.dumps(document, indent=2))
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
        _console().print(table)
    else:
        click.echo("no change of stability along the path")
    for b in path.existence_boundaries:
        click.echo(f"existence boundary: {name} = {b:.9g} (rho_b -> infinity)")
    for kind, file in files.items():
        click.echo(f"wrote {kind}: {file}")


_DESIGN_NAME = "designed-orbit"


@command("design")
@click.command(context_settings=_CONTEXT)
@click.option("--n", "n", type=click.IntRange(min=2), required=True, help="Number of agents.")
@click.option("--radius", type=_FLOAT_POSITIVE, required=True, help="Orbit radius R.")
@click.option("--m", "m", type=int, default=None, help="Formation spacing (leftmost m).")
@click.option(
    "--direction",
    type=click.Choice(["ccw", "cw"]),
    default=None,
    help="Sense of the orbit [default: ccw, or as --m implies].",
)
@click.option("--lam", type=_FLOAT_OPEN_UNIT, default=None, help="Fix lambda (else searched).")
@click.option("--alpha0", type=_Angle(), default=None, help="Fix alpha_0 (else searched).")
@click.option("--alpha", type=_Angle(), default=None, help="Fix alpha (else searched).")
@click.option("--speed", type=_FLOAT_POSITIVE, default=1.0, show_default=True, help="Speed nu.")
@click.option("--max-turn-rate", type=_FLOAT_POSITIVE, default=None, help="Robots' limit.")
@click.option("--max-gain", type=_FLOAT_POSITIVE, default=None, help="Largest gain mu.")
@click.option(
    "--out",
    "out_file",
    metavar="FILE",
    required=True,
    help="Scenario TOML file to write (runs with 'beaconpursuit run FILE').",
)
@click.option(
    "--name",
    default=None,
    help=f"Scenario name [default: FILE's stem, else {_DESIGN_NAME!r}].",
)
@click.option("--json", "as_json", is_flag=True, help="Print the design as JSON.")
@click.pass_context
def design_command(
    ctx: click.Context,
    n: int,
    radius: float,
    m: int | None,
    direction: str | None,
    lam: float | None,
    alpha0: float | None,
    alpha: float | None,
    speed: float,
    max_turn_rate: float | None,
    max_gain: float | None,
    out_file: str,
    name: str | None,
    as_json: bool,
) -> None:
    """Design stable parameters for a circling orbit of radius R, and write its scenario.

    Searches the parameters not fixed by options (alpha, alpha0, lam, and m unless given) for
    the leftmost-branch circling equilibrium of radius R that is locally exponentially stable
    with the best margin (Theorem THM:MAIN_Stability), within the robots' turn-rate and gain
    limits; mu follows from the radius. Writes a scenario that starts near the orbit.
    Example:

    \b
      beaconpursuit design --n 8 --radius 1.5 --out orbit.toml
      beaconpursuit run orbit.toml
    """
    import re
    from pathlib import Path

    from .errors import BeaconPursuitError
    from .files.scenario import parse_scenario
    from .theory.design import design_orbit

    out = Path(out_file)
    pattern = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*")
    if name is None:
        name = out.stem if pattern.fullmatch(out.stem) else _DESIGN_NAME
    elif not pattern.fullmatch(name):
        _fail(
            ctx,
            f"--name must start with a letter or digit and hold only letters, digits "
            f"and _ . + - (it names files), got {name!r}",
        )
        return
    sense = None if direction is None else (1 if direction == "ccw" else -1)
    try:
        design = design_orbit(
            n,
            radius,
            m=m,
            direction=sense,
            lam=lam,
            alpha0=alpha0,
            alpha=alpha,
            speed=speed,
            max_turn_rate=max_turn_rate,
            max_gain=max_gain,
        )
        text = design.to_scenario_toml(name=name)
        parse_scenario(text, source=str(out))
    except BeaconPursuitError as err:
        names = {
            k: f"--{k.replace('_', '-')}"
            for k in (
                "m",
                "direction",
                "lam",
                "alpha0",
                "alpha",
                "radius",
                "speed",
                "max_turn_rate",
                "max_gain",
                "n",
            )
        }
        message = _options_named(str(err), names)
        for value, word in ((1, "ccw"), (-1, "cw")):
            message = message.replace(f"--direction = {value}", f"--direction {word}")
        _fail(ctx, message)
        return
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text, encoding="utf-8")
    except OSError as err:
        _fail(ctx, f"cannot write {out_file!r}: {err.strerror or err}")
        return
    if as_json:
        import json

        summary = {**design.to_dict(), "predicted_radius": design.equilibrium.rho_b}
        summary["file"] = str(out)
        click.echo(json.dumps(summary, indent=2))
        return
    p = design.params
    sense_name = "ccw" if design.direction > 0 else "cw"
    click.echo(
        f"designed circling orbit: n = {p.n}, radius {radius:g}, m = {design.m} "
        f"({sense_name}); searched {', '.join(design.free) or 'nothing'}"
    )
    click.echo(
        f"parameters: lam = {p.lam:.9g}, mu = {p.mu_common:.9g}, alpha = "
        f"{float(p.alpha[0]):.9g}, alpha0 = {p.alpha0:.9g}, speed = {p.speed_common:.9g}"
    )
    click.echo(
        f"predicted radius rho_b = {design.equilibrium.rho_b:.9g}, margin = "
        f"{design.margin:.6g} 1/time (a perturbation shrinks by {design.decay_per_orbit:.3g} "
        f"per orbit), turn rate {design.turn_rate:.6g}"
    )
    click.echo(f"wrote scenario: {out} (run it with: beaconpursuit run {out})")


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
