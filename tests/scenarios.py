"""The small scenario file the command-line tests run: three agents on a ring, Figure 2's law."""

from __future__ import annotations


def small_scenario(
    *, t_end: float = 1.0, dt: float = 0.01, save_every: int = 10, png: bool = True
) -> str:
    """TOML text of a short run named "small" (n = 3, ring start); ``png=False`` writes no PNG."""
    text = f"""
name = "small"
[params]
n = 3
lam = 0.5
mu = 1.0
alpha = "pi/6"
alpha0 = "pi/4"
[initial]
kind = "ring"
radius = 1.0
[time]
t_end = {t_end!r}
[integrator]
dt = {dt!r}
save_every = {save_every}
"""
    return text if png else text + "[output]\npng = false\n"
