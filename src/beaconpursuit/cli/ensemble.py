"""Ensembles on the command line: ``sweep``, ``basins``, ``sweep-plot``.

The commands put :mod:`beaconpursuit.ensembles` (sweeps of parameter grids x random
starts into a resumable Zarr store, in this process or on Dask) and the ensemble plots of
:mod:`beaconpursuit.views.plots` on the command line. A running sweep shows a rich progress bar
on stderr (chunks and runs done, runs and agent-steps per second, time left), fed by the
library's ``progress`` callback the same way in-process and on Dask; it is erased when done and
never drawn off a terminal, so stdout holds only the table (or the JSON).

``sweep`` keeps the library's rule on existing stores: without ``--resume`` a store at
``--out`` is refused, even one of the same sweep, so finished results are never silently
reused; with ``--resume`` only the chunks not stored (or whose data fails its checksum) are
computed, and what the store's repair did is one ``note:`` line each on stderr. Ctrl-C stops
a sweep with one line saying how many chunks are stored, and exit status
:data:`~beaconpursuit.cli.common.EXIT_INTERRUPTED`.
"""

from __future__ import annotations

import contextlib
import math
import os.path
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import click

from ..errors import BeaconPursuitError
from .common import (
    EXIT_INTERRUPTED,
    EXIT_UNFINISHED,
    Failure,
    cannot_write,
    command,
    console,
    dict_rows,
    echo_json,
    figure_suffix_error,
    finite_or_none,
    one_output,
    options_named,
    output_folder,
    refuse_existing,
    reworded,
)
from .options import (
    figure_option,
    force_option,
    format_option,
    json_option,
    out_dir_option,
    quiet_force_options,
    scenario_argument,
    scheduler_option,
)
from .progress import ProgressBar

if TYPE_CHECKING:  # pragma: no cover
    from ..ensembles import BasinResult, SweepProgress, SweepRun, SweepSpec

# The library's argument names in its messages -> this command line's options.
_SWEEP_OPTIONS = {"out": "--out", "scheduler": "--scheduler", "resume": "--resume"}
_BASIN_OPTIONS = {
    "params_or_scenario": "SCENARIO",
    "replicates": "--replicates",
    "seed": "--seed",
    "scheduler": "--scheduler",
}


def _message(err: BaseException, names: Mapping[str, str]) -> str:
    # The store's messages say "`out` = 'x.zarr' holds ..."; on the command line: "--out 'x.zarr'".
    text = str(err).replace("`out` = ", "--out ")
    return options_named(text, names)


def _sweep_error(err: BaseException) -> str:
    return _message(err, _SWEEP_OPTIONS)


def _basins_error(err: BaseException) -> str:
    return _message(err, _BASIN_OPTIONS)


def _check_scheduler(scheduler: str | None) -> None:
    """Refuse a malformed ``--scheduler`` or a missing Dask before any store is opened.

    Raises
    ------
    BeaconPursuitError
        InvalidParameterError or MissingDependencyError, worded for the command line.
    """
    if scheduler is None:
        return
    from ..ensembles import check_scheduler
    from ..errors import InvalidParameterError, MissingDependencyError

    try:
        check_scheduler(scheduler)
    except InvalidParameterError as err:
        if scheduler.startswith("local:"):  # the library's message gives the bound on N
            raise InvalidParameterError(options_named(str(err), _SWEEP_OPTIONS)) from None
        raise InvalidParameterError(
            "--scheduler must be local:N (N worker processes on this machine) or the "
            f"address of a running Dask scheduler such as tcp://HOST:8786, got {scheduler!r}"
        ) from None
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise MissingDependencyError(
            f"--scheduler {scheduler} needs the optional dependency `distributed`, which is not "
            "installed: pip install 'beaconpursuit[distributed]' (or leave --scheduler out to "
            "run in this process)"
        ) from None


def _remove_if_empty(store: str) -> None:
    """Remove a store that this command created and no chunk reached (Dask never started).

    ``run_sweep`` creates the store before it connects to the scheduler: a mistyped address
    would otherwise leave an empty store that the next run must ``--resume``.
    """
    import shutil

    from ..files.sweep_store import read_sweep_store

    try:
        empty = not read_sweep_store(store).done.any()
    except (BeaconPursuitError, OSError):
        return
    if empty:
        shutil.rmtree(store, ignore_errors=True)


class _SweepBar(ProgressBar):
    """The progress bar (:class:`~.progress.ProgressBar`) driven by ``run_sweep``'s callback.

    Each :class:`~beaconpursuit.ensembles.SweepProgress` moves it: chunks and runs
    stored (earlier sessions included), runs per second of this session (and agent-steps per
    second), the time left at that rate. It also keeps the last report, which the line of an
    interrupted sweep reads.
    """

    def __init__(self, description: str, *, quiet: bool = False) -> None:
        super().__init__(description, quiet=quiet)
        self.last: SweepProgress | None = None

    def __call__(self, report: SweepProgress) -> None:
        self.last = report
        if not self.start():
            return
        speed = ""
        if report.rate:
            wide = self.wide and report.agent_steps_per_run  # none for dopri5
            extra = f" ({report.agent_steps_per_s:.2g} agent-steps/s)" if wide else ""
            speed = f"{report.rate:.3g} runs/s{extra},"
        self.update(
            report.runs_done,
            report.runs_total,
            f"{report.chunks_done}/{report.chunks_total} chunks, "
            f"{report.runs_done}/{report.runs_total} runs",
            speed,
            eta=report.eta if report.rate else None,
        )


def _unfinished(err: BaseException, store: str | None) -> Failure:
    """The failure of a sweep that Dask could not finish: one line, exit status 3."""
    line = str(err)
    if store is not None:
        from ..files.sweep_store import read_sweep_store

        with contextlib.suppress(BeaconPursuitError, OSError):
            mask = read_sweep_store(store).done
            line += (
                f"; {int(mask.sum())} of {mask.size} chunks are stored in {store}: run the same "
                "command with --resume to continue"
            )
    return Failure(line, EXIT_UNFINISHED)


def _interrupted(bar: _SweepBar, store: str | None) -> None:
    """The one line of a sweep stopped by Ctrl-C, then exit status 130."""
    last = bar.last
    done, total = (last.chunks_done, last.chunks_total) if last else (0, None)
    if store is not None:
        from ..files.sweep_store import read_sweep_store

        with contextlib.suppress(BeaconPursuitError, OSError):  # no store yet: the bar's count
            mask = read_sweep_store(store).done
            done, total = int(mask.sum()), int(mask.size)
    finished = f"{done} of {total} chunks" if done else "no chunk"
    if store is None:
        click.echo(f"interrupted: {finished} finished; nothing was stored", err=True)
    else:
        click.echo(
            f"interrupted: {finished} finished and stored in {store}; run the same command "
            "with --resume to continue",
            err=True,
        )
    raise click.exceptions.Exit(EXIT_INTERRUPTED)


# -- sweep ----------------------------------------------------------------------------------------


def _point_rows(spec: SweepSpec, ds: Any) -> list[dict[str, Any]]:
    """Per parameter point (in the sweep's order): its values, runs, and every basin."""
    dims = [d for d in ds["basin_fraction"].dims if d != "basin"]
    names = [str(b) for b in ds["basin"].to_numpy()]
    fields = ("basin_count", "basin_fraction", "basin_ci_low", "basin_ci_high")
    count, fraction, low, high = (
        ds[f].transpose(*dims, "basin").to_numpy().reshape(spec.n_points, -1) for f in fields
    )
    runs = ds["runs"].transpose(*dims).to_numpy().reshape(spec.n_points)
    return [
        {
            "point": p,
            "values": {k: float(v) for k, v in spec.point_values(p).items()},
            "runs": int(runs[p]),
            "basins": [
                {
                    "basin": b,
                    "count": int(count[p, k]),
                    "fraction": finite_or_none(fraction[p, k]),
                    "ci_low": finite_or_none(low[p, k]),
                    "ci_high": finite_or_none(high[p, k]),
                }
                for k, b in enumerate(names)
            ],
        }
        for p in range(spec.n_points)
    ]


def _sweep_summary(run: SweepRun, source: str, files: Mapping[str, str]) -> dict[str, Any]:
    spec, ds = run.spec, run.dataset
    return {
        "sweep": spec.name,
        "source": source,
        "digest": spec.digest(),
        "parameters": list(spec.names),
        **({"law": spec.to_dict()["law"]} if spec.setup is not None else {}),
        "points": spec.n_points,
        "replicates": spec.replicates,
        "seed": spec.seed,
        "runs": spec.n_runs,
        "chunks_total": run.chunks_total,
        "chunks_skipped": run.chunks_skipped,
        "chunks_computed": len(run.computed),
        "chunks_repaired": len(run.repaired),
        "store_notes": list(run.notes),
        "runs_computed": run.runs_computed,
        "wall_time": run.wall_time,
        "agent_steps_per_s": run.agent_steps_per_s,
        "solver": spec.solver_options,
        "scheduler": run.scheduler,
        "complete": bool(ds.attrs["complete"]),
        "confidence": float(ds.attrs["confidence"]),
        "basins": [str(b) for b in ds["basin"].to_numpy()],
        "results": _point_rows(spec, ds),
        "files": dict(files),
    }


def _store_lines(run: SweepRun) -> list[str]:
    """What opening the store did besides opening it, one line each (stderr): a stale lock
    taken over, leftovers removed, metadata rebuilt, and chunks computed again."""
    lines = [f"note: {text}" for text in run.notes]
    k = len(run.repaired)
    if k:
        lines.append(f"note: recomputed {k} chunk{'s' * (k > 1)} whose data was missing or damaged")
    return lines


def _interval(row: Mapping[str, Any]) -> str:
    return f"[{row['ci_low']:.3f}, {row['ci_high']:.3f}]"


def _print_sweep(summary: Mapping[str, Any]) -> None:
    from rich.table import Table
    from rich.text import Text

    out = console()
    names = summary["parameters"]
    level = f"{summary['confidence']:.0%}"
    table = Table(title=Text(f"{summary['sweep']}: basin fractions per parameter point"))
    for name in names:
        table.add_column(name, justify="right")
    table.add_column("runs", justify="right")
    table.add_column("basin", overflow="fold")
    table.add_column("count", justify="right")
    table.add_column("fraction", justify="right")
    table.add_column(f"{level} interval", justify="right")
    for point in summary["results"]:
        reached = [b for b in point["basins"] if b["count"] > 0]
        head = [f"{point['values'][k]:.6g}" for k in names] + [str(point["runs"])]
        if not reached:
            table.add_row(*head, "(not computed)", "", "", "", end_section=True)
            continue
        for i, row in enumerate(reached):
            cells = head if i == 0 else [""] * len(head)
            table.add_row(
                *cells,
                Text(row["basin"]),
                str(row["count"]),
                f"{row['fraction']:.3f}",
                _interval(row),
                end_section=i == len(reached) - 1,
            )
    out.print(table)
    note = (
        f"Wilson score intervals at confidence {summary['confidence']:g}; a basin that no run "
        "of a point reached is left out of its rows (--json lists every basin)"
    )
    out.print(Text(note), soft_wrap=True)


def _rate(summary: Mapping[str, Any]) -> str:
    """Agent-steps per second for RK4; for dopri5 (whose steps are its own) the method."""
    solver = summary.get("solver", {"method": "rk4"})
    if solver["method"] == "rk4":
        return f"{summary['agent_steps_per_s']:.3g} agent-steps/s"
    return f"on {solver['method']} (rtol {solver['rtol']:g}, atol {solver['atol']:g})"


def _law_line(law: Mapping[str, Any]) -> str:
    """The sweep's [law] in one line: the law, the graph and the beacons (agents 1..n)."""
    graph = law.get("graph", "ring")
    if isinstance(graph, Mapping):
        succ = graph["successor"]
        graph = ", ".join(
            f"{i + 1}->{s + 1}" if s >= 0 else f"{i + 1}->beacon only" for i, s in enumerate(succ)
        )
    beacons = law.get("beacons") or [{"motion": "fixed"}]
    motions = ", ".join(str(b["motion"]) for b in beacons)
    return f"law {law.get('name', 'paper')}; pursuit graph {graph}; beacons: {motions}"


def _sweep_header(summary: Mapping[str, Any]) -> list[str]:
    computed, total = summary["chunks_computed"], summary["chunks_total"]
    lines = [
        f"{summary['sweep']}: {summary['points']} points x {summary['replicates']} replicates = "
        f"{summary['runs']} runs in {total} chunks, seed {summary['seed']}"
    ]
    if "law" in summary:
        lines.append(_law_line(summary["law"]))
    if computed:
        lines.append(
            f"computed {computed} chunks ({summary['runs_computed']} runs) in "
            f"{summary['wall_time']:.1f} s ({summary['scheduler']}): "
            f"{summary['runs_computed'] / max(summary['wall_time'], 1e-9):.3g} runs/s, "
            + _rate(summary)
        )
    skipped = summary["chunks_skipped"]
    if skipped:
        lines.append(f"{skipped} of {total} chunks were stored already (not computed again)")
    return lines


@command("sweep")
@click.argument("sweep_file", metavar="SWEEP.toml")
@click.option(
    "--out",
    "store",
    metavar="STORE",
    required=True,
    help="The Zarr store (a folder, e.g. results.zarr) the results go to as chunks finish.",
)
@scheduler_option
@click.option(
    "--resume",
    is_flag=True,
    help="Continue the store at --out: compute only the chunks it lacks. Without it an "
    "existing store is refused.",
)
@click.option(
    "--nc", "nc_file", metavar="FILE", default=None, help="Also write the dataset (NetCDF4)."
)
@json_option()
@format_option
@quiet_force_options
def sweep_command(
    sweep_file: str,
    store: str,
    scheduler: str | None,
    resume: bool,
    nc_file: str | None,
    as_json: bool,
    table_format: str,
    quiet: bool,
    force: bool,
) -> None:
    """Run the sweep SWEEP.toml (a grid of parameter points x random starts) into a store.

    Every run is classified (circling on which equilibrium, spiral, periodic, collision, not
    settled); at the end a table gives, per parameter point, the fraction of its runs in each
    basin with its Wilson interval. The results go to the Zarr store --out as chunks finish
    (read them with read_sweep; --nc also writes NetCDF). The file format is in
    docs/ensembles.md; see examples/sweep.toml. A [law] table (as in a scenario) runs the
    sweep on another law, pursuit graph or beacons, and its [grid] may then vary
    beacon_speed, the speed of every moving beacon, e.g. beacon_speed = { start = 0.0,
    stop = 0.2, num = 5 }; a circling run is named by an equilibrium only where the paper's
    closed forms hold.

    \b
    The store and --resume:
      no store at --out       it is created (with or without --resume)
      a store, no --resume    refused (exit 2, untouched), even a finished one
      a store and --resume    only the chunks not stored yet are computed; a finished
                              store computes nothing and prints its table again;
                              chunks whose data is missing or damaged are computed
                              again and damaged metadata is rebuilt (a note each)
      another sweep's store   refused (exit 2, untouched), naming what changed
      a store being written   refused (exit 2): one driver writes a store at a time

    \b
    Exit status:
      0    the sweep is complete
      2    bad input: a bad sweep file, an unknown parameter, an empty range, a store that
           holds another sweep, a missing [distributed] extra; one line "error: ..."
      3    unfinished: Dask lost its scheduler, or a chunk's worker died on every try; one
           line "error: ..." naming it; the finished chunks are stored: --resume continues
      130  interrupted (Ctrl-C): the finished chunks are stored; run the same command with
           --resume to continue
    """
    from ..ensembles import SweepSpec, run_sweep
    from ..errors import DistributedError
    from ..files.sweep_file import load_sweep

    one_output(as_json, table_format)
    with reworded(_sweep_error):
        spec = SweepSpec.from_dict(load_sweep(sweep_file))
        _check_scheduler(scheduler)
    refuse_existing([nc_file], force, "--nc")  # the store's rule is --resume
    bar = _SweepBar(f"sweep {spec.name}", quiet=quiet)
    existed = os.path.exists(store)
    try:
        with bar:
            run = run_sweep(spec, store, scheduler=scheduler, resume=resume, progress=bar)
    except KeyboardInterrupt:
        _interrupted(bar, store)
    except DistributedError as err:
        raise _unfinished(err, store) from None
    except BeaconPursuitError as err:
        raise Failure(_sweep_error(err)) from None
    except (OSError, RuntimeError) as err:
        if scheduler is not None and not getattr(err, "filename", None):
            if not existed:
                _remove_if_empty(store)
            raise Failure(f"--scheduler {scheduler}: Dask failed: {err}") from None
        if isinstance(err, OSError):
            raise Failure(
                f"cannot write the store --out {store!r}: {err.strerror or err}"
            ) from None
        raise
    for line in [] if quiet else _store_lines(run):
        click.echo(line, err=True)
    files = {"store": str(run.path)}
    if nc_file is not None:
        from ..ensembles import sweep_to_netcdf

        with cannot_write(f"cannot write --nc {nc_file!r}", BeaconPursuitError):
            files["netcdf"] = str(sweep_to_netcdf(run.dataset, nc_file))
    summary = _sweep_summary(run, sweep_file, files)
    if as_json:
        echo_json(summary)
        return
    if table_format != "table":  # one row per (point, basin), every basin
        names = summary["parameters"]
        rows = [
            {**point["values"], "runs": point["runs"], **basin}
            for point in summary["results"]
            for basin in point["basins"]
        ]
        columns = (*names, "runs", "basin", "count", "fraction", "ci_low", "ci_high")
        dict_rows(columns, rows, table_format)
        return
    for line in _sweep_header(summary):
        click.echo(line)
    _print_sweep(summary)
    for kind, path in files.items():
        click.echo(f"wrote {kind}: {path}")


# -- basins ---------------------------------------------------------------------------------------


def _basins_summary(result: BasinResult, scenario: Any, files: Mapping[str, str]) -> dict[str, Any]:
    out = result.to_dict()
    return {
        "scenario": scenario.name,
        "source": scenario.source,
        "t_span": list(scenario.t_span),
        "initial": scenario.initial.kind,
        **out,
        "collided": result.fraction("collision"),
        "files": dict(files),
    }


def _print_basins(summary: Mapping[str, Any], seconds: float) -> None:
    from rich.table import Table
    from rich.text import Text

    out = console()
    level = f"{summary['confidence']:.0%}"
    t0, t1 = summary["t_span"]
    head = (
        f"{summary['scenario']}: basins of attraction from {summary['replicates']} random "
        f"starts ({summary['initial']}, seed {summary['seed']}), t = {t0:g}..{t1:g}"
    )
    out.print(Text(head), soft_wrap=True)
    if "law" in summary:
        out.print(Text(_law_line(summary["law"])), soft_wrap=True)
    table = Table()
    table.add_column("basin", overflow="fold")
    table.add_column("count", justify="right")
    table.add_column("fraction", justify="right")
    table.add_column(f"{level} interval", justify="right")
    table.add_column("mean radius", justify="right")
    table.add_column("median settle time", justify="right")
    for row in summary["basins"]:
        radius, settle = row["radius"], row["settle_time"]
        table.add_row(
            Text(row["basin"]),
            str(row["count"]),
            f"{row['fraction']:.3f}",
            _interval(row),
            "-" if radius is None else f"{radius:.6g}",
            "-" if settle is None else f"{settle:.4g}",
        )
    out.print(table)
    for row in summary.get("orbits", []):
        verdict = "stable" if row["stable"] else "unstable"
        out.print(
            Text(
                f"{row['label']}: period {row['period']:.6g}, precession "
                f"{row['precession']:.6g} rad, index shift {row['index_shift']}, {verdict} "
                f"(largest multiplier {row['largest']:.4g}), shooting residual "
                f"{row['residual']:.2g}"
            ),
            soft_wrap=True,
        )
    totals = (
        f"settled on a circling equilibrium: {summary['settled']:.3f}; never settled "
        f"(spiral, periodic, not settled): {summary['never_settled']:.3f}; collided: "
        f"{summary['collided']:.3f}"
    )
    out.print(Text(totals), soft_wrap=True)
    rate = summary["replicates"] / seconds if seconds > 0 else math.inf
    out.print(Text(f"{summary['replicates']} runs in {seconds:.1f} s ({rate:.3g} runs/s)"))
    for kind, path in summary["files"].items():
        out.print(Text(f"wrote {kind}: {path}"), soft_wrap=True)


@command("basins")
@scenario_argument
@click.option(
    "--replicates",
    type=click.IntRange(min=1),
    default=1000,
    show_default=True,
    help="Random starts.",
)
@click.option(
    "--seed",
    type=click.IntRange(min=0),
    default=None,
    help="Root seed of the starts [default: the scenario's initial.seed, else drawn and printed].",
)
@scheduler_option
@click.option(
    "--orbits",
    "name_orbits",
    is_flag=True,
    help="Name every periodic run by the periodic orbit it approaches (P1, P2, ... by share; "
    "the periodic runs are run again and their orbits refined).",
)
@out_dir_option("the bar plot NAME-basins.png")
@json_option("Print the basins (BasinResult.to_dict()) as JSON on stdout (and nothing else).")
@format_option
@quiet_force_options
def basins_command(
    scenario: str,
    replicates: int,
    seed: int | None,
    scheduler: str | None,
    name_orbits: bool,
    out_dir: str | None,
    as_json: bool,
    table_format: str,
    quiet: bool,
    force: bool,
) -> None:
    """Basins of attraction of SCENARIO's parameter point, from random starts.

    Runs the scenario's parameters from --replicates random initial conditions (its [initial]
    recipe: kind "random", or "ring" with jitter, with a fresh seed per start from --seed),
    over its time span with its integrator (RK4 at integrator.dt, or dopri5 at its rtol and
    atol; a scipy method is refused), classifies each run and prints which
    fraction settles on which circling equilibrium, which never settles (spirals, periodic,
    not settled) and which collide, each with its Wilson interval. Writes the bar plot
    NAME-basins.png. SCENARIO is a TOML scenario file or a shipped one (circling); its [law]
    table (another law, pursuit graph, moving or several beacons) is run as it says, a
    circling run then named by an equilibrium only where the paper's closed forms hold.
    With --orbits a periodic run is named by the periodic orbit it approaches, e.g.
    "periodic orbit P1 (T = 18.25, phi = 0.80)" (period T, precession phi in rad), for the
    paper's law with one beacon at rest; elsewhere it stays "periodic".
    """
    from ..errors import DistributedError
    from .paper import load_named_scenario

    one_output(as_json, table_format)
    with reworded(_basins_error):
        loaded = load_named_scenario(scenario)
        _check_scheduler(scheduler)
    import time

    from ..ensembles import basins

    folder = output_folder(out_dir, loaded)
    figure = folder / f"{loaded.output['name']}-basins.png"
    refuse_existing([figure], force)
    with cannot_write(f"cannot write the figure to {str(figure)!r}"):  # before the work
        folder.mkdir(parents=True, exist_ok=True)
    bar = _SweepBar(f"basins {loaded.name}", quiet=quiet)
    start = time.perf_counter()
    try:
        with bar:
            result = basins(
                loaded, replicates, seed=seed, scheduler=scheduler, progress=bar,
                orbits=name_orbits,
            )  # fmt: skip
    except KeyboardInterrupt:
        _interrupted(bar, None)
    except DistributedError as err:
        raise _unfinished(err, None) from None
    except BeaconPursuitError as err:
        raise Failure(_basins_error(err)) from None
    except (OSError, RuntimeError) as err:
        if scheduler is None:
            raise
        raise Failure(f"--scheduler {scheduler}: Dask failed: {err}") from None
    seconds = time.perf_counter() - start
    from ..views.plots import plot_basins, save_figure

    with cannot_write(f"cannot write the figure to {str(figure)!r}"):
        save_figure(plot_basins(result).figure, figure)
    summary = _basins_summary(result, loaded, {"figure": str(figure)})
    summary["wall_time"] = seconds
    if as_json:
        echo_json(summary)
    elif table_format != "table":
        columns = ("basin", "count", "fraction", "ci_low", "ci_high", "radius", "settle_time")
        dict_rows(columns, summary["basins"], table_format)
    else:
        _print_basins(summary, seconds)


# -- sweep-plot -----------------------------------------------------------------------------------


class _Fixed(click.ParamType):
    """``NAME=VALUE``: a grid dimension held at (the grid value nearest) VALUE."""

    name = "NAME=VALUE"

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        if isinstance(value, tuple):
            return value
        name, sep, number = (part.strip() for part in str(value).partition("="))
        if not sep or not name:
            self.fail(f"expected NAME=VALUE, got {value!r}", param, ctx)
        from ..files.toml import eval_angle

        try:
            return name, eval_angle(number)
        except ValueError as err:
            self.fail(f"{name}: VALUE must be a number or an angle like pi/4 ({err})", param, ctx)


def _read_results(path: str) -> Any:
    """A sweep's dataset from its store, or from a NetCDF file that ``sweep --nc`` wrote."""
    if os.path.isfile(path):
        from ..files.store import read_netcdf

        try:
            ds = read_netcdf(path)
        except (OSError, ValueError) as err:
            raise Failure(f"cannot read {path!r} as a NetCDF sweep file: {err}") from None
        if "basin_fraction" not in ds:
            raise Failure(f"{path!r} is not a sweep's NetCDF file (no basin_fraction)")
        return ds
    from ..ensembles import read_sweep

    return read_sweep(path)


@command("sweep-plot")
@click.argument("results", metavar="RESULTS")
@figure_option("outcome-map.png")
@click.option(
    "--x",
    "x",
    metavar="NAME",
    default=None,
    help="Horizontal parameter [default: the first grid axis].",
)
@click.option(
    "--y", "y", metavar="NAME", default=None, help="Vertical parameter [default: the second]."
)
@click.option(
    "--basin",
    metavar="BASIN",
    default=None,
    help='Draw the fraction of this basin (e.g. "collision") instead of the most frequent basin.',
)
@click.option(
    "--at",
    "fixed",
    type=_Fixed(),
    multiple=True,
    help="Hold a third grid parameter at its grid value nearest VALUE, e.g. --at mu=1 "
    "(repeat for each parameter besides --x and --y).",
)
@force_option
def sweep_plot_command(
    results: str,
    out_file: str,
    x: str | None,
    y: str | None,
    basin: str | None,
    fixed: tuple[tuple[str, float], ...],
    force: bool,
) -> None:
    """Draw the outcome map of a sweep over two of its grid parameters.

    RESULTS is the store of "beaconpursuit sweep" (or its --nc file). Each grid point takes
    the colour of its most frequent basin, paler the smaller that basin's share; --basin
    draws one basin's fraction instead. A sweep of more than two parameters needs --at for
    the others; an unfinished store is drawn from the runs computed so far.
    """
    bad = figure_suffix_error("--out", out_file)
    if bad:
        raise Failure(bad)
    refuse_existing([out_file], force)
    ds = _read_results(results)
    dims = [d for d in ds["basin_fraction"].dims if d != "basin"]
    for name, value in fixed:
        if name not in dims:
            raise Failure(f"--at {name}: not a grid parameter of {results!r}; its grid is {dims}")
        ds = ds.sel({name: value}, method="nearest")
    left = [d for d in dims if d not in dict(fixed)]
    if dims == ["point"]:
        raise Failure(f"{results!r} is a sweep of listed [[points]], not a grid: it has no map")
    if len(left) < 2:
        after = " after --at" if fixed else ""
        raise Failure(f"a map needs two grid parameters; {results!r} varies {left}{after}")
    from ..views.plots import plot_outcome_map, save_figure

    names = {"x": "--x", "y": "--y", "basin": "--basin", "select": "--at", "dataset": "RESULTS"}
    with reworded(names), cannot_write(f"cannot write the figure to {out_file!r}"):
        ax = plot_outcome_map(ds, x, y, basin=basin)
        path = save_figure(ax.figure, out_file)
    # The axes plot_outcome_map chose: x the first grid dimension, y the next other one.
    x = x or left[0]
    y = y or next(d for d in left if d != x)
    runs, total = int(ds["runs"].sum()), int(ds["runs"].size) * int(ds.sizes["replicate"])
    held = "".join(f", {k} = {float(ds[k]):.6g}" for k, _ in fixed)
    shown = f"fraction of {basin}" if basin else "most frequent basin"
    click.echo(f"outcome map ({shown}) over {x} x {y}{held}: {runs} of {total} runs computed")
    click.echo(f"wrote figure: {path}")
