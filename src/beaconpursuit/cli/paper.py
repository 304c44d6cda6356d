"""The paper rebuilt and runs as movies: ``figure``, ``reproduce``, ``report``, ``animate``.

The commands put :mod:`beaconpursuit.views.figures`, :mod:`beaconpursuit.views.report` and
:mod:`beaconpursuit.views.animate` on the command line. ``run --animate`` (in :mod:`.run`)
shares :func:`movie_target`, :func:`write_movie` and :func:`movie_errors` with ``animate``.

The figure names and formats are kept here as static tuples, so that ``--help`` and the
argument check import no matplotlib; ``tests/cli/test_cli_paper.py`` checks that they equal the
registry's. Long work shows a rich progress bar on stderr, erased once done (and not drawn
at all off a terminal), so stdout holds only the listing or the JSON.
"""

from __future__ import annotations

import contextlib
import math
import os.path
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from ..errors import BeaconPursuitError, show_value
from .common import (
    Failure,
    cannot_write,
    command,
    console,
    echo_json,
    options_named,
    output_folder,
    refuse_existing,
)
from .options import (
    FLOAT_POSITIVE,
    force_option,
    json_option,
    out_dir_option,
    quiet_force_options,
    scenario_argument,
)
from .progress import ProgressBar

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


def _cannot_write(what: str, where: Any) -> Any:
    """:func:`~.common.cannot_write` for ``what`` written to ``where``."""
    return cannot_write(f"cannot write {what} to {show_value(str(where))}")


# -- figure ---------------------------------------------------------------------------------------


def _figure_target(name: str, out_file: str | None, fmt: str | None) -> tuple[str, str]:
    """The file and format of ``figure``: ``--out`` and ``--format``, else ``NAME.png``.

    Raises
    ------
    Failure
        For an ``--out`` without a figure suffix and no ``--format``, or the two disagreeing.
    """
    if out_file is None:
        fmt = fmt or _FIGURE_FORMATS[0]
        return f"{name}.{fmt}", fmt
    suffix = os.path.splitext(out_file)[1].lower().lstrip(".")
    if fmt is None:
        if suffix not in _FIGURE_FORMATS:
            raise Failure(
                f"--out must end in {', '.join('.' + f for f in _FIGURE_FORMATS)} (or give "
                f"--format), got {show_value(out_file)}"
            )
        return out_file, suffix
    if suffix in _FIGURE_FORMATS and suffix != fmt:
        raise Failure(f"--format {fmt} disagrees with the suffix of --out {show_value(out_file)}")
    return (out_file if suffix == fmt else f"{out_file}.{fmt}"), fmt


def _print_figure(result: FigureResult, path: Path) -> None:
    from rich.table import Table
    from rich.text import Text

    from ..views.figures import format_value
    from ..views.paper_labels import in_words

    out = console()
    shown = in_words(result.label)
    label = f" ({shown})" if result.label and not result.title.startswith(shown) else ""
    table = Table(title=Text(f"{result.name}{label}: {result.title}"))
    table.add_column("number")
    table.add_column("value", justify="right", overflow="fold")
    table.add_column("meaning")
    for key, value in result.numbers.items():
        table.add_row(Text(key), Text(format_value(value)), Text(result.meanings[key]))
    out.print(table)
    out.print(Text(f"rebuilt from {result.scenario}"), soft_wrap=True)
    out.print(Text(f"wrote figure: {path}"), soft_wrap=True)


@command("figure")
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
@json_option("Print the figure's numbers (FigureResult.to_dict()) and file as JSON on stdout.")
@force_option
def figure_command(
    name: str,
    out_file: str | None,
    fmt: str | None,
    as_json: bool,
    force: bool,
) -> None:
    """Rebuild the paper figure NAME and print every number it shows.

    \b
    NAME is one of
      circling                 Figure 2: ten agents reach Theorem 1's orbit
      shape-variables          the shape variables of that run, with the equilibrium values
      binary-tree              Figure 3: the solution tree of Theorem 1
      pure-shape-trajectories  Figure 4: a spiral on M_2
      phase-portrait           Figure 5: the reduced flow on M_2
      stability-map            Theorem 2: stability over (alpha, alpha_0)

    Each is rebuilt from its shipped scenario (examples/circling.toml or examples/spiral.toml).
    Prints a table of the numbers the figure shows or is drawn from, each with what it is,
    and the file written.
    """
    target, fmt = _figure_target(name, out_file, fmt)
    refuse_existing([target], force)
    from ..views.figures import build_figure

    result = build_figure(name)
    with _cannot_write("the figure", target):
        path = result.save(target, format=fmt)
    if as_json:
        echo_json({**result.to_dict(), "file": str(path)})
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
@click.option(
    "--out", "out_dir", metavar="DIR", required=True,
    help="Folder for the figures and the report (created if missing).",
)  # fmt: skip
@quiet_force_options
def reproduce_command(out_dir: str, quiet: bool, force: bool) -> None:
    """Rebuild every paper figure and write the theory-beside-simulation report.

    Writes DIR/figures/NAME.png for each figure of "beaconpursuit figure", DIR/report.md
    (linking them), DIR/report.html (one self-contained page, figures embedded) and
    DIR/numbers.json (every number of every figure and claim), lists them and prints whether
    each claim of the paper agrees with its simulation.
    """
    import time

    from ..views.figures import FIGURES
    from ..views.report import REPORT_FILES, reproduce

    out = Path(out_dir)
    targets = [out / "figures" / f"{name}.png" for name in FIGURES]
    refuse_existing([*targets, *(out / name for name in REPORT_FILES)], force)
    start = time.perf_counter()
    # reproduce reports one step per shipped run (2), per figure, and one for the claims.
    bar = _Bar("reproducing", total=2 + len(FIGURES) + 1, quiet=quiet)
    with _cannot_write("the report", out_dir), bar:
        written = reproduce(out_dir, progress=bar.step)
    seconds = time.perf_counter() - start
    _print_files(written)
    numbers = [p for p in written if p.name == "numbers.json"]
    if numbers:
        _print_claims(numbers[0])
    figures = sum(p.parent.name == "figures" for p in written)
    click.echo(f"reproduced {figures} figures in {seconds:.1f} s")


@command("report")
@scenario_argument
@out_dir_option("the report")
@quiet_force_options
def report_command(scenario: str, out_dir: str | None, quiet: bool, force: bool) -> None:
    """Run SCENARIO and write its report: theory beside simulation.

    SCENARIO is a TOML scenario file, or the name of a shipped one (circling, spiral). Writes
    NAME.png (the run), NAME-report.md and NAME-report.html (self-contained): the run, the
    circling equilibrium of Theorem 1 it reaches beside the simulated radius and angular speed
    with Theorem 2's verdict, and its pure-shape manifold M_k if it starts on one.
    """
    from ..views.report import scenario_report

    loaded = load_named_scenario(scenario)
    folder = output_folder(out_dir, loaded)
    names = (".png", "-report.md", "-report.html")  # views.report.scenario_report's files
    refuse_existing([folder / f"{loaded.name}{end}" for end in names], force)
    # scenario_report reports three steps: the run, Theorems 1-2, the manifolds.
    bar = _Bar(f"report {loaded.name}", total=3, quiet=quiet)
    with _cannot_write("the report", folder), bar:
        written = scenario_report(loaded, folder, progress=bar.step)
    _print_files(written)


def load_named_scenario(scenario: str) -> Any:
    """The scenario file SCENARIO, or the shipped scenario of that name (circling, spiral)."""
    from ..files.scenario import load_scenario
    from ..views.figures import SHIPPED_SCENARIOS, shipped_scenario

    if scenario in SHIPPED_SCENARIOS and not os.path.exists(scenario):
        return shipped_scenario(scenario)
    return load_scenario(scenario)


# -- movies ---------------------------------------------------------------------------------------


def movie_target(option: str, file: str | None, default: Path, *, need_video: bool) -> Path:
    """The movie's path: FILE, else ``default`` with .mp4 when the video extra is there, else .gif.

    Checked before any work is done. ``need_video``: also refuse an .mp4 FILE without the
    video extra here (``run``, so as not to simulate in vain; ``animate`` lets the library's
    :class:`~beaconpursuit.views.animate.VideoUnavailableError` say it, before any frame).

    Raises
    ------
    Failure
        For a suffix other than .mp4 or .gif, or (``need_video``) .mp4 without the extra.
    """
    from ..views.animate import movie_suffix, video_available

    if file is None:
        return default.with_name(default.name + movie_suffix())
    suffix = os.path.splitext(file)[1].lower().lstrip(".")
    if suffix not in _MOVIE_FORMATS:
        raise Failure(
            f"{option} must end in {' or '.join('.' + f for f in _MOVIE_FORMATS)}, got "
            f"{show_value(file)}"
        )
    if need_video and suffix == "mp4" and not video_available():
        raise Failure(
            f"{option} {show_value(file)}: MP4 needs the ffmpeg binary of the imageio-ffmpeg "
            "wheel, which is not installed: pip install 'beaconpursuit[video]' (or write a .gif)"
        )
    return Path(file)


def write_movie(
    traj: Trajectory,
    out: Path,
    *,
    fps: float = 25.0,
    trail: float = 10.0,
    max_frames: int = 300,
    quiet: bool = False,
) -> Animation:
    """Render ``traj`` to ``out`` with a progress bar; ``trail`` inf draws the whole past.

    Raises what :func:`~beaconpursuit.views.animate.animate` raises; :func:`movie_errors`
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


@contextlib.contextmanager
def movie_errors(out: Path) -> Iterator[None]:
    """The errors of :func:`write_movie` as one line, naming options, not arguments."""
    with _cannot_write("the movie", out):
        try:
            yield
        except BeaconPursuitError as err:
            raise Failure(options_named(str(err), _MOVIE_OPTIONS)) from None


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
    "--fps", type=FLOAT_POSITIVE, default=25.0, show_default=True, help="Frames per second."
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
@quiet_force_options
def animate_command(
    result: str,
    out_file: str | None,
    fps: float,
    trail: float,
    max_frames: int,
    quiet: bool,
    force: bool,
) -> None:
    """Write a movie of the run in RESULT.nc (a NetCDF file of "beaconpursuit run").

    Each agent with its trail and heading, the beacon, the orbit of Theorem 1 when the run
    ends on a circling equilibrium, and the time. MP4 (H.264) needs the ffmpeg binary of the
    imageio-ffmpeg wheel: pip install 'beaconpursuit[video]'; GIF always works.
    """
    if math.isnan(trail):
        raise Failure("--trail must be a duration >= 0 or inf, got nan")
    target = movie_target("--out", out_file, Path(result).with_suffix(""), need_video=False)
    refuse_existing([target], force)
    from ..files.store import read_trajectory

    try:
        traj = read_trajectory(result)
    except FileNotFoundError:
        raise Failure(f"result file not found: {show_value(result)}") from None
    except (OSError, ValueError) as err:  # a BeaconPursuitError that is a ValueError too
        raise Failure(f"cannot read {show_value(result)} as a NetCDF result file: {err}") from None
    with movie_errors(target):
        movie = write_movie(traj, target, fps=fps, trail=trail, max_frames=max_frames, quiet=quiet)
    click.echo(f"wrote movie: {movie.path}")
    if not quiet:
        click.echo(_movie_line(movie))
