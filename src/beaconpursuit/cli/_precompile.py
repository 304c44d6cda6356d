r"""The first use of every compiled kernel, for the cache that the wheel ships (private).

``python -m beaconpursuit.cli._precompile [LABEL ...]`` makes the first call of the
kernels named (all of :data:`CASES` by default) through the engine's own entry points, with
the argument types of the public API (``integrate.rk4_batch`` and ``dopri5_batch`` build their
arguments with the same ``engine.drivers`` helpers; ``system.dynamics.full_rhs`` and the scipy
methods' ``member_field``), and prints each one's seconds. With ``--build`` it runs them in
processes of its own, :data:`PARTS`, in parallel (it exits 1 if two of them compiled the same
function), then all of them again in one process, which then must find every kernel compiled
(it exits 1 if one was not).

The wheel's build hook (``hatch_build.py``) runs ``--build`` on a copy of the package, and the
wheel carries numba's cache files (``__pycache__/*.nbi``, ``*.nbc``) beside the sources, so
that after ``pip install`` the first use of a kernel loads it instead of compiling it. numba
keys the cache by the sources' contents (sha256, numba >= 0.68), by its own version and the
Python version, and by the CPU: a wheel installed elsewhere, or with another numba, finds no
entry and compiles on first use as before, and so does a run with ``NUMBA_CACHE_DIR`` set
(numba then looks there only).

Besides the engine, the first uses cover the compiled parts of the theory (the closed-form
stability margin and conditions, serial and parallel, the factored spectrum, the orbit
design, the reduced flow on the pure-shape manifolds), of the start check (the scan of the
agents' positions) and of the classifier's signals: the
module lives with the command line, the one wing that may import both theory and simulation
(DESIGN.md); ``cli/__init__`` does not import it, so ``beaconpursuit --help`` never loads
numpy for it. The build hook's environment installs numpy, scipy, numba and click (which
``beaconpursuit.cli`` imports).
"""

from __future__ import annotations

import math
import subprocess
import sys
import time
from collections.abc import Sequence

import numpy as np

__all__ = ["CASES", "PARTS", "compiled_twice", "first_use", "main"]

_MODULE = "beaconpursuit.cli._precompile"  # as run with -m (its __name__ is "__main__")

CASES: dict[str, tuple[int, int, str]] = {
    # label: (agents n, members B, what runs)
    "lanes": (4, 9, "lanes"),
    "member ring": (4, 1, "member"),
    "member blocks": (600, 1, "member"),
    # more than engine.member._UNIFORM_ROWS agents: the compiled uniform-coefficients check
    "blocks": (5000, 1, "blocks"),
    "dopri5": (4, 1, "dopri5"),
    # the general kernels (engine.general): a chain on two beacons, RK4 and Dormand-Prince
    "general": (4, 2, "general"),
    # one state and a batch: a broadcast table of one member is C-contiguous, of more not
    "field": (4, 2, "field"),
    # the start check's compiled scan: a ring of engine.coincide.LARGE_N agents, in buckets
    "start": (65536, 1, "start"),
    # the compiled parts of the theory and of the classifier (scipy: a build dependency)
    "theory": (4, 1, "theory"),
    "classify": (4, 3, "classify"),
}
"""The first uses, by label."""

PARTS: tuple[tuple[str, ...], ...] = (
    ("lanes", "field", "start", "classify"),
    ("member ring", "member blocks", "blocks", "dopri5", "general"),
    ("theory",),
)
"""Labels compiled in one process each by ``--build``, in parallel. The parts share no
compiled function (the lanes kernel's and the field's helpers are inlined by numba;
"classify" runs its batch on the lanes kernel and checks its start with the scan of
"start"; "general" calls ``member``'s and ``dopri5``'s helpers, so it shares their part), so
that no two processes write the cache index of the same function: ``--build`` checks that the
sets of functions they compiled are disjoint."""


def _ring(n: int, radius: float) -> np.ndarray:
    """n agents evenly on a circle about the origin, heading along it, (n, 3)."""
    phi = 2.0 * math.pi * np.arange(n) / n
    return np.stack([radius * np.cos(phi), radius * np.sin(phi), phi + 0.5 * math.pi], axis=-1)


def first_use(label: str) -> float:
    """The first call of the kernel ``label`` (a key of :data:`CASES`); its seconds."""
    from ..params import PursuitParams
    from ..simulation.engine import drivers as _engine
    from ..system.dynamics import full_rhs, kernel_coefficients, member_field

    n, B, what = CASES[label]
    p = PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5)
    # rings of radius n / (2 pi) and up: neighbours about 1 apart, far from the guard's 1e-3
    y0 = np.stack([_ring(n, n / (2.0 * math.pi) + 1.0 + b) for b in range(B)])
    coef = np.broadcast_to(kernel_coefficients(p), (B, n, 9))
    beacon = np.broadcast_to(p.beacon, (B, 2))  # read-only, as simulate() passes it
    extra = np.zeros((0, 2), dtype=np.int64)
    steps = np.array([0, 1, 2], dtype=np.int64)
    start = time.perf_counter()
    if what == "theory":
        _theory(p)
    elif what == "classify":
        _classify(p, y0)
    elif what == "start":
        from ..simulation.initial import as_initial, as_initials

        as_initial(y0[0], n, beacon=p.beacon)  # past initial._FEW agents: the compiled scan
        as_initials(np.stack([_ring(4, 2.0 + b) for b in range(3)]), 4)  # one table a member
    elif what == "field":
        full_rhs(0.0, y0[0], p)
        full_rhs(0.0, y0, p)
        member_field(y0[0].copy(), kernel_coefficients(p), 0.0, 0.0, np.empty((n, 2)),
                     np.empty((n, 3)))  # fmt: skip
    elif what == "general":
        _general(p, y0)
    elif what == "dopri5":
        y, raw, bc = _engine.inputs(y0, coef, beacon)
        out = _engine.dopri5_outputs(steps.size, B, n)
        _engine.run_dopri5(y, raw, bc, steps * 0.01, 1e-6, 1e-9, 1e-3, extra, out, 2)
    else:
        y, raw, bc = _engine.inputs(y0, coef, beacon)
        out = _engine.rk4_outputs(steps.size, B, n)
        _engine.run_rk4(what, y, raw, bc, 0.01, 2, 1, 1e-6, extra, out, 2)
        if not (out[1] == 0).all():  # a run that stopped would skip the stepping kernels
            raise RuntimeError(f"the first use of {label!r} stopped its run")
    return time.perf_counter() - start


def _general(p, y0: np.ndarray) -> None:
    """The public API's first calls of the general kernels: ``rk4_batch`` and
    ``dopri5_batch`` with a resolved setup off the paper's configuration."""
    from ..simulation.integrate import dopri5_batch, rk4_batch
    from ..system.beacons import Circle, Fixed
    from ..system.laws import LawSetup
    from ..system.model import PursuitGraph

    n, B = y0.shape[1], y0.shape[0]
    beacons = (Fixed((0.0, 0.0)), Circle(radius=1.0, omega=0.1))
    setup = LawSetup(graph=PursuitGraph.chain(n), beacons=beacons, beacon_of=[0] * (n - 1) + [1])
    r = setup.resolve(p)
    # B members one at a time, and an ensemble of 16 with members innermost (RK4)
    y16 = np.concatenate([y0] * (16 // B))
    for run, ys in ((rk4_batch, y0), (rk4_batch, y16), (dopri5_batch, y0)):
        coef = np.broadcast_to(r.coefficients(p), (ys.shape[0], n, 9))
        out = run(ys, coef, None, dt=0.01, n_steps=2, resolved=r, threads=2)
        if not (out.status == 0).all():
            raise RuntimeError("the first use of 'general' stopped its run")


def _theory(p) -> None:
    """The public API's first calls of the theory's compiled functions."""
    from ..theory.design import design_orbit
    from ..theory.pure_shape import figure5_params, reduced_outcomes
    from ..theory.stability import kernels as kern
    from ..theory.stability import stability_margin, stability_report, theorem_holds

    for size in (3, kern.PARALLEL_MIN):  # the serial and the parallel kernels
        alpha = np.linspace(-3.0, 3.0, size)
        stability_margin(0.5, 1.0, alpha, 0.7, 1, 4)
        theorem_holds(0.5, alpha, 0.7, 1, 4)
    stability_report(p, m=1)  # the factored spectrum
    design_orbit(4, 2.0)
    q = figure5_params()
    reduced_outcomes([q, q], 2, (3.0, 0.5), s_final=1.0)


def _classify(p, y0: np.ndarray) -> None:
    """The public API's first calls of the classifier's compiled signals."""
    from ..ensembles import classify_batch
    from ..ensembles import signals as sig
    from ..simulation.simulate import simulate_batch

    batch = simulate_batch(p, y0, 0.05, dt=0.01, kernel="lanes")
    classify_batch(batch)
    # the signals that this batch does not reach (its members do not settle in 5 steps)
    st, bc = batch.states, np.stack([p.beacon] * y0.shape[0])
    members = np.arange(y0.shape[0], dtype=np.int64)
    sig.settle_index(st, bc, members, np.ones(members.size), 1e-3)
    sig.period_of(st, bc, members, 0.01)


def _dispatchers() -> list:
    """Every compiled dispatcher of this package that the process has loaded."""
    from numba.core.registry import CPUDispatcher

    found = {}
    for name, module in list(sys.modules.items()):
        if name.startswith("beaconpursuit"):
            for obj in vars(module).values():
                if isinstance(obj, CPUDispatcher):
                    found[id(obj)] = obj
    return list(found.values())


def _compiled() -> list[str]:
    """The names of this package's compiled functions that missed the cache in this process."""
    return sorted(
        f"{d.py_func.__module__}.{d.py_func.__qualname__}"
        for d in _dispatchers()
        if sum(d.stats.cache_misses.values())
    )


def compiled_twice(outs: Sequence[str]) -> list[str]:
    """The functions that more than one part compiled, from the parts' outputs (their last
    lines: "compiled" and the names)."""
    names = [set(out.splitlines()[-1].split()[1:]) if out.strip() else set() for out in outs]
    return sorted({f for i, a in enumerate(names) for b in names[i + 1 :] for f in a & b})


def main(argv: Sequence[str] | None = None) -> int:
    """Run the first uses of ``argv``'s labels (or ``--build``); print their seconds."""
    args = list(sys.argv[1:] if argv is None else argv)
    if args[:1] == ["--build"]:
        start = time.perf_counter()
        command = [sys.executable, "-m", _MODULE]
        procs = [
            subprocess.Popen([*command, "--part", *part], stdout=subprocess.PIPE, text=True)
            for part in PARTS
        ]
        outs = [proc.communicate()[0] for proc in procs]
        if any(proc.returncode != 0 for proc in procs):
            print("a first use failed:\n" + "".join(outs), file=sys.stderr)
            return 1
        compiled = time.perf_counter() - start
        shared = compiled_twice(outs)
        outs = ["".join(out.splitlines(keepends=True)[:-1]) for out in outs]
        if shared:
            print(f"compiled by two parts: {', '.join(shared)}", file=sys.stderr)
            return 1
        # all again in one process: every kernel must load from the cache now
        times = {label: first_use(label) for label in CASES}
        missed = sum(sum(d.stats.cache_misses.values()) for d in _dispatchers())
        print("".join(outs), end="")
        print(
            f"compiled in {compiled:.1f} s ({len(PARTS)} processes); then all from the cache "
            f"in {sum(times.values()):.2f} s, {missed} compiled again"
        )
        return 0 if missed == 0 else 1
    part = args[:1] == ["--part"]  # and a last line: "compiled" and the functions' names
    labels = args[part:] or list(CASES)
    unknown = [a for a in labels if a not in CASES]
    if unknown:
        print(f"unknown kernel {unknown[0]!r}; one of {', '.join(CASES)}", file=sys.stderr)
        return 2
    for label in labels:
        print(f"{label} {first_use(label):.2f} s")
    if part:
        print(" ".join(["compiled", *_compiled()]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
