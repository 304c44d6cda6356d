"""The shipped scenarios the paper figures are rebuilt from, and one run of each.

Private (used by :mod:`beaconpursuit.views.figures` and :mod:`beaconpursuit.views.report`).

The scenarios are the files ``examples/circling.toml`` (Figure 2) and ``examples/spiral.toml``
(Figure 4). In a source checkout those files are read, so editing them changes the figures; an
installed wheel has no ``examples/`` folder, so a verbatim copy of each is kept here
(``tests/views/test_figures.py`` checks that the copies equal the files).
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...errors import InvalidParameterError, show_value

if TYPE_CHECKING:  # pragma: no cover
    from ...files.scenario import Scenario
    from ...simulation.trajectory import Trajectory

__all__ = [
    "SHIPPED_SCENARIOS",
    "check_run",
    "display_source",
    "resolve_scenario",
    "run_scenario",
    "shipped_scenario",
    "source_root",
]

SHIPPED_SCENARIOS: dict[str, str] = {
    "circling": """\
# Figure 2 of Galloway and Dey: ten agents settle into a circling equilibrium about the beacon.
# Heterogeneous neighbour offsets alpha_i (Theorem 1 allows them), common beacon offset
# alpha_0 = pi/4, mu = 1, lambda = 1/2. From this seeded random start every agent ends on one
# circle about the beacon (radius 1.129097); the beacon distances agree and stay constant to
# better than 1e-6 from t ~ 97 on.
name = "circling"
description = "Figure 2: n = 10 agents converging to a circling equilibrium (heterogeneous alpha_i)"

[params]
n = 10
lam = 0.5
mu = 1.0            # mu_b defaults to mu (A2)
alpha = [
    "pi/6", "pi/6", "pi/6",
    "pi/7", "pi/7", "pi/7",
    "pi/8", "pi/8", "pi/8", "pi/8",
]
alpha0 = "pi/4"     # one beacon bearing offset for every agent (A3)
beacon = [0.0, 0.0]

[initial]
kind = "random"     # positions uniform in a disc about the beacon, headings uniform
seed = 19
radius = 3.0
min_separation = 0.1

[time]
t_end = 150.0

[integrator]
method = "rk4"
dt = 0.01
save_every = 10     # keep every 10th step: frames every 0.1 time units

[output]
netcdf = true
png = true
""",
    "spiral": """\
# Figure 4 of Galloway and Dey: three agents whose formation keeps its shape while it spirals
# out. With alpha_0 = 11 pi/12, alpha = 7 pi/12 and (A6) lambda = 1/2, mu = 2 no circling
# equilibrium exists on the pure-shape manifold M_2 (Theorem 4): from an equilateral start
# circling clockwise, kappa_i approaches the asymptote gamma_{2,3} pi + alpha_0^+ = 5 pi/6
# (Figure 5) while the distance to the beacon grows without bound.
name = "spiral"
description = "Figure 4: n = 3 agents spiralling out on the pure-shape manifold M_2"

[params]
n = 3
lam = 0.5
mu = 2.0
alpha = "7*pi/12"
alpha0 = "11*pi/12"

[initial]
kind = "ring"       # evenly spaced on a circle about the beacon, tangent to it
radius = 1.0
direction = -1      # clockwise: kappa_i = -pi/3 = 2 pi/3 + pi (mod 2 pi), on M_2

[time]
t_end = 30.0

[integrator]
method = "rk4"
dt = 0.01
save_every = 5

[output]
netcdf = true
png = true
""",
}
"""Verbatim copies of ``examples/<name>.toml``, used where the source tree is absent."""


def source_root() -> Path | None:
    """The repository root when running from a source checkout (it has pyproject.toml)."""
    root = Path(__file__).resolve().parents[3]
    return root if (root / "pyproject.toml").is_file() and (root / "src").is_dir() else None


def display_source(scenario: Scenario) -> str:
    """Where a scenario came from, relative to the source tree when it lies inside it."""
    source = scenario.source or scenario.name
    root = source_root()
    if root is not None:
        try:
            return Path(source).resolve().relative_to(root).as_posix()
        except (ValueError, OSError):
            pass
    return str(source)


def shipped_scenario(name: str) -> Scenario:
    """The shipped scenario ``name``: ``examples/<name>.toml`` of the checkout, else the copy.

    Raises
    ------
    InvalidParameterError
        For a name that is not shipped.
    """
    from ...files.scenario import load_scenario, parse_scenario

    if name not in SHIPPED_SCENARIOS:
        raise InvalidParameterError(
            f"`scenario` must be one of the shipped scenarios {sorted(SHIPPED_SCENARIOS)}, "
            f"got {show_value(name)}"
        )
    root = source_root()
    path = None if root is None else root / "examples" / f"{name}.toml"
    if path is not None and path.is_file():
        return load_scenario(path)
    return parse_scenario(SHIPPED_SCENARIOS[name], source=f"beaconpursuit:{name}.toml")


def resolve_scenario(scenario: Any, default: str) -> Scenario:
    """A :class:`Scenario` from None (the shipped ``default``), a shipped name, a path or itself."""
    from ...files.scenario import Scenario, load_scenario

    if scenario is None:
        return shipped_scenario(default)
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, str) and scenario in SHIPPED_SCENARIOS:
        return shipped_scenario(scenario)
    if isinstance(scenario, str | PathLike):
        return load_scenario(scenario)
    raise InvalidParameterError(
        f"`scenario` must be a Scenario, a path to a TOML file or one of "
        f"{sorted(SHIPPED_SCENARIOS)}, got {show_value(scenario)}"
    )


def run_scenario(scenario: Scenario) -> Trajectory:
    """Simulate a scenario as ``beaconpursuit run`` does."""
    from ...simulation.simulate import simulate

    return simulate(**scenario.simulate_arguments())


def check_run(trajectory: Trajectory | None, scenario: Scenario) -> Trajectory:
    """The given run of ``scenario`` (its parameters must match), or a fresh one."""
    from ...simulation.trajectory import Trajectory

    if trajectory is None:
        return run_scenario(scenario)
    if not isinstance(trajectory, Trajectory):
        raise InvalidParameterError(
            f"`trajectory` must be a Trajectory, got {show_value(trajectory)}"
        )
    if trajectory.params != scenario.params:
        raise InvalidParameterError(
            f"`trajectory` was run with other parameters than the scenario "
            f"{show_value(scenario.name)}"
        )
    return trajectory
