"""``beaconpursuit validate``: check a scenario file and say what ``run`` would do, without it.

Every check of ``run`` before it integrates is made: the file and its values (the scenario
loader), the saved frames against the memory available, the integrator's settings and the
start (by ``simulate`` itself, on a short run of the first steps). The short run is timed a few
times and the time of the whole run estimated from it, as a range.
"""

from __future__ import annotations

from typing import Any

import click

from .common import EXIT_OK, Failure, command, echo_json, output_folder, reworded
from .options import json_option, quiet_option, scenario_argument

# run's [output] switches and the suffixes of their files (cli.run writes them)
_SUFFIXES = {"netcdf": ".nc", "csv": ".csv", "png": ".png", "svg": ".svg"}
_SLICED_METHODS = ("rk4", "dopri5")
"""The compiled methods, which hold one copy of the saved frames (the others hold three)."""
_TIMED_RUNS = 3
"""How many times the first steps are run and timed; their fastest and slowest give the range."""
_TIMED_SECONDS = 0.05
"""The first steps are doubled until one timed run takes at least this long (or is the run)."""
_SLOW_STEPS = 1 << 20
"""No timed run integrates more steps than this..."""
_SHARE = 10
"""... nor more than this share (1 / _SHARE) of the run's steps: the run is not made."""


def _timed(simulate: Any, arguments: dict[str, Any], steps: int) -> tuple[Any, float]:
    """The run of ``arguments`` over its first ``steps`` steps, and the seconds it took."""
    import time

    t0 = arguments["t_span"][0]
    short = {**arguments, "t_span": (t0, t0 + steps * arguments["dt"])}
    start = time.perf_counter()
    traj = simulate(**short)
    return traj, time.perf_counter() - start


def _estimate(simulate: Any, arguments: dict[str, Any], n_steps: int) -> dict[str, Any]:
    """Time the first steps of the run and scale their time to the whole run.

    The first call loads (or compiles) the kernels and is not counted. Returns the range of
    seconds, the steps timed and the outcome of the short run.
    """
    most = max(1, min(n_steps // _SHARE, _SLOW_STEPS))
    steps = min(most, 16)
    traj, _ = _timed(simulate, arguments, steps)  # kernels loaded or compiled
    while True:
        traj, seconds = _timed(simulate, arguments, steps)
        if seconds >= _TIMED_SECONDS or steps >= most or not traj.success:
            break
        steps = min(most, 2 * steps)
    times = [seconds]
    while traj.success and len(times) < _TIMED_RUNS:
        times.append(_timed(simulate, arguments, steps)[1])
    scale = n_steps / steps
    return {
        "low": min(times) * scale,
        "high": max(times) * scale,
        "steps_timed": steps,
        "timed_runs": len(times),
        "short_run": traj,
    }


def _size(nbytes: float) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes:.0f} bytes"


def _duration(seconds: float) -> str:
    if seconds < 1.0:
        return f"{seconds * 1e3:.2g} ms"
    if seconds < 120.0:
        return f"{seconds:.3g} s"
    return f"{seconds / 60.0:.3g} min"


def _law_words(loaded: Any) -> str:
    """The scenario's law, graph and beacons in one line (agents numbered from 1)."""
    from ..system.laws import PAPER_LAW
    from ..system.model import as_graph

    setup = loaded.setup
    law = "the paper's law" if setup.law is PAPER_LAW else f"the law {setup.law.name!r}"
    graph = as_graph(setup.graph, loaded.params.n).describe()
    beacons = setup.beacons or ()
    kinds = ", ".join(b.kind for b in beacons) or "fixed"
    count = f"{len(beacons)} beacons" if len(beacons) > 1 else "one beacon"
    return f"{law} on {graph}, {count} ({kinds})"


@command("validate")
@scenario_argument
@json_option("Print what would run as JSON on stdout.")
@quiet_option
def validate_command(scenario: str, as_json: bool, quiet: bool) -> int:
    """Check the scenario file SCENARIO and print what "beaconpursuit run" would do.

    Makes every check that run makes before it integrates (the file and its values, the
    saved frames against the memory available, the integrator's settings and the start),
    then prints what would run: the agents, the method, the time span, the step, the steps
    and the saved frames, the memory of those frames, and an estimate of the run's time as a
    range: the first steps of the run are timed a few times and scaled to the whole run (for
    the adaptive methods, as if the steps stayed as short as in the first ones). With
    --quiet nothing is printed: the exit status says it.

    \b
    Exit status:
      0  the scenario is valid: run would start integrating
      2  it is not; one line "error: ..." on stderr (the same line as run's)
    """
    from ..files.scenario import load_scenario
    from ..simulation.integrate import FIXED_STEP_METHODS, check_frames_memory, resolve_method
    from ..simulation.simulate import simulate
    from .run import run_error

    loaded = load_scenario(scenario)
    arguments = loaded.simulate_arguments()
    n = loaded.params.n
    t0, t1 = loaded.t_span
    dt, save_every = arguments["dt"], arguments.get("save_every", 1)
    n_steps = round((t1 - t0) / dt)
    with reworded(run_error):
        # as simulate reads it: "RK4" and "DOPRI5" are the compiled methods
        method = resolve_method(arguments.get("method", "rk4"))
        # simulate's rule: the scipy methods hold their frames three times over at once
        copies = 1 if method in _SLICED_METHODS else 3
        frames = check_frames_memory(n_steps, save_every, 1, n, copies=copies)
        estimate = _estimate(simulate, arguments, n_steps)
    short = estimate.pop("short_run")
    if short.status == "step_too_large":  # as run: a bad integrator.dt is bad input
        raise Failure(f"integrator.dt: {short.message}; lower integrator.dt")
    folder = output_folder(None, loaded)
    targets = [
        folder / f"{loaded.output['name']}{suffix}"
        for switch, suffix in _SUFFIXES.items()
        if loaded.output.get(switch)
    ]
    exist = [str(path) for path in targets if path.exists()]
    summary = {
        "scenario": loaded.name,
        "source": loaded.source,
        "valid": True,
        "n": n,
        "method": method,
        "t_span": [t0, t1],
        "dt": dt,
        "steps": n_steps,
        "save_every": save_every,
        "frames": frames,
        "frame_bytes": frames * (n * 3 * 8 + 8),  # states and times, float64
        "seconds": {
            **estimate,
            "from": "timed runs of the first steps_timed steps",
            "adaptive": method not in FIXED_STEP_METHODS,
        },
        "short_run_status": short.status,
        "existing_files": exist,
    }
    if loaded.law_table is not None:
        summary["law"] = loaded.to_dict()["law"]
        summary["closed_forms"] = loaded.setup.closed_forms_apply(loaded.params)
    if as_json:
        echo_json(summary)
        return EXIT_OK
    if quiet:
        return EXIT_OK
    grid = "output grid" if method not in FIXED_STEP_METHODS else "step"
    click.echo(f"{loaded.name}: valid scenario ({loaded.source})")
    click.echo(
        f"would run: {n} agents, method {method}, t = {t0:g}..{t1:g}, {grid} dt = {dt:g}: "
        f"{n_steps} steps, {frames} saved frames (save_every {save_every})"
    )
    if not loaded.setup.is_default():
        click.echo(f"law: {_law_words(loaded)}")
    click.echo(
        f"memory: {_size(summary['frame_bytes'])} for the saved frames ({frames} frames x {n} "
        "agents x (x, y, heading) as float64, and their times)"
    )
    sec = summary["seconds"]
    timed = f"the first {sec['steps_timed']} of its {n_steps} steps"
    adaptive = "; adaptive steps may differ later in the run" if sec["adaptive"] else ""
    click.echo(
        f"time: {_duration(sec['low'])} to {_duration(sec['high'])} (estimated from "
        f"{sec['timed_runs']} timed runs of {timed}{adaptive})"
    )
    if short.status != "success":
        click.echo(
            f"note: the first {sec['steps_timed']} steps end in {short.status}: {short.message}"
        )
    if exist:
        click.echo(f"note: run needs --force to replace {', '.join(exist)}")
    return EXIT_OK
