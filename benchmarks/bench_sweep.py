"""Throughput of sweeps against the bare batched engine on the same work, in the same run.

The sweep: the Figure 2 system (n = 10, alpha_1..3 = pi/6, alpha_4..6 = pi/7, alpha_7..10 =
pi/8, mu = 1) over a grid of 10 lambda x 10 alpha_0 values, R random starts per point
(radius 3), T = 200, dt = 0.01, one frame every 50 steps. It prints, in agent-steps per second
(agents x fixed steps of dt per wall second):

* bare engine: ``simulate_batch`` on exactly the chunks of the sweep (same parameters, same
  starts, built before the clock starts), nothing else;
* in-process sweep: ``run_sweep`` to a Zarr store (starts drawn from their seeds, the engine,
  classification, region writes, the final dataset);
* a 2-worker ``LocalCluster`` on 127.0.0.1 (worker start-up included);

with the overhead of each over the bare engine (target: in-process < 10 %), and the time to
classify 10^5 members (``classify_batch`` on one chunk, scaled). xarray, zarr and distributed
are imported before the clock starts, like the engine's modules; the bare and in-process rows
are repeated, interleaved, and the fastest of each is kept (other processes share the machine).

The full size (100 points x 1,000 replicates = 10^5 runs, 2e10 agent-steps) takes about half
an hour per row on two cores; the script estimates it first. Run:

    python benchmarks/bench_sweep.py --quick          # 4 points x 25 replicates, ~1 minute
    python benchmarks/bench_sweep.py --replicates 20  # 100 points x 20: the figures in README
    python benchmarks/bench_sweep.py                  # the full size
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from beaconpursuit.ensembles import SweepSpec, classify_batch, run_sweep
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.simulate import simulate_batch

N = 10
ALPHA = np.array([np.pi / 6] * 3 + [np.pi / 7] * 3 + [np.pi / 8] * 4)
BASE = PursuitParams.from_common(N, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=ALPHA)


def make_spec(points: int, replicates: int, t_end: float, chunk_size: int) -> SweepSpec:
    side = max(1, round(points**0.5))
    lam = np.linspace(0.3, 0.7, side).tolist()
    alpha0 = np.linspace(np.pi / 8, 3 * np.pi / 8, max(1, points // side)).tolist()
    return SweepSpec(
        BASE,
        axes=[("lam", lam), ("alpha0", alpha0)],
        replicates=replicates,
        seed=20240611,
        initial={"kind": "random", "radius": 3.0},
        t_span=(0.0, t_end),
        dt=0.01,
        save_every=50,
        chunk_size=chunk_size,
        name="bench",
    )


def chunk_inputs(spec: SweepSpec) -> list[tuple[list[PursuitParams], np.ndarray]]:
    """Per chunk: the members' parameters and starts, as the sweep builds them."""
    out = []
    for c in range(spec.n_chunks):
        ps, rs = spec.chunk_region(c)
        plist, starts = [], []
        for p in range(ps.start, ps.stop):
            params = spec.point_params(p)
            for r in range(rs.start, rs.stop):
                plist.append(params)
                starts.append(spec.initial_state(p, r, params))
        out.append((plist, np.stack(starts)))
    return out


def bare(spec: SweepSpec, inputs) -> tuple[float, float]:
    """(wall, CPU) seconds of the engine alone on the sweep's chunks (``inputs`` None: draw the
    starts too, as random_state does for each run)."""
    t, cpu = time.perf_counter(), time.process_time()
    for plist, starts in inputs if inputs is not None else chunk_inputs(spec):
        simulate_batch(
            plist,
            starts,
            spec.t_span,
            dt=spec.dt,
            save_every=spec.save_every,
            collision_distance=spec.collision_distance,
        )
    return time.perf_counter() - t, time.process_time() - cpu


def swept(spec: SweepSpec, scheduler: str | None) -> tuple[float, float, object]:
    """(wall, CPU of this process) seconds of run_sweep to a fresh store, and the run."""
    folder = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    try:
        t, cpu = time.perf_counter(), time.process_time()
        run = run_sweep(spec, folder / "sweep.zarr", scheduler=scheduler)
        return time.perf_counter() - t, time.process_time() - cpu, run
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def row(label: str, agent_steps: float, wall: float, cpu: float | None, base) -> None:
    """One line: rate and wall time, and the overheads over ``base`` = (wall, CPU)."""
    over = ""
    if base is not None:
        over = f"{(wall / base[0] - 1) * 100:+8.1f} %"
        over += f" {(cpu / base[1] - 1) * 100:+8.1f} %" if cpu is not None else f"{'-':>11}"
    cpu_text = f"{cpu:9.2f} s" if cpu is not None else f"{'-':>11}"
    print(f"  {label:<34} {agent_steps / wall:12.3e} {wall:9.2f} s {cpu_text} {over}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="4 points x 25 replicates")
    parser.add_argument("--points", type=int, default=100)
    parser.add_argument("--replicates", type=int, default=1000)
    parser.add_argument("--t-end", type=float, default=200.0)
    parser.add_argument("--chunk-size", type=int, default=500)
    parser.add_argument("--repeats", type=int, default=3, help="of the bare and in-process rows")
    parser.add_argument("--no-dask", action="store_true", help="skip the LocalCluster row")
    args = parser.parse_args()
    if args.quick:
        args.points, args.replicates, args.chunk_size = 4, 25, 50
    spec = make_spec(args.points, args.replicates, args.t_end, args.chunk_size)
    agent_steps = spec.n_runs * N * spec.n_steps
    print(
        f"beaconpursuit sweep benchmark: numba {numba.__version__}, "
        f"{numba.config.NUMBA_NUM_THREADS} threads ({os.cpu_count()} CPUs), numpy {np.__version__}"
    )
    print(
        f"sweep: {spec.n_points} points ({' x '.join(map(str, spec.grid_shape))}) x "
        f"{spec.replicates} replicates = {spec.n_runs} runs of n = {N}, T = {args.t_end:g}, "
        f"dt = {spec.dt} ({spec.n_steps} steps): {agent_steps:.3g} agent-steps, "
        f"{spec.n_chunks} chunks of <= {spec.chunk_size} runs"
    )
    # Warm up (numba cache) and estimate the rate on one small batch.
    plist, starts = chunk_inputs(make_spec(1, 100, 20.0, 100))[0]
    simulate_batch(plist, starts, 20.0, dt=0.01, save_every=50)
    t = time.perf_counter()
    simulate_batch(plist, starts, 20.0, dt=0.01, save_every=50)
    rate = 100 * N * 2000 / (time.perf_counter() - t)
    full = 100 * 1000 * N * 20000
    print(
        f"estimate at {rate:.3g} agent-steps/s: this size {agent_steps / rate:.0f} s per row; "
        f"the full size (1e5 runs, {full:.1g} agent-steps) {full / rate / 60:.0f} min per row"
    )
    inputs = chunk_inputs(spec)
    import xarray  # noqa: F401  - imported before the clock, as the engine's modules are
    import zarr  # noqa: F401

    # Interleaved repeats, the fastest of each kept: other processes share the machine. CPU
    # time (every thread of this process) is the steadier measure when they do.
    bares, drawn, sweeps = [], [], []
    for i in range(args.repeats):
        order = (0, 1, 2) if i % 2 == 0 else (2, 1, 0)
        for which in order:
            if which == 0:
                bares.append(bare(spec, inputs))
            elif which == 1:
                drawn.append(bare(spec, None))
            else:
                wall, cpu, run = swept(spec, None)
                sweeps.append((wall, cpu))

    def fastest(rows):
        return min(w for w, _ in rows), min(c for _, c in rows)

    b, d, w = fastest(bares), fastest(drawn), fastest(sweeps)
    print(
        f"\n  {'fastest of ' + str(args.repeats):<34} {'agent-steps/s':>12} {'wall':>11} "
        f"{'CPU':>11} {'overhead: wall':>10} {'CPU':>9}"
    )
    row("bare engine (simulate_batch)", agent_steps, *b, None)
    row("bare engine + drawing the starts", agent_steps, *d, b)
    row("sweep in-process (Zarr store)", agent_steps, *w, b)
    print(f"  {'  ... over engine + starts':<34} {'':>12} {'':>11} {'':>11} "
          f"{(w[0] / d[0] - 1) * 100:+8.1f} % {(w[1] / d[1] - 1) * 100:+8.1f} %")  # fmt: skip
    if not args.no_dask:
        import distributed  # noqa: F401

        t_dask, _, run_dask = swept(spec, "local:2")
        row("sweep on LocalCluster, 2 workers", agent_steps, t_dask, None, b)
        same = run.dataset.identical(run_dask.dataset)
        print(f"  LocalCluster dataset identical to in-process: {same}")
    for base, what in ((b, "the bare engine"), (d, "the engine + drawing the starts")):
        for name, over in (("wall", w[0] / base[0] - 1), ("CPU", w[1] / base[1] - 1)):
            verdict = "OK" if over < 0.10 else "ABOVE"
            print(f"  in-process overhead over {what} ({name}): {over:+.1%} {verdict} (< 10 %)")
    # Classification alone, scaled to 1e5 members.
    plist, starts = inputs[0]
    batch = simulate_batch(plist, starts, spec.t_span, dt=spec.dt, save_every=spec.save_every)
    t = time.perf_counter()
    out = classify_batch(batch, spec.classify)
    t_cls = time.perf_counter() - t
    per = t_cls / len(out)
    print(
        f"\nclassify_batch: {len(out)} members x {batch.times.size} frames in {t_cls:.3f} s "
        f"({len(out) / t_cls:.0f} members/s): 1e5 members {per * 1e5:.0f} s, against "
        f"{1e5 * N * spec.n_steps / (agent_steps / b[0]):.0f} s of engine time for them"
    )
    counts = run.dataset["outcome"].to_series().value_counts().to_dict()
    print(f"outcomes: {counts}")


if __name__ == "__main__":
    main()
