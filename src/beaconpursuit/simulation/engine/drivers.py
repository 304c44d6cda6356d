"""Kernel choice and the thread drivers of the compiled integrators (private).

Every kernel is a ``nogil`` numba function over a range of units (groups of members, members
or blocks of agents); the threads here are plain Python threads, so no numba threading layer
is loaded and nothing is compiled for it. Work is split into more chunks than threads, so that
a thread slowed by another process on a shared machine takes fewer of them.

Kernels (``KERNELS[method]``):

* ``"lanes"`` - RK4, members innermost in groups of LANES (``lanes``): SIMD across
  members, threads over groups. For ensembles whose groups it fills.
* ``"member"`` - RK4 (or Dormand-Prince 5(4)), one member at a time per thread, SIMD across
  agents (``member``, ``dopri5``). For single runs and ensembles of larger rings.
* ``"blocks"`` - RK4, one member at a time, its ring in tiles of blocks of agents that the
  threads share, each tile up to ``ARC_STEPS`` steps at once (``blocks``), so that
  the threads meet once a batch of steps and the state streams through memory once a batch.
  For single runs of very large rings.

:func:`choose_kernel` picks one from the ensemble size B and the ring size n; the thresholds
come from ``benchmarks/suite.py`` on a 2-core machine.
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numba
import numpy as np

from ...errors import InvalidParameterError, ShapeError
from ...system.laws import folded_coefficients
from .blocks import (
    ARC_STEPS,
    TILE_BLOCKS,
    arc_rows,
    guard_steps,
    rk4_arc,
    rows_in,
    rows_out,
)
from .dopri5 import STEP_NOT_FINITE, STEP_TOO_SMALL, dopri5_members
from .dopri5 import workspace as dopri5_workspace
from .lanes import LANES, rk4_groups
from .lanes import workspace as lanes_workspace
from .member import (
    BLOCK,
    blocks_of,
    guard_blocks,
    guard_step,
    layout,
    rk4_members,
    uniform,
    workspace,
)

__all__ = [
    "BLOCKS_MIN_N",
    "KERNELS",
    "LANES_MAX_N",
    "MEMBER_SPEED",
    "STEP_NOT_FINITE",
    "STEP_TOO_SMALL",
    "choose_kernel",
    "default_threads",
    "dopri5_outputs",
    "inputs",
    "rk4_outputs",
    "run_dopri5",
    "run_rk4",
]

KERNELS: dict[str, tuple[str, ...]] = {
    "rk4": ("lanes", "member", "blocks"),
    "dopri5": ("member",),
}
"""Compiled kernels of each method; ``kernel="auto"`` lets :func:`choose_kernel` pick."""

LANES_MAX_N = 4096
"""Largest ring an ensemble runs members innermost ("lanes"): a group's scratch is 1.8 kB (28 x 8
numbers) per agent, which stays in the L2 cache up to about this size."""
MEMBER_SPEED = 0.75
"""Per-core rate of "member" relative to full "lanes" groups (``benchmarks/suite.py``)."""
BLOCKS_MIN_N = 20_000
"""From this ring size a run too small an ensemble to occupy the threads shares its ring's
tiles among them ("blocks"); below it, threads cost more than they bring."""


def inputs(states0: Any, coef: Any, beacon: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """States (B, n, 3), ``kernel_coefficients`` (B, n, 9) and beacons (B, 2) as the kernels
    take them: float64, the states and beacons C-contiguous and writable; checked, so that no
    kernel reads out of bounds or starts from NaN or inf.

    A read-only array (a ``Trajectory``'s frames, a broadcast beacon) is a numba type of its
    own, so it would compile every kernel a second time, and miss the cache that ``pip
    install`` ships (``cli._precompile``): it is copied. The coefficients are not: each kernel
    folds what it reads (:func:`_fold`), and a table broadcast over its agents or members
    (stride 0, ``kernel_coefficients(..., broadcast=True)``) is checked and folded on its one
    row. The checks are one pass over each array, nothing per step.

    Raises
    ------
    ShapeError
        If an array does not convert to float64, ``states0`` is not (B, n, 3) with B >= 1 and
        n >= 2, ``coef`` is not (B, n, 9) or ``beacon`` not (B, 2), or a state is not finite.
    InvalidParameterError
        If a coefficient or a beacon coordinate is not finite.
    """
    try:
        y0 = np.require(states0, np.float64, ("C", "W"))
        raw = np.asarray(coef, dtype=np.float64)
        bc = np.require(beacon, np.float64, ("C", "W"))
    except (TypeError, ValueError):
        for name, value in (("states0", states0), ("coef", coef), ("beacon", beacon)):
            try:
                np.asarray(value, dtype=np.float64)
            except (TypeError, ValueError) as exc:
                got = type(value).__name__
                msg = f"`{name}` must be an array of real numbers, got {got}: {exc}"
                raise ShapeError(msg) from None
        raise
    if y0.ndim != 3 or y0.shape[2] != 3:
        raise ShapeError(
            f"`states0` must have shape (B, n, 3) = (member, agent, (x, y, heading)), "
            f"got shape {y0.shape}"
        )
    B, n = y0.shape[0], y0.shape[1]
    if B < 1 or n < 2:
        raise ShapeError(
            f"`states0` must hold B >= 1 members of n >= 2 agents, got shape {y0.shape}"
        )
    if raw.shape != (B, n, 9):
        raise ShapeError(
            f"`coef` must have shape (B, n, 9) = ({B}, {n}, 9) to match `states0` (a "
            f"kernel_coefficients table per member), got shape {raw.shape}"
        )
    if bc.shape != (B, 2):
        raise ShapeError(
            f"`beacon` must have shape (B, 2) = ({B}, 2) to match `states0`, got shape {bc.shape}"
        )
    for name, arr, error in (
        ("states0", y0, ShapeError),
        ("coef", raw, InvalidParameterError),
        ("beacon", bc, InvalidParameterError),
    ):
        # the first index in the rows that a broadcast repeats is the first in the whole
        one = _compact(arr)
        finite = np.isfinite(one)
        if not finite.all():
            where = tuple(int(i) for i in np.unravel_index(np.argmin(finite), one.shape))
            raise error(f"`{name}` must be finite, got {arr[where]} at index {where}")
    return y0, raw, bc


def _compact(arr: np.ndarray) -> np.ndarray:
    """``arr`` cut to its first entry along every axis it repeats (stride 0: a broadcast), a
    view that holds each of its values."""
    return arr[tuple(slice(0, 1) if s == 0 else slice(None) for s in arr.strides)]


def _fold(raw: np.ndarray) -> np.ndarray:
    """The folded table (B, n, 7) of ``kernel_coefficients`` tables raw (B, n, 9), C-contiguous
    and writable as the kernels take it; rows that a broadcast repeats are folded once (a fold
    works row by row, :class:`~beaconpursuit.system.laws.Law`)."""
    B, n = raw.shape[0], raw.shape[1]
    b, m = (1 if s == 0 else size for s, size in zip(raw.strides[:2], (B, n), strict=True))
    if (b, m) == (B, n):
        return folded_coefficients(raw)
    folded = folded_coefficients(raw[:b, :m])
    return np.ascontiguousarray(np.broadcast_to(folded, (B, n, folded.shape[-1])))


def rk4_outputs(frames: int, size: int, n: int) -> tuple[np.ndarray, ...]:
    """What :func:`run_rk4` fills for B = ``size`` members: frames (S, B, n, 3), status,
    stop step, agents (B, 2) and closest approach."""
    B = size
    return (
        np.empty((frames, B, n, 3)),
        np.empty(B, np.int64),
        np.empty(B, np.int64),
        np.empty((B, 2), np.int64),
        np.empty(B),
    )


def dopri5_outputs(frames: int, size: int, n: int) -> tuple[np.ndarray, ...]:
    """What :func:`run_dopri5` fills: frames (S, B, n, 3), status, stop time, counters
    (B, 3), agents (B, 2), closest approach and why a member failed (B,) (0,
    ``STEP_TOO_SMALL`` or ``STEP_NOT_FINITE``)."""
    B = size
    return (
        np.empty((frames, B, n, 3)),
        np.empty(B, np.int64),
        np.empty(B),
        np.empty((B, 3), np.int64),
        np.empty((B, 2), np.int64),
        np.empty(B),
        np.empty(B, np.int64),
    )


def default_threads() -> int:
    """Worker threads: numba's current count (``numba.set_num_threads``, ``NUMBA_NUM_THREADS``)."""
    return int(numba.get_num_threads())


def choose_kernel(method: str, size: int, n: int, threads: int) -> str:
    """The kernel ``kernel="auto"`` runs for B = ``size`` members of n agents.

    Examples
    --------
    >>> choose_kernel("rk4", 10_000, 10, 2), choose_kernel("rk4", 1, 10, 2)
    ('lanes', 'member')
    >>> choose_kernel("rk4", 4, 500, 2), choose_kernel("rk4", 16, 500, 2)
    ('member', 'lanes')
    >>> choose_kernel("rk4", 1, 1_000_000, 2), choose_kernel("dopri5", 500, 10, 2)
    ('blocks', 'member')
    """
    if method != "rk4":
        return KERNELS[method][0]
    if size > 1 and n <= LANES_MAX_N:
        groups = -(-size // LANES)
        lanes = size / (LANES * groups) * min(groups, threads)  # filled lanes x busy threads
        if lanes >= MEMBER_SPEED * min(size, threads):
            return "lanes"
    if threads > 1 and size < threads and n >= BLOCKS_MIN_N:
        return "blocks"
    return "member"


_CHUNKS = 16
"""Chunks per thread: the last chunk of one thread runs alone, so the threads' finish times
differ by up to a chunk, and a thread that another process slows takes fewer."""


def _split(units: int, threads: int) -> list[tuple[int, int]]:
    parts = 1 if threads <= 1 else min(units, _CHUNKS * threads)
    return [(units * p // parts, units * (p + 1) // parts) for p in range(parts)]


def _over_threads(fn: Callable[..., None], units: int, threads: int, args: Sequence[Any]) -> None:
    """fn(lo, hi, *args) over chunks of range(units), on up to ``threads`` threads."""
    chunks = _split(units, threads)
    if len(chunks) == 1:
        fn(0, units, *args)
        return
    with ThreadPoolExecutor(max_workers=min(threads, len(chunks))) as pool:
        for future in [pool.submit(fn, lo, hi, *args) for lo, hi in chunks]:
            future.result()


class _Team:
    """Threads that run ``work(p)`` for p = 1..k each time the caller runs ``work(0)``.

    Two barriers a round; the caller's thread takes part 0, so a round with one part costs
    nothing. An exception in a worker is raised in the caller at the end of the round.
    """

    def __init__(self, work: Callable[[int], None], parts: int) -> None:
        self._work = work
        self._closing = False
        self._errors: list[BaseException] = []
        self._barrier = threading.Barrier(parts)
        self._threads = [
            threading.Thread(target=self._loop, args=(p,), daemon=True) for p in range(1, parts)
        ]
        for t in self._threads:
            t.start()

    def _loop(self, p: int) -> None:
        while True:
            self._barrier.wait()
            if self._closing:
                return
            try:
                self._work(p)
            except BaseException as exc:  # re-raised by the caller
                self._errors.append(exc)
            self._barrier.wait()

    def round(self) -> None:
        if not self._threads:
            self._work(0)
            return
        self._barrier.wait()
        self._work(0)
        self._barrier.wait()
        if self._errors:
            raise self._errors[0]

    def close(self) -> None:
        if self._threads:
            self._closing = True
            self._barrier.wait()
            for t in self._threads:
                t.join()


_SHARED_COPY = 1 << 18
"""Agent rows from which the "blocks" kernel shares a copy of the state (the start, a saved
step) among its threads: below, a round of the threads costs more than it saves."""


def _rk4_blocks(y0, raw, beacon, dt, n_steps, every, thr2, extra, out, threads):
    """Members one after another; each ring in tiles of blocks that the threads share.

    A tile runs up to ARC_STEPS steps at once (``rk4_arc``: it recomputes the successors it
    needs), so the threads meet once a batch of steps, and the state streams through memory
    once a batch while a tile's steps stay in the cache. The threads take tiles in turn
    (one that another process slows takes fewer); the main thread then runs the guard of
    each step in order. A step that stops the run is found after its batch: the batch runs
    again from its start, as far as the step before (every step is bitwise reproducible).
    With extra guarded pairs (they need the whole ring after every step) a batch is one step.
    The start (state rows, frame 0, the guard of the initial state) and the saved frames go
    over the same tiles, so that they do not wait on the main thread.
    """
    frames, status, stop, agents, dist = out
    n = y0.shape[1]
    # raw coefficients: a member whose rows are all the same folds one row (the fold of a
    # large table costs more than a step)
    same = uniform(raw)
    blocks = blocks_of(n)
    # tiles of at most TILE_BLOCKS, as equal as blocks allow, as many for every thread
    count = min(blocks, threads * -(-blocks // (threads * TILE_BLOCKS)))
    tiles = [(blocks * t // count, blocks * (t + 1) // count) for t in range(count)]
    size = max(hi - lo for lo, hi in tiles)
    parts = max(1, min(threads, len(tiles)))
    most = ARC_STEPS if extra.shape[0] == 0 else 1
    scratch, res, g, best = workspace(n, parts, most)
    tmp = [arc_rows(size * BLOCK) for _ in range(parts)]
    bufs = [np.empty((3, n)), np.empty((3, n))]
    job: list[Callable[[int, int, int], object]] = [lambda p, lo, hi: None]
    taken = [itertools.count()]  # next() on a shared count is atomic: the tile queue

    def work(p: int) -> None:
        for t in taken[0]:
            if t >= len(tiles):
                return
            lo, hi = tiles[t]
            job[0](p, lo, hi)

    team = _Team(work, parts)

    def over_tiles(fn: Callable[[int, int, int], object]) -> None:
        """fn(thread, first block, end block) over the tiles, on the team."""
        job[0], taken[0] = fn, itertools.count()
        team.round()

    def copy(fn: Callable[[int, int], object], rows: int) -> None:
        """fn(first agent, end agent) over the ring: on the threads from _SHARED_COPY rows."""
        if rows < _SHARED_COPY:
            fn(0, n)
        else:
            over_tiles(lambda p, lo, hi: fn(lo * BLOCK, min(hi * BLOCK, n)))

    def save(f0: int, f1: int, b: int) -> None:
        copy(lambda a0, a1: rows_out(bufs[0], frames, f0, f1, b, a0, a1), n * (f1 - f0))

    def member(b: int) -> None:
        folded = folded_coefficients(raw[b, :1] if same[b] else raw[b])
        cfb, (bx, by) = layout(folded, same[b]), (float(beacon[b, 0]), float(beacon[b, 1]))
        best[:] = (np.inf, 1.0, -1.0, -1.0)
        yb, first = y0[b], res[0]
        copy(lambda a0, a1: rows_in(yb, bufs[0], frames, b, a0, a1), n)
        over_tiles(lambda p, lo, hi: guard_blocks(scratch[p], bufs[0], cfb, bx, by, first, lo, hi))
        s = guard_step(res[0, :blocks], bufs[0], bufs[0], extra, thr2, g, best)
        frame, step = 1, 0
        batch = 0

        def arc(p: int, lo: int, hi: int) -> None:
            rk4_arc(scratch[p], bufs[0], bufs[1], tmp[p], cfb, lo, hi, batch, bx, by, dt, res)

        while s == 0 and step < n_steps:
            # a batch ends at the next saved step
            batch = min(most, every - step % every, n_steps - step)
            over_tiles(arc)
            s, good = guard_steps(res, batch, bufs[0], bufs[1], extra, thr2, g, best)
            if s != 0:
                if good > 0:  # the state before the step that stopped
                    batch = good
                    over_tiles(arc)
                    bufs.reverse()
                    step += good
                break
            bufs.reverse()
            step += batch
            if step % every == 0 or step == n_steps:
                save(frame, frame + 1, b)
                frame += 1
        if frame < frames.shape[0]:
            save(frame, frames.shape[0], b)
        status[b], stop[b] = s, step
        agents[b] = best[2:4].astype(np.int64)
        dist[b] = np.sqrt(best[0] / best[1])

    try:
        for b in range(y0.shape[0]):
            member(b)
    finally:
        team.close()


def run_rk4(kernel, y0, raw, beacon, dt, n_steps, every, thr2, extra, out, threads) -> None:
    """RK4 with a named kernel; arguments as ``rk4_groups``, but the coefficients ``raw`` are
    ``kernel_coefficients`` (B, n, 9): each kernel folds what it reads."""
    if kernel == "blocks":
        _rk4_blocks(y0, raw, beacon, dt, n_steps, every, thr2, extra, out, threads)
        return
    args = (beacon, dt, n_steps, every, thr2, extra, *out)
    if kernel == "lanes":

        def groups(g0: int, g1: int, *args: Any) -> None:  # a workspace for each chunk
            rk4_groups(g0, g1, *args, *lanes_workspace(y0.shape[1]))

        _over_threads(groups, -(-y0.shape[0] // LANES), threads, (y0, _fold(raw), *args))
    else:
        # a member whose rows are all the same reads its first row alone: when every member's
        # are, the table of first rows (B, 1, 7) is all the kernel needs
        same = uniform(raw)
        coef = _fold(raw[:, :1] if same.all() else raw)
        _over_threads(rk4_members, y0.shape[0], threads, (y0, coef, same, *args))


def run_dopri5(y0, raw, beacon, grid, rtol, atol, thr, extra, out, threads) -> None:
    """Dormand-Prince 5(4); raw coefficients as :func:`run_rk4`; out = (frames, status,
    stop_time, counts (B, 3), agents, dist, why) from :func:`dopri5_outputs`."""
    args = (y0, _fold(raw), beacon, grid, rtol, atol, thr, extra, *out)

    def members(b0: int, b1: int, *args: Any) -> None:  # a workspace for each chunk
        dopri5_members(b0, b1, *args, *dopri5_workspace(y0.shape[1]))

    _over_threads(members, y0.shape[0], threads, args)
