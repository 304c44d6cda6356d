"""``beaconpursuit orbits``: the periodic orbits that random starts of a scenario approach.

The runs come from the simulation engine and are classified as ``basins`` classifies them; the
orbits come from the theory (:mod:`beaconpursuit.theory.orbits`): each run that neither settles
on a circling equilibrium nor collides seeds a Newton shooting, and the refined orbits are
deduplicated. The starts are those of ``basins`` with the same ``--seed`` and count.
"""

from __future__ import annotations

import math
from typing import Any

import click

from .common import Failure, command, echo_json
from .options import FLOAT_POSITIVE, json_option, scenario_argument

#: A run approaches an orbit when its last frame's shape is this close to the orbit's shape
#: curve (largest difference of distance, cosine or sine of an angle), or when its own seed
#: refines to that orbit.
NEAR = 1e-2
#: Runs integrated at a time (their frames held in memory together).
_CHUNK = 50
#: Time between the frames kept for the seeds.
_FRAME_STEP = 0.1


def _random_recipe(loaded: Any) -> dict[str, Any]:
    """The keyword arguments of the scenario's random start; a fixed start is refused."""
    initial = loaded.initial
    args = {k: v for k, v in dict(initial.arguments).items() if k not in ("beacon", "state")}
    if initial.kind == "explicit" or (initial.kind == "ring" and not args.get("jitter")):
        raise Failure(
            f"the scenario's start (initial kind {initial.kind!r}) is the same for every run; "
            "orbits need random starts (kind 'random', or 'ring' with jitter)"
        )
    return args


def _starts(loaded: Any, runs: int, root: int) -> Any:
    """The ``runs`` starts (runs, n, 3) of ``basins --replicates RUNS --seed ROOT``."""
    import numpy as np

    from ..ensembles.spec import run_seed
    from ..simulation.initial import initial_from_spec

    initial = loaded.initial
    args = _random_recipe(loaded)
    p = loaded.params
    return np.stack([
        initial_from_spec(initial.kind, p.n, beacon=p.beacon, seed=run_seed(root, 0, r),
                          **args).state
        for r in range(runs)
    ])  # fmt: skip


def _integrate(loaded: Any, starts: Any, t_end: float) -> tuple[Any, Any, Any]:
    """Runs in chunks: (times (S,), last frames of the window (S, B, n, 3), labels (B,))."""
    import numpy as np

    from ..ensembles.classify import classify_batch
    from ..simulation.simulate import simulate_batch

    integ = dict(loaded.integrator)
    method = integ.get("method", "rk4")
    if method not in ("rk4", "dopri5"):
        method = "dopri5"
    dt = float(integ.get("dt", 0.01))
    every = max(1, round(_FRAME_STEP / dt))
    t0 = float(loaded.t_span[0])
    tol = {k: integ[k] for k in ("rtol", "atol") if k in integ and method == "dopri5"}
    times, states, labels = None, [], []
    for lo in range(0, starts.shape[0], _CHUNK):
        batch = simulate_batch(
            loaded.params, starts[lo : lo + _CHUNK], (t0, t_end), method=method, dt=dt,
            save_every=every, collision_distance=integ.get("collision_distance", 1e-3),
            collision_pairs=integ.get("collision_pairs", "pursuit"), **tol,
        )  # fmt: skip
        labels.append(np.asarray(classify_batch(batch).labels))
        times = np.asarray(batch.times)
        states.append(np.asarray(batch.states))
    return times, np.concatenate(states, axis=1), np.concatenate(labels)


def find_orbits(loaded: Any, runs: int, root: int, t_end: float) -> dict[str, Any]:
    """Run, classify, seed, refine and deduplicate: the summary the command prints."""
    import numpy as np

    from ..errors import BeaconPursuitError
    from ..theory.orbits import (
        find_periodic_orbit,
        floquet_multipliers,
        orbit_distance,
        orbit_seed,
        same_orbit,
    )

    p = loaded.params
    times, states, labels = _integrate(loaded, _starts(loaded, runs, root), t_end)
    orbits: list[Any] = []
    counts: list[int] = []
    unrefined = 0
    candidates = np.flatnonzero(~np.isin(labels, ("circling", "collision", "failed")))
    for b in candidates.tolist():
        run = states[:, b]
        near = [j for j, o in enumerate(orbits) if orbit_distance(p, o, run[-1]) <= NEAR]
        if near:
            counts[near[0]] += 1
            continue
        try:
            seed = orbit_seed(p, run, times)
            orbit = find_periodic_orbit(p, seed.state, seed.period, index_shift=seed.index_shift)
        except BeaconPursuitError:
            unrefined += 1
            continue
        if not orbit.converged:
            unrefined += 1
            continue
        same = [j for j, o in enumerate(orbits) if same_orbit(p, o, orbit, tol=1e-6)]
        if same:
            counts[same[0]] += 1
        else:
            orbits.append(orbit)
            counts.append(1)
    rows = []
    for orbit, count in sorted(zip(orbits, counts, strict=True), key=lambda oc: -oc[1]):
        fl = floquet_multipliers(p, orbit)
        rows.append({
            **orbit.to_dict(), **fl.to_dict(), "runs": count, "basin_fraction": count / runs,
        })  # fmt: skip
    outcome_counts = {str(k): int(v) for k, v in zip(*np.unique(labels, return_counts=True),
                                                       strict=True)}  # fmt: skip
    return {
        "scenario": loaded.name,
        "runs": runs,
        "seed": root,
        "t_span": [float(loaded.t_span[0]), float(t_end)],
        "initial": loaded.initial.kind,
        "outcomes": outcome_counts,
        "candidates": int(candidates.size),
        "unrefined": unrefined,
        "orbits": rows,
    }


def _print(summary: dict[str, Any]) -> None:
    t0, t1 = summary["t_span"]
    runs = summary["runs"]
    click.echo(
        f"{summary['scenario']}: periodic orbits from {runs} random starts "
        f"({summary['initial']}, seed {summary['seed']}), t = {t0:g}..{t1:g}"
    )
    click.echo(
        f"{summary['candidates']} runs neither settled on a circling equilibrium nor collided; "
        f"{summary['unrefined']} of them gave no orbit"
    )
    if not summary["orbits"]:
        click.echo("no periodic orbit found")
    for k, row in enumerate(summary["orbits"], start=1):
        verdict = "stable" if row["stable"] else "unstable"
        click.echo(
            f"orbit P{k}: period {row['period']:.6g}, precession {row['precession']:.6g} rad, "
            f"index shift {row['index_shift']}, {verdict} (largest multiplier "
            f"{row['largest']:.4g}, margin {row['margin']:.3g}), approached by {row['runs']} of "
            f"{runs} runs ({100 * row['basin_fraction']:.1f} %)"
        )
        click.echo(f"  shooting residual {row['residual']:.2g}")
        lead = ", ".join(
            f"{a:.4g}{f' {b:+.4g}i' if abs(b) > 0 else ''}" for a, b in row["multipliers"][:4]
        )
        click.echo(f"  leading multipliers: {lead}")
        amp = [a[3] for a in row["amplitude"]]
        click.echo(
            "  swing of the beacon distance (half range) per agent: "
            + ", ".join(f"{i + 1}: {a:.3g}" for i, a in enumerate(amp))
        )
        click.echo("  start (x, y, heading) per agent:")
        for i, (x, y, h) in enumerate(row["state0"]):
            click.echo(f"    agent {i + 1}: {x:.6f}, {y:.6f}, {h:.6f}")


@command("orbits")
@scenario_argument
@click.option(
    "--from-runs",
    "runs",
    type=click.IntRange(min=1),
    default=200,
    show_default=True,
    help="Random starts to run.",
)
@click.option(
    "--seed",
    type=click.IntRange(min=0),
    default=None,
    help="Root seed of the starts, as for basins [default: the scenario's initial.seed].",
)
@click.option(
    "--t-max",
    "t_max",
    type=FLOAT_POSITIVE,
    default=None,
    help="End of every run [default: the scenario's time.t_end].",
)
@json_option(
    "Print the orbits as JSON on stdout: per orbit period, precession (rad), index_shift, "
    "state0 (n x 3), multipliers ([re, im], the non-trivial ones), trivial_multipliers, "
    "stable, margin, residual, amplitude, runs, basin_fraction."
)
def orbits_command(scenario: str, runs: int, seed: int | None, t_max: float | None,
                   as_json: bool) -> None:  # fmt: skip
    """The periodic orbits that random starts of SCENARIO approach.

    Runs SCENARIO's parameters from --from-runs random starts (its [initial] recipe, one
    seed per start from --seed, the starts of basins with the same seed), classifies every
    run, and refines each run that neither settles on a circling equilibrium nor collides
    into a periodic orbit: the formation's shape repeats after the period, the formation
    turned about the beacon by the precession angle and, for agents with equal parameters,
    relabelled by the index shift. Each orbit is listed once, with its Floquet multipliers,
    its stability and the share of the runs that approach it (agents numbered from 1).
    """
    from .paper import load_named_scenario

    loaded = load_named_scenario(scenario)
    _random_recipe(loaded)
    root = seed if seed is not None else loaded.initial.seed
    if root is None:
        raise Failure("the scenario has no initial.seed; give --seed")
    t_end = float(t_max) if t_max is not None else float(loaded.t_span[1])
    if not t_end > loaded.t_span[0] or not math.isfinite(t_end):
        raise Failure(f"--t-max must be after the scenario's start t = {loaded.t_span[0]:g}")
    summary = find_orbits(loaded, runs, int(root), t_end)
    if as_json:
        echo_json(summary)
    else:
        _print(summary)
