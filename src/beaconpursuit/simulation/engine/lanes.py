r"""RK4 for ensembles of small rings, members innermost (private; the "lanes" kernel).

Members run :data:`LANES` at a time, one per lane. The lanes' working set lives in one flat
scratch array laid out record by record: a sentinel record -1, one record per agent 0..n-1
and a halo record n that repeats agent 0, so that the pursued agent of record i is always
record i + 1. A record holds :data:`_NF` fields, each a row of LANES numbers, one per lane.
Every inner loop runs over the LANES lanes at offsets that differ by compile-time
constants, so LLVM proves it free of aliasing and vectorises it across members.
The engine splits an ensemble into chunks of whole groups of LANES members, which Python
threads take in turn (``drivers``); within a chunk, a lane whose member stops or ends takes
the chunk's next member.

One step is four passes over the agents, one per stage. Each pass evaluates the field and
writes the next stage state in place (agent i reads agents i and i + 1 of the old stage, so an
ascending pass never reads a value it has overwritten) with its heading vector from
:func:`~.arith.turn` (the lifted RK4: no sine or cosine within a step). The last pass
computes the sine and cosine of the new headings, so the divider (two square roots and one
division per agent and stage) and the adders work in the same loop, and runs the guard: the
closest approach of each pursuit pair and of the beacon along the straight step, finiteness
and the step's turn (``arith.TURN_MAX``), as a running minimum that record i + 1
carries for agents 0..i. A member that collides, fails or turns too far in a step keeps its
last good state and stops, and its lane takes the next member;
the others carry on. The scratch is allocated in Python once per chunk, never per step.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ...system.arith import fma, select, sincos
from ...system.laws import PAPER_LAW
from .arith import TURN_MAX, sweep_min2, turn

__all__ = ["LANES", "rk4_groups", "workspace"]

agent_rate = PAPER_LAW.field
"""The law's field of one agent that the kernels call (``generate.kernels`` binds another)."""

LANES = 8
"""Members per SIMD group: one AVX-512 register of doubles, two AVX2 ones."""

# Fields of a record (each a row of LANES numbers).
_YX, _YY, _YH = 0, 1, 2  # state at the start of the step
_SX, _SY, _SH = 3, 4, 5  # stage state, updated in place; the new state after stage 4
_AX, _AY, _AH = 6, 7, 8  # k1 + 2 k2 + 2 k3
_TS, _TC = 9, 10  # sin and cos of the stage heading (its heading vector, lifted RK4)
_P = 11  # 7 folded coefficients
_BX, _BY = 18, 19  # the member's beacon, repeated in every record so its offset is constant
_GN, _GD, _GI, _GJ, _GP, _GH = 20, 21, 22, 23, 24, 25  # running guard result (see _stage_last)
# _GH: 1.0 where an agent so far turned by more than TURN_MAX in the step or has a non-finite
# heading (a member that stops on it is told apart by _head_status)
_XS, _XC = 26, 27  # sin and cos of the heading at the start of the step
_NF = 28
# _commit and _halo_stage copy y, S, T and X as blocks of adjacent rows
assert (_YY, _YH, _SY, _SH, _TC, _XC) == (_YX + 1, _YX + 2, _SX + 1, _SX + 2, _TS + 1, _XS + 1)
_R = _NF * LANES  # one record
_R0 = 2 * _R  # record 0, after the sentinel records -2 and -1
_BIG = 1.7976931348623157e308  # |v| <= _BIG is False for inf and nan
_FAR = 1e300  # sentinel position: every distance to it is inf, never the closest


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _halo_stage(w, n):  # pragma: no cover - compiled
    """The halo record n repeats record 0's stage state and its sine and cosine."""
    L = LANES
    h = n * _R + _R0
    # whole rows at once (S, then T, each adjacent fields): one loop per row block becomes
    # vector moves, where a loop over the lanes field by field stayed scalar
    for k in range(3 * L):
        w[h + _SX * L + k] = w[_R0 + _SX * L + k]
    for k in range(2 * L):
        w[h + _TS * L + k] = w[_R0 + _TS * L + k]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _halo_all(w, n):  # pragma: no cover - compiled
    """The halo record n repeats every field of record 0 (the state at the step start too)."""
    h = n * _R + _R0
    for k in range(_R):
        w[h + k] = w[_R0 + k]


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _rate(w, r, q, m):  # pragma: no cover - compiled
    """Field of the agent at record offset r pursuing the one at q, from the stage state."""
    L = LANES
    return agent_rate(
        w[r + _SX * L + m], w[r + _SY * L + m], w[r + _TS * L + m], w[r + _TC * L + m],
        w[q + _SX * L + m], w[q + _SY * L + m], w[q + _TS * L + m], w[q + _TC * L + m],
        w[r + _BX * L + m], w[r + _BY * L + m],
        w[r + _P * L + m], w[r + (_P + 1) * L + m], w[r + (_P + 2) * L + m],
        w[r + (_P + 3) * L + m], w[r + (_P + 4) * L + m], w[r + (_P + 5) * L + m],
        w[r + (_P + 6) * L + m],
    )  # fmt: skip


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _put_stage(w, r, m, x, y, h):  # pragma: no cover - compiled
    L = LANES
    w[r + _SX * L + m] = x
    w[r + _SY * L + m] = y
    w[r + _SH * L + m] = h


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _put_trig(w, r, m):  # pragma: no cover - compiled
    L = LANES
    s, c = sincos(w[r + _SH * L + m])
    w[r + _TS * L + m] = s
    w[r + _TC * L + m] = c


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _trig(w, n):  # pragma: no cover - compiled
    """sin, cos of the stage heading of records 0..n (the halo included)."""
    L = LANES
    for i in range(n + 1):
        r = i * _R + _R0
        for m in range(L):
            _put_trig(w, r, m)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _commit(w, n):  # pragma: no cover - compiled
    """y = S and X = (sin, cos) of S, records 0..n: the state at the start of a step.

    A pass of its own, so that the stage passes store only what changes. The halo record n
    holds record 0's stage state and trig already (``_guard_tail``), so its y is record 0's.
    """
    L = LANES
    for i in range(n + 1):
        r = i * _R + _R0
        # y = S and X = T as two blocks of adjacent rows: vector moves (the loop over the
        # lanes field by field compiled to scalar ones)
        for k in range(3 * L):
            w[r + _YX * L + k] = w[r + _SX * L + k]
        for k in range(2 * L):
            w[r + _XS * L + k] = w[r + _TS * L + k]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _stage(w, n, h, first):  # pragma: no cover - compiled
    """Stages 1-3: k from the stage state; S = y + h k (position and heading vector); acc = k,
    or acc + 2 k.

    ``first != 0`` (a float so that one version is compiled) at the first stage, whose stage
    state is y, committed by :func:`_commit`.
    """
    L = LANES
    for i in range(n):
        r = i * _R + _R0
        q = r + _R
        for m in range(L):
            kx, ky, kh = _rate(w, r, q, m)
            ax, ay, ah = w[r + _AX * L + m], w[r + _AY * L + m], w[r + _AH * L + m]
            # acc = k at the first stage, acc + 2 k after (2 k is exact: the fma has its bits)
            f1 = first != 0.0
            w2 = select(f1, 1.0, 2.0)
            w[r + _AX * L + m] = fma(w2, kx, select(f1, -0.0, ax))
            w[r + _AY * L + m] = fma(w2, ky, select(f1, -0.0, ay))
            w[r + _AH * L + m] = fma(w2, kh, select(f1, -0.0, ah))
            sn, cs = turn(
                w[r + _XS * L + m], w[r + _XC * L + m], w[r + _TS * L + m], w[r + _TC * L + m],
                h, kh,
            )  # fmt: skip
            # the stage's heading is never read (the field takes the heading vector), so
            # only the position and the vector are stored; _stage_last forms the new heading
            w[r + _SX * L + m] = fma(h, kx, w[r + _YX * L + m])
            w[r + _SY * L + m] = fma(h, ky, w[r + _YY * L + m])
            w[r + _TS * L + m] = sn
            w[r + _TC * L + m] = cs


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _closer(num, den, i, j, w, g, m):  # pragma: no cover - compiled
    """The closer of (num/den, i, j) and the running result at record offset g; ties keep it."""
    L = LANES
    bn, bd = w[g + _GN * L + m], w[g + _GD * L + m]
    c = num * bd < bn * den
    return (
        select(c, num, bn), select(c, den, bd), select(c, i, w[g + _GI * L + m]),
        select(c, j, w[g + _GJ * L + m]),
    )  # fmt: skip


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _put_guard(w, g, m, bn, bd, bi, bj, bad_pos, bad_head):  # pragma: no cover - compiled
    L = LANES
    w[g + _GN * L + m] = bn
    w[g + _GD * L + m] = bd
    w[g + _GI * L + m] = bi
    w[g + _GJ * L + m] = bj
    w[g + _GP * L + m] = bad_pos
    w[g + _GH * L + m] = bad_head


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _guard_agent(w, r, p, g, m, fi):  # pragma: no cover - compiled
    """Running guard over agent fi (record offset r; its predecessor at p): its beacon, the
    pair (fi - 1, fi), finiteness and the step's turn, from the result at record offset g
    into record r."""
    L = LANES
    x0, y0 = w[r + _YX * L + m], w[r + _YY * L + m]
    x1, y1 = w[r + _SX * L + m], w[r + _SY * L + m]
    num, den = sweep_min2(
        x0 - w[p + _YX * L + m], y0 - w[p + _YY * L + m],
        x1 - w[p + _SX * L + m], y1 - w[p + _SY * L + m],
    )  # fmt: skip
    bn, bd, bi, bj = _closer(num, den, fi - 1.0, fi, w, g, m)
    bx, by = w[r + _BX * L + m], w[r + _BY * L + m]
    num, den = sweep_min2(bx - x0, by - y0, bx - x1, by - y1)
    better = num * bd < bn * den
    bn, bd = select(better, num, bn), select(better, den, bd)
    bi, bj = select(better, fi, bi), select(better, -1.0, bj)
    good_pos = (abs(x1) <= _BIG) & (abs(y1) <= _BIG)  # False for inf and nan
    # the step's turn: the finiteness test of the new heading, moved to its change (the
    # heading at the step's start is finite, so a non-finite new heading fails it too)
    good_head = abs(w[r + _SH * L + m] - w[r + _YH * L + m]) <= TURN_MAX
    _put_guard(
        w, r, m, bn, bd, bi, bj,
        select(good_pos, w[g + _GP * L + m], 1.0), select(good_head, w[g + _GH * L + m], 1.0),
    )  # fmt: skip


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _stage_last(w, n, h6):  # pragma: no cover - compiled
    """k4; S = y + h6 (acc + k4), the new state; the guard.

    The pass is software pipelined: pass i evaluates agent i and the sine and cosine of agent
    i - 1's new heading, two independent dependency chains that the core overlaps (one chain of
    field, square roots, division and sine is longer than the reorder window). Pass i also
    guards agent i - 1 (its beacon and the pair (i-2, i-1)), whose new state the previous pass
    wrote: record i - 1 receives the running result over agents 0..i-1. Sentinel records -2 and
    -1 sit at distance inf, so they are never the closest; the last agent and the pair (n-1, 0)
    follow in :func:`_guard_tail`.
    """
    L = LANES
    for i in range(n):
        r = i * _R + _R0
        q = r + _R
        p = r - _R
        pp = p - _R
        fi = float(i - 1)
        for m in range(L):
            kx, ky, kh = _rate(w, r, q, m)
            x1 = fma(h6, w[r + _AX * L + m] + kx, w[r + _YX * L + m])
            y1 = fma(h6, w[r + _AY * L + m] + ky, w[r + _YY * L + m])
            h1 = fma(h6, w[r + _AH * L + m] + kh, w[r + _YH * L + m])
            _put_stage(w, r, m, x1, y1, h1)
            _put_trig(w, p, m)
            _guard_agent(w, p, pp, pp, m, fi)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _guard_tail(w, n):  # pragma: no cover - compiled
    """Finish a step: sine and cosine of agent n-1, its guard, the halo, the pair (n-1, 0).

    The guard result over every agent and pursuit pair ends in the halo record n.
    """
    L = LANES
    base = (n - 3) * _R + _R0  # record n-3 (a sentinel when n < 3)
    v = w[base : base + 4 * _R]  # records n-3..n; a view, so that the loops vectorise
    r, p, g = 2 * _R, _R, 3 * _R
    for m in range(L):
        _put_trig(v, r, m)
        _guard_agent(v, r, p, p, m, float(n - 1))
    _halo_stage(w, n)
    for m in range(L):
        num, den = sweep_min2(
            v[g + _YX * L + m] - v[r + _YX * L + m], v[g + _YY * L + m] - v[r + _YY * L + m],
            v[g + _SX * L + m] - v[r + _SX * L + m], v[g + _SY * L + m] - v[r + _SY * L + m],
        )  # fmt: skip
        bn, bd, bi, bj = _closer(num, den, 0.0, float(n - 1), v, r, m)
        _put_guard(v, g, m, bn, bd, bi, bj, v[r + _GP * L + m], v[r + _GH * L + m])


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _guard_start(w, n):  # pragma: no cover - compiled
    """The guard of the initial state (y = S): distances, and finiteness of the headings.

    Candidates in the order of every step: beacon 0, pair (0, 1), beacon 1, ..., pair
    (n-1, 0); the result ends in the halo record n.
    """
    L = LANES
    for m in range(L):
        _put_guard(w, _R0, m, np.inf, 1.0, -1.0, -1.0, 0.0, 0.0)
    for i in range(n):
        r = i * _R + _R0
        q = r + _R
        lo = 0.0 if i == n - 1 else float(i)
        hi = float(n - 1) if i == n - 1 else float(i + 1)
        for m in range(L):
            x, y = w[r + _SX * L + m], w[r + _SY * L + m]
            bx, by = w[r + _BX * L + m], w[r + _BY * L + m]
            num, den = sweep_min2(bx - x, by - y, bx - x, by - y)
            bn, bd, bi, bj = _closer(num, den, float(i), -1.0, w, r, m)
            num, den = sweep_min2(
                w[q + _SX * L + m] - x, w[q + _SY * L + m] - y,
                w[q + _SX * L + m] - x, w[q + _SY * L + m] - y,
            )  # fmt: skip
            better = num * bd < bn * den
            bn, bd = (num, den) if better else (bn, bd)
            bi, bj = (lo, hi) if better else (bi, bj)
            bad_head = not (abs(w[r + _SH * L + m]) <= _BIG)
            _put_guard(
                w, q, m, bn, bd, bi, bj, w[r + _GP * L + m],
                1.0 if bad_head else w[r + _GH * L + m],
            )  # fmt: skip


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _guard_extra(w, n, extra):  # pragma: no cover - compiled
    """Add the pairs of ``extra`` (P, 2) to the guard result in the halo record."""
    L = LANES
    g = n * _R + _R0
    for k in range(extra.shape[0]):
        i, j = extra[k, 0], extra[k, 1]
        r, q = i * _R + _R0, j * _R + _R0
        for m in range(L):
            num, den = sweep_min2(
                w[q + _YX * L + m] - w[r + _YX * L + m], w[q + _YY * L + m] - w[r + _YY * L + m],
                w[q + _SX * L + m] - w[r + _SX * L + m], w[q + _SY * L + m] - w[r + _SY * L + m],
            )  # fmt: skip
            bn, bd, bi, bj = _closer(num, den, float(i), float(j), w, g, m)
            _put_guard(w, g, m, bn, bd, bi, bj, w[g + _GP * L + m], w[g + _GH * L + m])


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _head_status(w, n, m):  # pragma: no cover - compiled
    """Status of lane m's member whose step failed the heading test: 2 (failed) if a new
    heading is not finite, else 3 (step_too_large: an agent turned by more than TURN_MAX).
    Read once per stopped member, before :func:`_restore`."""
    L = LANES
    for i in range(n):
        if not (abs(w[i * _R + _R0 + _SH * L + m]) <= _BIG):
            return 2
    return 3


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _restore(w, n, m):  # pragma: no cover - compiled
    """S = y for lane m: its member stopped, and its last good state is the start of the
    step."""
    L = LANES
    for i in range(n + 1):
        r = i * _R + _R0
        for c in range(3):
            w[r + (_SX + c) * L + m] = w[r + (_YX + c) * L + m]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _save(w, n, frames, f0, f1, b, m):  # pragma: no cover - compiled
    """frames[f0:f1, b] = the stage state of lane m (its member b)."""
    L = LANES
    for f in range(f0, f1):
        for i in range(n):
            r = i * _R + _R0
            for c in range(3):
                frames[f, b, i, c] = w[r + (_SX + c) * L + m]


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _load_lane(w, m, b, y0, coef, beacon):  # pragma: no cover - compiled
    """Member b into lane m: its state (y and S), coefficients and beacon in records 0..n-1,
    the sentinels' far positions, and the empty guard result that the steps start from."""
    L = LANES
    for i in range(y0.shape[1]):
        r = i * _R + _R0
        w[r + _BX * L + m] = beacon[b, 0]
        w[r + _BY * L + m] = beacon[b, 1]
        for c in range(3):
            w[r + (_SX + c) * L + m] = y0[b, i, c]
            w[r + (_YX + c) * L + m] = y0[b, i, c]
        for k in range(7):
            w[r + (_P + k) * L + m] = coef[b, i, k]
    for c in range(2):
        for f in (_YX, _SX):
            w[(f + c) * L + m] = -_FAR
            w[_R + (f + c) * L + m] = _FAR
    _put_guard(w, 0, m, np.inf, 1.0, -1.0, -1.0, 0.0, 0.0)


def workspace(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The workspace of one :func:`rk4_groups` call on rings of n agents: the scratch, and per
    lane (best num, den) (2, LANES) and (member, step, next frame, unread, i, j, steps to the
    next saved one) (7, LANES).
    Allocated by the caller, so that numba compiles no allocation overloads into the
    kernel."""
    return (
        np.empty((n + 3) * _R),
        np.empty((2, LANES)),
        np.empty((7, LANES), dtype=np.int64),
    )


@nb.njit(cache=True, nogil=True, error_model="numpy")
def rk4_groups(
    g0,
    g1,
    y0,
    coef,
    beacon,
    dt,
    n_steps,
    every,
    thr2,
    extra,
    frames,
    status,
    stop,
    agents,
    best,
    w,
    lane_f,
    lane_i,
):  # pragma: no cover - compiled
    """Groups g0 .. g1-1 of LANES members, the last cut at B (a chunk of an ensemble).

    y0 (B, n, 3), folded coef (B, n, 7), beacon (B, 2); frames (S, B, n, 3), status, stop
    step, agents (B, 2) and closest approach (B,) are written for the members of the groups.
    ``extra`` (P, 2) lists guarded pairs beyond the pursuit pairs; thr2 is the squared
    collision distance. w, lane_f, lane_i: the thread's :func:`workspace`.

    The lanes take the members in turn: a lane whose member stops (a collision, a failure)
    or ends takes the next member of the chunk at once, so that no lane steps a member
    that has stopped while others run. Each lane has its own step
    count and frames; the lanes' arithmetic is independent, so every member's numbers are
    those of a run alone.
    """
    # The loop over members is written here, not in a callee: every compiled level
    # re-optimises the code it calls, so one level fewer shortens the cold compile.
    L = LANES
    B, n = y0.shape[0], y0.shape[1]
    bnum, bden = lane_f[0], lane_f[1]
    mem, st, fr, unread, bi, bj, due = (
        lane_i[0], lane_i[1], lane_i[2], lane_i[3], lane_i[4], lane_i[5], lane_i[6],
    )  # fmt: skip
    nxt, end = g0 * L, min(g1 * L, B)  # the next member to load, the end of the chunk
    for k in range(w.size):
        w[k] = 0.0
    for m in range(L):
        mem[m], unread[m] = -1, 0
        _load_lane(w, m, end - 1, y0, coef, beacon)  # a lane left idle steps a real ring
    h2, h6 = 0.5 * dt, dt / 6.0
    g = n * _R + _R0  # the halo record: the guard result over every agent and pair
    while True:
        # 1. The results not read yet: of the step for the lanes that ran it, of the initial
        # state for the lanes just loaded.
        if extra.shape[0] > 0:
            _guard_extra(w, n, extra)
        for m in range(L):
            if unread[m] == 0:
                continue
            unread[m] = 0
            b, step = mem[m], st[m]
            num, den = w[g + _GN * L + m], w[g + _GD * L + m]
            if w[g + _GP * L + m] != 0.0:
                s = 2
            else:
                if num * bden[m] < bnum[m] * den:
                    bnum[m], bden[m] = num, den
                    bi[m] = int(w[g + _GI * L + m])
                    bj[m] = int(w[g + _GJ * L + m])
                # A meeting wins over a non-finite heading (the heading blows up because
                # agents met), and that over a turn too large for the step.
                s = 1 if num < thr2 * den else (0 if w[g + _GH * L + m] == 0.0 else -1)
                s = _head_status(w, n, m) if s < 0 else s
            # due[m] counts down to the next multiple of every (no division per lane and step)
            if s == 0 and (step == 0 or due[m] == 0 or step == n_steps):
                _save(w, n, frames, fr[m], fr[m] + 1, b, m)
                fr[m] += 1
            if due[m] == 0:
                due[m] = every
            if s == 0 and step < n_steps:
                continue
            if s != 0:  # it keeps its last good state, the start of the step
                _restore(w, n, m)
            _save(w, n, frames, fr[m], frames.shape[0], b, m)
            status[b], stop[b] = s, n_steps if s == 0 else max(step - 1, 0)
            agents[b, 0], agents[b, 1] = bi[m], bj[m]
            best[b] = math.sqrt(bnum[m] / bden[m])
            mem[m] = -1
        # 2. Free lanes take the next members, and their initial guard is read first.
        loaded = False
        for m in range(L):
            if mem[m] < 0 and nxt < end:
                _load_lane(w, m, nxt, y0, coef, beacon)
                mem[m], st[m], fr[m], unread[m], due[m] = nxt, 0, 0, 1, every
                bnum[m], bden[m], bi[m], bj[m] = np.inf, 1.0, -1, -1
                nxt += 1
                loaded = True
        if loaded:
            # Over every lane: the running ones are at the end of a step whose result was
            # read, so their guard rows are dead and their sines and cosines the same bits
            # (idle lanes' numbers are never read).
            _halo_all(w, n)
            _trig(w, n)
            _guard_start(w, n)
            continue
        running = 0
        for m in range(L):
            running += 1 if mem[m] >= 0 else 0
        if running == 0:
            break
        # 3. One step of every lane.
        _commit(w, n)
        _stage(w, n, h2, 1.0)
        _halo_stage(w, n)
        _stage(w, n, h2, 0.0)
        _halo_stage(w, n)
        _stage(w, n, dt, 0.0)
        _halo_stage(w, n)
        _stage_last(w, n, h6)
        _guard_tail(w, n)
        for m in range(L):
            if mem[m] >= 0:
                st[m] += 1
                due[m] -= 1
                unread[m] = 1
