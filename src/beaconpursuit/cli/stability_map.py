"""``beaconpursuit stability-map``: the leftmost equilibrium's stability over two parameters."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import click

from ..errors import BeaconPursuitError, show_value
from .common import (
    Failure,
    cannot_write,
    command,
    dict_rows,
    echo_json,
    figure_suffix_error,
    one_output,
    refuse_existing,
    reworded,
)
from .options import (
    FLOAT_OPEN_UNIT,
    FLOAT_POSITIVE,
    MAX_MAP_POINTS,
    Angle,
    Axis,
    figure_option,
    format_option,
    json_option,
    quiet_force_options,
    speed_option,
)
from .progress import ProgressBar

if TYPE_CHECKING:  # pragma: no cover
    from pathlib import Path

# The parameters a map may span (theory.stability.MAP_PARAMETERS; spelled out here so that
# --help imports nothing heavy, and held equal by a test).
_MAP_AXES = ("alpha", "alpha0", "lam", "mu", "m", "n")
_INTEGER_AXES = ("m", "n")


def _write_dataset(ds: Any, path: Path) -> None:
    from ..files.store import write_dataset

    write_dataset(ds, path)


# --variable -> the Dataset variable plot_stability_map draws ("margin": the deprecated alias).
_PLOTTED = {"spectral-abscissa": "spectral_abscissa", "margin": "spectral_abscissa",
            "verdict": "verdict", "frequency": "frequency", "mode": "mode"}  # fmt: skip
_SUMMARY_FRACTIONS = ("points", "exists", "stable", "marginal", "unstable", "collision_free_stable")
"""The summary's numbers in the row of --format csv/tsv (fractions of the grid, but points)."""

_BAND_POINTS = 500_000
"""Grid points of one band of rows of a large map (about a quarter second): the bar moves
once a band."""


@command("stability-map")
@click.option(
    "--x",
    "x_axis",
    type=Axis(_MAP_AXES, _INTEGER_AXES),
    required=True,
    help=f"Horizontal axis, e.g. alpha=-pi:pi:400; NAME one of {', '.join(_MAP_AXES)}.",
)
@click.option(
    "--y",
    "y_axis",
    type=Axis(_MAP_AXES, _INTEGER_AXES),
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
    "--lam", type=FLOAT_OPEN_UNIT, default=None, help="lambda in (0, 1) (unless an axis)."
)
@click.option(
    "--alpha", type=Angle(), default=None, help="Neighbour offset, e.g. pi/6 (unless an axis)."
)
@click.option(
    "--alpha0", type=Angle(), default=None, help="Beacon offset, e.g. pi/4 (unless an axis)."
)
@click.option(
    "--mu", type=FLOAT_POSITIVE, default=None, help="Gain mu (unless an axis) [default: 1]."
)
@speed_option
@click.option(
    "--tol",
    type=FLOAT_POSITIVE,
    default=1e-7,
    show_default=True,
    help="Half-width of the marginal band of the spectral abscissa.",
)
@click.option(
    "--variable",
    type=click.Choice(["spectral-abscissa", "verdict", "frequency", "mode", "margin"]),
    default="spectral-abscissa",
    show_default=True,
    help="What the heat map shows (margin: a deprecated alias of spectral-abscissa).",
)
@figure_option("stability-map.png")
@click.option("--nc", "nc_file", metavar="FILE", default=None, help="Also write the map (NetCDF).")
@json_option("Print the summary as JSON.")
@format_option
@quiet_force_options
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
    table_format: str,
    quiet: bool,
    force: bool,
) -> None:
    """Map the stability of the leftmost equilibrium over two parameters (closed form).

    Each axis is NAME=LO:HI:COUNT (LO, HI may be angles such as -pi or 7pi/12); the other
    parameters are fixed by their options. Draws the spectral abscissa (largest real part of the
    eigenvalues; blue stable, red unstable, grey: no equilibrium) with the existence boundary
    and the line spectral abscissa = 0, and prints the fractions of the grid where the
    equilibrium exists and is stable. Example:

    \b
      beaconpursuit stability-map --x alpha=-pi:pi:400 --y alpha0=-pi:pi:400 \\
          --n 10 --m 1 --lam 0.5 --out map.png --nc map.nc

    A large map shows a progress bar on stderr when it is a terminal (not with --quiet).
    """
    (xname, xv), (yname, yv) = x_axis, y_axis
    bad_out = figure_suffix_error("--out", out_file)
    if bad_out:
        raise Failure(bad_out)
    one_output(as_json, table_format)
    refuse_existing([out_file], force)
    refuse_existing([nc_file], force, "--nc")
    if xname == yname:
        raise Failure(f"--x and --y must name different parameters, both are {show_value(xname)}")
    fixed = {"n": n, "m": m, "lam": lam, "alpha": alpha, "alpha0": alpha0, "mu": mu}
    for name, value in fixed.items():
        axis = "--x" if name == xname else "--y" if name == yname else None
        if axis and value is not None:
            raise Failure(f"--{name} is given, but {name} is the {axis} axis")
        if not axis and value is None and name != "mu":
            raise Failure(f"--{name} is required (it is not an axis of --x or --y)")
    if xv.size * yv.size > MAX_MAP_POINTS:
        raise Failure(f"--x and --y span {xv.size * yv.size} points; at most {MAX_MAP_POINTS}")
    import time

    import numpy as np

    from ..theory.stability import VERDICTS, stability_map

    kwargs = {k: v for k, v in fixed.items() if v is not None and k not in (xname, yname)}
    if "mu" not in (xname, yname):
        kwargs.setdefault("mu", 1.0)
    points = int(xv.size * yv.size)
    # Load the compiled kernels first (from numba's cache, or compile them), so that the rate
    # printed is the map's own; 64 x 64 reaches the kernels' parallel threshold.
    warm = (np.resize(xv, 64), np.resize(yv, 64)) if points >= 64 * 64 else (xv, yv)
    bands = max(1, min(int(yv.size), points // _BAND_POINTS))
    targets = [("figure", out_file)] + ([("netcdf", nc_file)] if nc_file else [])
    # the bar is erased on every way out (Ctrl-C too): rich hides the cursor while it draws
    names = {k: f"--{k}" for k in fixed}
    names.update({xname: f"--x {xname}", yname: f"--y {yname}"})
    with ProgressBar("stability map", quiet=quiet, unit="steps") as bar:
        with reworded(names):
            stability_map((xname, warm[0]), (yname, warm[1]), speed=speed, tol=tol, **kwargs)
            start = time.perf_counter()
            parts = []
            for k in range(bands):  # bands of rows, so that the bar moves; each point is its own
                rows = yv[int(yv.size) * k // bands : int(yv.size) * (k + 1) // bands]
                part = stability_map((xname, xv), (yname, rows), speed=speed, tol=tol, **kwargs)
                parts.append(part)
                if bands > 1:
                    bar.count(k + 1, bands + len(targets))
            if bands > 1:
                import xarray as xr

                ds = xr.concat(parts, dim=yname, combine_attrs="override")
            else:
                ds = parts[0]
            seconds = time.perf_counter() - start
        from pathlib import Path

        from .. import __version__
        from ..views.plots import plot_stability_map, save_figure

        ds.attrs.update(beaconpursuit_version=__version__, command=ctx.command_path)
        files: dict[str, str] = {}
        for done, (kind, file) in enumerate(targets, start=bands + 1):
            with cannot_write(f"cannot write {show_value(file)}", BeaconPursuitError):
                if kind == "figure":
                    ax = plot_stability_map(ds, variable=_PLOTTED[variable])
                    save_figure(ax.figure, Path(file))
                else:
                    _write_dataset(ds, Path(file))
            files[kind] = file
            if bands > 1:
                bar.count(done, bands + len(targets))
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
        echo_json(summary)
        return
    if table_format != "table":  # the summary as one row
        row = {
            "x": xname, "x_low": summary["x"]["low"], "x_high": summary["x"]["high"],
            "x_count": summary["x"]["count"], "y": yname, "y_low": summary["y"]["low"],
            "y_high": summary["y"]["high"], "y_count": summary["y"]["count"],
            **{k: summary[k] for k in _SUMMARY_FRACTIONS},
        }  # fmt: skip
        dict_rows(list(row), [row], table_format)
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
    if not quiet:
        click.echo(
            f"computed in {seconds:.3g} s: "
            + (f"{rate:.3g} grid points per second" if rate else "too fast to time")
        )
    for kind, path in files.items():
        click.echo(f"wrote {kind}: {path}")
