"""The paper rebuilt and runs as movies: ``figure``, ``reproduce``, ``report``, ``animate``.

The commands put :mod:`beaconpursuit.views.figures`, :mod:`beaconpursuit.views.report` and
:mod:`beaconpursuit.views.animate` on the command line. ``run --animate`` (in :mod:`.run`)
shares :func:`_movie_target` and :func:`_write_movie` with ``animate``.

The figure names and formats are kept here as static tuples, so that ``--help`` and the
argument check import no matplotlib; ``tests/cli/test_cli_paper.py`` checks that they equal the
registry's. Long work shows a rich progress bar on stderr, erased once done (and not drawn
at all off a terminal), so stdout holds only the listing or the JSON.
"""

from __future__ import annotations

import math
import os.path
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from ..errors import show_value
from ._common import (
    _CONTEXT,
    _FLOAT_POSITIVE,
    _console,
    _echo_json,
    _fail,
    _options_named,
    command,
    force_option,
    refuse_existing,
)
from .progress import ProgressBar, quiet_option

if TYPE_CHECKING:  # pragma: no cover
    from ..simulation.trajectory import Trajectory
    from ..views.animate import Animation
    from ..views.figures import FigureResult

_FIGURE_NAMES = (
    "circling",
    "shape-variables",
    "binary-tree",
    "pure-shape-trajectories",
    "phase-portrait",
    "stability-map",
)
"""``beaconpursuit.views.figures.figure_names()``, in the registry's order."""

_FIGURE_FORMATS = ("png", "svg", "pdf")
"""``beaconpursuit.views.figures.FIGURE_FORMATS``."""

_MOVIE_FORMATS = ("mp4", "gif")
"""``beaconpursuit.views.animate.MOVIE_FORMATS``."""

# The library's argument names in its messages -> this command line's options.
_MOVIE_OPTIONS = {"fps": "--fps", "trail": "--trail", "max_frames": "--max-frames"}

# What each file that reproduce and report write is, by suffix.
_FILE_KINDS = {
    ".png": "figure",
    ".svg": "figure",
    ".pdf": "figure",
    ".md": "report (Markdown)",
    ".html": "report (HTML)",
    ".json": "numbers",
}


_Bar = ProgressBar
"""The progress bar of the long paper commands (the one helper of :mod:`.progress`)."""


def _print_files(paths: list[Path]) -> None:
    for path in paths:
        kind = _FILE_KINDS.get(path.suffix.lower(), "file")
        click.echo(f"wrote {kind}: {path}")


def _write_error(what: str, where: Any, err: OSError) -> str:
    return f"cannot write {what} to {show_value(str(where))}: {err.strerror or err}"


# -- figure ---------------------------------------------------------------------------------------


def _figure_target(name: str, out_file: str | None, fmt: str | None) -> tuple[str, str]:
    """The file and format of ``figure``: ``--out`` and ``--format``, else ``NAME.png``.

    Raises
    ------
    click.BadParameter
        For an ``--out`` without a figure suffix and no ``--format``, or the two disagreeing.
    """
    if out_file is None:
        fmt = fmt or _FIGURE_FORMATS[0]
        return f"{name}.{fmt}", fmt
    suffix = os.path.splitext(out_file)[1].lower().lstrip(".")
    if fmt is None:
        if suffix not in _FIGURE_FORMATS:
            raise click.BadParameter(
                f"--out must end in {', '.join('.' + f for f in _FIGURE_FORMATS)} (or give "
                f"--format), got {show_value(out_file)}"
            )
        return out_file, suffix
    if suffix in _FIGURE_FORMATS and suffix != fmt:
        raise click.BadParameter(
            f"--format {fmt} disagrees with the suffix of --out {show_value(out_file)}"
        )
    return (out_file if suffix == fmt else f"{out_file}.{fmt}"), fmt


def _print_figure(result: FigureResult, path: Path) -> None:
    from rich.table import Table
    from rich.text import Text

    from ..views.figures import format_value

    console = _console()
    label = f" ({result.label})" if result.label else ""
    table = Table(title=Text(f"{result.name}{label}: {result.title}"))
    table.add_column("number")
    table.add_column("value", justify="right", overflow="fold")
    table.add_column("meaning")
    for key, value in result.numbers.items():
        table.add_row(Text(key), Text(format_value(value)), Text(result.meanings[key]))
    console.print(table)
    console.print(Text(f"rebuilt from {result.scenario}"), soft_wrap=True)
    console.print(Text(f"wrote figure: {path}"), soft_wrap=True)


@command("figure")
@click.command(context_settings=_CONTEXT)
@click.argument("name", metavar="NAME", type=click.Choice(_FIGURE_NAMES))
@click.option(
    "--out",
    "out_file",
    metavar="FILE",
    default=None,
    help="The figure file (.png, .svg or .pdf) [default: NAME.FORMAT in the current folder].",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(_FIGURE_FORMATS),
    default=None,
    help="File format [default: the suffix of --out, else png].",
)
@click.option(
    "--json",
    "as_json",
    is_flag=True,
    help="Print the figure's numbers (FigureResult.to_dict()) and file as JSON on stdout.",
)
@force_option
@click.pass_context
def figure_command(
    ctx: click.Context,
    name: str,
    out_file: str | None,
    fmt: str | None,
    as_json: bool,
    force: bool,
) -> None:
    """Rebuild the paper figure NAME and print every number it shows.

    \b
    NAME is one of
      circling                 fig:circling, Figure 2: ten agents reach Theorem 1's orbit
      shape-variables          the shape variables of that run, with the equilibrium values
      binary-tree              fig:tree_1: the solution tree of Theorem 1
      pure-shape-trajectories  fig:pureShapeTrajectories, Figure 4: a spiral on M_2
      phase-portrait           fig:phasePortrait, Figure 5: the reduced flow on M_2
      stability-map            Theorem 2: stability over (alpha, alpha_0)

    Each is rebuilt from its shipped scenario (examples/circling.toml or examples/spiral.toml).
    Prints a table of the numbers the figure shows or is drawn from, each with what it is,
    and the file written.
    """
    try:
        target, fmt = _figure_target(name, out_file, fmt)
    except click.BadParameter as err:
        _fail(ctx, err.message)
        return
    if refuse_existing(ctx, [target], force):
        return
    from ..errors import BeaconPursuitError
    from ..views.figures import build_figure

    try:
        result = build_figure(name)
    except BeaconPursuitError as err:
        _fail(ctx, err)
        return
    try:
        path = result.save(target, format=fmt)
    except OSError as err:
        _fail(ctx, _write_error("the figure", target, err))
        return
    if as_json:
        _echo_json({**result.to_dict(), "file": str(path)})
    else:
        _print_figure(result, path)


# -- reproduce and report -------------------------------------------------------------------------


def _print_claims(numbers_json: Path) -> None:
    """The verdict of each claim, from the ``numbers.json`` that reproduce has just written."""
    import json

    claims = json.loads(numbers_json.read_text(encoding="utf-8")).get("claims", [])
    agreed = sum(bool(c.get("agrees")) for c in claims)
    click.echo(f"claims: {agreed} of {len(claims)} agree with the simulation")
    for claim in claims:
        verdict = "agrees   " if claim.get("agrees") else "DISAGREES"
        click.echo(f"  {verdict} {claim.get('title', '')}")


@command("reproduce")
@click.command(context_settings=_CONTEXT)
@click.option(
    "--out",
    "out_dir",
    metavar="DIR",
    required=True,
    help="Folder for the figures and the report (created if missing).",
)
@quiet_option
@force_option
@click.pass_context
def reproduce_command(ctx: click.Context, out_dir: str, quiet: bool, force: bool) -> None:
    """Rebuild every paper figure and write the theory-beside-simulation report.

    Writes DIR/figures/NAME.png for each figure of "beaconpursuit figure", DIR/report.md
    (linking them), DIR/report.html (one self-contained page, figures embedded) and
    DIR/numbers.json (every number of every figure and claim), lists them and prints whether
    each claim of the paper agrees with its simulation.
    """
    import time

    from ..errors import BeaconPursuitError
    from ..views.figures import FIGURES
    from ..views.report import REPORT_FILES, reproduce

    out = Path(out_dir)
    targets = [out / "figures" / f"{name}.png" for name in FIGURES]
    if refuse_existing(ctx, [*targets, *(out / name for name in REPORT_FILES)], force):
        return
    start = time.perf_counter()
    # reproduce reports one step per shipped run (2), per figure, and one for the claims.
    try:
        with _Bar("reproducing", total=2 + len(FIGURES) + 1, quiet=quiet) as bar:
            written = reproduce(out_dir, progress=bar.step)
    except BeaconPursuitError as err:
        _fail(ctx, err)
        return
    except OSError as err:
        _fail(ctx, _write_error("the report", out_dir, err))
        return
    seconds = time.perf_counter() - start
    _print_files(written)
    numbers = [p for p in written if p.name == "numbers.json"]
    if numbers:
        _print_claims(numbers[0])
    figures = sum(p.parent.name == "figures" for p in written)
    click.echo(f"reproduced {figures} figures in {seconds:.1f} s")


@command("report")
@click.command(context_settings=_CONTEXT)
@click.argument("scenario", metavar="SCENARIO")
@click.option(
    "--out",
    "out_dir",
    metavar="DIR",
    default=None,
    help="Folder for the report [default: output.dir of the scenario, else ./out/NAME].",
)
@force_option
@click.pass_context
def report_command(ctx: click.Context, scenario: str, out_dir: str | None, force: bool) -> None:
    """Run SCENARIO and write its report: theory beside simulation.

    SCENARIO is a TOML scenario file, or the name of a shipped one (circling, spiral). Writes
    NAME.png (the run), NAME-report.md and NAME-report.html (self-contained): the run, the
    circling equilibrium of Theorem 1 it reaches beside the simulated radius and angular speed
    with Theorem 2's verdict, and its pure-shape manifold M_k if it starts on one.
    """
    from ..errors import BeaconPursuitError
    from ..files.scenario import load_scenario
    from ..views.figures import SHIPPED_SCENARIOS, shipped_scenario
    from ..views.report import scenario_report

    try:
        if scenario in SHIPPED_SCENARIOS and not os.path.exists(scenario):
            loaded = shipped_scenario(scenario)
        else:
            loaded = load_scenario(scenario)
    except BeaconPursuitError as err:
        _fail(ctx, err)
        return
    folder = Path(out_dir or loaded.output["dir"] or Path("out") / loaded.name)
    names = (".png", "-report.md", "-report.html")  # views.report.scenario_report's files
    if refuse_existing(ctx, [folder / f"{loaded.name}{end}" for end in names], force):
        return
    try:
        # scenario_report reports three steps: the run, Theorems 1-2, the manifolds.
        with _Bar(f"report {loaded.name}", total=3) as bar:
            written = scenario_report(loaded, folder, progress=bar.step)
    except BeaconPursuitError as err:
        _fail(ctx, err)
        return
    except OSError as err:
        _fail(ctx, _write_error("the report", folder, err))
        return
    _print_files(written)


# -- movies ---------------------------------------------------------------------------------------


def _movie_target(option: str, file: str | None, default: Path, *, need_video: bool) -> Path:
    """The movie's path: FILE, else ``default`` with .mp4 when the video extra is there, else .gif.

    Checked before any work is done. ``need_video``: also refuse an .mp4 FILE without the
    video extra here (``run``, so as not to simulate in vain; ``animate`` lets the library's
    :class:`~beaconpursuit.views.animate.VideoUnavailableError` say it, before any frame).

    Raises
    ------
    click.BadParameter
        For a suffix other than .mp4 or .gif, or (``need_video``) .mp4 without the extra.
    """
    from ..views.animate import movie_suffix, video_available

    if file is None:
        return default.with_name(default.name + movie_suffix())
    suffix = os.path.splitext(file)[1].lower().lstrip(".")
    if suffix not in _MOVIE_FORMATS:
        raise click.BadParameter(
            f"{option} must end in {' or '.join('.' + f for f in _MOVIE_FORMATS)}, got "
            f"{show_value(file)}"
        )
    if need_video and suffix == "mp4" and not video_available():
        raise click.BadParameter(
            f"{option} {show_value(file)}: MP4 needs the ffmpeg binary of the imageio-ffmpeg "
            f"wheel, "
            "which is not installed: pip install 'beaconpursuit[video]' (or write a .gif)"
        )
    return Path(file)


def _write_movie(
    traj: Trajectory,
    out: Path,
    *,
    fps: float = 25.0,
    trail: float = 10.0,
    max_frames: int = 300,
    quiet: bool = False,
) -> Animation:
    """Render ``traj`` to ``out`` with a progress bar; ``trail`` inf draws the whole past.

    Raises what :func:`~beaconpursuit.views.animate.animate` raises; :func:`_movie_error`
    words it for the command line.
    """
    from ..views.animate import animate

    with _Bar(f"movie {out.name}", quiet=quiet, unit="frames") as bar:
        return animate(
            traj,
            out,
            fps=fps,
            trail=None if math.isinf(trail) else trail,
            max_frames=max_frames,
            progress=bar.count,
        )


def _movie_error(err: BaseException, out: Path) -> str:
    """The one line for an error of :func:`_write_movie`, naming options, not arguments."""
    if isinstance(err, OSError):
        return _write_error("the movie", out, err)
    return _options_named(str(err), _MOVIE_OPTIONS)


def _movie_line(movie: Animation) -> str:
    times = movie.times
    width, height = movie.size
    orbit = (
        f"Theorem 1 orbit drawn, rho_b = {movie.orbit.rho_b:.9g}"
        if movie.orbit is not None
        else "no circling orbit reached"
    )
    return (
        f"{movie.frames} frames of t = {times[0]:g}..{times[-1]:g} at {movie.fps:g} fps, "
        f"{width}x{height}, {movie.format} by {movie.writer}; {orbit}"
    )


@command("animate")
@click.command(context_settings=_CONTEXT)
@click.argument("result", metavar="RESULT.nc")
@click.option(
    "--out",
    "out_file",
    metavar="FILE",
    default=None,
    help="The movie: .mp4 (needs the [video] extra) or .gif [default: RESULT's name beside it, "
    ".mp4 when the video extra is installed, else .gif].",
)
@click.option(
    "--fps", type=_FLOAT_POSITIVE, default=25.0, show_default=True, help="Frames per second."
)
@click.option(
    "--trail",
    type=click.FloatRange(min=0.0),
    default=10.0,
    show_default=True,
    help="Length of each agent's trail in time units; 0: none, inf: the whole past.",
)
@click.option(
    "--max-frames",
    type=click.IntRange(min=1),
    default=300,
    show_default=True,
    help="At most this many frames, evenly spaced over the saved times.",
)
@force_option
@click.pass_context
def animate_command(
    ctx: click.Context,
    result: str,
    out_file: str | None,
    fps: float,
    trail: float,
    max_frames: int,
    force: bool,
) -> None:
    """Write a movie of the run in RESULT.nc (a NetCDF file of "beaconpursuit run").

    Each agent with its trail and heading, the beacon, the orbit of Theorem 1 when the run
    ends on a circling equilibrium, and the time. MP4 (H.264) needs the ffmpeg binary of the
    imageio-ffmpeg wheel: pip install 'beaconpursuit[video]'; GIF always works.
    """
    from ..errors import BeaconPursuitError

    try:
        if math.isnan(trail):
            raise click.BadParameter("--trail must be a duration >= 0 or inf, got nan")
        target = _movie_target("--out", out_file, Path(result).with_suffix(""), need_video=False)
    except click.BadParameter as err:
        _fail(ctx, err.message)
        return
    if refuse_existing(ctx, [target], force):
        return
    from ..files.store import read_trajectory

    try:
        traj = read_trajectory(result)
    except FileNotFoundError:
        _fail(ctx, f"result file not found: {show_value(result)}")
        return
    except (OSError, ValueError) as err:
        _fail(ctx, f"cannot read {show_value(result)} as a NetCDF result file: {err}")
        return
    except BeaconPursuitError as err:
        _fail(ctx, err)
        return
    try:
        movie = _write_movie(traj, target, fps=fps, trail=trail, max_frames=max_frames)
    except (BeaconPursuitError, OSError) as err:
        _fail(ctx, _movie_error(err, target))
        return
    click.echo(f"wrote movie: {movie.path}")
    click.echo(_movie_line(movie))
