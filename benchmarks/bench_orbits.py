"""Cost of refining a relative periodic orbit (theory.orbits) for n = 10, target < 2 s.

Figure 2's parameters (examples/circling.toml). The seeds are those the ``orbits`` command
uses: the last frame and the shape's return time of a run that the classifier calls periodic
(random starts 26 and 82 of ``random_state(10, seed=..., radius=3.0, min_separation=0.1)``,
RK4 at dt = 0.01 to t = 150); they approach Figure 2's two periodic orbits. Timed, best and
median of 5 calls: ``find_periodic_orbit`` from each seed, ``floquet_multipliers``,
``monodromy_fd``, and as the baseline one plain DOP853 period (rtol 1e-12) of the orbit on the
package's numpy-facing field ``full_rhs`` through ``solve_ivp``, measured in the same run.

Run: ``python benchmarks/bench_orbits.py`` (numba compiles on the first call; not timed).
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from beaconpursuit import full_rhs, load_scenario, random_state, simulate
from beaconpursuit.theory.orbits import (
    find_periodic_orbit,
    floquet_multipliers,
    monodromy_fd,
    orbit_seed,
)

ROOT = Path(__file__).resolve().parents[1]
SEEDS = (26, 82)
REPEAT = 5


def timed(fn, repeat=REPEAT):
    """(best, median) wall time of ``repeat`` calls, and the last result."""
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), statistics.median(times), out


def main() -> None:
    p = load_scenario(ROOT / "examples" / "circling.toml").params
    for s in SEEDS:
        start = random_state(p.n, seed=s, radius=3.0, min_separation=0.1)
        run = simulate(p, start, 150.0, dt=0.01, save_every=10)
        seed = orbit_seed(p, run.states, run.times)
        find_periodic_orbit(p, seed.state, seed.period)  # compile, not timed
        best, med, orbit = timed(lambda seed=seed: find_periodic_orbit(p, seed.state, seed.period))
        print(
            f"start {s}: seed period {seed.period:.4f} -> orbit period {orbit.period:.6f}, "
            f"precession {orbit.precession:.6f} rad, residual {orbit.residual:.1e}, "
            f"{orbit.iterations} Newton steps: find_periodic_orbit best {best:.3f} s, "
            f"median {med:.3f} s (target < 2 s)"
        )
    best, med, fl = timed(lambda: floquet_multipliers(p, orbit))
    print(f"floquet_multipliers: best {best:.3f} s, median {med:.3f} s (largest {fl.largest:.4f})")
    best, med, _ = timed(lambda: monodromy_fd(p, orbit), repeat=3)
    print(f"monodromy_fd (60 perturbed starts in one DOP853 run): best {best:.3f} s")

    def baseline():
        rhs = lambda t, y: full_rhs(t, y.reshape(p.n, 3), p).ravel()  # noqa: E731
        return solve_ivp(rhs, (0, orbit.period), orbit.state0.ravel(), method="DOP853",
                         rtol=1e-12, atol=1e-12)  # fmt: skip

    best, med, sol = timed(baseline)
    print(
        f"baseline, one period by solve_ivp DOP853 on full_rhs: best {best:.3f} s, "
        f"median {med:.3f} s ({sol.nfev} field evaluations)"
    )
    print(f"numpy {np.__version__}")


if __name__ == "__main__":
    main()
