"""The small scenario file the command-line tests run: three agents on a ring, Figure 2's law."""

from __future__ import annotations

SMALL_PARAMS = """[params]
n = 3
lam = 0.5
mu = 1.0
alpha = "pi/6"
alpha0 = "pi/4"
"""
"""The [params] table of the small files: three agents, Figure 2's law."""


def small_scenario(
    *, t_end: float = 1.0, dt: float = 0.01, save_every: int = 10, png: bool = True
) -> str:
    """TOML text of a short run named "small" (n = 3, ring start); ``png=False`` writes no PNG."""
    text = f"""
name = "small"
{SMALL_PARAMS}[initial]
kind = "ring"
radius = 1.0
[time]
t_end = {t_end!r}
[integrator]
dt = {dt!r}
save_every = {save_every}
"""
    return text if png else text + "[output]\npng = false\n"


def hopf_scenario(name: str, *, lam: float) -> str:
    """TOML text of five agents from a ring start (alpha = 0, alpha0 = 0.3, T = 1), near the
    Hopf point in lam that ``beaconpursuit continue`` crosses; docs/cli.md shows it as
    ``hopf5.toml`` (lam = 0.62)."""
    return f"""name = "{name}"
[params]
n = 5
lam = {lam!r}
mu = 1.0
alpha = 0.0
alpha0 = 0.3
[initial]
kind = "ring"
radius = 1.0
[time]
t_end = 1.0
"""
