"""Speed of continuation (theory.orbits.continuation); prints figures, baselines in-process.

1. An equilibrium branch of 200 points (closed form and 3n - 1 eigenvalues per point), for the
   Hopf case of the docs (n = 5) and for Figure 2's parameters (n = 10, heterogeneous alpha_i).
2. A periodic branch of 200 points from the Hopf point of the docs' case (n = 5, lam), target
   under 60 s, with its Newton iterations per point; against, in the same run, one period of
   the variational equations (what one Newton iteration integrates) and one period of the plain
   field with scipy DOP853 on ``full_rhs``.

Run: ``python benchmarks/bench_continuation.py [--points 200]`` (numba compiles on the first
call; that call is not timed).
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np
from scipy.integrate import solve_ivp

from beaconpursuit.params import PursuitParams
from beaconpursuit.system.dynamics import full_rhs
from beaconpursuit.theory.orbits import continue_equilibria, hopf_branch
from beaconpursuit.theory.orbits.rotating_frame import DEFAULT_RTOL, MinimalFlow, shoot

HOPF = PursuitParams.from_common(5, lam=0.6, mu=1.0, alpha0=0.3, alpha=0.0)
HOPF_NAME = (1, (1,) * 5, 2)
FIGURE2 = PursuitParams.from_common(
    10,
    lam=0.5,
    mu=1.0,
    alpha0=math.pi / 4,
    alpha=[math.pi / 6] * 3 + [math.pi / 7] * 3 + [math.pi / 8] * 4,
)


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=200)
    args = parser.parse_args()
    points = args.points
    print(f"cpus {os.cpu_count()}, {points} points per branch")

    # -- 1. equilibrium branches ---------------------------------------------------------------
    continue_equilibria(HOPF, HOPF_NAME, "lam", 0.62, points=3)  # compile / warm
    t, b = timed(lambda: continue_equilibria(HOPF, HOPF_NAME, "lam", 0.7, points=points))
    kinds = ", ".join(f"{x.kind} at {x.value:.6f}" for x in b.bifurcations) or "none"
    print(f"equilibrium branch n=5  lam 0.6..0.7 : {t:7.3f} s ({len(b)} points; {kinds})")
    t, b = timed(lambda: continue_equilibria(FIGURE2, (1, (1,) * 10, 1), "lam", 0.9, points=points))
    kinds = ", ".join(f"{x.kind} at {x.value:.6f}" for x in b.bifurcations) or "none"
    print(f"equilibrium branch n=10 lam 0.5..0.9 : {t:7.3f} s ({len(b)} points; {kinds})")

    # -- 2. a periodic branch from the Hopf point ----------------------------------------------
    eb = continue_equilibria(HOPF, HOPF_NAME, "lam", 0.7, points=41)
    (hopf,) = [x for x in eb.bifurcations if x.kind == "hopf"]
    iterations: list[int] = []
    from beaconpursuit.theory.orbits import continuation as cont

    plain = cont.correct

    def counting(*a, **k):
        point, why = plain(*a, **k)
        if point is not None:
            iterations.append(point.iterations)
        return point, why

    cont.correct = counting
    try:
        t, pb = timed(
            lambda: hopf_branch(
                HOPF, hopf, stop=0.55, epsilon=0.005, step=0.005, max_step=0.005, max_points=points
            )
        )
    finally:
        cont.correct = plain
    T = float(np.median(pb.period))
    print(
        f"periodic branch n=5 from the Hopf point lam = {hopf.value:.6f}: {t:7.2f} s for "
        f"{len(pb)} points ({t / max(len(pb), 1) * 1e3:.0f} ms a point), status {pb.status}; "
        f"target < 60 s: {'met' if t < 60 and len(pb) >= points else 'MISSED'}"
    )
    print(
        f"  lam {pb.values[0]:.6f} .. {pb.values[-1]:.6f}, amplitude up to "
        f"{pb.amplitude.max():.3f}, residual <= {pb.residual.max():.1e}, Newton iterations a "
        f"point: mean {np.mean(iterations):.2f}, stable points {int(pb.stable.sum())}"
    )
    flow = MinimalFlow(HOPF, "lam", float(pb.values[-1]))
    z0 = pb.minimal[-1]
    shoot(flow, z0, T, DEFAULT_RTOL)  # warm
    t_var, _ = timed(lambda: shoot(flow, z0, T, DEFAULT_RTOL))
    p = flow.params
    s0 = pb.states[-1].ravel()
    t_plain, _ = timed(
        lambda: solve_ivp(
            lambda _, y: full_rhs(0.0, y.reshape(5, 3), p).ravel(),
            (0.0, T),
            s0,
            method="DOP853",
            rtol=DEFAULT_RTOL,
            atol=DEFAULT_RTOL,
        )
    )
    print(
        f"one period T = {T:.3f}: variational equations ({14 * 14 + 29} numbers) "
        f"{t_var * 1e3:6.1f} ms; plain field by solve_ivp on full_rhs {t_plain * 1e3:6.1f} ms "
        f"(ratio {t_var / t_plain:.2f})"
    )


if __name__ == "__main__":
    main()
