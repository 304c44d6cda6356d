"""The general kernels (any graph, moving and several beacons) against the paper's fast
kernels on the same work, measured in the same run.

Run from a source checkout: ``python benchmarks/bench_general.py [--quick]`` (``suite.py``
prints it too). The work is the paper's ring with its one fixed beacon, which both kernels
run with the same bits (``tests/simulation/test_general_kernels.py``): the general one is
forced onto it with a resolved setup whose ``fixed_beacon`` is None. Rows:

* an ensemble of 10,000 members of 10 agents (Figure 2's law), 200 RK4 steps, end frame only;
* one ring of 10^5 agents, 200 RK4 steps, end frame only, on all threads and on one;
* a moving beacon (a circle) on the same ensemble through the general kernel, against the
  fixed one: the cost of placing the beacons at every stage.

Each row prints agent-steps per second of both and the ratio fast / general (how many times
the fast kernel is faster), from the fastest of a few alternating calls.
"""

import argparse
import dataclasses
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numba as nb
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT / "src") not in sys.path:  # a source checkout without an installed package
    sys.path.insert(0, str(ROOT / "src"))

from beaconpursuit.params import PursuitParams  # noqa: E402
from beaconpursuit.simulation.initial import random_state, ring_state  # noqa: E402
from beaconpursuit.simulation.integrate import choose_kernel, rk4_batch  # noqa: E402
from beaconpursuit.system.beacons import Circle  # noqa: E402
from beaconpursuit.system.dynamics import kernel_coefficients  # noqa: E402
from beaconpursuit.system.laws import LawSetup  # noqa: E402

DT = 0.01
ALPHA = np.array([np.pi / 6] * 3 + [np.pi / 7] * 3 + [np.pi / 8] * 4)
FIG2 = PursuitParams.from_common(10, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=ALPHA)


def _fastest(calls: list[Callable[[], object]], repeats: int) -> list[float]:
    """The fastest wall seconds of each call, the calls alternating (the same machine load)."""
    for c in calls:
        c()  # compiled, pages touched
    best = [np.inf] * len(calls)
    for _ in range(repeats):
        for k, c in enumerate(calls):
            t = time.perf_counter()
            c()
            best[k] = min(best[k], time.perf_counter() - t)
    return best


def _forced(p: PursuitParams):
    """The paper's setup for p on the general kernels."""
    return dataclasses.replace(LawSetup().resolve(p), fixed_beacon=None)


def rows(quick: bool = False, threads: int | None = None) -> list[tuple[str, str, float, float]]:
    """(work, kernels compared, agent-steps/s of the general kernel, fast / general)."""
    threads = nb.get_num_threads() if threads is None else threads
    out = []
    B, steps = (2000, 100) if quick else (10_000, 200)
    y0 = np.stack([random_state(10, seed=s, radius=3.0) for s in range(B)])
    coef = np.ascontiguousarray(np.broadcast_to(kernel_coefficients(FIG2), (B, 10, 9)))
    beacon = np.zeros((B, 2))
    r = _forced(FIG2)
    moving = LawSetup(beacons=Circle(radius=0.5, omega=0.05)).resolve(FIG2)

    def fast(k="auto"):
        return lambda: rk4_batch(y0, coef, beacon, dt=DT, n_steps=steps, save_every=steps,
                                 kernel=k, threads=threads)  # fmt: skip

    def general(res):
        return lambda: rk4_batch(y0, coef, None, dt=DT, n_steps=steps, save_every=steps,
                                 resolved=res, threads=threads)  # fmt: skip

    reps = 3 if quick else 5
    t_auto, t_member, t_gen, t_move = _fastest(
        [fast(), fast("member"), general(r), general(moving)], reps
    )
    work = B * 10 * steps
    lanes = choose_kernel("rk4", B, 10, threads)
    out.append((f"ensemble {B:,} x 10, {steps} steps", f"{lanes} / general", work / t_gen,
                t_gen / t_auto))  # fmt: skip
    out.append((f"ensemble {B:,} x 10, {steps} steps", "member / general", work / t_gen,
                t_gen / t_member))  # fmt: skip
    out.append((f"ensemble {B:,} x 10, {steps} steps", "general: circle / fixed beacon",
                work / t_move, t_move / t_gen))  # fmt: skip

    n, steps = (100_000, 50) if quick else (100_000, 200)
    p = PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=0.3 * np.pi / n)
    y1 = ring_state(n, n / (2 * np.pi), jitter=0.01, seed=1)[None]
    c1 = kernel_coefficients(p)[None]
    r1 = _forced(p)
    for th in sorted({threads, 1}, reverse=True):
        ring_fast = lambda th=th: rk4_batch(y1, c1, p.beacon[None], dt=DT, n_steps=steps,  # noqa: E731
                                            save_every=steps, threads=th)  # fmt: skip
        ring_gen = lambda th=th: rk4_batch(y1, c1, None, dt=DT, n_steps=steps,  # noqa: E731
                                           save_every=steps, resolved=r1, threads=th)  # fmt: skip
        t_fast, t_gen = _fastest([ring_fast, ring_gen], 2 if quick else 3)
        kern = choose_kernel("rk4", 1, n, th)
        out.append((f"one ring n={n:,}, {steps} steps, {th} thread{'s' if th > 1 else ''}",
                    f"{kern} / general", n * steps / t_gen, t_gen / t_fast))  # fmt: skip
    return out


def print_rows(table: list[tuple[str, str, float, float]]) -> None:
    print(f"  {'work':<40} {'kernels':<30} {'general agent-steps/s':>22} {'ratio':>7}")
    for work, what, rate, ratio in table:
        print(f"  {work:<40} {what:<30} {rate:>22.3e} {ratio:>6.2f}x")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="smaller problems")
    args = parser.parse_args(argv)
    print(
        "general kernels against the fast ones on the paper's ring (same bits); ratio = "
        "general time / fast time (the moving beacon's row: circle / fixed, both general)"
    )
    print_rows(rows(args.quick))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
