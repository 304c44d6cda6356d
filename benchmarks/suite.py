"""Benchmark suite of the compiled simulation engine, with the machine measured in the same run.

Run from a source checkout: ``python benchmarks/suite.py [--quick]`` (``beaconpursuit bench``
calls :func:`main`). It prints

1. the machine: peak flops of a compiled fused-multiply-add loop, square-root and division
   throughput, copy bandwidth, on one thread and on all, and how busy the other processes
   kept the CPUs meanwhile (the machine is shared: figures move with that);
2. the operation counts of one RK4 agent-step, read from the kernels' own source
   (``simulation/engine/arith.py``, checked by ``tests/simulation/test_engine_kernels.py``), and the
   machine limit they imply: the time of the flops at peak, or of the square roots and
   divisions at their throughput, or of the bytes at the copy bandwidth, whichever is longest;
3. one row per piece of work: agent-steps per second (agents x fixed steps of dt = 0.01 per
   wall second; adaptive methods count the dt = 0.01 steps of simulated time they cover),
   the ratio to a baseline run in the same process, the fraction of the machine limit, and
   the target of issue 6 with its verdict;
4. the general kernels (any pursuit graph, moving and several beacons) against the fast
   ones on the same work, the paper's ring (``bench_general.py``);
5. the public calls against the engine on the same prepared arrays: ``simulate_batch`` and
   ``simulate`` beside ``rk4_batch`` (10,000 x 10 members, 200 steps, and one ring of 10^6
   agents, 20 steps, end frame only), as public / engine, and the set-up of 10,000 members
   with their own alpha as a ``PursuitParamsBatch``;
6. memory (peak resident set of a fresh process) and compile times (fresh process, empty
   and then warm numba cache; ``import beaconpursuit`` must compile nothing).

Rates are medians of repeats; ``spread`` is (max - min) / median of the repeats.
``--quick`` runs smaller problems (about a minute); the full suite takes about 2-3 minutes.
"""

import argparse
import importlib.util
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numba as nb
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT / "src") not in sys.path:  # a source checkout without an installed package
    sys.path.insert(0, str(ROOT / "src"))

from beaconpursuit.params import PursuitParams, PursuitParamsBatch  # noqa: E402
from beaconpursuit.simulation.engine import arith as _kernel_math  # noqa: E402
from beaconpursuit.simulation.initial import random_state, ring_state  # noqa: E402
from beaconpursuit.simulation.integrate import choose_kernel, dopri5_batch, rk4_batch  # noqa: E402
from beaconpursuit.simulation.simulate import simulate, simulate_batch  # noqa: E402
from beaconpursuit.system.dynamics import kernel_coefficients, member_field  # noqa: E402

DT = 0.01
ALPHA = np.array([np.pi / 6] * 3 + [np.pi / 7] * 3 + [np.pi / 8] * 4)
FIG2 = PursuitParams.from_common(10, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=ALPHA)


# -- the machine -------------------------------------------------------------------------------
@nb.njit(nogil=True, fastmath={"contract"})
def _fma_loop(reps):  # pragma: no cover - compiled
    x = np.empty(64)
    for k in range(64):
        x[k] = 1.0 + k * 1e-3
    for _ in range(reps):
        for k in range(64):
            x[k] = x[k] * 0.999999 + 1e-7
    return x.sum()


@nb.njit(nogil=True, error_model="numpy")
def _sqrt_loop(reps):  # pragma: no cover - compiled
    x = np.empty(64)
    acc = np.zeros(64)
    for k in range(64):
        x[k] = 1.0 + k * 1e-3
    for _ in range(reps):
        for k in range(64):
            acc[k] += np.sqrt(x[k] + acc[k] * 1e-30)
    return acc.sum()


@nb.njit(nogil=True, error_model="numpy")
def _div_loop(reps):  # pragma: no cover - compiled
    x = np.empty(64)
    acc = np.zeros(64)
    for k in range(64):
        x[k] = 1.0 + k * 1e-3
    for _ in range(reps):
        for k in range(64):
            acc[k] += 1.0 / (x[k] + acc[k] * 1e-30)
    return acc.sum()


@nb.njit(nogil=True)
def _copy(src, dst, lo, hi):  # pragma: no cover - compiled
    for i in range(lo, hi):
        dst[i] = src[i]


def _on_threads(fn: Callable[[int], object], threads: int) -> float:
    """Wall time of fn(k) run on ``threads`` threads at once, k = 0..threads-1."""
    workers = [threading.Thread(target=fn, args=(k,)) for k in range(threads)]
    t = time.perf_counter()
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    return time.perf_counter() - t


def _best(fn: Callable[[], float], repeats: int) -> float:
    return min(fn() for _ in range(repeats))


@dataclass
class Machine:
    threads: int
    flops: dict[int, float]  # threads -> flop/s
    sqrt: dict[int, float]
    div: dict[int, float]
    copy: dict[int, float]  # threads -> bytes/s (read + write)


def measure_machine(threads: int, quick: bool) -> Machine:
    reps = 400_000 if quick else 2_000_000
    for loop in (_fma_loop, _sqrt_loop, _div_loop):
        loop(10)
    n = 2**24 if quick else 2**26
    src, dst = np.ones(n), np.empty(n)
    _copy(src, dst, 0, 10)
    out = Machine(threads, {}, {}, {}, {})
    r = reps // 8
    loops = ((_fma_loop, reps, 128 * reps, out.flops), (_sqrt_loop, r, 64 * r, out.sqrt),
             (_div_loop, r, 64 * r, out.div))  # fmt: skip
    for t in sorted({1, threads}):
        for loop, count, ops, store in loops:

            def run(k: int, loop=loop, count=count) -> None:
                loop(count)

            store[t] = ops * t / _best(lambda t=t, run=run: _on_threads(run, t), 3)

        def copy(k: int, t: int = t) -> None:
            _copy(src, dst, n * k // t, n * (k + 1) // t)

        _on_threads(copy, t)  # first touch of the pages on this split
        out.copy[t] = 2 * src.nbytes / _best(lambda t=t: _on_threads(copy, t), 3)
    return out


class CpuShare:
    """CPU time the other processes used while the suite ran, in cores (from /proc/stat)."""

    def __init__(self) -> None:
        self._start = self._read()

    @staticmethod
    def _read() -> tuple[float, float, float] | None:
        try:
            fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]
        except OSError:
            return None
        ticks = [int(v) for v in fields]
        hz = os.sysconf("SC_CLK_TCK")
        busy = (sum(ticks) - ticks[3] - ticks[4]) / hz  # all but idle and iowait
        own = sum(os.times()[:4])
        return busy, own, time.monotonic()

    def others(self) -> float | None:
        end = self._read()
        if self._start is None or end is None:
            return None
        busy, own, wall = (e - s for e, s in zip(end, self._start, strict=True))
        return max(0.0, (busy - own) / wall)


# -- operation counts --------------------------------------------------------------------------
def agent_step_counts() -> dict[str, int]:
    """Operations of one RK4 agent-step in the compiled kernels (the lifted RK4):
    ``_kernel_math.agent_step_counts`` (the helpers' counts, checked against their source, and
    how many calls and own flops a step has, checked against the lanes kernel's source)."""
    return _kernel_math.agent_step_counts()


# Bytes an agent-step of the "member" kernel (one step at a time) moves when the ring is not
# cache resident: the state read and written (3 doubles each, plus a write-allocate read); the
# benchmark's coefficients are the same for every agent, so they are loaded once. The "blocks"
# kernel runs batches of up to ARC_STEPS (32) steps per tile in the cache, so the state streams
# once per batch and its limit is the arithmetic one.
BYTES_PER_AGENT_STEP = 8 * (3 + 3 + 3)


def limit(machine: Machine, threads: int, counts: dict[str, int], memory: bool) -> float:
    """Agent-steps per second at the machine limit on ``threads`` threads."""
    t_flops = counts["flops"] / machine.flops[threads]
    t_div = counts["sqrt"] / machine.sqrt[threads] + counts["div"] / machine.div[threads]
    t_mem = BYTES_PER_AGENT_STEP / machine.copy[threads] if memory else 0.0
    return 1.0 / max(t_flops, t_div, t_mem)


# -- timing helpers ----------------------------------------------------------------------------
def timed(fn: Callable[[], object], repeats: int) -> tuple[float, float]:
    """(median wall seconds, spread = (max - min) / median) over ``repeats`` calls."""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    med = statistics.median(times)
    return med, (max(times) - min(times)) / med


def load_reference():
    spec = importlib.util.spec_from_file_location("bench_reference", ROOT / "tests/reference.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["bench_reference"] = module
    spec.loader.exec_module(module)
    return module


def scipy_run(method: str, params: PursuitParams, y0: np.ndarray, T: float) -> None:
    """solve_ivp on the compiled field, output on the dt grid, no events (the lean call)."""
    from scipy.integrate import solve_ivp

    n = params.n
    coef = kernel_coefficients(params)
    bx, by = float(params.beacon[0]), float(params.beacon[1])
    trig = np.empty((n, 2))

    def fun(t: float, y: np.ndarray) -> np.ndarray:
        out = np.empty((n, 3))
        member_field(y.reshape(n, 3), coef, bx, by, trig, out)
        return out.reshape(-1)

    grid = np.linspace(0.0, T, round(T / DT) + 1)
    sol = solve_ivp(fun, (0.0, T), y0.reshape(-1), method=method, t_eval=grid, rtol=1e-6, atol=1e-9)
    assert sol.status == 0, sol.message


def scipy_run_numpy(ref, method: str, params: PursuitParams, y0: np.ndarray, T: float) -> None:
    """solve_ivp on the plain-numpy field of tests/reference.py: what a user without the
    compiled engine writes (vector form of the law, numpy arrays), same grid and tolerances."""
    from scipy.integrate import solve_ivp

    n = params.n
    bp = ref.BatchParams.of(params, 1)

    def fun(t: float, y: np.ndarray) -> np.ndarray:
        return ref.field(y.reshape(1, n, 3), bp).reshape(-1)

    grid = np.linspace(0.0, T, round(T / DT) + 1)
    sol = solve_ivp(fun, (0.0, T), y0.reshape(-1), method=method, t_eval=grid, rtol=1e-6, atol=1e-9)
    assert sol.status == 0, sol.message


@dataclass
class Row:
    work: str
    kernel: str
    rate: float
    spread: float
    baseline: str = ""
    ratio: float | None = None
    limit: float | None = None
    target: float | None = None
    note: str = ""

    def verdict(self) -> str:
        if self.target is None:
            return ""
        return "met" if self.rate >= self.target else "MISSED"


def print_rows(rows: list[Row]) -> None:
    print(
        f"  {'work':<38} {'kernel':<7} {'agent-steps/s':>13} {'spread':>6}  {'x baseline':<26}"
        f" {'% limit':>7}  {'target':>8} verdict"
    )
    for r in rows:
        ratio = f"{r.ratio:9.1f}x {r.baseline}" if r.ratio is not None else ""
        lim = f"{100 * r.rate / r.limit:6.0f}%" if r.limit else ""
        tgt = f"{r.target:8.1e}" if r.target else ""
        print(
            f"  {r.work:<38} {r.kernel:<7} {r.rate:13.3e} {100 * r.spread:5.0f}%  {ratio:<26}"
            f" {lim:>7}  {tgt:>8} {r.verdict()}"
        )
        if r.note:
            print(f"  {'':<38} {r.note}")


# -- the work ----------------------------------------------------------------------------------
def ensemble(ref, quick: bool, lim: float) -> list[Row]:
    B, T = (2000, 5.0) if quick else (10_000, 20.0)
    steps = round(T / DT)
    y0 = np.stack([random_state(10, seed=s, radius=3.0) for s in range(B)])
    coef = np.broadcast_to(kernel_coefficients(FIG2), (B, 10, 9))
    beacon = np.zeros((B, 2))
    rows = []
    reps = 3 if quick else 5
    work = f"ensemble {B:,} x 10, T={T:g}"
    for kernel in ("lanes", "member"):  # compiled (or loaded) before the clock starts
        rk4_batch(y0[:16], coef[:16], beacon[:16], dt=DT, n_steps=2, kernel=kernel)
    for kernel in ("auto", "member"):
        last = []
        wall, spread = timed(
            lambda k=kernel, out=last: out.append(
                rk4_batch(y0, coef, beacon, dt=DT, n_steps=steps, save_every=100, kernel=k)
            ),
            reps if kernel == "auto" else 1 + reps // 2,
        )
        # the agent-steps the runs covered: a run stopped by a collision covers fewer
        covered = 10 * int(last[-1].stop_step.sum())
        # the kernel that "auto" ran, as rk4_batch chooses it
        label = choose_kernel("rk4", B, 10) if kernel == "auto" else kernel
        rows.append(Row(work, label, covered / wall, spread, limit=lim))
    stopped = int((last[-1].status != 0).sum())
    per_run = rows[0].rate / (10 * steps)  # whole runs' worth per second
    ref_steps = 10 if quick else 20
    wall, spread = timed(lambda: ref.rk4(y0, FIG2, DT, ref_steps, save_every=ref_steps), 3)
    numpy_rate = B * 10 * ref_steps / wall
    few = 2 if quick else 3
    # scipy's calls, median of 3 as the engine's is of 5: one sample is at the mercy of the
    # machine's noise (scipy's time a run read 86.7-143.4 ms in one round's four suites)
    wall, _ = timed(lambda: [scipy_run("RK45", FIG2, y0[b], T) for b in range(few)], 3)
    scipy_runs = few / wall
    wall, _ = timed(lambda: [scipy_run_numpy(ref, "RK45", FIG2, y0[b], T) for b in range(few)], 3)
    scipy_np_runs = few / wall
    rows[0].baseline, rows[0].ratio = "numpy ref (batched)", rows[0].rate / numpy_rate
    rows[0].target = 1.5e8
    verdict = "met" if per_run / scipy_np_runs >= 1000 else "MISSED"
    rows[0].note = (
        f"{stopped:,} of {B:,} runs stop at a collision ({covered / (B * 10 * steps):.1%} of "
        f"the steps covered, the rate counts those)\n  {'':<38} "
        f"per run {1e3 / per_run:.3f} ms; scipy RK45 rtol 1e-6 with the numpy field of "
        f"tests/reference.py {1e3 / scipy_np_runs:.1f} ms = {per_run / scipy_np_runs:.0f}x "
        f"(target 1000x: {verdict}), with the compiled field {1e3 / scipy_runs:.1f} ms = "
        f"{per_run / scipy_runs:.0f}x\n  {'':<38} numpy reference {numpy_rate:.3e} "
        f"agent-steps/s ({ref_steps} steps) = {rows[0].ratio:.1f}x (target 20x: "
        f"{'met' if rows[0].ratio >= 20 else 'MISSED'})"
    )
    rows[1].baseline, rows[1].ratio = rows[0].kernel, rows[1].rate / rows[0].rate
    return rows


def field_counts() -> dict[str, int]:
    """One agent's field evaluation as dopri5 makes it (``field_ring``: the heading's sine and
    cosine, then the rate): flops, square roots, divisions."""
    parts = ("sincos", "agent_rate")
    return {k: sum(_kernel_math.FLOPS[p][k] for p in parts) for k in ("flops", "sqrt", "div")}


def adaptive(quick: bool, field_lim: float) -> list[Row]:
    B, T = (200, 5.0) if quick else (1000, 20.0)
    steps = round(T / DT)
    y0 = np.stack([random_state(10, seed=s, radius=3.0) for s in range(B)])
    coef = np.broadcast_to(kernel_coefficients(FIG2), (B, 10, 9))
    beacon = np.zeros((B, 2))
    opts = {"dt": DT, "n_steps": steps, "save_every": 100, "rtol": 1e-6, "atol": 1e-9}
    dopri5_batch(y0[:2], coef[:2], beacon[:2], **{**opts, "n_steps": 10})
    last = []
    wall, spread = timed(lambda: last.append(dopri5_batch(y0, coef, beacon, **opts)), 3)
    rate = 10 * float(last[-1].stop_time.sum()) / DT / wall  # the steps of dt it covered
    stats = last[-1].stats
    taken = int(stats["accepted"].sum() + stats["rejected"].sum())
    evals = 10 * int(stats["nfev"].sum()) / wall  # agent field evaluations per second
    few = 2 if quick else 3
    wall_s, _ = timed(lambda: [scipy_run("DOP853", FIG2, y0[b], T) for b in range(few)], 3)
    scipy_rate = few * 10 * steps / wall_s
    # accuracy of both against a tight run, on the first member
    tight = simulate(FIG2, y0[0], T, method="dop853", dt=1.0, rtol=1e-12, atol=1e-12).final_state
    ours = simulate(FIG2, y0[0], T, method="dopri5", dt=1.0, rtol=1e-6, atol=1e-9).final_state
    theirs = simulate(FIG2, y0[0], T, method="dop853", dt=1.0, rtol=1e-6, atol=1e-9).final_state
    note = (
        f"per run {1e3 * wall / B:.3f} ms vs scipy DOP853 {1e3 * wall_s / few:.1f} ms; final-state "
        f"error vs rtol 1e-12: dopri5 {np.abs(ours - tight).max():.1e}, DOP853 "
        f"{np.abs(theirs - tight).max():.1e}\n  {'':<38} {taken / B:.0f} steps a run "
        f"({stats['rejected'].sum() / B:.1f} rejected), {stats['nfev'].sum() / taken:.2f} field "
        f"evaluations a step: {evals:.3e} agent field evaluations/s = "
        f"{100 * evals / field_lim:.0f}% of the machine limit for the field alone "
        f"({field_counts()['flops']} flops, 2 sqrt, 1 div; the stage sums, error norm and guard "
        f"not counted)"
    )
    work = f"dopri5 {B:,} x 10, T={T:g}, rtol 1e-6"
    return [
        Row(work, "member", rate, spread, "scipy DOP853 rtol 1e-6", rate / scipy_rate, note=note)
    ]


def single_small(quick: bool, lim1: float) -> list[Row]:
    y0 = random_state(10, seed=0, radius=3.0)
    simulate(FIG2, y0, 1.0)
    wall, spread = timed(lambda: simulate(FIG2, y0, 200.0, dt=DT), 5 if quick else 9)
    rate = 10 * 20_000 / wall
    note = f"simulate(T=200, every step saved): {1e3 * wall:.1f} ms, serial (no threads)"
    return [
        Row("single run n=10 (Figure 2)", "member", rate, spread, limit=lim1, target=2e7, note=note)
    ]


def single_large(quick: bool, lim: float, lim_mem: float) -> list[Row]:
    rows = []
    sizes = ((100_000, 20),) if quick else ((100_000, 100), (1_000_000, 100))
    for n, steps in sizes:
        p = PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=0.3 * np.pi / n)
        y0 = ring_state(n, n / (2 * np.pi), jitter=0.01, seed=1)[None]
        coef = kernel_coefficients(p)[None]
        for kernel in ("blocks", "member"):
            rk4_batch(y0, coef, p.beacon[None], dt=DT, n_steps=1, kernel=kernel)
        base = None
        for kernel in ("auto", "member"):

            def call(k=kernel, y0=y0, coef=coef, beacon=p.beacon[None], steps=steps) -> None:
                rk4_batch(y0, coef, beacon, dt=DT, n_steps=steps, save_every=steps, kernel=k)

            # the median of 5 for the target's row: a run of 0.1 s is at the mercy of a burst
            # of another tenant of the machine
            wall, spread = timed(call, 5 if kernel == "auto" else 3)
            rate = n * steps / wall
            label = choose_kernel("rk4", 1, n) if kernel == "auto" else kernel
            row = Row(f"single run n={n:,}", label, rate, spread)
            row.limit = lim_mem if n > 200_000 and kernel == "member" else lim
            if base is None:
                row.target, base = 1.5e8, rate
            else:
                row.baseline, row.ratio = rows[-1].kernel, rate / base
            rows.append(row)
    return rows


# -- the general kernels against the fast ones -------------------------------------------------
def general_kernels(quick: bool) -> None:
    """``bench_general.py``'s rows: the general kernels (any graph and beacons) against the
    fast ones on the paper's ring, which both run with the same bits."""
    path = ROOT / "benchmarks" / "bench_general.py"
    spec = importlib.util.spec_from_file_location("bench_general", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    print("\ngeneral kernels (any graph, moving and several beacons) on the paper's ring: ratio =")
    print("general time / fast time (the circle row: moving / fixed beacon, both general)")
    module.print_rows(module.rows(quick))


# -- the public calls against the engine on the same work ------------------------------------
PUBLIC_TARGET = 1.10
"""The public call may take at most this many times the engine call on the same work."""


def side_by_side(
    engine: Callable[[], object], public: Callable[[], object], repeats: int
) -> tuple[float, float, float, float]:
    """(engine seconds, public seconds, public / engine, median of the pairs' ratios): the
    fastest of ``repeats`` calls of each, the two alternating so that both see the same load
    of the machine. On a shared machine the fastest call of each is the least disturbed one;
    the pairs' ratios show how far the load moved them."""
    engine(), public()  # compiled, and the pages of the arrays touched
    times: tuple[list[float], list[float]] = ([], [])
    for _ in range(repeats):
        for fn, out in ((engine, times[0]), (public, times[1])):
            t = time.perf_counter()
            fn()
            out.append(time.perf_counter() - t)
    e, p = min(times[0]), min(times[1])
    pairs = [b / a for a, b in zip(*times, strict=True)]
    return e, p, p / e, statistics.median(pairs)


def public_api(quick: bool) -> None:
    """simulate_batch and simulate against rk4_batch on the same prepared arrays: what the
    checks of the start, the coefficient tables and the result objects add to a call."""
    repeats = 5 if quick else 9
    B, n, steps = 10_000, 10, 200
    y0 = np.stack([random_state(n, seed=s, radius=3.0) for s in range(B)])
    coef = np.broadcast_to(kernel_coefficients(FIG2), (B, n, 9))
    beacon = np.zeros((B, 2))
    grid = {"dt": DT, "save_every": steps}
    print(
        f"\npublic API against the engine on the same work (fastest of {repeats} alternating "
        f"pairs; target public <= {PUBLIC_TARGET:.2f} x engine)"
    )
    print(
        f"  {'work':<44} {'engine':>9} {'public':>9} {'public/engine':>14} {'pairs (median)':>14}"
    )

    def show(work: str, e: float, p: float, ratio: float, pairs: float) -> None:
        verdict = "met" if ratio <= PUBLIC_TARGET else "MISSED"
        print(
            f"  {work:<44} {1e3 * e:7.1f} ms {1e3 * p:7.1f} ms {ratio:13.3f}x {pairs:13.3f}x "
            f"{verdict}"
        )

    show(
        f"ensemble {B:,} x {n}, {steps} steps, end frame",
        *side_by_side(
            lambda: rk4_batch(y0, coef, beacon, n_steps=steps, **grid),
            lambda: simulate_batch(FIG2, y0, steps * DT, **grid),
            repeats,
        ),
    )
    rng = np.random.default_rng(0)
    alpha = rng.uniform(0.3, 0.6, (B, n))  # every member its own alpha_i

    def build() -> PursuitParamsBatch:
        return PursuitParamsBatch.from_common(n, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=alpha)

    batch = build()
    coef_b = kernel_coefficients(batch)
    show(
        "  the same, alpha (B, n) per member (batch)",
        *side_by_side(
            lambda: rk4_batch(y0, coef_b, beacon, n_steps=steps, **grid),
            lambda: simulate_batch(batch, y0, steps * DT, **grid),
            repeats,
        ),
    )
    # the set-up of that call: the public call of one step less the engine's one step, the
    # fastest of many (a difference of two times of a few ms: the minima are the steady part)
    built = min(timed(build, 1)[0] for _ in range(4 * repeats))
    e1, p1, _, _ = side_by_side(
        lambda: rk4_batch(y0, coef_b, beacon, n_steps=1, dt=DT),
        lambda: simulate_batch(batch, y0, DT, dt=DT),
        4 * repeats,
    )
    setup = built + max(0.0, p1 - e1)
    verdict = "met" if setup <= 0.010 else "MISSED"
    print(
        f"  {'  set-up: PursuitParamsBatch + checks, tables':<44} build {1e3 * built:.2f} ms + "
        f"in simulate_batch {1e3 * max(0.0, p1 - e1):.2f} ms = {1e3 * setup:.2f} ms (target "
        f"<= 10 ms: {verdict})"
    )
    t = time.perf_counter()
    plist = [
        PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=alpha[b])
        for b in range(B)
    ]
    listed = time.perf_counter() - t
    e1, p1, _, _ = side_by_side(
        lambda: rk4_batch(y0, coef_b, beacon, n_steps=1, dt=DT),
        lambda: simulate_batch(plist, y0, DT, dt=DT),
        3,
    )
    print(
        f"  {'':<44} as a list of {B:,} PursuitParams: build {1e3 * listed:.0f} ms + in "
        f"simulate_batch {1e3 * max(0.0, p1 - e1):.1f} ms"
    )
    ring = 1_000_000
    ring_steps = 20
    p_ring = PursuitParams.from_common(
        ring, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=0.3 * np.pi / ring
    )
    y_ring = ring_state(ring, ring / (2 * np.pi), jitter=0.01, seed=1)
    c_ring = kernel_coefficients(p_ring, broadcast=True)[None]  # the table simulate passes
    ring_calls = side_by_side(
        lambda: rk4_batch(
            y_ring[None], c_ring, p_ring.beacon[None], n_steps=ring_steps, dt=DT,
            save_every=ring_steps,
        ),
        lambda: simulate(p_ring, y_ring, ring_steps * DT, dt=DT, save_every=ring_steps),
        repeats,
    )  # fmt: skip
    show(f"one ring of {ring:,} agents, {ring_steps} steps, end frame", *ring_calls)


_MEMORY = textwrap.dedent(
    """
    import json, resource, sys
    import numpy as np
    from beaconpursuit.params import PursuitParams
    from beaconpursuit.simulation.initial import ring_state
    from beaconpursuit.simulation.integrate import rk4_batch
    from beaconpursuit.simulation.simulate import simulate
    from beaconpursuit.system.dynamics import kernel_coefficients
    n, every, how = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
    p = PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=0.3 * np.pi / n)
    y0 = ring_state(n, n / (2 * np.pi), jitter=0.01, seed=1)
    if how == "engine":
        raw = rk4_batch(y0[None], kernel_coefficients(p)[None], p.beacon[None], dt=0.01,
                        n_steps=99 * every, save_every=every)
        frames = raw.states.shape[0]
    else:
        frames = simulate(p, y0, 0.99 * every, dt=0.01, save_every=every).times.size
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(json.dumps({"frames": frames, "peak": peak}))
    """
)


def memory(quick: bool) -> None:
    n = 1_000_000
    print(
        f"\nmemory: n = {n:,}, 100 saved frames ({100 * n * 24 / 1e9:.2f} GB of frames), peak RSS"
    )
    for how in ("engine",) if quick else ("engine", "simulate"):
        done = subprocess.run(
            [sys.executable, "-c", _MEMORY, str(n), "1", how],
            capture_output=True, text=True, check=True, env=_env(),
        )  # fmt: skip
        out = json.loads(done.stdout)
        peak = out["peak"] / 1e9
        what = "rk4_batch" if how == "engine" else "simulate() (Trajectory owns the frames)"
        flag = "met" if peak < 4.0 else "MISSED"
        print(f"  {what:<44} {out['frames']} frames, peak {peak:5.2f} GB   target < 4 GB: {flag}")


_COMPILE = textwrap.dedent(
    """
    import time
    t = time.perf_counter()
    import beaconpursuit
    t_import = time.perf_counter() - t
    import sys
    import numpy as np
    from numba.core.registry import CPUDispatcher
    from beaconpursuit.params import PursuitParams
    from beaconpursuit.simulation.initial import ring_state
    from beaconpursuit.simulation.integrate import dopri5_batch, rk4_batch
    from beaconpursuit.system.dynamics import kernel_coefficients
    ours = [m for m in list(sys.modules.values())
            if getattr(m, "__name__", "").startswith("beaconpursuit")]
    compiled = sum(1 for m in ours for obj in vars(m).values()
                   if isinstance(obj, CPUDispatcher) and obj.signatures)
    times, cpu = {}, {}
    cases = (("lanes", 4, 3, "lanes"), ("member ring", 4, 1, "member"),
             ("member blocks", 600, 1, "member"), ("blocks", 600, 1, "blocks"),
             ("dopri5", 4, 1, "dopri5"))
    only = sys.argv[1:]  # labels to run (default: all, in this order)
    for label, n, size, kernel in (c for c in cases if not only or c[0] in only):
        p = PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5)
        y0 = np.stack([ring_state(n, 1.0 + b) for b in range(size)])
        coef, beacon = np.stack([kernel_coefficients(p)] * size), np.zeros((size, 2))
        t, c = time.perf_counter(), time.process_time()
        if kernel == "dopri5":
            dopri5_batch(y0, coef, beacon, dt=0.01, n_steps=2)
        else:
            rk4_batch(y0, coef, beacon, dt=0.01, n_steps=2, kernel=kernel, threads=2)
        times[label] = time.perf_counter() - t
        cpu[label] = time.process_time() - c
    print(t_import, compiled, *times.values(), sep=" ")
    print(*times, sep="|")
    print(*cpu.values(), sep=" ")
    """
)


def _env(**extra: str) -> dict[str, str]:
    path = os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])
    return {**os.environ, "PYTHONPATH": path, **extra}


KERNEL_LABELS = ("lanes", "member ring", "member blocks", "blocks", "dopri5")


def _first_uses(
    env: dict[str, str], *labels: str, prefix: tuple[str, ...] = ()
) -> tuple[float, int, dict[str, float], list]:
    """A fresh process's import time, compiled dispatchers after import, and the first use of
    the kernels ``labels`` (all, in order, if none): wall and CPU seconds. ``prefix`` runs the
    process as another account (``setpriv``)."""
    out = subprocess.run(
        [*prefix, sys.executable, "-c", _COMPILE, *labels], env=env, capture_output=True,
        text=True, check=True,
    ).stdout.splitlines()  # fmt: skip
    values = [float(v) for v in out[0].split()]
    names = out[1].split("|")
    cpu = [float(v) for v in out[2].split()]
    return values[0], int(values[1]), dict(zip(names, values[2:], strict=True)), cpu


def compile_times(quick: bool) -> None:
    print("\ncompile: fresh process; first use of each kernel, seconds wall (CPU)")
    # The full suite starts from an empty cache folder of its own. The quick suite uses the
    # checkout's cache as it finds it: the kernels that this run used above are cached there,
    # the others (and all of them in a fresh clone whose files numba has not seen) compile in
    # the first process; the second process finds every kernel cached.
    labels = ("empty numba cache", "warm numba cache")
    if quick:
        labels = ("checkout's cache as found (compiles what it lacks)", "warm numba cache")
    shared = tempfile.TemporaryDirectory()  # empty for the first process, warm for the second
    for label in labels:
        env = _env() if quick else _env(NUMBA_CACHE_DIR=shared.name)
        t_import, compiled, times, cpu = _first_uses(env)
        parts = "  ".join(
            f"{k} {v:.2f} ({c:.2f})" for (k, v), c in zip(times.items(), cpu, strict=True)
        )
        total = sum(times.values())
        target = 0.5 if label.startswith("warm") else 10.0
        print(f"  {label}\n  {'':<18} import {t_import:.2f} ({compiled} compiled)  {parts}")
        if label.startswith("checkout"):
            print(f"  {'':<18} all kernels together {total:.2f} s wall (no target: it depends "
                  "on what the cache held)")  # fmt: skip
            continue
        print(
            f"  {'':<18} all kernels together, one after another in one process {total:.2f} s "
            f"wall ({sum(cpu):.2f} s CPU), target <= {target:g} s: "
            f"{'met' if total <= target else 'MISSED'}"
        )
        if label.startswith("warm"):
            worst = max(times.values())
            verdict = "met" if worst <= target else "MISSED"
            print(f"  {'':<18} slowest kernel {worst:.2f} s: {verdict}")
            continue
        # A kernel used first pays for the compiled functions it shares with the others (above,
        # the later kernels found them compiled): each alone, in a process of its own.
        alone = {}
        for k in KERNEL_LABELS:
            with tempfile.TemporaryDirectory() as cache:
                alone[k] = _first_uses(_env(NUMBA_CACHE_DIR=cache), k)[2][k]
        worst = max(alone, key=alone.__getitem__)
        print(
            f"  {'each alone':<18} "
            + "  ".join(f"{k} {v:.2f}" for k, v in alone.items())
            + f"\n  {'':<18} slowest alone {worst} {alone[worst]:.2f} s, target <= 10 s: "
            f"{'met' if alone[worst] <= target else 'MISSED'}"
        )
    shared.cleanup()
    if not quick:
        installed_wheel()


_NO_CACHE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc")


def installed_wheel() -> None:
    """First uses as after ``pip install``: the wheel's build hook (``hatch_build.py``) compiles
    the kernels on a copy of the package (``_precompile --build``), and the wheel carries
    numba's cache files; here a second copy with new modification times stands for the
    installed package."""
    with tempfile.TemporaryDirectory() as tmp:
        built, installed = Path(tmp, "built"), Path(tmp, "installed")
        shutil.copytree(ROOT / "src" / "beaconpursuit", built / "beaconpursuit", ignore=_NO_CACHE)
        env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
        t = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "beaconpursuit.cli._precompile", "--build"],
            env={**env, "PYTHONPATH": str(built)}, cwd=built, check=True, capture_output=True,
        )  # fmt: skip
        build = time.perf_counter() - t
        shutil.copytree(built, installed, copy_function=shutil.copy)  # new mtimes, as pip's
        t_import, compiled, times, _ = _first_uses({**env, "PYTHONPATH": str(installed)})
        total = sum(times.values())
        parts = "  ".join(f"{k} {v:.2f}" for k, v in times.items())
        print(
            f"  {'after pip install':<18} import {t_import:.2f} ({compiled} compiled)  {parts}\n"
            f"  {'':<18} all kernels together {total:.2f} s, target <= 10 s: "
            f"{'met' if total <= 10.0 else 'MISSED'} (the wheel's build compiled them in "
            f"{build:.1f} s wall)"
        )
        print(f"  {'read-only install':<18} " + _read_only_install(Path(tmp), built, env))


def _read_only_install(tmp: Path, built: Path, env: dict[str, str]) -> str:
    """The first uses as an account that may not write to the installed copy (numba caches in
    its own folder, which the package seeds with the shipped files: ``numba_cache``)."""
    prefix: tuple[str, ...] = ()
    if os.geteuid() == 0:  # file modes do not stop root: run as nobody
        if shutil.which("setpriv") is None:
            return "not measured: running as root without setpriv"
        prefix = ("setpriv", "--reuid=65534", "--regid=65534", "--clear-groups")
    ro, home = tmp / "read-only", tmp / "home"
    shutil.copytree(built, ro, copy_function=shutil.copy)
    for p in [ro, *ro.rglob("*")]:
        p.chmod(0o555 if p.is_dir() else 0o444)
    home.mkdir()
    for p in (tmp, home):
        p.chmod(0o755 if p == tmp else 0o777)
    user = {**env, "PYTHONPATH": str(ro), "HOME": str(home), "XDG_CACHE_HOME": str(home / "c")}
    try:
        t_import, compiled, times, _ = _first_uses(user, prefix=prefix)
    except subprocess.CalledProcessError as exc:
        return f"not measured: {(exc.stderr or '').strip().splitlines()[-1:]}"
    finally:
        for p in [ro, *ro.rglob("*")]:
            if p.is_dir():
                p.chmod(0o755)  # removable again
    total = sum(times.values())
    who = "as nobody" if prefix else "as the owner of a read-only copy"
    return (
        f"import {t_import:.2f} ({compiled} compiled)  all kernels together {total:.2f} s "
        f"{who}, target <= 10 s: {'met' if total <= 10.0 else 'MISSED'}"
    )


# -- main --------------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    """Run the suite and print the table; returns 0."""
    parser = argparse.ArgumentParser(prog="beaconpursuit bench", description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="smaller problems, about a minute")
    args = parser.parse_args(argv)
    quick = args.quick
    start = time.perf_counter()
    share = CpuShare()
    threads = nb.get_num_threads()
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    print(
        f"beaconpursuit engine benchmark{' (quick)' if quick else ''}: {cpu}, "
        f"{os.cpu_count()} CPUs, {threads} threads; numba {nb.__version__}, numpy "
        f"{np.__version__}, Python {platform.python_version()}"
    )
    m = measure_machine(threads, quick)
    print("\nmachine (measured now):")
    for t in sorted(m.flops):
        print(
            f"  {t} thread{'s' if t > 1 else ' '}  FMA {m.flops[t] / 1e9:6.1f} Gflop/s   sqrt "
            f"{m.sqrt[t] / 1e9:5.2f} G/s   div {m.div[t] / 1e9:5.2f} G/s   copy "
            f"{m.copy[t] / 1e9:5.1f} GB/s (read + write)"
        )
    counts = agent_step_counts()
    lim, lim1 = limit(m, threads, counts, False), limit(m, 1, counts, False)
    lim_mem = limit(m, threads, counts, True)
    print(
        f"\none RK4 agent-step: {counts['flops']} flops ({counts['law_rk4']} law and RK4 "
        f"updates, {counts['trig']} heading vectors (1 sine/cosine, 3 turns), "
        f"{counts['guard']} guard), {counts['sqrt']} "
        f"square roots, {counts['div']} divisions, {BYTES_PER_AGENT_STEP:.0f} bytes when not "
        f"cache resident"
    )
    print(
        f"machine limit: {lim:.3e} agent-steps/s on {threads} threads ({lim1:.3e} on one; "
        f"{lim_mem:.3e} when memory bound)"
    )
    ref = load_reference()
    rows = ensemble(ref, quick, lim)
    rows += adaptive(quick, limit(m, threads, field_counts(), False))
    rows += single_small(quick, lim1)
    rows += single_large(quick, lim, lim_mem)
    print()
    print_rows(rows)
    general_kernels(quick)
    public_api(quick)
    memory(quick)
    compile_times(quick)
    others = share.others()
    busy = "unknown" if others is None else f"{others:.2f} of {os.cpu_count()} CPUs"
    print(f"\nother processes kept {busy} busy on average during the suite")
    print(f"suite wall time {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
