"""A law of your own: the paper's law with its turn rate saturated, |u_i| <= u_max.

A law is the compiled field of one agent i that pursues agent j (``numba.njit``), with the
signature of :mod:`beaconpursuit.system.laws`::

    field(xi, yi, si, ci, xj, yj, sj, cj, bx, by, p0, p1, p2, p3, p4, p5, p6)
        -> (dx_i/dt, dy_i/dt, dh_i/dt)

(positions, sine and cosine of the two headings, agent i's beacon, and agent i's row of
coefficients, here the paper's: ``folded_coefficients``, with p0 = nu_i the agent's speed).
Since dh_i/dt = nu_i u_i, saturating u_i at u_max is clipping the turn rate at nu_i u_max.
The law then runs wherever the paper's does: ``simulate``, ``simulate_batch``, sweeps and
basins (a sweep records it by its module-level name, ``module:SATURATED``).

Run it with ``python examples/custom_law.py`` (a few seconds once its kernels are compiled;
numba compiles a new law's kernels on its first use).
"""

from __future__ import annotations

import numba
import numpy as np

from beaconpursuit import LawSetup, PursuitParams, simulate, simulate_batch
from beaconpursuit.ensembles import ClassifyOptions, SweepSpec, basins, run_sweep
from beaconpursuit.ensembles.classify import classify
from beaconpursuit.system.laws import Law, folded_coefficients, paper_field

U_MAX = 0.8
"""The largest turn rate per unit speed, |u_i| (rad per unit length)."""


def saturated_law(u_max: float, name: str = "saturated") -> Law:
    """The paper's law with u_i clipped to [-u_max, u_max]."""

    @numba.njit(inline="always", error_model="numpy")
    def field(xi, yi, si, ci, xj, yj, sj, cj, bx, by, p0, p1, p2, p3, p4, p5, p6):
        vx, vy, turn = paper_field(
            xi, yi, si, ci, xj, yj, sj, cj, bx, by, p0, p1, p2, p3, p4, p5, p6
        )
        limit = p0 * u_max  # dh/dt = nu_i u_i
        return vx, vy, min(max(turn, -limit), limit)

    return Law(name=name, field=field, n_coef=7, fold=folded_coefficients)


SATURATED = saturated_law(U_MAX)
"""The saturated law at :data:`U_MAX` (module level, so that sweeps can record it)."""


def main() -> None:
    p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    start = np.array([[2.0, 0.0, 0.3], [0.0, 1.5, 2.0], [-1.8, 0.2, -2.5], [0.3, -2.2, 0.1]])

    one = simulate(p, start, 20.0, dt=0.05, law=SATURATED)
    print(f"simulate: t = {one.t_final:g}, {one.status}, {classify(one).label}")

    starts = np.stack([start, start[::-1].copy()])
    batch = simulate_batch(p, starts, 20.0, dt=0.05, law=SATURATED)
    print(f"simulate_batch: {batch.states.shape[1]} members, {batch.status.tolist()}")

    setup = LawSetup(law=SATURATED)
    short = {"t_span": (0.0, 20.0), "dt": 0.05, "initial": {"kind": "random", "radius": 2.0}}
    spec = SweepSpec(p, axes=[("lam", [0.4, 0.6])], replicates=3, seed=1, setup=setup, **short)
    ds = run_sweep(spec).dataset
    print(f"sweep: outcomes {ds['outcome'].to_numpy().tolist()}")

    res = basins(
        p,
        6,
        seed=2,
        t_end=20.0,
        dt=0.05,
        initial={"kind": "random", "radius": 2.0},
        classify=ClassifyOptions(),
        setup=setup,
    )
    print(f"basins: {dict(zip(res.labels, res.counts.tolist(), strict=True))}")


if __name__ == "__main__":
    main()
