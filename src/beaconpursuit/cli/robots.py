"""The law on robots: ``beaconpursuit export robotarium`` and ``beaconpursuit robustness``."""

from __future__ import annotations

from typing import Any

import click

from ..errors import BeaconPursuitError, show_value
from .common import (
    CONTEXT,
    Failure,
    cannot_write,
    command,
    console,
    dict_rows,
    echo_json,
    one_output,
    options_named,
    output_folder,
    refuse_existing,
    reworded,
)
from .options import (
    FLOAT_POSITIVE,
    force_option,
    format_option,
    json_option,
    out_dir_option,
    quiet_force_options,
    scenario_argument,
)
from .progress import ProgressBar

# The sweepable disturbances (robots.DISTURBANCE_KINDS, in its order; spelled out here so that
# --help imports nothing heavy, and held equal by a test): name -> what a level is.
_DISTURBANCES = {
    "noise": "std of Gaussian noise on every bearing sample (rad)",
    "delay": "sensing delay (time)",
    "period": "sample-and-hold period (time, > 0)",
    "speed_spread": "speed spread s: speeds nu (1 + s z), z uniform in [-1, 1]",
    "beacon_speed": "beacon speed (length/time; constant velocity, or along the waypoints)",
    "beacon_jump": "distance the beacon jumps (at jump_time, default mid-run)",
}
# A level whose largest radius error passes this (or whose run failed) breaks the formation.
_BREAKING_ERROR = 0.1
_NONNEGATIVE = click.FloatRange(min=0.0)


def _option(kind: str) -> str:
    return "--" + kind.replace("_", "-")


# -- beaconpursuit export robotarium -----------------------------------------------------------


@command("export", group=True, no_args_is_help=False)
def export_group() -> None:
    """Write files that run the law outside this package (the Robotarium testbed)."""


@export_group.command("robotarium", context_settings=CONTEXT)
@click.argument("scenario", metavar="[SCENARIO]", required=False)
@click.option(
    "--robots",
    "robots",
    type=click.IntRange(min=2),
    default=None,
    metavar="N",
    help="Design for N robots afresh, instead of SCENARIO's parameters.",
)
@click.option(
    "--out",
    "out_dir",
    metavar="DIR",
    required=True,
    help="Folder for main.py, beacon_controller.py and design.json (created if missing).",
)
@click.option(
    "--radius", type=FLOAT_POSITIVE, default=None, metavar="R", help="Orbit radius (m) [0.5]."
)
@click.option(
    "--speed",
    type=FLOAT_POSITIVE,
    default=None,
    metavar="V",
    help="Cruise speed (m/s) [the speed whose orbit uses half the wheel speed].",
)
@click.option(
    "--m",
    "m",
    type=int,
    default=None,
    metavar="M",
    help="Formation (leftmost-branch m) [the stable one with the most negative spectral "
    "abscissa].",
)
@click.option(
    "--duration",
    type=FLOAT_POSITIVE,
    default=120.0,
    metavar="S",
    show_default=True,
    help="Experiment length (s).",
)
@click.option(
    "--perturbation",
    type=_NONNEGATIVE,
    default=0.1,
    metavar="P",
    show_default=True,
    help="Start on the orbit, perturbed by this (relative, seeded).",
)
@click.option(
    "--seed",
    type=click.IntRange(min=0),
    default=0,
    show_default=True,
    metavar="K",
    help="Seed of the perturbation.",
)
@click.option(
    "--los-filter",
    type=_NONNEGATIVE,
    default=0.0,
    show_default=True,
    metavar="TAU",
    help="Time constant (s) of the line-of-sight rate filter; 0: none.",
)
@force_option
def export_robotarium_command(
    scenario: str | None,
    robots: int | None,
    out_dir: str,
    radius: float | None,
    speed: float | None,
    m: int | None,
    duration: float,
    perturbation: float,
    seed: int,
    los_filter: float,
    force: bool,
) -> None:
    """Write a Robotarium experiment for SCENARIO's parameters (or for --robots N).

    SCENARIO's lambda, alpha and alpha0 are kept (A1-A4 needed) and put on the arena: mu sets
    the orbit radius, the speed fits the wheels. Writes into DIR main.py (the experiment:
    upload it with the controller, or run it locally with 'python main.py [ITERATIONS]
    [--headless]'), beacon_controller.py (numpy only; 'python beacon_controller.py' checks it
    offline) and design.json (the design, the limits, the seed, the package version), and
    prints the design: radius, speed, formation m and spectral abscissa. See docs/robots.md.

    \b
    Exit status:
      0  the files were written
      2  bad input, or no stable circling formation that fits the arena (e.g. the
         spiral of Figure 4); one line "error: ..." on stderr
    """
    if (scenario is None) == (robots is None):
        both = "not both" if robots is not None else "one of them"
        raise Failure(f"give SCENARIO or --robots N ({both})")
    from pathlib import Path

    from ..robots.export import export_robotarium

    def reword(err: BeaconPursuitError) -> str:
        names = {
            "out_dir": "--out",
            "n": "--robots",
            "los_filter": "--los-filter",
            **{k: f"--{k}" for k in ("radius", "speed", "m", "duration", "perturbation", "seed")},
        }
        message = options_named(str(err), names).replace("overwrite=True", "--force")
        if scenario is not None:
            message = message.replace("`params`", f"{scenario}: the parameters")
        return message.replace("design from n with design_for_robotarium", "give --robots N")

    # export_robotarium refuses existing files itself (overwrite=False), after the design has
    # checked the input and before it writes, in the words of refuse_existing.
    with reworded(reword), cannot_write(f"cannot write to {show_value(out_dir)}"):
        if scenario is not None:
            from ..files.scenario import load_scenario

            source: Any = load_scenario(scenario)
        else:
            source = robots
        paths = export_robotarium(
            source,
            out_dir,
            radius=radius,
            speed=speed,
            m=m,
            duration=duration,
            perturbation=perturbation,
            seed=seed,
            los_filter=los_filter,
            overwrite=force,
        )
    import json

    provenance = json.loads(Path(paths[-1]).read_text(encoding="utf-8"))
    design, controller = provenance["design"], provenance["controller"]
    for label, path in zip(("experiment", "controller", "design"), paths, strict=True):
        click.echo(f"wrote {label}: {path}")
    sense = "ccw" if design["direction"] > 0 else "cw"
    click.echo(
        f"robotarium: {controller['n']} robots, radius {design['radius']:.6g} m, speed "
        f"{controller['speed']:.6g} m/s, m = {design['m']} ({sense}), spectral abscissa "
        f"{design['spectral_abscissa']:.6g} 1/s; {provenance['iterations']} iterations "
        f"({provenance['duration']:.6g} s)"
    )


# -- beaconpursuit robustness ------------------------------------------------------------------


def _disturbance_options(func: Any) -> Any:
    for kind, text in reversed(_DISTURBANCES.items()):
        func = click.option(
            _option(kind), kind, metavar="LEVELS", default=None, help=f"Sweep the {text}."
        )(func)
    return func


def _percent(value: float) -> str:
    return "-" if value != value else f"{100 * value:.3g}%"


def _print_robustness(name: str, result: Any, files: dict[str, str]) -> None:
    from rich.markup import escape
    from rich.table import Table

    s = result.settings
    out = console()
    out.print(
        escape(
            f"{name}: {result.disturbance} [{result.unit}] at {len(result.levels)} levels: "
            f"{s['description']}; seed {result.seed}"
        ),
        soft_wrap=True,
    )
    settled = "yes" if result.reference_settled else "no (still moving over the window)"
    out.print(
        f"reference (undisturbed): radius {result.reference_radius:.6g}, settled: {settled}; "
        f"period {s['period']:g}, window {s['window']:g} of {s['duration']:g}, tolerance "
        f"{_percent(s['tolerance'])}",
        soft_wrap=True,
    )
    table = Table()
    for col in (
        "level",
        "radius error (RMS)",
        "largest radius error",
        "spacing error (rad)",
        "settling time",
        "limits active",
        "status",
    ):
        table.add_column(col, justify="left" if col == "status" else "right")
    for row in result.rows():
        ok = row["status"] == "ok"
        settle = row["settling_time"]
        table.add_row(
            f"{row['level']:.6g}",
            _percent(row["radius_error"]),
            _percent(row["max_radius_error"]),
            f"{row['spacing_error']:.3g}" if ok else "-",
            "-" if not ok else "never" if settle != settle else f"{settle:.4g}",
            _percent(row["saturation"]),
            f"[{'green' if ok else 'bold red'}]{row['status']}[/]",
        )
    out.print(table)
    for level, status, message in zip(result.levels, result.status, result.messages, strict=True):
        if status != "ok":
            line = f"{result.disturbance} = {level:g}: {status}: {message}"
            out.print(escape(line), soft_wrap=True)
    breaking = result.breaking_level(_BREAKING_ERROR)
    rule = f"largest radius error > {_percent(_BREAKING_ERROR)} or a failed run"
    out.print(
        f"holds at every level ({rule}: none)"
        if breaking != breaking
        else f"breaks at {result.disturbance} = {breaking:.6g} ({rule})",
        soft_wrap=True,
    )
    for kind, path in files.items():
        out.print(escape(f"wrote {kind}: {path}"), soft_wrap=True)


@command("robustness")
@scenario_argument
@_disturbance_options
@click.option(
    "--seed",
    type=click.IntRange(min=0),
    default=None,
    metavar="K",
    help="Seed of every level's run [robustness.seed, else drawn and printed].",
)
@click.option(
    "--duration", type=FLOAT_POSITIVE, default=None, metavar="S", help="Run time [t_end - t0]."
)
@click.option(
    "--window",
    type=FLOAT_POSITIVE,
    default=None,
    metavar="S",
    help="The final window that is measured [robustness.window, else a quarter of the run].",
)
@click.option(
    "--tolerance",
    type=FLOAT_POSITIVE,
    default=None,
    metavar="TOL",
    help="Settling band, relative to the radius [robustness.tolerance, else 0.02].",
)
@out_dir_option("the figure")
@json_option("Print the sweep as JSON on stdout.")
@format_option
@quiet_force_options
def robustness_command(
    scenario: str,
    seed: int | None,
    duration: float | None,
    window: float | None,
    tolerance: float | None,
    out_dir: str | None,
    as_json: bool,
    table_format: str,
    quiet: bool,
    force: bool,
    **levels: str | None,
) -> None:
    """Sweep one disturbance over SCENARIO's robots and measure what it does to the orbit.

    Runs the sampled robots (SCENARIO's [robustness] table is the base) at each level of one
    disturbance, LEVELS being 'start:stop:count' or 'a,b,c'; without a disturbance option,
    the sweep of [robustness.sweep]. Each run is measured over the final window against the
    undisturbed run: RMS and largest relative radius error, RMS angular spacing error, the
    settling time into the tolerance band, and how often the actuator limits acted. The same
    seed drives every level. Prints the table and writes the figure (errors against the
    level) into DIR as NAME-robustness-KIND.png. Example:

    \b
      beaconpursuit robustness examples/robotarium.toml --delay 0,1,2 --duration 60

    \b
    Exit status:
      0  the sweep ran, even where a level's run collided (its status column says so)
      2  bad input; one line "error: ..." on stderr
    """
    one_output(as_json, table_format)
    given = {kind: text for kind, text in levels.items() if text is not None}
    if len(given) > 1:
        named = " and ".join(_option(k) for k in given)
        raise Failure(f"sweep one disturbance at a time, got {named}")
    from ..files.scenario import load_scenario
    from ..robots import parse_levels, robustness_sweep, scenario_sweep

    loaded = load_scenario(scenario)
    if given:
        ((kind, text),) = given.items()
        where = _option(kind)
        with reworded({"levels": where}):
            values = parse_levels(text)
    else:
        sweep = scenario_sweep(loaded)
        if sweep is None:
            options = ", ".join(_option(k) for k in _DISTURBANCES)
            raise Failure(f"{scenario}: name a disturbance ({options}) or add [robustness.sweep]")
        (kind, values), where = sweep, "robustness.sweep.levels"
    figure = output_folder(out_dir, loaded) / f"{loaded.name}-robustness-{kind}.png"
    refuse_existing([figure], force)

    def reword(err: BeaconPursuitError) -> str:
        names = {k: f"--{k}" for k in ("seed", "duration", "window", "tolerance")}
        message = str(err).replace(f"`levels` of {kind!r}", "`levels`")
        return options_named(message, {"levels": where, "scenario": "SCENARIO", **names})

    with reworded(reword), ProgressBar(f"robustness {kind}", quiet=quiet, unit="runs") as bar:
        result = robustness_sweep(
            loaded, kind, values, seed=seed, duration=duration, window=window,
            tolerance=tolerance, progress=bar.count,
        )  # fmt: skip
    from ..views.plots import plot_robustness, save_figure

    with cannot_write(f"cannot write {show_value(str(figure))}", BeaconPursuitError):
        save_figure(plot_robustness(result)[0].figure, figure)
    files = {"figure": str(figure)}
    if as_json:
        echo_json({**result.to_dict(), "files": files})
    elif table_format != "table":
        rows = result.rows()
        dict_rows(list(rows[0]) if rows else ["level"], rows, table_format)
    else:
        _print_robustness(loaded.name, result, files)
