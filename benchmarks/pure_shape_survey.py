"""Where the pure-shape manifolds M_k attract: the survey of ``docs/pure_shape.md`` Sec. 5.

For each (n, k), :func:`~beaconpursuit.theory.pure_shape.attractivity_map` runs over a G x G grid
of (alpha0, alpha), offset by pi/48 from -pi (alpha0_i = -pi + pi/48 + 2 pi i/G), and
lam = 1/4, 1/2, 3/4, with mu = 2, started in the middle of Delta. Printed per row: how many
grid points reached a circling equilibrium and how many of those M_k attracts (overall and per
lam), the same for the spirals, how many collapsed or stayed undetermined, and how often the
finite-time exponent has the sign of the limit exponent.

Run::

    python benchmarks/pure_shape_survey.py                 # the full survey: n = 3..6, G = 24
    python benchmarks/pure_shape_survey.py --n 3 --grid 6  # the reduced grid

The reduced grid is the one ``tests/theory/test_pure_shape_survey.py`` checks; G = 6 is a
sub-grid of G = 24 (every fourth angle).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from beaconpursuit.theory import pure_shape as ps

LAMS = (0.25, 0.5, 0.75)
MU = 2.0
S_FINAL = 60.0
SPIRALS = ("spiral-out", "spiral-in-then-out")


def survey_angles(grid: int) -> np.ndarray:
    """The survey's angle grid: -pi + pi/48 + 2 pi i/grid, i = 0..grid-1."""
    return -math.pi + math.pi / 48 + 2 * math.pi * np.arange(grid) / grid


def survey(n: int, k: int, grid: int):
    """The attractivity map of one row of the survey (an ``xarray.Dataset``)."""
    angles = survey_angles(grid)
    return ps.attractivity_map(n, k, angles, angles, lam=list(LAMS), mu=MU, s_final=S_FINAL)


def _share(mask: np.ndarray, attractive: np.ndarray) -> str:
    count = int(mask.sum())
    total = f"{100 * attractive[mask].mean():.0f} %" if count else "-"
    per_lam = ", ".join(
        f"{100 * attractive[i][mask[i]].mean():.0f}" if mask[i].any() else "-"
        for i in range(mask.shape[0])
    )
    return f"{count} | {total} ({per_lam})"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[3, 4, 5, 6])
    parser.add_argument("--grid", type=int, default=24)
    args = parser.parse_args(argv)
    print(
        "| n, k | reached a circling equilibrium | ... of which M_k attracts (lam = 1/4, 1/2, 3/4)"
        " | spiralled out | ... of which M_k attracts (lam = 1/4, 1/2, 3/4) | other |"
        " ftle sign = limit sign |"
    )
    print("|---|---|---|---|---|---|---|")
    for n in args.n:
        for k in range(1, max(2, n // 2) + 1):
            ds = survey(n, k, args.grid)
            outcome = ds.outcome.values
            attractive = ds.attractive.values
            circling = outcome == "circling"
            spiral = np.isin(outcome, SPIRALS)
            lim, ftle = ds.limit_exponent.values, ds.ftle.values
            known = np.isfinite(lim)
            agree = np.mean(np.sign(lim[known]) == np.sign(ftle[known])) if known.any() else 0
            other = int((~circling & ~spiral).sum())
            print(
                f"| {n}, {k} | {_share(circling, attractive)} | {_share(spiral, attractive)}"
                f" | {other} | {100 * agree:.0f} % |"
            )


if __name__ == "__main__":
    main()
