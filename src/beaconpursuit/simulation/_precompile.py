r"""The first use of every compiled kernel, for the cache that the wheel ships (private).

``python -m beaconpursuit.simulation._precompile [LABEL ...]`` makes the first call of the
kernels named (all of :data:`CASES` by default) through the engine's own entry points, with
the argument types of the public API (``integrate.rk4_batch`` and ``dopri5_batch`` build their
arguments with the same ``_engine`` helpers; ``system.dynamics.full_rhs`` and the scipy
methods' ``member_field``), and prints each one's seconds. With ``--build`` it runs them in
processes of its own, :data:`PARTS`, in parallel, then all of them again in one process, which
then must find every kernel compiled (it exits 1 if one was not).

The wheel's build hook (``hatch_build.py``) runs ``--build`` on a copy of the package, and the
wheel carries numba's cache files (``__pycache__/*.nbi``, ``*.nbc``) beside the sources, so
that after ``pip install`` the first use of a kernel loads it (about 0.3 s for all of them)
instead of compiling it (about 25 s for all of them on the development machine). numba keys
the cache by the sources' contents (sha256, numba >= 0.68), by its own version and the
Python version, and by the CPU: a wheel installed elsewhere, or with another numba, finds no
entry and compiles on first use as before, and so does a run with ``NUMBA_CACHE_DIR`` set
(numba then looks there only).

Only numpy, numba and the standard library are imported (besides this package's light
modules), so that the build environment needs nothing else.
"""

from __future__ import annotations

import math
import subprocess
import sys
import time
from collections.abc import Sequence

import numpy as np

__all__ = ["CASES", "PARTS", "first_use", "main"]

_MODULE = "beaconpursuit.simulation._precompile"  # as run with -m (its __name__ is "__main__")

CASES: dict[str, tuple[int, int, str]] = {
    # label: (agents n, members B, what runs)
    "lanes": (4, 9, "lanes"),
    "member ring": (4, 1, "member"),
    "member blocks": (600, 1, "member"),
    # more than _kernels_large._UNIFORM_ROWS agents: the compiled uniform-coefficients check
    "blocks": (5000, 1, "blocks"),
    "dopri5": (4, 1, "dopri5"),
    # one state and a batch: a broadcast table of one member is C-contiguous, of more not
    "field": (4, 2, "field"),
}
"""The first uses, by label."""

PARTS: tuple[tuple[str, ...], ...] = (
    ("lanes", "field"),
    ("member ring", "member blocks", "blocks", "dopri5"),
)
"""Labels compiled in one process each by ``--build``. The parts share no compiled function
(the lanes kernel's and the field's helpers are inlined by numba), so that no two processes
write the cache index of the same function."""


def _ring(n: int, radius: float) -> np.ndarray:
    """n agents evenly on a circle about the origin, heading along it, (n, 3)."""
    phi = 2.0 * math.pi * np.arange(n) / n
    return np.stack([radius * np.cos(phi), radius * np.sin(phi), phi + 0.5 * math.pi], axis=-1)


def first_use(label: str) -> float:
    """The first call of the kernel ``label`` (a key of :data:`CASES`); its seconds."""
    from ..params import PursuitParams
    from ..system.dynamics import full_rhs, kernel_coefficients, member_field
    from . import _engine

    n, B, what = CASES[label]
    p = PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5)
    # rings of radius n / (2 pi) and up: neighbours about 1 apart, far from the guard's 1e-3
    y0 = np.stack([_ring(n, n / (2.0 * math.pi) + 1.0 + b) for b in range(B)])
    coef = np.broadcast_to(kernel_coefficients(p), (B, n, 9))
    beacon = np.broadcast_to(p.beacon, (B, 2))  # read-only, as simulate() passes it
    extra = np.zeros((0, 2), dtype=np.int64)
    steps = np.array([0, 1, 2], dtype=np.int64)
    start = time.perf_counter()
    if what == "field":
        full_rhs(0.0, y0[0], p)
        full_rhs(0.0, y0, p)
        member_field(y0[0].copy(), kernel_coefficients(p), 0.0, 0.0, np.empty((n, 2)),
                     np.empty((n, 3)))  # fmt: skip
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


def _dispatchers() -> list:
    """Every compiled dispatcher of this package that the process has loaded."""
    from numba.core.registry import CPUDispatcher

    found = []
    for name, module in list(sys.modules.items()):
        if name.startswith("beaconpursuit"):
            found += [obj for obj in vars(module).values() if isinstance(obj, CPUDispatcher)]
    return found


def main(argv: Sequence[str] | None = None) -> int:
    """Run the first uses of ``argv``'s labels (or ``--build``); print their seconds."""
    args = list(sys.argv[1:] if argv is None else argv)
    if args[:1] == ["--build"]:
        start = time.perf_counter()
        command = [sys.executable, "-m", _MODULE]
        procs = [
            subprocess.Popen([*command, *part], stdout=subprocess.PIPE, text=True) for part in PARTS
        ]
        outs = [proc.communicate()[0] for proc in procs]
        if any(proc.returncode != 0 for proc in procs):
            print("a first use failed:\n" + "".join(outs), file=sys.stderr)
            return 1
        compiled = time.perf_counter() - start
        # all again in one process: every kernel must load from the cache now
        times = {label: first_use(label) for label in CASES}
        missed = sum(sum(d.stats.cache_misses.values()) for d in _dispatchers())
        print("".join(outs), end="")
        print(
            f"compiled in {compiled:.1f} s ({len(PARTS)} processes); then all from the cache "
            f"in {sum(times.values()):.2f} s, {missed} compiled again"
        )
        return 0 if missed == 0 else 1
    labels = args or list(CASES)
    unknown = [a for a in labels if a not in CASES]
    if unknown:
        print(f"unknown kernel {unknown[0]!r}; one of {', '.join(CASES)}", file=sys.stderr)
        return 2
    for label in labels:
        print(f"{label} {first_use(label):.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
