"""The small sweep file that the sweep, store and interrupt tests share."""

from __future__ import annotations


def small_sweep(name: str, *, replicates: int = 4, seed: int = 5, chunk_size: int = 4) -> str:
    """A sweep file of 2 x 2 points (lam, alpha0) of three agents, T = 20, dt = 0.05."""
    return f"""
name = "{name}"
replicates = {replicates}
seed = {seed}
[params]
n = 3
lam = 0.5
mu = 1.0
alpha = "pi/6"
alpha0 = "pi/4"
[grid]
lam = [0.4, 0.6]
alpha0 = ["pi/5", "pi/4"]
[initial]
radius = 2.0
[time]
t_end = 20.0
[integrator]
dt = 0.05
[run]
chunk_size = {chunk_size}
"""
