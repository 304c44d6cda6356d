"""Files to upload to the Robotarium: a script and a numpy-only controller, designed to fit.

:func:`export_robotarium` writes into a folder

* ``main.py``: the Robotarium experiment (``rps.robotarium.Robotarium``, the loop, and
  ``debug()`` / ``call_at_scripts_end()`` at the end, whichever the simulator has);
* ``beacon_controller.py``: the controller with the designed parameters, the initial poses and
  the number of iterations written in; it imports only numpy and runs on Python >= 3.10
  (``python beacon_controller.py`` checks it offline on numpy unicycles);
* ``design.json``: provenance (package version, the design, the limits, the seed).

The parameters come from :func:`~beaconpursuit.robots.robotarium.fit_to_arena` (a scenario's or
a parameter set's lambda, alpha, alpha0 on the arena's radius and speed) or
:func:`~beaconpursuit.robots.robotarium.design_for_robotarium` (from the number of robots).
"""

from __future__ import annotations

import json
import math
import pprint
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..atomic import write_text
from ..checks import positive
from ..errors import InfeasibleDesignError, InvalidParameterError, show_value
from ..params import PursuitParams
from ..theory.design import Design
from .robotarium import ROBOTARIUM, RobotariumSpec, design_for_robotarium, fit_to_arena

__all__ = ["CONTROLLER_FILE", "SCRIPT_FILE", "export_robotarium", "robotarium_design"]

SCRIPT_FILE = "main.py"
CONTROLLER_FILE = "beacon_controller.py"
DESIGN_FILE = "design.json"
_TEMPLATE = Path(__file__).with_name("standalone_script.py")

_SCRIPT = '''\
"""Beacon-referenced cyclic CB pursuit on the Robotarium: {n} robots circling the point
({bx:g}, {by:g}) at radius {radius:g} m, {speed:.4g} m/s.

Written by beaconpursuit {version} (``beaconpursuit export robotarium``). Upload this file with
beacon_controller.py. Locally: ``python main.py [ITERATIONS] [--headless]``.
"""

import sys

import numpy as np
import rps.robotarium as robotarium

from beacon_controller import INITIAL_POSES, ITERATIONS, PARAMETERS, BeaconPursuitController

args = [a for a in sys.argv[1:] if not a.startswith("--")]
iterations = int(args[0]) if args else ITERATIONS
show = "--headless" not in sys.argv[1:]

N = {n}
initial_conditions = np.array(INITIAL_POSES)
try:
    r = robotarium.Robotarium(number_of_robots=N, show_figure=show,
                              initial_conditions=initial_conditions, sim_in_real_time=show,
                              skip_initialization=False)
except TypeError:  # the simulator before v2 has no skip_initialization
    r = robotarium.Robotarium(number_of_robots=N, show_figure=show,
                              initial_conditions=initial_conditions, sim_in_real_time=show)

controller = BeaconPursuitController(**PARAMETERS)
ids = np.arange(N)
for _ in range(iterations):
    x = np.array(r.get_poses(), dtype=float)
    r.set_velocities(ids, controller.step(x))
    r.step()

print(controller.summary())
if hasattr(r, "debug"):
    r.debug()
else:
    r.call_at_scripts_end()
'''


def robotarium_design(
    source: Any,
    *,
    radius: float | None = None,
    speed: float | None = None,
    m: int | None = None,
    spec: RobotariumSpec = ROBOTARIUM,
) -> Design:
    """The design an export would use for ``source`` (see :func:`export_robotarium`)."""
    if isinstance(source, bool):
        raise InvalidParameterError(
            f"`source` must be a scenario, params, design or n, got {show_value(source)}"
        )
    if isinstance(source, int | np.integer):
        return design_for_robotarium(int(source), radius=radius, speed=speed, m=m, spec=spec)
    if isinstance(source, Design):
        return fit_to_arena(
            source.params, radius=radius, speed=speed, m=source.m if m is None else m, spec=spec
        )
    params = getattr(source, "params", source)
    if not isinstance(params, PursuitParams):
        raise InvalidParameterError(
            "`source` must be a Scenario, PursuitParams, Design or a number of robots, got "
            f"{type(source).__name__}"
        )
    return fit_to_arena(params, radius=radius, speed=speed, m=m, spec=spec)


def _fill(template: str, values: dict[str, Any]) -> str:
    lines = template.splitlines(keepends=True)
    out = []
    for line in lines:
        for key, value in values.items():
            marker = f"# beaconpursuit:{key}"
            if line.rstrip().endswith(marker):
                name = line.split("=", 1)[0].strip()
                text = pprint.pformat(value, width=96, sort_dicts=False)
                line = f"{name} = {text}\n"
                break
        out.append(line)
    return "".join(out)


def _check_start(state: np.ndarray, spec: RobotariumSpec) -> None:
    x0, x1, y0, y1 = spec.arena
    r = spec.robot_diameter / 2
    xy = state[:, :2]
    if (
        (xy[:, 0] < x0 + r).any()
        or (xy[:, 0] > x1 - r).any()
        or (xy[:, 1] < y0 + r).any()
        or (xy[:, 1] > y1 - r).any()
    ):
        raise InfeasibleDesignError("the perturbed start leaves the arena: lower `perturbation`")
    gaps = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    gaps[np.diag_indices(len(xy))] = np.inf
    if gaps.min() <= spec.robot_diameter:
        raise InfeasibleDesignError(
            f"two robots start {gaps.min():.3g} m apart, within a robot diameter: lower "
            "`perturbation` or change `seed`"
        )


def export_robotarium(
    source: Any,
    out_dir: str | PathLike[str],
    *,
    radius: float | None = None,
    speed: float | None = None,
    m: int | None = None,
    duration: float = 120.0,
    perturbation: float = 0.1,
    seed: int = 0,
    los_filter: float = 0.0,
    overwrite: bool = False,
    spec: RobotariumSpec = ROBOTARIUM,
) -> list[Path]:
    """Write a Robotarium experiment for a scenario, a parameter set, a design or n robots.

    Parameters
    ----------
    source : Scenario, PursuitParams, Design or int
        A scenario or parameters: their (lambda, alpha, alpha0) are kept and put on the arena
        (A1-A4 needed); a design: likewise, with its m; an int: n robots, designed afresh.
    out_dir : path
        Created if missing. Each file is replaced atomically: a failed or interrupted write
        leaves the file it would replace as it was (the three files together are not one
        transaction: an interrupted export may leave some new files beside some old ones).
    radius, speed : float, optional
        Orbit radius (m) and cruise speed (m/s); defaults of
        :func:`~beaconpursuit.robots.robotarium.design_for_robotarium` (0.5 m, 0.09 m/s).
    m : int, optional
        The formation (leftmost-branch label); default the stable one with the most negative
        spectral abscissa.
    duration : float
        Experiment length (s); ``ceil(duration / 0.033)`` iterations.
    perturbation : float
        Start on the designed orbit, perturbed by this (relative, seeded; see
        :meth:`~beaconpursuit.theory.design.Design.initial_state`).
    seed : int
        Seed of the perturbation.
    los_filter : float
        Time constant of the line-of-sight rate filter (s); 0: none.
    overwrite : bool
        Replace files that exist.
    spec : RobotariumSpec

    Returns
    -------
    list of Path
        ``main.py``, ``beacon_controller.py``, ``design.json``.

    Raises
    ------
    InvalidParameterError
        For a bad argument, parameters that are not A1-A4, or files in the way.
    InfeasibleDesignError
        If the parameters have no stable circling formation, or it cannot fit the arena.
    """
    dur = positive("duration", duration)
    design = robotarium_design(source, radius=radius, speed=speed, m=m, spec=spec)
    out = Path(out_dir)
    paths = [out / SCRIPT_FILE, out / CONTROLLER_FILE, out / DESIGN_FILE]
    if not overwrite:
        for p in paths:
            if p.exists():
                raise InvalidParameterError(
                    f"output file {show_value(str(p))} exists already: pass overwrite=True to "
                    "replace it, or choose another `out_dir`"
                )
    state = design.initial_state(perturbation=perturbation, seed=seed)
    _check_start(state, spec)
    p, lim = design.params, spec.limits
    iterations = math.ceil(dur / spec.time_step - 1e-9)
    parameters = {
        "n": p.n,
        "lam": p.lam,
        "mu": p.mu_common,
        "mu_b": p.mu_common,
        "alpha": float(p.alpha[0]),
        "alpha_b": p.alpha0,
        "speed": p.speed_common,
        "beacon": [float(b) for b in p.beacon],
        "period": spec.time_step,
        "max_speed": lim.max_speed,
        "max_turn_rate": lim.max_turn_rate,
        "max_wheel_speed": lim.max_wheel_speed,
        "wheel_radius": lim.wheel_radius,
        "axle_length": lim.axle_length,
        "los_filter": float(los_filter),
    }
    summary = {
        "radius": design.radius,
        "m": design.m,
        "direction": design.direction,
        "spectral_abscissa": design.spectral_abscissa,
        "turn_rate": design.turn_rate,
    }
    controller = _fill(
        _TEMPLATE.read_text(encoding="utf-8"),
        {
            "parameters": parameters,
            "initial_poses": state.T.tolist(),
            "iterations": iterations,
            "design": summary,
        },
    )
    script = _SCRIPT.format(
        n=p.n,
        bx=float(p.beacon[0]),
        by=float(p.beacon[1]),
        radius=design.radius,
        speed=p.speed_common,
        version=__version__,
    )
    provenance = {
        "beaconpursuit": __version__,
        "source": type(source).__name__,
        "source_name": getattr(source, "name", None),
        "design": design.to_dict(),
        "controller": parameters,
        "iterations": iterations,
        "duration": iterations * spec.time_step,
        "perturbation": perturbation,
        "seed": seed,
        "robotarium": {
            "time_step": spec.time_step,
            "max_speed": spec.max_speed,
            "max_wheel_speed": spec.max_wheel_speed,
            "wheel_radius": spec.wheel_radius,
            "axle_length": spec.axle_length,
            "arena": list(spec.arena),
        },
    }
    # Each file is replaced atomically; design.json, which names the others, goes last.
    write_text(paths[0], script)
    write_text(paths[1], controller)
    write_text(paths[2], json.dumps(provenance, indent=2) + "\n")
    return paths
