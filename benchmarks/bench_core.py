"""Throughput of the compiled batched RK4 against baselines measured in the same run.

Prints agent-steps per second (agents x fixed steps of dt = 0.01 per wall second) of

* the compiled RK4 (``simulate`` / ``simulate_batch``, one numba call, prange over members),
* the plain-numpy RK4 of ``tests/reference.py`` (vectorised over the batch),
* :func:`scipy.integrate.solve_ivp` with RK45 and DOP853 at rtol = 1e-6, atol = 1e-9 on the
  compiled field (``full_rhs``), output on the same grid; for adaptive methods "steps" means
  the dt = 0.01 steps of simulated time they cover,

for one n = 10 run and for an ensemble of 1,000 x 10 agents (the scipy ensemble figure is
extrapolated from a few runs), with ratios; the first-call compile time in a fresh process with
an empty numba cache and with a warm one; and the wall time of the Figure 2 run (n = 10,
T = 200, dt = 0.01). Figures are medians of repeats.

Run: ``python benchmarks/bench_core.py`` (about a minute on 2 cores).
"""

from __future__ import annotations

import importlib.util
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np
from scipy.integrate import solve_ivp

from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.initial import random_state
from beaconpursuit.simulation.simulate import simulate, simulate_batch
from beaconpursuit.system.dynamics import full_rhs

ROOT = Path(__file__).resolve().parents[1]
DT = 0.01
N = 10
ALPHA = np.array([np.pi / 6] * 3 + [np.pi / 7] * 3 + [np.pi / 8] * 4)
PARAMS = PursuitParams.from_common(N, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=ALPHA)


def load_reference():
    spec = importlib.util.spec_from_file_location("bench_reference", ROOT / "tests/reference.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["bench_reference"] = module
    spec.loader.exec_module(module)
    return module


def median_time(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def scipy_run(method: str, y0: np.ndarray, T: float) -> None:
    grid = np.linspace(0.0, T, round(T / DT) + 1)
    sol = solve_ivp(
        lambda t, y: full_rhs(t, y.reshape(N, 3), PARAMS).reshape(-1),
        (0.0, T), y0.reshape(-1), method=method, t_eval=grid, rtol=1e-6, atol=1e-9,
    )  # fmt: skip
    assert sol.status == 0, sol.message


def row(
    label: str, agent_steps: float, seconds: float, base: float | None, note: str = ""
) -> float:
    rate = agent_steps / seconds
    ratio = "" if base is None else f"{base / rate:10.1f}x"
    print(f"  {label:<28} {rate:12.3e} {seconds * 1e3:12.1f} ms {ratio:>11}  {note}")
    return rate


def header(title: str) -> None:
    print(f"\n{title}")
    print(f"  {'method':<28} {'agent-steps/s':>12} {'wall':>15} {'rk4 faster':>11}")


def single_run(ref) -> None:
    y0 = random_state(N, seed=0, radius=3.0)
    T = 20.0
    steps = round(T / DT)
    header(f"single run: n = {N}, T = {T:g}, dt = {DT} ({steps} steps)")
    t = median_time(lambda: simulate(PARAMS, y0, T, dt=DT), 7)
    base = row("compiled rk4", N * steps, t, None)
    ref_steps = 200
    t = median_time(lambda: ref.rk4(y0[None], PARAMS, DT, ref_steps), 3)
    row("numpy reference rk4", N * ref_steps, t, base, f"({ref_steps} steps)")
    for method in ("RK45", "DOP853"):
        t = median_time(lambda m=method: scipy_run(m, y0, T), 3)
        row(f"scipy {method} rtol=1e-6", N * steps, t, base)


def ensemble(ref) -> None:
    B, T = 1000, 20.0
    steps = round(T / DT)
    y0 = np.stack([random_state(N, seed=s, radius=3.0) for s in range(B)])
    header(f"ensemble: {B} x {N} agents, T = {T:g}, dt = {DT} ({steps} steps)")
    t = median_time(lambda: simulate_batch(PARAMS, y0, T, dt=DT, save_every=100), 3)
    base = row("compiled rk4 (one call)", B * N * steps, t, None)
    ref_steps = 100
    t = median_time(lambda: ref.rk4(y0, PARAMS, DT, ref_steps, save_every=100), 3)
    row("numpy reference rk4 (batched)", B * N * ref_steps, t, base, f"({ref_steps} steps)")
    few = 3
    for method in ("RK45", "DOP853"):
        t = median_time(lambda m=method: [scipy_run(m, y0[b], T) for b in range(few)], 1)
        row(f"scipy {method} rtol=1e-6", B * N * steps, t / few * B, base, f"(from {few} runs)")


COMPILE_SNIPPET = textwrap.dedent(
    """
    import time
    t = time.perf_counter()
    import numpy as np
    from beaconpursuit.params import PursuitParams
    from beaconpursuit.simulation.initial import ring_state
    from beaconpursuit.simulation.simulate import simulate, simulate_batch
    t_import = time.perf_counter() - t
    p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5)
    t = time.perf_counter()
    simulate(p, ring_state(3, 1.0), 0.1)
    t_single = time.perf_counter() - t
    t = time.perf_counter()
    simulate_batch(p, np.stack([ring_state(3, 1.0), ring_state(3, 2.0)]), 0.1)
    print(t_import, t_single, time.perf_counter() - t)
    """
)


def compile_times() -> None:
    print("\nfirst calls in a fresh process: import, simulate() (serial kernel), then")
    print("simulate_batch() (parallel kernel)")
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("empty numba cache", "warm numba cache"):
            out = subprocess.run(
                [sys.executable, "-c", COMPILE_SNIPPET],
                env=env, capture_output=True, text=True, check=True,
            ).stdout  # fmt: skip
            t_import, t_single, t_batch = (float(v) for v in out.split())
            print(
                f"  {label:<20} import {t_import * 1e3:6.0f} ms   simulate {t_single:7.3f} s"
                f"   simulate_batch {t_batch:7.3f} s"
            )


def figure2() -> None:
    y0 = random_state(N, seed=0, radius=3.0)
    simulate(PARAMS, y0, 200.0, dt=DT)
    t = median_time(lambda: simulate(PARAMS, y0, 200.0, dt=DT), 9)
    flag = "OK" if t < 0.050 else "SLOWER THAN TARGET"
    print(f"\nFigure 2 run (n = 10, T = 200, dt = 0.01, every step saved), warm: {t * 1e3:.1f} ms")
    print(f"  target < 50 ms: {flag}")


def main() -> None:
    ref = load_reference()
    print(
        f"beaconpursuit core benchmark: numba {numba.__version__}, "
        f"{numba.config.NUMBA_NUM_THREADS} threads ({os.cpu_count()} CPUs), numpy {np.__version__}"
    )
    simulate(PARAMS, random_state(N, seed=0, radius=3.0), 0.1)  # compile / load the cache
    single_run(ref)
    ensemble(ref)
    compile_times()
    figure2()
    print(f"threading layer: {numba.threading_layer()}")


if __name__ == "__main__":
    main()
