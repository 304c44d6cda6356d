"""The small sweep file that the sweep, store and interrupt tests share."""

from __future__ import annotations

from scenarios import SMALL_PARAMS

_GRID = """[grid]
lam = [0.4, 0.6]
alpha0 = ["pi/5", "pi/4"]
"""


def small_sweep(
    name: str,
    *,
    replicates: int = 4,
    seed: int = 5,
    chunk_size: int | None = 4,
    grid: bool = True,
) -> str:
    """A sweep file of 2 x 2 points (lam, alpha0) of three agents, T = 20, dt = 0.05.

    ``grid=False`` leaves the [grid] table out (for a caller that appends its own) and
    ``chunk_size=None`` the [run] table.
    """
    text = f"""
name = "{name}"
replicates = {replicates}
seed = {seed}
{SMALL_PARAMS}{_GRID if grid else ""}[initial]
radius = 2.0
[time]
t_end = 20.0
[integrator]
dt = 0.05
"""
    return text if chunk_size is None else text + f"[run]\nchunk_size = {chunk_size}\n"
