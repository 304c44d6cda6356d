"""The compiled kernels of the working tree against those of a git revision, side by side.

Extracts ``src/`` of the revision (``git archive``) into a temporary folder and times the same
workloads on both trees in alternating fresh processes (one tree per process, chosen by
``PYTHONPATH``; the order flips every round, so a drift of the machine's load hits both
alike). Each process loads (or compiles, the first time) the kernels, runs the workload once
untimed, then times it ``--repeats`` times (default 3, and 10 for the short "blocks"
workload) and reports its best wall time and its best CPU time (``time.process_time``, all
its threads': on a machine that other processes keep busy it is the steadier figure, since
time spent waiting for a core does not count). Printed per workload, for each of the two:
the best time of each tree over the rounds and their ratio (tree / revision: above 1 is
slower), the median and range of the rounds' ratios; then whether the two trees gave the
same bits: every member whose status is the same on both must have the same frames, stop
step and closest approach, and the members whose status changed are counted.

Workloads: "ensemble", Figure 2 from 10,000 random starts (n = 10, T = 20, dt = 0.01, the
"lanes" kernel that ``kernel="auto"`` picks); "member", 2,000 of the same starts on the
"member" kernel; "blocks", one ring of n = 10^5 agents, 100 steps, on the "blocks" kernel;
"dopri5", 500 of the same starts, T = 20 with rtol 1e-6 and atol 1e-9.

Run: ``python benchmarks/bench_revision.py [--base REV] [--rounds R] [--repeats K]
[--threads T] [--only NAME ...]`` from the repository (about 4 minutes with the defaults on a
quiet 2-core machine, plus the first compile of the revision's kernels). The temporary folder
is removed at the end.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_CHILD = textwrap.dedent(
    """
    import json, sys, time
    import numpy as np
    from beaconpursuit.params import PursuitParams
    from beaconpursuit.simulation.initial import random_state, ring_state
    from beaconpursuit.simulation.integrate import dopri5_batch, rk4_batch
    from beaconpursuit.system.dynamics import kernel_coefficients

    name, repeats, save = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    run = dopri5_batch if name == "dopri5" else rk4_batch
    if name in ("ensemble", "member", "dopri5"):
        B = {"ensemble": 10_000, "member": 2_000, "dopri5": 500}[name]
        p = PursuitParams.from_common(10, lam=0.5, mu=1.0, alpha0=np.pi / 4,
                                      alpha=[np.pi / 6] * 3 + [np.pi / 7] * 3 + [np.pi / 8] * 4)
        y0 = np.stack([random_state(10, seed=s, radius=3.0) for s in range(B)])
        coef = np.broadcast_to(kernel_coefficients(p), (B, 10, 9))
        beacon = np.zeros((B, 2))
        opts = {"dt": 0.01, "n_steps": 2000, "save_every": 100,
                "kernel": "lanes" if name == "ensemble" else "member"}
        if name == "dopri5":
            opts = {"dt": 0.1, "n_steps": 200, "save_every": 10, "rtol": 1e-6, "atol": 1e-9}
    else:
        n = 100_000
        p = PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=0.3 * np.pi / n)
        y0 = ring_state(n, n / (2 * np.pi), jitter=0.01, seed=1)[None]
        coef, beacon = kernel_coefficients(p)[None], p.beacon[None]
        opts = {"dt": 0.01, "n_steps": 100, "save_every": 100, "kernel": "blocks"}
    raw = run(y0, coef, beacon, **opts)  # loads or compiles the kernel
    best, cpu = float("inf"), float("inf")
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        raw = run(y0, coef, beacon, **opts)
        best = min(best, time.perf_counter() - t)
        cpu = min(cpu, time.process_time() - c)
    if save:
        np.savez(save, states=raw.states, status=raw.status, stop=raw.stop_step,
                 distance=raw.distance, agents=raw.agents)
    print(json.dumps({"best": best, "cpu": cpu}))
    """
)

WORKLOADS = ("ensemble", "member", "blocks", "dopri5")


def _extract(rev: str, into: Path) -> Path:
    """``src/`` of revision ``rev`` under ``into``; returns the folder to put on PYTHONPATH."""
    into.mkdir(parents=True)
    archive = into / "src.tar"
    with archive.open("wb") as out:
        subprocess.run(["git", "archive", rev, "src"], cwd=ROOT, stdout=out, check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(into, filter="data")
    archive.unlink()
    return into / "src"


def _child(src: Path, name: str, repeats: int, save: Path | None, threads: int | None) -> dict:
    env = {**os.environ, "PYTHONPATH": str(src)}
    if threads:
        env["NUMBA_NUM_THREADS"] = str(threads)
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, name, str(repeats), str(save or "")],
        env=env, capture_output=True, text=True, check=False,
    )  # fmt: skip
    if proc.returncode != 0:
        raise SystemExit(f"the {name} workload failed on {src}:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _bits(base: Path, tree: Path) -> str:
    """Same status -> same numbers? And how many members changed status."""
    import numpy as np

    a, b = np.load(base), np.load(tree)
    same = a["status"] == b["status"]
    equal = (
        np.array_equal(a["states"][:, same], b["states"][:, same])
        and np.array_equal(a["stop"][same], b["stop"][same])
        and np.array_equal(a["distance"][same], b["distance"][same])
        and np.array_equal(a["agents"][same], b["agents"][same])
    )
    changed = np.flatnonzero(~same)
    moves = {}
    for m in changed.tolist():
        key = f"{int(a['status'][m])}->{int(b['status'][m])}"
        moves[key] = moves.get(key, 0) + 1
    verdict = "identical bits" if equal else "DIFFERENT bits"
    extra = f"; status changed for {changed.size} (codes {moves})" if changed.size else ""
    return f"{int(same.sum())} members with the same status: {verdict}{extra}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--base", default="de50aeb", help="the revision to compare with")
    parser.add_argument("--rounds", type=int, default=5, help="alternating rounds per workload")
    parser.add_argument(
        "--repeats", type=int, default=None,
        help="timed calls per process [default: 3, and 10 for blocks]",
    )  # fmt: skip
    parser.add_argument("--only", nargs="*", choices=WORKLOADS, default=list(WORKLOADS))
    parser.add_argument("--threads", type=int, default=None, help="[default: every core]")
    args = parser.parse_args(argv)
    rev = subprocess.run(
        ["git", "rev-parse", "--short", args.base], cwd=ROOT, capture_output=True, text=True,
        check=True,
    ).stdout.strip()  # fmt: skip
    tmp = Path(tempfile.mkdtemp(prefix="bench-revision-"))
    try:
        trees = {"revision": _extract(rev, tmp / "base"), "tree": ROOT / "src"}
        threads = args.threads or os.cpu_count()
        print(f"Kernels: working tree against {rev}, {args.rounds} alternating rounds of "
              f"fresh processes, {threads} threads, {os.cpu_count()} CPUs")  # fmt: skip
        for name in args.only:
            repeats = args.repeats or (10 if name == "blocks" else 3)
            best: dict[str, list[float]] = {"revision": [], "tree": []}
            cpu: dict[str, list[float]] = {"revision": [], "tree": []}
            ratios, cpu_ratios = [], []
            saved = {k: tmp / f"{name}-{k}.npz" for k in trees}
            for r in range(args.rounds):
                order = ("revision", "tree") if r % 2 == 0 else ("tree", "revision")
                got, used = {}, {}
                for k in order:
                    save = saved[k] if r == 0 else None
                    out = _child(trees[k], name, repeats, save, args.threads)
                    got[k], used[k] = out["best"], out["cpu"]
                    best[k].append(out["best"])
                    cpu[k].append(out["cpu"])
                ratios.append(got["tree"] / got["revision"])
                cpu_ratios.append(used["tree"] / used["revision"])
            for what, times, per_round in (("wall", best, ratios), ("cpu", cpu, cpu_ratios)):
                lo, hi = min(times["revision"]), min(times["tree"])
                print(
                    f"{name if what == 'wall' else '':<9} {what:<4} best: revision {lo:.4f} s, "
                    f"tree {hi:.4f} s, tree / revision {hi / lo:.4f}; per round: median "
                    f"{statistics.median(per_round):.4f} "
                    f"({min(per_round):.4f}-{max(per_round):.4f})"
                )
            print(f"{'':<9} {_bits(saved['revision'], saved['tree'])}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
