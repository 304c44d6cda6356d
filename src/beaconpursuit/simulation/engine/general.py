r"""RK4 and Dormand-Prince 5(4) for any system of the law family (private; the "general"
kernels).

The kernels of ``lanes``, ``member``, ``blocks`` and ``dopri5`` are written for the paper's
configuration: the ring i -> i + 1 and one beacon at rest. These run the rest: any successor
map s(i) (``successor`` (n,) int64, -1 for an agent without a target, which is given a
virtual target one unit ahead on its own heading, as ``system.field`` does), each agent's
beacon b(i) (``beacon_of`` (n,)), and K beacons in the encoding of ``system.beacons``
(``kinds``, ``params``, ``table``, ``rows``), each placed by
:func:`~beaconpursuit.system.beacons.position_at` at the time of every stage. The law is the
module global ``agent_rate``, bound by ``generate.kernels`` as in the other kernels; a
``Custom`` beacon's function is bound there in place of ``system.beacons.custom_path``.

RK4 is the lifted RK4 of ``arith.turn``, with the fast kernels' operations in their order:
the stage at t_k (the step's start t0 + k dt), two at t_k + dt / 2 and the last at
t0 + (k + 1) dt; on the paper's ring with one fixed beacon it gives their bits. Each stage is
one pass over the agents that reads the stage before from one set of fields and writes the
next into another (the target s(i) may be any agent). Two layouts, the same bits
(``tests/simulation/test_general_kernels.py``): :func:`rk4_lanes` runs an ensemble with
members innermost, eight per SIMD group as ``lanes`` does (the graph is the same for every
member), and :func:`rk4_members` one member at a time with its agents in records of eight;
either way a pass first copies each agent's operands that live elsewhere (its target's
stage state, its beacon's position) into its own record, so that the field vectorises.
Unlike the fast kernels, the stages of a step cannot be fused block by block (a target may
be anywhere), so a large ring streams its state through memory once a stage. The guard at
the step's end is the fast kernels': the closest approach along the straight step of every
agent to its own beacon (the beacon's positions at the two ends) and of every pursuit pair
(i, s(i)), in the order beacon 0, pair (0, s(0)), beacon 1, ..., then the pairs of
``extra``; finiteness; the step's turn against ``arith.TURN_MAX``.

Dormand-Prince (:func:`dopri5_members`) is ``dopri5.dopri5_members`` with this field: the
same step control, dense output and guard, the beacons at each stage's time. Its test of
whether a step may meet the threshold bounds how fast an agent closes on its beacon by the
agent's speed plus the beacon's speed bound ``vb`` (K,) (inf for a custom path: every step
is resampled).

Groups of members, or members, run on ``drivers``' threads; nothing is allocated in
compiled code.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ...system.arith import fma, select, sincos
from ...system.beacons import position_at
from ...system.laws import PAPER_LAW
from .arith import TURN_MAX, sweep_min2, turn
from .dopri5 import (
    _A21,
    _A31,
    _A32,
    _A41,
    _A42,
    _A43,
    _A51,
    _A52,
    _A53,
    _A54,
    _A61,
    _A62,
    _A63,
    _A64,
    _A65,
    _B1,
    _B3,
    _B4,
    _B5,
    _B6,
    _BIG,
    _EPS,
    _MAX_FACTOR,
    _MIN_FACTOR,
    _SAFETY,
    _SAMPLES,
    STEP_NOT_FINITE,
    STEP_TOO_SMALL,
    _copy,
    _dense,
    _error_norm,
)
from .drivers import _fold, _over_threads, choose_kernel
from .lanes import LANES
from .member import save_rows

__all__ = [
    "dopri5_members",
    "dopri5_workspace",
    "lanes_workspace",
    "rk4_lanes",
    "rk4_members",
    "rk4_workspace",
    "run_dopri5",
    "run_rk4",
]

agent_rate = PAPER_LAW.field
"""The law's field of one agent that the kernels call (``generate.kernels`` binds another)."""

_C2, _C3, _C4, _C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9  # Dormand-Prince's stage times


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _place(kinds, bp, table, rows, t, bxy):  # pragma: no cover - compiled
    """bxy (K, 2) = every beacon's position at time t."""
    for k in range(kinds.shape[0]):
        bxy[k, 0], bxy[k, 1] = position_at(kinds[k], bp[k], table[k], rows[k], t)


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _rate(i, sx, tx, succ, of, P, bxy):  # pragma: no cover - compiled
    """The field of agent i from stage positions sx (>= 2, n) and heading vectors tx (2, n):
    (sin, cos) rows; its target s(i), or a virtual one a unit ahead when s(i) = -1."""
    xi, yi, si, ci = sx[0, i], sx[1, i], tx[0, i], tx[1, i]
    j = succ[i]
    if j >= 0:
        xj, yj, sj, cj = sx[0, j], sx[1, j], tx[0, j], tx[1, j]
    else:
        xj, yj, sj, cj = xi + ci, yi + si, si, ci
    k = of[i]
    return agent_rate(
        xi, yi, si, ci, xj, yj, sj, cj, bxy[k, 0], bxy[k, 1],
        P[i, 0], P[i, 1], P[i, 2], P[i, 3], P[i, 4], P[i, 5], P[i, 6],
    )  # fmt: skip


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _trig(y, ty):  # pragma: no cover - compiled
    """ty (2, n) = (sin, cos) of the headings y[2]."""
    for i in range(y.shape[1]):
        ty[0, i], ty[1, i] = sincos(y[2, i])


# -- RK4 with members innermost (ensembles) ---------------------------------------------------
# Members run LANES at a time, one per lane, as in ``lanes``: a flat workspace of records,
# a sentinel record -1 and one record per agent, each of _LF fields of LANES numbers. The
# passes over the lanes of one record read and write that record alone at compile-time
# offsets, so they vectorise across members; the target's state, at any record s(i), is
# first copied into the record's own fields (the graph is the same for every member). The
# guard's running result moves from record i - 1 to record i, a constant offset. Every
# member's arithmetic is that of :func:`rk4_members`, operation for operation: the same bits.
# A lane whose member stops idles until its group ends.
_L = LANES
_LY, _LT, _LS, _LS2, _LJ, _LA, _LP, _LN, _LG = 0, 3, 5, 9, 13, 17, 20, 27, 30
_LF = 36
_LR = _LF * _L  # one record


def lanes_workspace(n: int, K: int) -> tuple[np.ndarray, ...]:
    """The workspace of one :func:`rk4_lanes` call: records ((n + 1) _LR,), beacon
    positions (3, K, 2), the lanes' members, active flags (LANES,) and guard (6, LANES)."""
    return (
        np.zeros((n + 1) * _LR), np.zeros((3, K, 2)), np.zeros(_L, np.int64),
        np.zeros(_L, np.int64), np.zeros((6, _L)),
    )  # fmt: skip


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _ltarget(w, r, i, succ, ps, vs):  # pragma: no cover - compiled
    """Record r's target fields J = the stage state (positions at ps, vectors at vs) of
    agent s(i), or a virtual target a unit ahead when s(i) = -1."""
    L = _L
    j = succ[i]
    if j >= 0:
        q = j * _LR + _LR
        for m in range(L):
            w[r + _LJ * L + m] = w[q + ps * L + m]
            w[r + (_LJ + 1) * L + m] = w[q + (ps + 1) * L + m]
            w[r + (_LJ + 2) * L + m] = w[q + vs * L + m]
            w[r + (_LJ + 3) * L + m] = w[q + (vs + 1) * L + m]
    else:
        for m in range(L):
            xi, yi = w[r + ps * L + m], w[r + (ps + 1) * L + m]
            si, ci = w[r + vs * L + m], w[r + (vs + 1) * L + m]
            w[r + _LJ * L + m] = xi + ci
            w[r + (_LJ + 1) * L + m] = yi + si
            w[r + (_LJ + 2) * L + m] = si
            w[r + (_LJ + 3) * L + m] = ci


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _lrate(w, r, m, ps, vs, bx, by):  # pragma: no cover - compiled
    """The field of lane m of record r (stage state at ps, vs; target in J)."""
    L = _L
    return agent_rate(
        w[r + ps * L + m], w[r + (ps + 1) * L + m], w[r + vs * L + m], w[r + (vs + 1) * L + m],
        w[r + _LJ * L + m], w[r + (_LJ + 1) * L + m], w[r + (_LJ + 2) * L + m],
        w[r + (_LJ + 3) * L + m], bx, by,
        w[r + _LP * L + m], w[r + (_LP + 1) * L + m], w[r + (_LP + 2) * L + m],
        w[r + (_LP + 3) * L + m], w[r + (_LP + 4) * L + m], w[r + (_LP + 5) * L + m],
        w[r + (_LP + 6) * L + m],
    )  # fmt: skip


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _lstage(w, n, succ, of, bxy, h, first, ps, vs, os):  # pragma: no cover - compiled
    """Stages 1-3 over the agents: k from positions at field ps and heading vectors at vs;
    acc = k (first != 0) or acc + 2 k; positions y + h k and the turned vectors into the
    fields at os (constants where inlined)."""
    L = _L
    f1 = first != 0.0
    w2 = select(f1, 1.0, 2.0)
    for i in range(n):
        r = i * _LR + _LR
        _ltarget(w, r, i, succ, ps, vs)
        k = of[i]
        bx, by = bxy[k, 0], bxy[k, 1]
        for m in range(L):
            kx, ky, kh = _lrate(w, r, m, ps, vs, bx, by)
            w[r + _LA * L + m] = fma(w2, kx, select(f1, -0.0, w[r + _LA * L + m]))
            w[r + (_LA + 1) * L + m] = fma(w2, ky, select(f1, -0.0, w[r + (_LA + 1) * L + m]))
            w[r + (_LA + 2) * L + m] = fma(w2, kh, select(f1, -0.0, w[r + (_LA + 2) * L + m]))
            sn, cs = turn(
                w[r + _LT * L + m], w[r + (_LT + 1) * L + m], w[r + vs * L + m],
                w[r + (vs + 1) * L + m], h, kh,
            )  # fmt: skip
            w[r + os * L + m] = fma(h, kx, w[r + _LY * L + m])
            w[r + (os + 1) * L + m] = fma(h, ky, w[r + (_LY + 1) * L + m])
            w[r + (os + 2) * L + m] = sn
            w[r + (os + 3) * L + m] = cs


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _lstage1(w, n, succ, of, bxy, h):  # pragma: no cover - compiled
    """Stage 1: from the step's start (y, its vectors) into S."""
    _lstage(w, n, succ, of, bxy, h, 1.0, _LY, _LT, _LS)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _lstage2(w, n, succ, of, bxy, h):  # pragma: no cover - compiled
    """Stage 2: from S into S2."""
    _lstage(w, n, succ, of, bxy, h, 0.0, _LS, _LS + 2, _LS2)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _lstage3(w, n, succ, of, bxy, h):  # pragma: no cover - compiled
    """Stage 3: from S2 into S."""
    _lstage(w, n, succ, of, bxy, h, 0.0, _LS2, _LS2 + 2, _LS)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _lstage4(w, n, succ, of, bxy, h6):  # pragma: no cover - compiled
    """Stage 4: k4 from S; the new state N = y + h6 (acc + k4)."""
    L = _L
    for i in range(n):
        r = i * _LR + _LR
        _ltarget(w, r, i, succ, _LS, _LS + 2)
        k = of[i]
        bx, by = bxy[k, 0], bxy[k, 1]
        for m in range(L):
            kx, ky, kh = _lrate(w, r, m, _LS, _LS + 2, bx, by)
            w[r + _LN * L + m] = fma(h6, w[r + _LA * L + m] + kx, w[r + _LY * L + m])
            w[r + (_LN + 1) * L + m] = fma(
                h6, w[r + (_LA + 1) * L + m] + ky, w[r + (_LY + 1) * L + m]
            )
            w[r + (_LN + 2) * L + m] = fma(
                h6, w[r + (_LA + 2) * L + m] + kh, w[r + (_LY + 2) * L + m]
            )


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _lguard(w, n, succ, of, b0, b1, start):  # pragma: no cover - compiled
    """The guard of the step Y -> N (``start``: of the state Y alone) as :func:`_guard`, per
    lane: the running result of agents 0 .. i in record i's fields G (num, den, i, j, bad
    position, bad heading), from record i - 1's (the sentinel's for agent 0)."""
    L = _L
    nf = _LY if start else _LN
    for m in range(L):
        w[_LG * L + m] = np.inf
        w[(_LG + 1) * L + m] = 1.0
        for c in range(2, 6):
            w[(_LG + c) * L + m] = -1.0 if c < 4 else 0.0
    for i in range(n):
        r = i * _LR + _LR
        p = r - _LR
        j = succ[i]
        has = j >= 0
        q = j * _LR + _LR if has else r
        for m in range(L):  # the target's two ends into J
            w[r + _LJ * L + m] = w[q + _LY * L + m]
            w[r + (_LJ + 1) * L + m] = w[q + (_LY + 1) * L + m]
            w[r + (_LJ + 2) * L + m] = w[q + nf * L + m]
            w[r + (_LJ + 3) * L + m] = w[q + (nf + 1) * L + m]
        k = of[i]
        b0x, b0y, b1x, b1y = b0[k, 0], b0[k, 1], b1[k, 0], b1[k, 1]
        fi = float(i)
        lo, hi = float(min(i, j)), float(max(i, j))
        for m in range(L):
            x0, z0 = w[r + _LY * L + m], w[r + (_LY + 1) * L + m]
            x1, z1 = w[r + nf * L + m], w[r + (nf + 1) * L + m]
            h0, h1 = w[r + (_LY + 2) * L + m], w[r + (nf + 2) * L + m]
            bn, bd = w[p + _LG * L + m], w[p + (_LG + 1) * L + m]
            bi, bj = w[p + (_LG + 2) * L + m], w[p + (_LG + 3) * L + m]
            num, den = sweep_min2(b0x - x0, b0y - z0, b1x - x1, b1y - z1)
            c = num * bd < bn * den
            bn, bd = select(c, num, bn), select(c, den, bd)
            bi, bj = select(c, fi, bi), select(c, -1.0, bj)
            num, den = sweep_min2(
                w[r + _LJ * L + m] - x0, w[r + (_LJ + 1) * L + m] - z0,
                w[r + (_LJ + 2) * L + m] - x1, w[r + (_LJ + 3) * L + m] - z1,
            )  # fmt: skip
            c = has & (num * bd < bn * den)
            w[r + _LG * L + m] = select(c, num, bn)
            w[r + (_LG + 1) * L + m] = select(c, den, bd)
            w[r + (_LG + 2) * L + m] = select(c, lo, bi)
            w[r + (_LG + 3) * L + m] = select(c, hi, bj)
            bad = not ((abs(x1) <= _BIG) & (abs(z1) <= _BIG))
            w[r + (_LG + 4) * L + m] = select(bad, 1.0, w[p + (_LG + 4) * L + m])
            dh = abs(h1 - h0)
            hd = select(dh <= _BIG, select(dh <= TURN_MAX, 0.0, 0.5), 1.0)
            w[r + (_LG + 5) * L + m] = max(w[p + (_LG + 5) * L + m], hd)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _lcommit(w, n):  # pragma: no cover - compiled
    """Y = N and its heading vectors, every record."""
    L = _L
    for i in range(n):
        r = i * _LR + _LR
        for k in range(3 * L):  # the three fields as one block: vector moves
            w[r + _LY * L + k] = w[r + _LN * L + k]
        for m in range(L):
            sn, cs = sincos(w[r + (_LN + 2) * L + m])
            w[r + _LT * L + m] = sn
            w[r + (_LT + 1) * L + m] = cs


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _lsave(w, n, frames, f0, f1, b, m):  # pragma: no cover - compiled
    """frames[f0:f1, b] = lane m's state Y."""
    L = _L
    for f in range(f0, f1):
        for i in range(n):
            for c in range(3):
                frames[f, b, i, c] = w[i * _LR + _LR + (_LY + c) * L + m]


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _lverdict(w, n, m, extra, first, thr2, gres):  # pragma: no cover - compiled
    """Status of lane m's step (``_verdict``): its guard over the agents (record n - 1), the
    pairs of ``extra``; updates its best (num, den, i, j) in gres[:4, m]."""
    L = _L
    gl = n * _LR  # record n - 1
    gn, gd = w[gl + _LG * L + m], w[gl + (_LG + 1) * L + m]
    gi, gj = w[gl + (_LG + 2) * L + m], w[gl + (_LG + 3) * L + m]
    nf = _LY if first else _LN
    for p in range(extra.shape[0]):
        i, j = extra[p, 0], extra[p, 1]
        ri, rj = i * _LR + _LR, j * _LR + _LR
        num, den = sweep_min2(
            w[rj + _LY * L + m] - w[ri + _LY * L + m],
            w[rj + (_LY + 1) * L + m] - w[ri + (_LY + 1) * L + m],
            w[rj + nf * L + m] - w[ri + nf * L + m],
            w[rj + (nf + 1) * L + m] - w[ri + (nf + 1) * L + m],
        )  # fmt: skip
        if num * gd < gn * den:
            gn, gd, gi, gj = num, den, float(i), float(j)
    if w[gl + (_LG + 4) * L + m] != 0.0:
        return 2
    if gn * gres[1, m] < gres[0, m] * gd:
        gres[0, m], gres[1, m], gres[2, m], gres[3, m] = gn, gd, gi, gj
    if gn < thr2 * gd:
        return 1
    head = w[gl + (_LG + 5) * L + m]
    return 0 if head == 0.0 else (2 if head == 1.0 else 3)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def rk4_lanes(
    g0, g1, y0, coef, succ, of, kinds, bp, table, rows, t0, dt, n_steps, every, thr2, extra,
    frames, status, stop, agents, dist, w, bw, who, live, gres,
):  # pragma: no cover - compiled  # fmt: skip
    """RK4 of the groups g0 .. g1-1 of LANES members (members innermost); arguments and
    outputs as :func:`rk4_members`, the workspace from :func:`lanes_workspace`. The same bits
    as :func:`rk4_members`."""
    L = _L
    B, n = y0.shape[0], y0.shape[1]
    S = frames.shape[0]
    bs, bh, be = bw[0], bw[1], bw[2]
    h2, h6 = 0.5 * dt, dt / 6.0
    for grp in range(g0, g1):
        for m in range(L):
            b = min(grp * L + m, B - 1)  # a lane past the ensemble repeats its last member
            who[m] = b
            live[m] = 1 if grp * L + m < B else 0
            gres[0, m], gres[1, m], gres[2, m], gres[3, m] = np.inf, 1.0, -1.0, -1.0
            for i in range(n):
                r = i * _LR + _LR
                for c in range(3):
                    w[r + (_LY + c) * L + m] = y0[b, i, c]
                for c in range(7):
                    w[r + (_LP + c) * L + m] = coef[b, i, c]
                sn, cs = sincos(y0[b, i, 2])
                w[r + _LT * L + m] = sn
                w[r + (_LT + 1) * L + m] = cs
        _place(kinds, bp, table, rows, t0, bs)
        _lguard(w, n, succ, of, bs, bs, True)
        step, frame = 0, np.int64(1)
        for m in range(L):
            if live[m] == 0:
                continue
            s = _lverdict(w, n, m, extra, True, thr2, gres)
            if s != 0:
                _lsave(w, n, frames, np.int64(0), S, who[m], m)
                status[who[m]], stop[who[m]], live[m] = s, 0, 0
            else:
                _lsave(w, n, frames, np.int64(0), np.int64(1), who[m], m)
        alive = 0
        for m in range(L):
            alive += live[m]
        while alive > 0 and step < n_steps:
            tk = t0 + step * dt
            _place(kinds, bp, table, rows, tk, bs)
            _place(kinds, bp, table, rows, tk + h2, bh)
            _place(kinds, bp, table, rows, t0 + (step + 1) * dt, be)
            _lstage1(w, n, succ, of, bs, h2)
            _lstage2(w, n, succ, of, bh, h2)
            _lstage3(w, n, succ, of, bh, dt)
            _lstage4(w, n, succ, of, be, h6)
            _lguard(w, n, succ, of, bs, be, False)
            for m in range(L):
                if live[m] == 0:
                    continue
                s = _lverdict(w, n, m, extra, False, thr2, gres)
                if s != 0:  # its last good state is the step's start, Y
                    _lsave(w, n, frames, frame, S, who[m], m)
                    status[who[m]], stop[who[m]], live[m] = s, step, 0
                    alive -= 1
            _lcommit(w, n)
            step += 1
            if step % every == 0 or step == n_steps:
                for m in range(L):
                    if live[m] != 0:
                        _lsave(w, n, frames, frame, frame + 1, who[m], m)
                frame += 1
        for m in range(L):
            b = who[m]
            if live[m] != 0:
                _lsave(w, n, frames, frame, S, b, m)
                status[b], stop[b] = 0, step
            if grp * L + m < B:
                agents[b, 0], agents[b, 1] = int(gres[2, m]), int(gres[3, m])
                dist[b] = math.sqrt(gres[0, m] / gres[1, m])


# -- RK4 of one member at a time, agents in chunks of 8 (single runs, small ensembles) ----------
# The member's agents live in records of 8, agent i in lane i % 8 of record i // 8, each
# record _AF fields of 8 numbers; a pass copies every agent's operands that sit elsewhere
# (its target's stage state, its beacon) into its own lane first, so that the field of a
# record's 8 agents is evaluated at compile-time offsets and vectorises across them (the
# layout of ``lanes`` with agents in the lanes). The guard's candidates are formed per lane
# the same way and then scanned in agent order, so that the result and its ties are those of
# :func:`rk4_lanes`. Lanes past the last agent repeat it and are never read out.
_AY, _AT, _AS, _AS2, _AJ, _AA, _AP, _AN, _AB, _AE = 0, 3, 5, 9, 13, 17, 20, 27, 30, 32
_ABN, _ABD, _APN, _APD, _AFL = 34, 35, 36, 37, 38
_AF = 39
_AR = _AF * _L  # one record


def rk4_workspace(n: int, K: int) -> tuple[np.ndarray, ...]:
    """The workspace of one :func:`rk4_members` call on members of n agents and K beacons:
    records, beacon positions (3, K, 2), guard result (6,), best (4,)."""
    recs = -(-n // _L)
    return np.zeros(recs * _AR), np.zeros((3, K, 2)), np.empty(6), np.empty(4)


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _agather(w, k, n, succ, of, bxy, ps, vs):  # pragma: no cover - compiled
    """Record k's lanes: the target's stage state (positions at ps, vectors at vs; a virtual
    target a unit ahead when s(i) = -1) into J, the agent's beacon into B."""
    L = _L
    r = k * _AR
    for m in range(L):
        i = min(k * L + m, n - 1)
        j = succ[i]
        if j >= 0:
            q = (j // L) * _AR + j % L
            w[r + _AJ * L + m] = w[q + ps * L]
            w[r + (_AJ + 1) * L + m] = w[q + (ps + 1) * L]
            w[r + (_AJ + 2) * L + m] = w[q + vs * L]
            w[r + (_AJ + 3) * L + m] = w[q + (vs + 1) * L]
        else:
            xi, yi = w[r + ps * L + m], w[r + (ps + 1) * L + m]
            si, ci = w[r + vs * L + m], w[r + (vs + 1) * L + m]
            w[r + _AJ * L + m] = xi + ci
            w[r + (_AJ + 1) * L + m] = yi + si
            w[r + (_AJ + 2) * L + m] = si
            w[r + (_AJ + 3) * L + m] = ci
        kb = of[i]
        w[r + _AB * L + m] = bxy[kb, 0]
        w[r + (_AB + 1) * L + m] = bxy[kb, 1]


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _arate(w, r, m, ps, vs):  # pragma: no cover - compiled
    """The field of lane m of record r (stage state at ps, vs; target in J, beacon in B)."""
    L = _L
    return agent_rate(
        w[r + ps * L + m], w[r + (ps + 1) * L + m], w[r + vs * L + m], w[r + (vs + 1) * L + m],
        w[r + _AJ * L + m], w[r + (_AJ + 1) * L + m], w[r + (_AJ + 2) * L + m],
        w[r + (_AJ + 3) * L + m], w[r + _AB * L + m], w[r + (_AB + 1) * L + m],
        w[r + _AP * L + m], w[r + (_AP + 1) * L + m], w[r + (_AP + 2) * L + m],
        w[r + (_AP + 3) * L + m], w[r + (_AP + 4) * L + m], w[r + (_AP + 5) * L + m],
        w[r + (_AP + 6) * L + m],
    )  # fmt: skip


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _astage(w, n, succ, of, bxy, h, first, ps, vs, os):  # pragma: no cover - compiled
    """Stages 1-3 (``_lstage``'s arithmetic) over the records; the field offsets are
    constants where inlined. Every target's stage state is read before any is written: the
    stages alternate between S and S2."""
    L = _L
    f1 = first != 0.0
    w2 = select(f1, 1.0, 2.0)
    for k in range(-(-n // L)):
        r = k * _AR
        _agather(w, k, n, succ, of, bxy, ps, vs)
        for m in range(L):
            kx, ky, kh = _arate(w, r, m, ps, vs)
            w[r + _AA * L + m] = fma(w2, kx, select(f1, -0.0, w[r + _AA * L + m]))
            w[r + (_AA + 1) * L + m] = fma(w2, ky, select(f1, -0.0, w[r + (_AA + 1) * L + m]))
            w[r + (_AA + 2) * L + m] = fma(w2, kh, select(f1, -0.0, w[r + (_AA + 2) * L + m]))
            sn, cs = turn(
                w[r + _AT * L + m], w[r + (_AT + 1) * L + m], w[r + vs * L + m],
                w[r + (vs + 1) * L + m], h, kh,
            )  # fmt: skip
            w[r + os * L + m] = fma(h, kx, w[r + _AY * L + m])
            w[r + (os + 1) * L + m] = fma(h, ky, w[r + (_AY + 1) * L + m])
            w[r + (os + 2) * L + m] = sn
            w[r + (os + 3) * L + m] = cs


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _astage1(w, n, succ, of, bxy, h):  # pragma: no cover - compiled
    _astage(w, n, succ, of, bxy, h, 1.0, _AY, _AT, _AS)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _astage2(w, n, succ, of, bxy, h):  # pragma: no cover - compiled
    _astage(w, n, succ, of, bxy, h, 0.0, _AS, _AS + 2, _AS2)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _astage3(w, n, succ, of, bxy, h):  # pragma: no cover - compiled
    _astage(w, n, succ, of, bxy, h, 0.0, _AS2, _AS2 + 2, _AS)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _astage4(w, n, succ, of, bxy, h6):  # pragma: no cover - compiled
    """Stage 4: k4 from S; the new state N = y + h6 (acc + k4)."""
    L = _L
    for k in range(-(-n // L)):
        r = k * _AR
        _agather(w, k, n, succ, of, bxy, _AS, _AS + 2)
        for m in range(L):
            kx, ky, kh = _arate(w, r, m, _AS, _AS + 2)
            w[r + _AN * L + m] = fma(h6, w[r + _AA * L + m] + kx, w[r + _AY * L + m])
            w[r + (_AN + 1) * L + m] = fma(
                h6, w[r + (_AA + 1) * L + m] + ky, w[r + (_AY + 1) * L + m]
            )
            w[r + (_AN + 2) * L + m] = fma(
                h6, w[r + (_AA + 2) * L + m] + kh, w[r + (_AY + 2) * L + m]
            )


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _aguard(w, n, succ, of, b0, b1, extra, start, g):  # pragma: no cover - compiled
    """The guard of the step Y -> N (``start``: of the state Y alone) into g (num, den, i, j,
    bad position, bad heading), as :func:`_lguard` and :func:`_lverdict` form it for a lane:
    the candidates per lane, then scanned in agent order, then ``extra``."""
    L = _L
    nf = _AY if start else _AN
    recs = -(-n // L)
    for k in range(recs):
        r = k * _AR
        for m in range(L):  # the target's two ends into J, the beacon's into B and E
            i = min(k * L + m, n - 1)
            j = succ[i]
            q = (j // L) * _AR + j % L if j >= 0 else r + m
            w[r + _AJ * L + m] = w[q + _AY * L]
            w[r + (_AJ + 1) * L + m] = w[q + (_AY + 1) * L]
            w[r + (_AJ + 2) * L + m] = w[q + nf * L]
            w[r + (_AJ + 3) * L + m] = w[q + (nf + 1) * L]
            kb = of[i]
            w[r + _AB * L + m], w[r + (_AB + 1) * L + m] = b0[kb, 0], b0[kb, 1]
            w[r + _AE * L + m], w[r + (_AE + 1) * L + m] = b1[kb, 0], b1[kb, 1]
        for m in range(L):
            x0, z0 = w[r + _AY * L + m], w[r + (_AY + 1) * L + m]
            x1, z1 = w[r + nf * L + m], w[r + (nf + 1) * L + m]
            num, den = sweep_min2(
                w[r + _AB * L + m] - x0, w[r + (_AB + 1) * L + m] - z0,
                w[r + _AE * L + m] - x1, w[r + (_AE + 1) * L + m] - z1,
            )  # fmt: skip
            w[r + _ABN * L + m] = num
            w[r + _ABD * L + m] = den
            num, den = sweep_min2(
                w[r + _AJ * L + m] - x0, w[r + (_AJ + 1) * L + m] - z0,
                w[r + (_AJ + 2) * L + m] - x1, w[r + (_AJ + 3) * L + m] - z1,
            )  # fmt: skip
            w[r + _APN * L + m] = num
            w[r + _APD * L + m] = den
            bad = not ((abs(x1) <= _BIG) & (abs(z1) <= _BIG))
            dh = abs(w[r + (nf + 2) * L + m] - w[r + (_AY + 2) * L + m])
            hd = select(dh <= _BIG, select(dh <= TURN_MAX, 0.0, 0.5), 1.0)
            w[r + _AFL * L + m] = select(bad, 2.0, 0.0) + hd
    bn, bd, bi, bj = np.inf, 1.0, -1.0, -1.0
    pos, head = 0.0, 0.0
    for i in range(n):
        a = (i // L) * _AR + i % L
        num, den = w[a + _ABN * L], w[a + _ABD * L]
        if num * bd < bn * den:
            bn, bd, bi, bj = num, den, float(i), -1.0
        j = succ[i]
        if j >= 0:
            num, den = w[a + _APN * L], w[a + _APD * L]
            if num * bd < bn * den:
                bn, bd, bi, bj = num, den, float(min(i, j)), float(max(i, j))
        fl = w[a + _AFL * L]
        if fl >= 2.0:
            pos, fl = 1.0, fl - 2.0
        head = max(head, fl)
    for p in range(extra.shape[0]):
        i, j = extra[p, 0], extra[p, 1]
        ai, aj = (i // L) * _AR + i % L, (j // L) * _AR + j % L
        num, den = sweep_min2(
            w[aj + _AY * L] - w[ai + _AY * L], w[aj + (_AY + 1) * L] - w[ai + (_AY + 1) * L],
            w[aj + nf * L] - w[ai + nf * L], w[aj + (nf + 1) * L] - w[ai + (nf + 1) * L],
        )  # fmt: skip
        if num * bd < bn * den:
            bn, bd, bi, bj = num, den, float(i), float(j)
    g[0], g[1], g[2], g[3], g[4], g[5] = bn, bd, bi, bj, pos, head


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _acommit(w, n):  # pragma: no cover - compiled
    """Y = N and its heading vectors, every record."""
    L = _L
    for k in range(-(-n // L)):
        r = k * _AR
        for q in range(3 * L):  # the three fields as one block: vector moves
            w[r + _AY * L + q] = w[r + _AN * L + q]
        for m in range(L):
            sn, cs = sincos(w[r + (_AN + 2) * L + m])
            w[r + _AT * L + m] = sn
            w[r + (_AT + 1) * L + m] = cs


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _asave(w, n, frames, f0, f1, b):  # pragma: no cover - compiled
    """frames[f0:f1, b] = the state Y."""
    L = _L
    for f in range(f0, f1):
        for i in range(n):
            a = (i // L) * _AR + i % L
            for c in range(3):
                frames[f, b, i, c] = w[a + (_AY + c) * L]


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _verdict(g, thr2, best):  # pragma: no cover - compiled
    """Status of a step from its guard g; updates best (num, den, i, j) (``member``'s)."""
    if g[4] != 0.0:
        return 2
    if g[0] * best[1] < best[0] * g[1]:
        best[0], best[1], best[2], best[3] = g[0], g[1], g[2], g[3]
    if g[0] < thr2 * g[1]:
        return 1
    return 0 if g[5] == 0.0 else (2 if g[5] == 1.0 else 3)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def rk4_members(
    b0, b1, y0, coef, succ, of, kinds, bp, table, rows, t0, dt, n_steps, every, thr2, extra,
    frames, status, stop, agents, dist, w, bw, g, best,
):  # pragma: no cover - compiled  # fmt: skip
    """RK4 of members b0 .. b1-1, one at a time (a thread's share of an ensemble).

    y0 (B, n, 3), folded coef (B, n, 7), succ, of (n,) int64, the beacons' encoding (kinds
    (K,), params (K, 6), table (K, W, 3), rows (K,)), start time t0, dt, n_steps, save every
    ``every`` steps, squared threshold thr2, extra guarded pairs (P, 2); writes frames (S, B,
    n, 3), status, stop step, agents (B, 2), closest approach (B,) as ``member``'s kernels.
    The workspace from :func:`rk4_workspace` follows. The same bits as :func:`rk4_lanes`.
    """
    L = _L
    n = y0.shape[1]
    S = frames.shape[0]
    bs, bh, be = bw[0], bw[1], bw[2]
    h2, h6 = 0.5 * dt, dt / 6.0
    for b in range(b0, b1):
        for i in range(-(-n // L) * L):
            src = min(i, n - 1)  # lanes past the last agent repeat it
            a = (i // L) * _AR + i % L
            for c in range(3):
                w[a + (_AY + c) * L] = y0[b, src, c]
            for c in range(7):
                w[a + (_AP + c) * L] = coef[b, src, c]
            sn, cs = sincos(y0[b, src, 2])
            w[a + _AT * L] = sn
            w[a + (_AT + 1) * L] = cs
        best[0], best[1], best[2], best[3] = np.inf, 1.0, -1.0, -1.0
        _place(kinds, bp, table, rows, t0, bs)
        _aguard(w, n, succ, of, bs, bs, extra, True, g)
        s = _verdict(g, thr2, best)
        _asave(w, n, frames, np.int64(0), np.int64(1), b)
        frame, step = np.int64(1), 0
        while s == 0 and step < n_steps:
            tk = t0 + step * dt
            _place(kinds, bp, table, rows, tk, bs)
            _place(kinds, bp, table, rows, tk + h2, bh)
            _place(kinds, bp, table, rows, t0 + (step + 1) * dt, be)
            _astage1(w, n, succ, of, bs, h2)
            _astage2(w, n, succ, of, bh, h2)
            _astage3(w, n, succ, of, bh, dt)
            _astage4(w, n, succ, of, be, h6)
            _aguard(w, n, succ, of, bs, be, extra, False, g)
            s = _verdict(g, thr2, best)
            if s != 0:
                break
            _acommit(w, n)
            step += 1
            if step % every == 0 or step == n_steps:
                _asave(w, n, frames, frame, frame + 1, b)
                frame += 1
        _asave(w, n, frames, frame, S, b)
        status[b], stop[b] = s, step
        agents[b, 0], agents[b, 1] = int(best[2]), int(best[3])
        dist[b] = math.sqrt(best[0] / best[1])


# -- Dormand-Prince ---------------------------------------------------------------------------
@nb.njit(cache=True, nogil=True, error_model="numpy")
def _field(y, t, succ, of, P, kinds, bp, table, rows, bxy, trig, out):  # pragma: no cover
    """out (3, n) = the closed-loop field at the state y (3, n) and time t; bxy (K, 2) and
    trig (2, n) are scratch."""
    _place(kinds, bp, table, rows, t, bxy)
    _trig(y, trig)
    for i in range(y.shape[1]):
        out[0, i], out[1, i], out[2, i] = _rate(i, y, trig, succ, of, P, bxy)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _sweep(y0, y1, b0, b1, succ, of, extra):  # pragma: no cover - compiled
    """Closest approach along the straight path y0 -> y1 (the beacons b0 -> b1): (num, den,
    i, j), j = -1 the beacon; candidates in the order of :func:`_guard`."""
    n = y0.shape[1]
    bn, bd, bi, bj = np.inf, 1.0, -1, -1
    for i in range(n):
        k = of[i]
        num, den = sweep_min2(
            b0[k, 0] - y0[0, i], b0[k, 1] - y0[1, i], b1[k, 0] - y1[0, i], b1[k, 1] - y1[1, i]
        )  # fmt: skip
        if num * bd < bn * den:
            bn, bd, bi, bj = num, den, i, -1
        j = succ[i]
        if j >= 0:
            num, den = sweep_min2(
                y0[0, j] - y0[0, i], y0[1, j] - y0[1, i],
                y1[0, j] - y1[0, i], y1[1, j] - y1[1, i],
            )  # fmt: skip
            if num * bd < bn * den:
                bn, bd, bi, bj = num, den, min(i, j), max(i, j)
    for p in range(extra.shape[0]):
        i, j = extra[p, 0], extra[p, 1]
        num, den = sweep_min2(
            y0[0, j] - y0[0, i], y0[1, j] - y0[1, i], y1[0, j] - y1[0, i], y1[1, j] - y1[1, i]
        )
        if num * bd < bn * den:
            bn, bd, bi, bj = num, den, i, j
    return bn, bd, bi, bj


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _may_meet(y0, y1, b0, b1, nu, vb, h, thr, succ, of, extra):  # pragma: no cover
    """False when no guarded distance can reach thr within the step: each end farther than
    thr plus half the distance the pair can close in h (speeds nu_i, beacon bounds vb)."""
    n = y0.shape[1]
    half = 0.5 * h
    hits = 0
    for i in range(n):
        k = of[i]
        reach = thr + half * (nu[i] + vb[k])
        r2 = reach * reach
        dx, dy = b0[k, 0] - y0[0, i], b0[k, 1] - y0[1, i]
        hits += dx * dx + dy * dy < r2
        dx, dy = b1[k, 0] - y1[0, i], b1[k, 1] - y1[1, i]
        hits += dx * dx + dy * dy < r2
        j = succ[i]
        if j >= 0:
            reach = thr + half * (nu[i] + nu[j])
            r2 = reach * reach
            dx, dy = y0[0, j] - y0[0, i], y0[1, j] - y0[1, i]
            hits += dx * dx + dy * dy < r2
            dx, dy = y1[0, j] - y1[0, i], y1[1, j] - y1[1, i]
            hits += dx * dx + dy * dy < r2
    for p in range(extra.shape[0]):
        i, j = extra[p, 0], extra[p, 1]
        reach = thr + half * (nu[i] + nu[j])
        r2 = reach * reach
        dx, dy = y0[0, j] - y0[0, i], y0[1, j] - y0[1, i]
        hits += dx * dx + dy * dy < r2
        dx, dy = y1[0, j] - y1[0, i], y1[1, j] - y1[1, i]
        hits += dx * dx + dy * dy < r2
    return hits > 0


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _locate(
    yf, kf, t, h, thr2, succ, of, extra, kinds, bp, table, rows, ya, yb, af, bf, ba, bb
):  # pragma: no cover - compiled
    """Where in the step from t the guard first fires: (theta, num, den, i, j), theta < 0 if
    never; ``dopri5._locate`` with the beacons at the sample times (ba, bb (K, 2) scratch).
    The last good state is left in ya."""
    lo, hi = 0.0, 1.0
    sn, sd, si, sj = np.inf, 1.0, -1, -1
    for _ in range(4):
        prev = lo
        _dense(yf, kf, h, prev, af)
        _place(kinds, bp, table, rows, t + prev * h, ba)
        inside = False
        for s in range(1, _SAMPLES + 1):
            th = lo + (hi - lo) * s / _SAMPLES
            _dense(yf, kf, h, th, bf)
            _place(kinds, bp, table, rows, t + th * h, bb)
            pn, pd, _, _ = _sweep(yb, yb, bb, bb, succ, of, extra)
            if pn < thr2 * pd:  # the distance crosses thr in (prev, th]: bisect on it
                a, b = prev, th
                for _ in range(60):
                    mid = 0.5 * (a + b)
                    if mid <= a or mid >= b:
                        break
                    _dense(yf, kf, h, mid, bf)
                    _place(kinds, bp, table, rows, t + mid * h, bb)
                    mn, md, _, _ = _sweep(yb, yb, bb, bb, succ, of, extra)
                    if mn < thr2 * md:
                        b = mid
                    else:
                        a = mid
                _dense(yf, kf, h, a, af)
                _place(kinds, bp, table, rows, t + a * h, ba)
                mn, md, mi, mj = _sweep(ya, ya, ba, ba, succ, of, extra)
                return a, mn, md, mi, mj
            sn, sd, si, sj = _sweep(ya, yb, ba, bb, succ, of, extra)
            if sn < thr2 * sd:  # they pass each other between prev and th: look closer
                lo, hi = prev, th
                inside = True
                break
            _copy(bf, af)
            _copy(bb.reshape(-1), ba.reshape(-1))
            prev = th
        if not inside:
            return -1.0, np.inf, 1.0, -1, -1
    _dense(yf, kf, h, lo, af)
    return lo, sn, sd, si, sj


def dopri5_workspace(n: int, K: int) -> tuple[np.ndarray, ...]:
    """The workspace of one :func:`dopri5_members` call on members of n agents and K beacons:
    state rows (5, 3, n), stages (7, 3, n), trigonometry (2, n), speeds (n,), beacon
    positions (4, K, 2)."""
    return (
        np.empty((5, 3, n)),
        np.empty((7, 3, n)),
        np.empty((2, n)),
        np.empty(n),
        np.empty((4, K, 2)),
    )


@nb.njit(cache=True, nogil=True, error_model="numpy")
def dopri5_members(
    b0,
    b1,
    y0,
    coef,
    succ,
    of,
    kinds,
    bp,
    table,
    rows,
    vb,
    t0,
    grid,
    rtol,
    atol,
    thr,
    extra,
    frames,
    status,
    stop_time,
    counts,
    agents,
    dist,
    why,
    rw,
    k,
    trig,
    nu,
    bw,
):  # pragma: no cover - compiled
    """Dormand-Prince of members b0 .. b1-1 (a thread's share of an ensemble).

    Arguments as :func:`rk4_members` up to the beacons' encoding, then the beacons' speed
    bounds vb (K,), the start time t0, the output times grid (S,) after t0 (grid[0] = 0),
    rtol, atol, the threshold thr and ``extra``; the outputs as ``dopri5.dopri5_members``
    (times after t0); the workspace from :func:`dopri5_workspace` follows.
    """
    n = y0.shape[1]
    y, yn, tmp, ya, yb = rw[0], rw[1], rw[2], rw[3], rw[4]
    flat = rw.reshape(5, 3 * n)
    yf, nf, tf, af, bf = flat[0], flat[1], flat[2], flat[3], flat[4]
    kf = k.reshape(7, 3 * n)
    k0, k1, k2, k3, k4, k5, k6 = k[0], k[1], k[2], k[3], k[4], k[5], k[6]
    bxy, ba, bb, bs = bw[0], bw[1], bw[2], bw[3]
    thr2 = thr * thr
    t_end = grid[-1]
    N = 3 * n
    for b in range(b0, b1):
        P = coef[b]
        for j in range(7):
            for q in range(N):
                kf[j, q] = 0.0
        for i in range(n):
            nu[i] = P[i, 0]
            for c in range(3):
                y[c, i] = y0[b, i, c]
        _place(kinds, bp, table, rows, t0, bs)
        bn, bd, bi, bj = _sweep(y, y, bs, bs, succ, of, extra)
        save_rows(y, n, frames, np.int64(0), b)
        nfev, nacc, nrej = 0, 0, 0
        t = 0.0
        f = np.int64(1)
        s = 1 if bn < thr2 * bd else 0
        h = 0.0
        if s == 0:
            _field(y, t0, succ, of, P, kinds, bp, table, rows, bxy, trig, k0)
            # Hairer's first step (scipy's select_initial_step, order 4)
            d0, d1 = 0.0, 0.0
            for q in range(N):
                sc = atol + abs(yf[q]) * rtol
                d0 += (yf[q] / sc) ** 2
                d1 += (kf[0, q] / sc) ** 2
            d0, d1 = math.sqrt(d0 / N), math.sqrt(d1 / N)
            h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
            h0 = min(h0, t_end)
            for q in range(N):
                tf[q] = yf[q] + h0 * kf[0, q]
            _field(tmp, t0 + h0, succ, of, P, kinds, bp, table, rows, bxy, trig, k1)
            d2 = 0.0
            for q in range(N):
                sc = atol + abs(yf[q]) * rtol
                d2 += ((kf[1, q] - kf[0, q]) / sc) ** 2
            d2 = math.sqrt(d2 / N) / h0
            flat1 = d1 <= 1e-15 and d2 <= 1e-15
            h1 = max(1e-6, h0 * 1e-3) if flat1 else (0.01 / max(d1, d2)) ** 0.2
            h = min(100 * h0, h1, t_end)
            nfev += 2
        rejected = False
        w = 0
        if s == 0 and not t_end <= _BIG:
            s, w = 2, STEP_NOT_FINITE
        while s == 0 and t < t_end:
            if not abs(h) <= _BIG:
                s, w = 2, STEP_NOT_FINITE
                break
            h = min(h, t_end - t)
            if not h > 10.0 * _EPS * max(abs(t), 1.0):
                s, w = 2, STEP_TOO_SMALL
                break
            ta = t0 + t
            for q in range(N):
                tf[q] = yf[q] + h * (_A21 * kf[0, q])
            _field(tmp, ta + _C2 * h, succ, of, P, kinds, bp, table, rows, bxy, trig, k1)
            for q in range(N):
                tf[q] = yf[q] + h * (_A31 * kf[0, q] + _A32 * kf[1, q])
            _field(tmp, ta + _C3 * h, succ, of, P, kinds, bp, table, rows, bxy, trig, k2)
            for q in range(N):
                tf[q] = yf[q] + h * (_A41 * kf[0, q] + _A42 * kf[1, q] + _A43 * kf[2, q])
            _field(tmp, ta + _C4 * h, succ, of, P, kinds, bp, table, rows, bxy, trig, k3)
            for q in range(N):
                tf[q] = yf[q] + h * (
                    _A51 * kf[0, q] + _A52 * kf[1, q] + _A53 * kf[2, q] + _A54 * kf[3, q]
                )
            _field(tmp, ta + _C5 * h, succ, of, P, kinds, bp, table, rows, bxy, trig, k4)
            for q in range(N):
                tf[q] = yf[q] + h * (
                    _A61 * kf[0, q] + _A62 * kf[1, q] + _A63 * kf[2, q] + _A64 * kf[3, q]
                    + _A65 * kf[4, q]
                )  # fmt: skip
            _field(tmp, ta + h, succ, of, P, kinds, bp, table, rows, bxy, trig, k5)
            for q in range(N):
                nf[q] = yf[q] + h * (
                    _B1 * kf[0, q] + _B3 * kf[2, q] + _B4 * kf[3, q] + _B5 * kf[4, q]
                    + _B6 * kf[5, q]
                )  # fmt: skip
            _field(yn, ta + h, succ, of, P, kinds, bp, table, rows, bxy, trig, k6)
            nfev += 6
            err = _error_norm(yf, nf, kf, h, rtol, atol)
            if not err <= 1.0:
                nrej += 1
                h *= max(_MIN_FACTOR, _SAFETY * err**-0.2) if err < np.inf else _MIN_FACTOR
                rejected = True
                continue
            nacc += 1
            t_new = t_end if t_end - t - h <= 4.0 * _EPS * t_end else t + h
            theta = 2.0
            _place(kinds, bp, table, rows, t0 + t_new, bxy)  # the beacons at the step's end
            if thr > 0.0 and _may_meet(y, yn, bs, bxy, nu, vb, h, thr, succ, of, extra):
                theta, mn, md, mi, mj = _locate(
                    yf, kf, ta, h, thr2, succ, of, extra, kinds, bp, table, rows,
                    ya, yb, af, bf, ba, bb,
                )  # fmt: skip
                if theta >= 0.0:
                    s = 1
                    bn, bd, bi, bj = mn, md, mi, mj
                    t_new = t + theta * h
            if s == 0:
                sn, sd, si, sj = _sweep(y, yn, bs, bxy, succ, of, extra)
                if sn * bd < bn * sd:
                    bn, bd, bi, bj = sn, sd, si, sj
            while f < grid.size and grid[f] <= t_new:
                th = (grid[f] - t) / h
                if s == 1 and th >= theta:
                    save_rows(ya, n, frames, f, b)
                elif s == 0 and grid[f] >= t_new:
                    save_rows(yn, n, frames, f, b)
                else:
                    _dense(yf, kf, h, th, bf)
                    save_rows(yb, n, frames, f, b)
                f += 1
            if s == 1:
                _copy(af, yf)
                t = t_new
                break
            factor = _MAX_FACTOR if err == 0.0 else min(_MAX_FACTOR, _SAFETY * err**-0.2)
            if rejected:
                factor = min(1.0, factor)
            rejected = False
            _copy(nf, yf)
            for q in range(N):
                kf[0, q] = kf[6, q]
            _copy(bxy.reshape(-1), bs.reshape(-1))  # the next step starts at these
            t = t_new
            h *= factor
        for g in range(f, frames.shape[0]):
            save_rows(y, n, frames, g, b)
        status[b] = s
        why[b] = w
        stop_time[b] = t
        counts[b, 0], counts[b, 1], counts[b, 2] = nfev, nacc, nrej
        agents[b, 0], agents[b, 1] = bi, bj
        dist[b] = math.sqrt(bn / bd)


# -- drivers ------------------------------------------------------------------------------------
def _arrays(succ, of, enc):
    """The graph and the beacons' encoding as the kernels take them: int64 and float64,
    C-contiguous and writable (a read-only array is a numba type of its own: a second compile,
    and a miss of the shipped cache)."""
    return (
        np.array(succ, dtype=np.int64),
        np.array(of, dtype=np.int64),
        np.array(enc.kinds, dtype=np.int64),
        np.array(enc.params, dtype=np.float64),
        np.array(enc.table, dtype=np.float64),
        np.array(enc.rows, dtype=np.int64),
    )


def run_rk4(y0, raw, succ, of, enc, t0, dt, n_steps, every, thr2, extra, out, threads) -> None:
    """RK4 of the members of y0 (B, n, 3) with ``kernel_coefficients`` raw (B, n, 9) (folded
    by the law's fold) on the graph succ and beacons of (n,), enc (``system.beacons.Encoded``),
    from time t0; out from ``drivers.rk4_outputs``; on up to ``threads`` threads, a member
    per thread at a time."""
    n, graph = y0.shape[1], _arrays(succ, of, enc)
    K = graph[2].size
    args = (y0, _fold(raw), *graph, float(t0), dt, n_steps, every, thr2, extra, *out)

    if choose_kernel("rk4", y0.shape[0], n, threads) == "lanes":  # members innermost

        def groups(g0: int, g1: int, *args) -> None:
            rk4_lanes(g0, g1, *args, *lanes_workspace(n, K))

        _over_threads(groups, -(-y0.shape[0] // LANES), threads, args)
        return

    def members(b0: int, b1: int, *args) -> None:  # a workspace for each chunk
        rk4_members(b0, b1, *args, *rk4_workspace(n, K))

    _over_threads(members, y0.shape[0], threads, args)


def run_dopri5(y0, raw, succ, of, enc, vb, t0, grid, rtol, atol, thr, extra, out, threads):
    """Dormand-Prince of the members, arguments as :func:`run_rk4` with the beacons' speed
    bounds vb (K,) and the output times grid (S,) after t0; out from
    ``drivers.dopri5_outputs``."""
    n, graph = y0.shape[1], _arrays(succ, of, enc)
    K = graph[2].size
    bound = np.array(vb, dtype=np.float64)
    args = (y0, _fold(raw), *graph, bound, float(t0), grid, rtol, atol, thr, extra, *out)

    def members(b0: int, b1: int, *args) -> None:
        dopri5_members(b0, b1, *args, *dopri5_workspace(n, K))

    _over_threads(members, y0.shape[0], threads, args)
