"""Initial conditions: ``random_state`` against the first, O(n^2) version, in the same run.

Run from a source checkout: ``python benchmarks/bench_initial.py`` (about 15 s). It prints, for
random starts at a fixed density (disc radius ``0.5 sqrt(n)``, ``min_separation`` 0.1), the
reference (``tests/reference.py::random_state_quadratic``) and the grid-based
``random_state`` at n = 10^4 with their ratio and whether the two states are identical, then
``random_state`` alone at n = 10^5 and 10^6, and ``as_initial`` (the validation every run does)
at n = 10^6. Times are medians of repeats, in seconds.
"""

from __future__ import annotations

import importlib.util
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT / "src") not in sys.path:  # a source checkout without an installed package
    sys.path.insert(0, str(ROOT / "src"))

from beaconpursuit.simulation.initial import as_initial, random_state  # noqa: E402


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


def disc(n: int) -> dict[str, float]:
    return {"radius": 0.5 * np.sqrt(n), "min_separation": 0.1}


def main() -> None:
    ref = load_reference()
    n = 10_000
    same = np.array_equal(
        random_state(n, seed=1, **disc(n)), ref.random_state_quadratic(n, seed=1, **disc(n))
    )
    t_old = median_time(lambda: ref.random_state_quadratic(n, seed=1, **disc(n)), 3)
    t_new = median_time(lambda: random_state(n, seed=1, **disc(n)), 5)
    print("random_state, radius 0.5 sqrt(n), min_separation 0.1 (median s)")
    print(
        f"  n = 1e4  reference O(n^2) {t_old:8.3f}  grid {t_new:8.4f}  ratio {t_old / t_new:6.1f}"
        f"  identical {same}"
    )
    for n in (100_000, 1_000_000):
        t = median_time(lambda n=n: random_state(n, seed=1, **disc(n)), 3 if n < 10**6 else 1)
        print(f"  n = 1e{len(str(n)) - 1}  grid {t:8.3f}")
    n = 1_000_000
    state = random_state(n, seed=2, **disc(n))
    print(f"as_initial, n = 1e6 {median_time(lambda: as_initial(state, n), 3):8.3f}")


if __name__ == "__main__":
    main()
