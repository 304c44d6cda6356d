"""Throughput of the stability analysis (theory.stability); prints figures, baselines in-process.

1. Spectrum of the block-circulant Jacobian via the D_k blocks (Proposition
   `Lemma_A_hat_SPECTRUM`), n = 10,000 agents, target < 0.1 s; against the dense eigen-route at
   n = 400 in the same run (and the D_k route at n = 400, for the ratio at equal n).
2. A 1000 x 1000 stability map (alpha x alpha0, n = 10) in grid points per second, target 1e7/s,
   with the margin (closed-form roots) and verdict-only (corrected Theorem 2 conditions).

Run: ``python benchmarks/bench_stability.py`` (numba compiles on the first call; that call is
not timed).
"""

from __future__ import annotations

import os
import time

import numba
import numpy as np

from beaconpursuit.theory import stability as st

LAM, MU, ALPHA, ALPHA0, M = 0.5, 1.0, 0.1, 0.3, 1


def best_of(fn, repeat=5):
    """Smallest wall time of ``repeat`` calls (the machine is shared; the minimum is the cost)."""
    times = []
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def main() -> None:
    print(f"numba {numba.__version__}, threads {numba.get_num_threads()}, cpus {os.cpu_count()}")

    # -- 1. spectra ----------------------------------------------------------------------------
    for method in ("eig", "factor"):
        st.block_spectrum(LAM, MU, ALPHA, ALPHA0, M, 16, method=method)  # compile / warm
    n_big = 10_000
    for method in ("eig", "factor"):
        t, sp = best_of(lambda m=method: st.block_spectrum(LAM, MU, ALPHA, ALPHA0, M, n_big,
                                                          method=m))  # fmt: skip
        print(
            f"spectrum n={n_big:>6} via D_k ({method:6}): {t * 1e3:8.2f} ms "
            f"({5 * n_big} eigenvalues, margin {sp.margin:+.6f}) target < 100 ms: "
            f"{'met' if t < 0.1 else 'MISSED'}"
        )
    n_small = 400
    blocks = st.linearization_blocks(LAM, MU, ALPHA, ALPHA0, M, n_small)
    t_dense, dense = best_of(lambda: np.linalg.eigvals(st.block_circulant(blocks, n_small)), 2)
    t_dk, sp = best_of(lambda: st.block_spectrum(LAM, MU, ALPHA, ALPHA0, M, n_small))
    err = np.abs(np.sort_complex(np.round(dense, 8)) - np.sort_complex(np.round(
        sp.eigenvalues.ravel(), 8))).max()  # fmt: skip
    print(f"spectrum n={n_small:>6} dense eig ({5 * n_small}x{5 * n_small}): {t_dense:8.3f} s")
    print(f"spectrum n={n_small:>6} via D_k (eig)   : {t_dk * 1e3:8.2f} ms")
    print(f"ratio dense / D_k at n = {n_small}: {t_dense / t_dk:,.0f}x   (max |diff| {err:.1e})")
    t_big, _ = best_of(lambda: st.block_spectrum(LAM, MU, ALPHA, ALPHA0, M, n_big), 3)
    print(f"ratio dense at n = {n_small} / D_k at n = {n_big}: {t_dense / t_big:,.1f}x")

    # -- 2. maps ---------------------------------------------------------------------------------
    al = np.linspace(-np.pi, np.pi, 1000)
    a0 = np.linspace(-np.pi, np.pi, 1000)
    kw = {"n": 10, "m": 3, "lam": 0.5}
    st.stability_map(("alpha", al[:64]), ("alpha0", a0[:64]), **kw)  # compile
    st.stability_map(("alpha", al[:64]), ("alpha0", a0[:64]), spectral_abscissa=False, **kw)
    P = al.size * a0.size
    t_m, ds = best_of(lambda: st.stability_map(("alpha", al), ("alpha0", a0), **kw), 3)
    t_v, dv = best_of(lambda: st.stability_map(("alpha", al), ("alpha0", a0),
                                               spectral_abscissa=False, **kw), 3)  # fmt: skip
    A, A0 = np.meshgrid(al, a0)
    t_k, _ = best_of(lambda: st.stability_margin(0.5, 1.0, A, A0, 3, 10), 3)
    t_h, _ = best_of(lambda: st.theorem_holds(0.5, A, A0, 3, 10), 3)
    frac = float(ds.exists.mean())
    print(f"map 1000x1000, n=10 (numba, parallel, {numba.get_num_threads()} threads); "
          f"equilibrium exists on {frac:.0%} of the grid")  # fmt: skip
    print(f"  margin + verdict (Dataset)        : {t_m:6.3f} s = {P / t_m:10.3g} points/s")
    print(f"  margin + verdict (kernel, arrays) : {t_k:6.3f} s = {P / t_k:10.3g} points/s")
    print(f"  verdict only (Dataset)            : {t_v:6.3f} s = {P / t_v:10.3g} points/s")
    print(f"  verdict only (kernel, arrays)     : {t_h:6.3f} s = {P / t_h:10.3g} points/s")
    target = 1e7
    print(
        f"  target 1e7 points/s: margin {'met' if P / t_m >= target else 'MISSED'}, "
        f"verdict-only {'met' if P / t_v >= target else 'MISSED'}"
    )
    agree = np.array_equal(dv.verdict.values == 1, ds.verdict.values == 1)
    print(f"  verdict-only and margin maps agree on 'stable': {agree}")


if __name__ == "__main__":
    main()
