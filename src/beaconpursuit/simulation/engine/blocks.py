r"""The tiles of the "blocks" kernel: a run of blocks, several RK4 steps at once (private).

A tile (:func:`rk4_arc`) runs up to :data:`ARC_STEPS` steps of its blocks (the blocks of
``member``) on private rows that hold the tile and the successors it needs
(recomputed: each step needs 5 more than the next), so that the threads that share the tiles
of a ring meet once a batch of steps, and a ring larger than the cache streams through memory
once a batch. The guards of a batch's steps are then checked in order (:func:`guard_steps`).
The state's transposes between the rows (3, n) and the frames (S, B, n, 3) go over the same
tiles (:func:`rows_in`, :func:`rows_out`) when the ring is large.

The compiled functions here allocate nothing: rows, scratch and results come from the caller,
allocated once per run. Each call from Python (:func:`rk4_arc` once a tile and a batch,
:func:`guard_steps` once a batch) has numba unbox its array arguments, one NRT MemInfo each,
freed on return: NRT's allocation counter grows by those (``tests/test_engine_kernels.py``
subtracts them).

Its compiled functions call ``member``'s and inline its ``_block`` (numba's
``inline="always"``): numba's cache does not notice an edit there in these, so delete
``simulation/engine/__pycache__`` after editing it.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ...system.arith import select
from .member import _ROW, BLOCK, _block, _load_coef, guard_step

__all__ = ["ARC_STEPS", "TILE_BLOCKS", "arc_rows", "guard_steps", "rk4_arc", "rows_in", "rows_out"]

ARC_STEPS = 32
"""Most steps that :func:`rk4_arc` runs at once (the "blocks" kernel's batch of steps): the
threads meet once a batch, each round losing up to a tile to imbalance, and a tile recomputes
5 (steps - 1) successors."""
TILE_BLOCKS = 4096 // BLOCK
"""Blocks of a tile of :func:`rk4_arc`: its private rows (2 x 3 x 4.3k numbers) stay in L2."""


def arc_rows(arc: int):
    """Private rows (2, 3, .) of :func:`rk4_arc` for an arc of ``arc`` agents."""
    return np.zeros((2, 3, arc + 5 * (ARC_STEPS - 1) + _ROW))


@nb.njit(cache=True, nogil=True, error_model="numpy")
def rows_in(y, rows, frames, b, a0, a1):  # pragma: no cover - compiled
    """Agents a0 .. a1-1 of member b's state y (n, 3) into the rows (3, n) and frame 0 of
    frames (S, B, n, 3) (a thread's share of the run's start)."""
    for i in range(a0, a1):
        for c in range(3):
            rows[c, i] = y[i, c]
            frames[0, b, i, c] = y[i, c]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def rows_out(rows, frames, f0, f1, b, a0, a1):  # pragma: no cover - compiled
    """Agents a0 .. a1-1 of the rows (3, n) into frames f0 .. f1-1 of member b (a thread's
    share of a saved step)."""
    for f in range(f0, f1):
        for i in range(a0, a1):
            for c in range(3):
                frames[f, b, i, c] = rows[c, i]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def guard_steps(res, steps, ys, ynews, extra, thr2, g, best):  # pragma: no cover - compiled
    """:func:`guard_step` of the steps 0 .. steps-1 of res (steps, blocks + 1, _RES) in order, up
    to the first that stops: (its status, the number of steps before it)."""
    for s in range(steps):
        st = guard_step(res[s, : res.shape[1] - 1], ys, ynews, extra, thr2, g, best)
        if st != 0:
            return st, s
    return 0, steps


@nb.njit(cache=True, nogil=True, error_model="numpy")
def rk4_arc(sc, ys, yout, tmp, cfb, k0, k1, steps, bx, by, dt, res):  # pragma: no cover - compiled
    """``steps`` RK4 steps of the agents of blocks k0 .. k1-1 (a tile, or an arc, of the
    ring): from the state rows ys (3, n) into yout (3, n), with the guard result of block k
    at step s in res[s, k] (res (>= steps, blocks + 1, _RES) from :func:`workspace`). cfb
    from :func:`layout`.

    A tile needs no other between its steps: the steps between the first and the last run
    on the private rows tmp (2, 3, .) of :func:`arc_rows`, the tile followed by the
    5 (steps - 1) successors that it needs (computed here too, from ys: each step needs 5
    more than the next), so that tiles are independent for ``steps`` <= ARC_STEPS steps.
    Every agent's arithmetic is the same wherever it runs: the result is that of one step at
    a time.
    """
    n = ys.shape[1]
    if cfb.shape[0] == 1:
        _load_coef(sc, cfb[0], np.int64(_ROW))
    last = steps - 1
    nbl = (n + BLOCK - 1) // BLOCK
    for s in range(steps):
        # ys -> tmp[1] -> tmp[0] -> ... -> yout. The step: src -> dst (3, .), at the agents'
        # indices (gsrc, gdst) or from the arc's start; then ``left`` successors (from block
        # k1, mod blocks) of the arc into the private rows, unguarded (their tile guards them). One
        # call site of _block (each would compile the block's code again), and no compiled
        # level between here and _block (each level compiles again the code it calls).
        src = ys if s == 0 else tmp[s % 2]
        dst = yout if s == last else tmp[1 - s % 2]
        gsrc, gdst, rs = s == 0, s == last, res[s]
        left = 5 * (last - s)
        off, j = min(k1 * BLOCK, n) - k0 * BLOCK, k0
        while j < k1 or left > 0:
            arc = j < k1
            k = select(arc, j, j % nbl)
            m = min(BLOCK, n - k * BLOCK)
            m = select(arc, m, min(m, left))
            a = select(gsrc, k * BLOCK, select(arc, (k - k0) * BLOCK, off))
            w = select(gdst & arc, k * BLOCK, select(arc, (k - k0) * BLOCK, off))
            _block(sc, src, a, dst, w, cfb, k, m, n, bx, by, dt, rs[select(arc, k, nbl)], arc)
            off += select(arc, 0, m)
            left -= select(arc, 0, m)
            j += 1
