"""``beaconpursuit run``: simulate a scenario file, print its final state, write its results."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import click

from .common import (
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_STOPPED,
    Failure,
    cannot_write,
    command,
    dict_rows,
    echo_json,
    finite_or_none,
    one_output,
    output_folder,
    refuse_existing,
    reworded,
)
from .options import (
    format_option,
    json_option,
    out_dir_option,
    quiet_force_options,
    scenario_argument,
)
from .progress import ProgressBar

if TYPE_CHECKING:  # pragma: no cover
    from pathlib import Path

    from ..errors import BeaconPursuitError
    from ..files.scenario import Scenario
    from ..simulation.trajectory import Trajectory


def _write_netcdf(traj: Trajectory, path: Path) -> None:
    from ..files.store import write_netcdf

    write_netcdf(traj, path)


def _write_csv(traj: Trajectory, path: Path) -> None:
    from ..files.store import write_csv

    write_csv(traj, path)


def _write_figure(traj: Trajectory, path: Path) -> None:
    from ..views.plots import plot_run, save_figure

    save_figure(plot_run(traj), path)


# [output] switch -> (file suffix, writer); the order is the order of writing and reporting.
_WRITERS: Mapping[str, tuple[str, Callable[[Trajectory, Path], None]]] = {
    "netcdf": (".nc", _write_netcdf),
    "csv": (".csv", _write_csv),
    "png": (".png", _write_figure),
    "svg": (".svg", _write_figure),
}


def _summary(scenario: Scenario, traj: Trajectory, files: Mapping[str, str]) -> dict[str, Any]:
    """The run's outcome as plain Python: what the table shows and ``--json`` prints.

    Theorem 1's prediction (``equilibrium``) only where the paper's closed forms hold for the
    scenario's law, graph, beacons and lambda; elsewhere ``closed_forms`` says which
    assumption fails and ``beacon_groups`` gives what the run measures of each beacon's group.
    """
    fails = scenario.setup.closed_forms_apply(scenario.params)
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
                "orbit_radius": finite_or_none(radii[i]),
            }
            for i in range(traj.n)
        ],
        "beacon_distance": {
            "min": float(distances.min()),
            "max": float(distances.max()),
            "spread": float(distances.max() - distances.min()),
        },
        "collision": traj.collision.to_dict() if traj.collision else None,
        "equilibrium": _theorem1_prediction(scenario, traj) if fails is None else None,
        **(
            {}
            if fails is None
            else {
                "closed_forms": fails,
                "beacon_groups": _groups(scenario, traj),
                "numeric_equilibrium": _numeric(scenario, traj),
            }
        ),
        "files": dict(files),
    }


def _groups(scenario: Scenario, traj: Trajectory) -> list[dict[str, Any]]:
    """Each beacon's group at the end of the run: its agents, where the beacon is, and the
    mean and spread of their distances to it."""
    import numpy as np

    setup = scenario.setup
    resolved = setup.resolve(scenario.params)
    where = resolved.beacon_path([traj.t_final])[0]  # (K, 2)
    of = resolved.beacon_of
    end = traj.final_state[:, :2]
    distances = np.hypot(*(end - where[of]).T)
    out = []
    for k, beacon in enumerate(resolved.beacons):
        agents = np.flatnonzero(of == k)
        if not agents.size:
            continue
        d = distances[agents]
        out.append(
            {
                "beacon": k,
                "motion": beacon.kind,
                "position": [float(v) for v in where[k]],
                "agents": [int(i) for i in agents],
                "mean_distance": float(d.mean()),
                "spread": float(d.max() - d.min()),
            }
        )
    return out


def _numeric(scenario: Scenario, traj: Trajectory) -> dict[str, Any] | None:
    """Newton's relative equilibrium from the run's end state and its numeric stability
    (``theory.equilibria.numeric``), where the closed forms do not apply; None where there is
    none to look for (a moving beacon, or a run that did not finish)."""
    from ..errors import InvalidParameterError
    from ..system.beacons import Fixed
    from ..theory.equilibria.numeric import numeric_stability, relative_equilibrium

    setup = scenario.setup
    moving = setup.beacons is not None and any(not isinstance(b, Fixed) for b in setup.beacons)
    if moving or traj.status != "success":
        return None
    try:
        eq = relative_equilibrium(scenario.params, traj.final_state, setup=setup)
    except InvalidParameterError:
        return None
    out: dict[str, Any] = {"converged": eq.converged, "residual": eq.residual,
                           "message": eq.message}  # fmt: skip
    if eq.converged:
        st = numeric_stability(scenario.params, eq, setup=setup)
        out |= {
            "radius": [float(r) for r in eq.radius],
            "rates": [float(w) for w in eq.rates],
            "verdict": st.verdict,
            "spectral_abscissa": st.spectral_abscissa,
        }
    return out


def _numeric_line(num: Mapping[str, Any]) -> str:
    """The numeric relative equilibrium in one line."""
    if not num["converged"]:
        return (
            "numeric relative equilibrium: none about the beacons near the end state (Newton's "
            f"residual {num['residual']:.3g})"
        )
    r, w = num["radius"], num["rates"]
    return (
        f"numeric relative equilibrium from the end state: distances to the beacons "
        f"{min(r):.9g} .. {max(r):.9g}, turning rates {min(w):.6g} .. {max(w):.6g}; "
        f"{num['verdict']} (spectral abscissa {num['spectral_abscissa']:.3g})"
    )


def _paper_view(scenario: Scenario, traj: Trajectory) -> tuple[Any, Any]:
    """The final state and parameters as the paper's system: the agents in pursuit order
    (a single cycle through all agents is the ring i + 1 relabelled) and the beacon at rest
    where the setup puts it."""
    import dataclasses

    from ..system.model import as_graph

    setup, params = scenario.setup, traj.params
    state = traj.final_state
    order = list(as_graph(setup.graph, params.n).ring_order() or range(params.n))
    if order != list(range(params.n)):
        state = state[order]
        params = dataclasses.replace(
            params, **{f: getattr(params, f)[order] for f in _AGENT_FIELDS}
        )
    if setup.beacons is not None:  # one beacon at rest (the closed forms hold)
        params = dataclasses.replace(params, beacon=setup.beacons[0].position(0.0))
    return state, params


_AGENT_FIELDS = ("mu", "mu_b", "alpha", "alpha_b", "speed")


_ALL_BRANCHES_UP_TO = 12
"""Up to this n, a run that reaches no equilibrium is told whether any exists on any branch."""


def _theorem1_prediction(scenario: Scenario, traj: Trajectory) -> dict[str, Any] | None:
    """Theorem 1 beside the simulation: the circling equilibrium nearest the final state.

    ``None`` when Theorem 1 does not apply (A1-A3 fail) or the run did not end normally.
    """
    if not (traj.success and traj.params.satisfies_a1_a3()):
        return None
    from ..theory.equilibria import identify_equilibrium

    state, params = _paper_view(scenario, traj)
    match = identify_equilibrium(state, params)
    eq = match.equilibrium
    distances = traj.beacon_distances()[-1]
    reason = match.reason
    if eq is None:
        from ..theory.equilibria import find_equilibria

        # every branch only while 2^n sign patterns stay few: a proof of none costs them all
        every = traj.n <= _ALL_BRANCHES_UP_TO
        found = find_equilibria(params, branch="all" if every else "leftmost", limit=1)
        if not len(found):
            # none exists: say so, and which condition of Theorem 1 fails
            where = "" if every else " on the leftmost branch"
            reason = (
                f"no circling equilibrium exists{where} for these parameters: "
                + found.reason.split(": ", 1)[-1]
            )
    return {
        "reached": bool(match.matched),
        "label": eq.label if eq is not None else None,
        "predicted": eq.to_dict() if eq is not None else None,
        "simulated_rho_b": float(distances.mean()),
        "shape_distance": finite_or_none(match.distance),
        "reason": reason,
    }


def run_error(err: BeaconPursuitError) -> str:
    """A ``simulate`` error on a scenario's values, with the scenario's key paths."""
    from ..files.scenario import simulate_error

    return simulate_error(err)


def _print_summary(summary: Mapping[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console(highlight=False)
    table = Table(title=f"{summary['scenario']}: final state at t = {summary['t_final']:g}")
    table.add_column("agent", justify="right")
    table.add_column("beacon distance rho_ib", justify="right")
    table.add_column(summary.get("rho_label", "rho_i (to agent i+1)"), justify="right")
    table.add_column("orbit radius 1/|u_i|", justify="right")
    for row in summary["agents"]:
        radius = row["orbit_radius"]
        table.add_row(
            str(row["agent"] + 1),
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
            reason = eq["reason"]
            if not reason.startswith("no circling equilibrium exists"):
                reason = f"no circling equilibrium reached: {reason}"
            console.print(f"Theorem 1: {reason}", soft_wrap=True)
    if summary.get("closed_forms"):
        console.print(f"closed forms do not apply: {summary['closed_forms']}", soft_wrap=True)
    for group in summary.get("beacon_groups", ()):
        console.print(_group_line(group), soft_wrap=True)
    if summary.get("numeric_equilibrium"):
        console.print(_numeric_line(summary["numeric_equilibrium"]), soft_wrap=True)
    for kind, path in summary["files"].items():
        console.print(f"wrote {kind}: {path}", soft_wrap=True)


def _group_line(group: Mapping[str, Any]) -> str:
    """One beacon's group in words (agents and beacons numbered from 1)."""
    x, y = group["position"]
    agents = ", ".join(str(i + 1) for i in group["agents"])
    return (
        f"beacon {group['beacon'] + 1} ({group['motion']}, at ({x:.6g}, {y:.6g})): agents "
        f"{agents}: mean distance to it {group['mean_distance']:.9g} (spread max - min "
        f"{group['spread']:.3g})"
    )


@command("run")
@scenario_argument
@out_dir_option("the result files")
@json_option()
@click.option(
    "--animate",
    "movie",
    is_flag=False,
    flag_value="",
    default=None,
    metavar="[FILE]",
    help="Also write a movie of the run: FILE (.mp4 or .gif) [default: NAME.mp4 in the "
    "output folder when the video extra is installed, else NAME.gif]. Put it after SCENARIO.",
)
@format_option
@quiet_force_options
def run_command(
    scenario: str,
    out_dir: str | None,
    as_json: bool,
    movie: str | None,
    table_format: str,
    quiet: bool,
    force: bool,
) -> int:
    """Simulate the TOML scenario file SCENARIO and write its results.

    Prints a table of the final state (each agent's distance to its beacon, its distance
    rho_i to the agent it pursues, its orbit radius 1/|u_i|) and a status line, and writes
    the NetCDF file NAME.nc and the figure NAME.png (as set in [output]) into the output
    folder, and with --animate a movie of the run. See docs/scenario.md for the file format.

    Where the paper's closed forms hold (its law, lambda in (0, 1), one beacon at rest, one
    cycle through all agents) the final state is compared with Theorem 1's prediction; for
    another law, graph, beacons or lambda of the [law] table one line says which assumption
    fails, and one line per beacon gives its group's mean distance to it at the end.

    \b
    Exit status:
      0  the run reached t_end
      1  the run stopped early (a collision, or a solver failure); the table, the JSON and
         the files still report it, with status "collision" or "failed"
      2  bad input: missing or unreadable file, malformed TOML, unknown key, bad value,
         coincident agents in an explicit start, saved frames too large for the memory
         available, an integrator.dt too large for the motion (status "step_too_large": no
         files); one line "error: ..." on stderr
      130 interrupted (Ctrl-C): the files hold the run up to the time reached, with status
         "interrupted"; one line "error: ..." on stderr

    A long run shows a progress bar on stderr when it is a terminal (not with --quiet).
    """
    from ..errors import RunInterrupted
    from ..files.scenario import load_scenario

    one_output(as_json, table_format)
    loaded = load_scenario(scenario)
    folder = output_folder(out_dir, loaded)
    movie_path = None
    if movie is not None:
        from .paper import movie_target

        movie_path = movie_target(
            "--animate", movie or None, folder / loaded.output["name"], need_video=True
        )
    targets = [
        folder / f"{loaded.output['name']}{suffix}"
        for switch, (suffix, _) in _WRITERS.items()
        if loaded.output[switch]
    ]
    refuse_existing([*targets, movie_path], force)
    from ..simulation.simulate import simulate

    interrupted = False
    try:
        bar = ProgressBar(loaded.name, quiet=quiet, unit="time units", origin=loaded.t_span[0])
        with reworded(run_error), bar:
            traj = simulate(**loaded.simulate_arguments(), progress=bar.time)
    except RunInterrupted as stop:
        traj, interrupted = stop.trajectory, True
    if traj.status == "step_too_large":  # a bad integrator.dt: no result to write
        raise Failure(f"integrator.dt: {traj.message}; lower integrator.dt")
    # everything that can fail on the values comes before the first file is written
    summary = _summary(loaded, traj, {})
    files: dict[str, str] = summary["files"]  # filled in as the files are written
    with cannot_write(f"cannot write results to {str(folder)!r}"):
        for switch, (suffix, write) in _WRITERS.items():
            if loaded.output[switch]:
                path = folder / f"{loaded.output['name']}{suffix}"
                write(traj, path)
                files[switch] = str(path)
    if movie_path is not None:
        from .paper import movie_errors, write_movie

        with movie_errors(movie_path):
            files["movie"] = str(write_movie(traj, movie_path, quiet=quiet).path)
    if as_json:
        echo_json(summary)
    elif table_format != "table":  # the final state, one row per agent; the exit status says how
        columns = ("agent", "beacon_distance", "rho", "orbit_radius")
        dict_rows(columns, summary["agents"], table_format)
    else:  # --quiet: the result without the comparison with Theorem 1
        shown = {**summary, "equilibrium": None, "closed_forms": None} if quiet else summary
        if not loaded.setup.is_default():
            shown = {**shown, "rho_label": "rho_i (to its target)"}
        _print_summary(shown)
    if interrupted:
        where = f"; wrote what it reached to {str(folder)!r}" if files else ""
        raise Failure(
            f"interrupted at t = {traj.t_final:.6g} of t_end = {loaded.t_span[1]:g}{where}",
            EXIT_INTERRUPTED,
        )
    return EXIT_OK if traj.success else EXIT_STOPPED
