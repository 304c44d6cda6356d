r"""RK4 vectorised over agents: one member per thread ("member") or one ring over threads
("blocks") (private).

A step advances the ring block by block. A block of up to :data:`BLOCK` agents is copied with
a halo of five successors into a scratch array with one row of :data:`_ROW` numbers per field
(a compile-time stride, so the passes vectorise over agents), and the four RK4 stages run
fused on it: stage s evaluates one agent fewer than stage s - 1, because agent i needs its
successor, so the new state of the block and of one agent beyond comes out without any
temporary the size of the ring. The new state goes to a second buffer; the blocks read only
the old one, so they are independent, and the step commits by swapping the two buffers.
A ring of at most BLOCK agents runs as one block that wraps onto itself (a halo copy per
stage instead of recomputation).
The RK4 is the lifted one of ``arith.turn``: the sine and cosine of the headings are
computed once per step, when a block is loaded; the stages turn the heading vectors. When all
agents share one row of coefficients (:func:`uniform`, :func:`layout`), the rows P are loaded
once, not per block.

The "blocks" kernel runs tiles of these blocks (``blocks``), several steps at once.

The guard of a block (closest approach of each pursuit pair and of the beacon along the
straight step, finiteness, the step's turn against ``arith.TURN_MAX``) is written per
agent by a vectorised pass and reduced in agent order (:func:`_scan`, or a vectorised check
that gives the same result, :func:`_reduce`), then across blocks in block order, so that
the result and its ties do not depend on the number of threads. The order of candidates is
that of ``lanes`` (beacon 0, pair (0, 1), beacon 1, ..., pair (n-1, 0), then the
extra pairs), and every arithmetic operation is the same, so all kernels agree bitwise.

The small functions called from one or two places (``_block``, ``_load_coef``, ``_trig2``,
``_scan``, ``_combine``, ``_verdict``, ``_ring_stages``, ``_wrap``) are inlined by numba
(``inline="always"``): each compiled function's module is linked into every caller and
optimised and code-generated again there, so each level fewer shortens the cold compile.

Nothing is allocated per step, and nothing in compiled code: the scratch, the state
buffers, the tiles' private rows and the per-block guard results are allocated in Python,
once per run or per chunk of members (:func:`member_workspace`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ...system.arith import fma, select, sincos
from ...system.laws import PAPER_LAW
from .arith import TURN_MAX, sweep_min2, turn

__all__ = [
    "BLOCK",
    "SCRATCH",
    "arrange",
    "blocks_of",
    "field_ring",
    "guard_blocks",
    "guard_step",
    "layout",
    "member_workspace",
    "rk4_members",
    "save_rows",
    "uniform",
    "workspace",
]

agent_rate = PAPER_LAW.field
"""The law's field of one agent that the kernels call (``generate.kernels`` binds another)."""

BLOCK = 256
"""Agents per block. A block's scratch (25 rows of 272 numbers, 54 KiB) stays in the L2 cache;
the passes of a stage stream each row once, and a ring of up to 256 agents is one block."""

_HALO = 5  # successors a block needs: one per stage, and one more for the guard
_ROW = 272  # >= BLOCK + _HALO rounded up to the vector width, plus one
# Rows. The stages alternate between two stage states (and their sines and cosines), so that
# no pass reads a row it writes: agent r reads entry r + 1, and an in-place update would
# limit the vector width to one entry of distance.
_YX, _YY, _YH = 0, 1, 2  # state at the step start
_AX, _AY, _AH = 3, 4, 5  # k1 + 2 k2 + 2 k3
_S1, _S2 = 6, 9  # stage states (x, y, h); S2 starts as y and ends as the new state
_T1, _T2 = 12, 14  # (sin, cos) of S1 and S2: their heading vectors (lifted RK4)
_P = 16  # 7 folded coefficients
_TY = 23  # (sin, cos) of the heading at the step start
_NF = 25
# The guard's per-agent rows reuse S1 and T1, dead by then.
_PN, _PD, _BN, _BD, _FL = 6, 7, 8, 12, 13
_BIG = 1.7976931348623157e308
_FAR = 1.0 + 2.0**-40  # "decisively farther" in _reduce
_V = 8  # entries per vector: passes run in chunks of _V with a constant trip count, which
# LLVM turns into full-width SIMD (a runtime trip count gets narrower vectors from its cost
# model); the chunks may run past the count into padding entries, which are never used.
# Guard result of a block or a step: (num, den, i, j, bad position, bad heading: 1.0 not
# finite, 0.5 a turn beyond TURN_MAX), and for a block the candidate that won (a hint for the
# next time, see _reduce).
_RES = 7
SCRATCH = _NF * _ROW
"""Numbers in one block's scratch array."""


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _rate(sc, r, s, t, bx, by):  # pragma: no cover - compiled
    """Field of entry r from the stage state at row s and its trigonometry at row t."""
    R = _ROW
    return agent_rate(
        sc[s * R + r], sc[(s + 1) * R + r], sc[t * R + r], sc[(t + 1) * R + r],
        sc[s * R + r + 1], sc[(s + 1) * R + r + 1], sc[t * R + r + 1], sc[(t + 1) * R + r + 1],
        bx, by,
        sc[_P * R + r], sc[(_P + 1) * R + r], sc[(_P + 2) * R + r], sc[(_P + 3) * R + r],
        sc[(_P + 4) * R + r], sc[(_P + 5) * R + r], sc[(_P + 6) * R + r],
    )  # fmt: skip


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _put(sc, r, s, t, x, y, sn, cs):  # pragma: no cover - compiled
    """Entry r of the stage state at row s, and its heading vector (sn, cs) at row t. The
    stage's heading (row s + 2) is never read: the field takes the heading vector."""
    R = _ROW
    sc[s * R + r] = x
    sc[(s + 1) * R + r] = y
    sc[t * R + r] = sn
    sc[(t + 1) * R + r] = cs


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _load(sc, ys, a, cnt, cfk, coefs):  # pragma: no cover - compiled
    """Agents a, a+1, ... (mod n) of the state rows ys (3, n) into the rows y and S2, with
    the heading vectors T2 = TY, and if ``coefs`` != 0 the block's arranged coefficients cfk
    (7, _ROW) into P: at least ``cnt`` entries, and as many more as the vector chunks of the
    passes read."""
    R = _ROW
    n = ys.shape[1]
    cnt = (cnt + _V - 1) // _V * _V + 1
    r = 0
    while r < cnt:
        i = a + r
        while i >= n:
            i -= n
        run = min(cnt - r, n - i)  # a stretch that does not wrap
        for c in range(3):
            # views, so that the copies index from zero and vectorise
            src = ys[c, i : i + run]
            y_dst = sc[c * R + r : c * R + r + run]
            s_dst = sc[(_S2 + c) * R + r : (_S2 + c) * R + r + run]
            for k in range(run):
                y_dst[k] = src[k]
                s_dst[k] = src[k]
        r += run
    if coefs != 0:
        _load_coef(sc, cfk, cnt)
    _trig2(sc, cnt)


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _load_coef(sc, cfk, cnt):  # pragma: no cover - compiled
    """The first ``cnt`` entries of a block's arranged coefficients cfk (7, _ROW) into P."""
    R = _ROW
    for c in range(7):
        for k in range(min(cnt, _ROW)):
            sc[(_P + c) * R + k] = cfk[c, k]


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _trig2(sc, cnt):  # pragma: no cover - compiled
    """T2 = TY = (sin, cos) of the heading of S2, entries 0 .. cnt-1 (whole vector chunks)."""
    R = _ROW
    for c in range((cnt + _V - 1) // _V):
        for v in range(_V):
            r = c * _V + v
            sn, cs = sincos(sc[(_S2 + 2) * R + r])
            sc[_T2 * R + r] = sn
            sc[(_T2 + 1) * R + r] = cs
            sc[_TY * R + r] = sn
            sc[(_TY + 1) * R + r] = cs


@nb.njit(cache=True, nogil=True, error_model="numpy")
def arrange(coef, rows, out):  # pragma: no cover - compiled
    """Folded coefficients coef (>= rows, 7) as block rows into out (blocks, 7, _ROW): entry r
    of block k is agent (k BLOCK + r) mod rows, so that a block reads its halo without
    wrapping (rows = 1 and one block: the first row alone, see :func:`layout`)."""
    for k in range(out.shape[0]):
        for r in range(_ROW):
            i = (k * BLOCK + r) % rows
            for c in range(7):
                out[k, c, r] = coef[i, c]


def uniform(coef) -> np.ndarray:
    """Per member of coef (B, n, k), folded (k = 7) or raw (k = 9, ``kernel_coefficients``):
    do all its agents' rows have the same bits? Then :func:`layout` arranges one row, and no
    block copies its coefficients.

    A table broadcast over the agents (stride 0: one row, ``kernel_coefficients(...,
    broadcast=True)``) is uniform without a look at its rows; one broadcast over the members
    is looked at once, for all of them.
    """
    B = coef.shape[0]
    if coef.strides[1] == 0:
        return np.ones(B, dtype=np.bool_)
    if B > 1 and coef.strides[0] == 0:
        return np.repeat(uniform(coef[:1]), B)
    bits = np.ascontiguousarray(coef).view(np.int64)
    if bits.shape[1] <= _UNIFORM_ROWS:
        return (bits == bits[:, :1]).all(axis=(1, 2))
    # a large ring compiled, a chunk of rows at a time: no table of booleans as large as its
    # own, and a mixed ring stops at its first differing chunk; a read-only table is a numba
    # type of its own (a second compile, and a miss of the cache that `pip install` ships)
    same = np.ones(bits.shape[0], dtype=np.bool_)
    _same_rows(bits if bits.flags.writeable else bits.copy(), same)
    return same


_UNIFORM_ROWS = 4096


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _same_rows(bits, same):  # pragma: no cover - compiled
    """:func:`uniform` of the bits (B, n, k) of a table: same (B,), all True on entry, is
    cleared where a member's rows differ."""
    B, n, w = bits.shape
    for b in range(B):
        first = bits[b, 0]
        for a in range(0, n, _UNIFORM_ROWS):
            diff = 0
            for i in range(a, min(a + _UNIFORM_ROWS, n)):  # no early exit: it vectorises
                for c in range(w):
                    diff |= bits[b, i, c] ^ first[c]
            if diff != 0:
                same[b] = False
                break


def blocks_of(n: int) -> int:
    """Blocks of a ring of n agents."""
    return -(-n // BLOCK)


def layout(coef: np.ndarray, same: bool) -> np.ndarray:
    """The kernels' table of folded coefficients coef (n, 7) in block rows (blocks, 7,
    _ROW) (:func:`arrange`), or of the first row alone (one block) when all rows are the same
    (``same``, from :func:`uniform`)."""
    n = coef.shape[0]
    out = np.empty((1 if same else blocks_of(n), 7, _ROW))
    arrange(coef, 1 if same else n, out)
    return out


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _stage_chunk(sc, c, bx, by, h, first, s, t, so, to):  # pragma: no cover - compiled
    """Vector chunk c of a stage from (s, t) to (so, to); acc = k (first != 0) or acc + 2 k."""
    R = _ROW
    for v in range(_V):
        r = c * _V + v
        kx, ky, kh = _rate(sc, r, s, t, bx, by)
        ax, ay, ah = sc[_AX * R + r], sc[_AY * R + r], sc[_AH * R + r]
        # acc = k at the first stage, acc + 2 k after (2 k is exact: the fma has its bits)
        f1 = first != 0.0
        w2 = select(f1, 1.0, 2.0)
        sc[_AX * R + r] = fma(w2, kx, select(f1, -0.0, ax))
        sc[_AY * R + r] = fma(w2, ky, select(f1, -0.0, ay))
        sc[_AH * R + r] = fma(w2, kh, select(f1, -0.0, ah))
        sn, cs = turn(
            sc[_TY * R + r], sc[(_TY + 1) * R + r], sc[t * R + r], sc[(t + 1) * R + r], h, kh
        )
        _put(sc, r, so, to, fma(h, kx, sc[_YX * R + r]), fma(h, ky, sc[_YY * R + r]), sn, cs)


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _stage_pass(sc, cnt, bx, by, h, first, s, t, so, to):  # pragma: no cover - compiled
    for c in range((cnt + _V - 1) // _V):
        _stage_chunk(sc, c, bx, by, h, first, s, t, so, to)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _stage_12(sc, cnt, bx, by, h):  # pragma: no cover - compiled
    """Stage 2: k from S1; acc += 2 k; S2 = y + h k."""
    _stage_pass(sc, cnt, bx, by, h, 0.0, _S1, _T1, _S2, _T2)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _stage_21(sc, cnt, bx, by, h, first):  # pragma: no cover - compiled
    """Stages 1 and 3: k from S2; acc = k (first != 0) or acc + 2 k; S1 = y + h k.

    ``first`` is a float so that numba compiles one version, not one per literal flag.
    """
    _stage_pass(sc, cnt, bx, by, h, first, _S2, _T2, _S1, _T1)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _field_pass(sc, cnt, bx, by):  # pragma: no cover - compiled
    """The field alone: acc = k of the loaded state (y), for entries 0 .. cnt-1."""
    R = _ROW
    for c in range((cnt + _V - 1) // _V):
        for v in range(_V):
            r = c * _V + v
            kx, ky, kh = _rate(sc, r, _YX, _TY, bx, by)
            sc[_AX * R + r] = kx
            sc[_AY * R + r] = ky
            sc[_AH * R + r] = kh


@nb.njit(cache=True, nogil=True, error_model="numpy")
def field_ring(sc, ys, cfb, bx, by, ks):  # pragma: no cover - compiled
    """The closed-loop field ks (3, n) of the whole ring at the state rows ys (3, n), block by
    block; cfb (blocks, 7, _ROW) from :func:`arrange`."""
    R = _ROW
    n = ys.shape[1]
    for b in range(cfb.shape[0]):
        a = b * BLOCK
        m = min(BLOCK, n - a)
        _load(sc, ys, a, m + 1, cfb[b], cfb.shape[0] > 0)  # not a literal: one _load
        _field_pass(sc, m, bx, by)
        for c in range(3):
            for r in range(m):
                ks[c, a + r] = sc[(_AX + c) * R + r]


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _last_chunk(sc, c, bx, by, h6):  # pragma: no cover - compiled
    R = _ROW
    for v in range(_V):
        r = c * _V + v
        kx, ky, kh = _rate(sc, r, _S1, _T1, bx, by)
        sc[_S2 * R + r] = fma(h6, sc[_AX * R + r] + kx, sc[_YX * R + r])
        sc[(_S2 + 1) * R + r] = fma(h6, sc[_AY * R + r] + ky, sc[_YY * R + r])
        sc[(_S2 + 2) * R + r] = fma(h6, sc[_AH * R + r] + kh, sc[_YH * R + r])


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _last(sc, cnt, bx, by, h6):  # pragma: no cover - compiled
    """Stage 4: k4 from S1; the new state S2 = y + h6 (acc + k4)."""
    for c in range((cnt + _V - 1) // _V):
        _last_chunk(sc, c, bx, by, h6)


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _wrap(sc, n, s):  # pragma: no cover - compiled
    """Ring mode: the halo entry n of stage state s (S1 or S2) and its trig repeats entry 0."""
    R = _ROW
    t = _T1 if s == _S1 else _T2
    for f in (s, s + 1, s + 2, t, t + 1):
        sc[f * R + n] = sc[f * R]


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _cand_chunk(sc, c, bx, by):  # pragma: no cover - compiled
    """Per agent r of chunk c: swept distances of the beacon and of the pair (r, r+1), flags."""
    R = _ROW
    for v in range(_V):
        r = c * _V + v
        x0, y0 = sc[_YX * R + r], sc[_YY * R + r]
        x1, y1 = sc[_S2 * R + r], sc[(_S2 + 1) * R + r]
        num, den = sweep_min2(bx - x0, by - y0, bx - x1, by - y1)
        sc[_BN * R + r] = num
        sc[_BD * R + r] = den
        num, den = sweep_min2(
            sc[_YX * R + r + 1] - x0, sc[_YY * R + r + 1] - y0,
            sc[_S2 * R + r + 1] - x1, sc[(_S2 + 1) * R + r + 1] - y1,
        )  # fmt: skip
        sc[_PN * R + r] = num
        sc[_PD * R + r] = den
        bad_pos = not ((abs(x1) <= _BIG) & (abs(y1) <= _BIG))
        # the step's turn: not finite (False in both compares) exactly when the new heading
        # is not, since the heading at the step's start is finite
        dh = abs(sc[(_S2 + 2) * R + r] - sc[_YH * R + r])
        head = select(dh <= _BIG, select(dh <= TURN_MAX, 0.0, 0.5), 1.0)
        sc[_FL * R + r] = (2.0 if bad_pos else 0.0) + head


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _candidates(sc, cnt, bx, by):  # pragma: no cover - compiled
    """Per agent r < cnt: swept distances of the beacon and of the pair (r, r+1), flags."""
    for c in range((cnt + _V - 1) // _V):
        _cand_chunk(sc, c, bx, by)


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _scan(sc, cnt, a, n, res):  # pragma: no cover - compiled
    """The closest candidate of agents a .. a+cnt-1 (beacon, then the pair), in order: a
    candidate replaces the closest so far if num * bd < bn * den (the first of ties wins)."""
    R = _ROW
    bn, bd, bi, bj, key = np.inf, 1.0, -1, -1, -1.0
    for r in range(cnt):
        i = a + r
        num, den = sc[_BN * R + r], sc[_BD * R + r]
        if num * bd < bn * den:
            bn, bd, bi, bj, key = num, den, i, -1, 2.0 * r
        num, den = sc[_PN * R + r], sc[_PD * R + r]
        if num * bd < bn * den:
            j = i + 1 if i + 1 < n else 0
            bn, bd, bi, bj, key = num, den, min(i, j), max(i, j), 2.0 * r + 1.0
    res[0], res[1], res[2], res[3], res[6] = bn, bd, bi, bj, key


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _reduce(sc, cnt, a, n, res):  # pragma: no cover - compiled
    """The closest candidate of agents a .. a+cnt-1 and the flags into res: :func:`_scan`'s
    result, checked in one vectorised pass in the common case.

    res[6] holds the candidate (2 r, or 2 r + 1 for the pair) that won the last time this
    res was used, w. If every other candidate c is decisively farther as computed,
    num_c bd > (bn den_c) (1 + 2^-40), then the scan's comparisons of c with w and of w
    with the closest before it go the same way whatever else happens, and the scan ends
    at w. Otherwise (another winner, near ties, non-finite values) the scan runs.
    """
    R = _ROW
    hint = res[6]
    ok = (hint >= 0.0) & (hint < 2.0 * cnt)
    k = int(hint) if ok else 0
    r = k // 2
    wn = sc[(_PN if k % 2 else _BN) * R + r]
    wd = sc[(_PD if k % 2 else _BD) * R + r]
    ok = ok & (wn < np.inf) & (wd > 0.0) & (wd < np.inf)
    near, pos, head, fast = 0, 0, 0, 0
    for r in range(cnt):
        far_b = sc[_BN * R + r] * wd > (wn * sc[_BD * R + r]) * _FAR
        far_p = sc[_PN * R + r] * wd > (wn * sc[_PD * R + r]) * _FAR
        near += (0 if far_b else 1) + (0 if far_p else 1)
        fl = sc[_FL * R + r]
        pos += 1 if fl >= 2.0 else 0
        head += 1 if (fl == 1.0) | (fl == 3.0) else 0
        fast += 1 if (fl == 0.5) | (fl == 2.5) else 0
    res[4] = 1.0 if pos > 0 else 0.0
    res[5] = 1.0 if head > 0 else (0.5 if fast > 0 else 0.0)
    if not ok or near != 1:
        _scan(sc, cnt, a, n, res)
        return
    i = a + k // 2
    if k % 2 == 0:
        res[0], res[1], res[2], res[3] = wn, wd, i, -1
    else:
        j = i + 1 if i + 1 < n else 0
        res[0], res[1], res[2], res[3] = wn, wd, min(i, j), max(i, j)


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _ring_stages(sc, n, bx, by, dt):  # pragma: no cover - compiled
    """Ring mode (the whole ring of n agents in one block): the four stages from y to the new
    state in S2, every stage over the n agents, the halo entry n wrapped after each."""
    h2, h6 = 0.5 * dt, dt / 6.0
    _stage_21(sc, n, bx, by, h2, 1.0)
    _wrap(sc, n, np.int64(_S1))
    _stage_12(sc, n, bx, by, h2)
    _wrap(sc, n, np.int64(_S2))
    _stage_21(sc, n, bx, by, dt, 0.0)
    _wrap(sc, n, np.int64(_S1))
    _last(sc, n, bx, by, h6)
    _wrap(sc, n, np.int64(_S2))


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _block(sc, ys, a, ynews, w, cfb, k, m, n, bx, by, dt, res, guard):  # pragma: no cover
    """One RK4 step of the m first agents of block k of a ring of n (block mode): their state
    from the rows ys (3, .) at a, a+1, ... (mod ys.shape[1]; their successors follow), the new
    state into the rows ynews at w .. w+m-1, and if ``guard`` the guard into res. A uniform
    table cfb (one block, see :func:`layout`) is already in the rows P.

    ``guard`` is False for the successors that a tile recomputes (``blocks``): the
    tile that owns them guards them, and their shared result row made every tile's
    :func:`_reduce` miss its hint and scan.
    """
    R = _ROW
    # stage 1 reads one entry beyond its m + 4
    _load(sc, ys, a, m + 4, cfb[k if cfb.shape[0] > 1 else 0], cfb.shape[0] > 1)
    h2, h6 = 0.5 * dt, dt / 6.0
    _stage_21(sc, m + 4, bx, by, h2, 1.0)
    _stage_12(sc, m + 3, bx, by, h2)
    _stage_21(sc, m + 2, bx, by, dt, 0.0)
    _last(sc, m + 1, bx, by, h6)
    if guard:
        _candidates(sc, m, bx, by)
        _reduce(sc, m, k * BLOCK, n, res)
    for c in range(3):
        src = sc[(_S2 + c) * R : (_S2 + c) * R + m]
        dst = ynews[c, w : w + m]
        for r in range(m):
            dst[r] = src[r]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def guard_blocks(sc, ys, cfb, bx, by, res, k0, k1):  # pragma: no cover - compiled
    """The guard of the initial state ys (3, n) of blocks k0 .. k1-1 into res[k] (blocks,
    _RES) (a thread's share; :func:`guard_step` with ynews = ys then reduces them).

    y = S2 after loading: the straight step has length zero. cfb from :func:`layout`.
    """
    n = ys.shape[1]
    for k in range(k0, k1):
        a = k * BLOCK
        m = min(BLOCK, n - a)
        _load(sc, ys, a, m + 1, cfb[k if cfb.shape[0] > 1 else 0], cfb.shape[0] > 0)
        _candidates(sc, m, bx, by)
        _reduce(sc, m, a, n, res[k])


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _combine(res, blocks, ys, ynews, extra, out):  # pragma: no cover - compiled
    """Reduce the block results in block order, then add the pairs of ``extra`` (P, 2).

    ys, ynews (3, >= n): the state rows at the ends of the step.
    """
    bn, bd, bi, bj = np.inf, 1.0, -1.0, -1.0
    pos, head = 0.0, 0.0
    for k in range(blocks):
        if res[k, 0] * bd < bn * res[k, 1]:
            bn, bd, bi, bj = res[k, 0], res[k, 1], res[k, 2], res[k, 3]
        pos = max(pos, res[k, 4])
        head = max(head, res[k, 5])
    for p in range(extra.shape[0]):
        i, j = extra[p, 0], extra[p, 1]
        num, den = sweep_min2(
            ys[0, j] - ys[0, i], ys[1, j] - ys[1, i],
            ynews[0, j] - ynews[0, i], ynews[1, j] - ynews[1, i],
        )  # fmt: skip
        if num * bd < bn * den:
            bn, bd, bi, bj = num, den, float(i), float(j)
    out[0], out[1], out[2], out[3], out[4], out[5] = bn, bd, bi, bj, pos, head


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _verdict(g, thr2, best):  # pragma: no cover - compiled
    """Status of a step from its guard result g; updates best (num, den, i, j) in place.

    A non-finite position fails without a distance (it has none); otherwise a meeting wins
    over a non-finite heading, since the heading blows up because agents met, and that over
    a turn of more than TURN_MAX (g[5]: 1.0 a non-finite heading, 0.5 such a turn; status 3,
    "step_too_large").
    """
    if g[4] != 0.0:
        return 2
    if g[0] * best[1] < best[0] * g[1]:
        best[0], best[1], best[2], best[3] = g[0], g[1], g[2], g[3]
    if g[0] < thr2 * g[1]:
        return 1
    return 0 if g[5] == 0.0 else (2 if g[5] == 1.0 else 3)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def guard_step(res, ys, ynews, extra, thr2, g, best):  # pragma: no cover - compiled
    """Status of a step ys -> ynews from the block results res (blocks, _RES)."""
    _combine(res, res.shape[0], ys, ynews, extra, g)
    return _verdict(g, thr2, best)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def save_rows(rows, n, frames, f, b):  # pragma: no cover - compiled
    """frames[f, b] (n, 3) = the state rows (3, >= n), transposed."""
    for i in range(n):
        for c in range(3):
            frames[f, b, i, c] = rows[c, i]


def workspace(n: int, parts: int = 1, steps: int = 1):
    """Scratch (parts, ...), block results (steps, blocks + 1, _RES) (the last row stands in
    for the unguarded successors that ``blocks.rk4_arc`` recomputes), step result,
    best (num, den, i, j)."""
    blocks = blocks_of(n)
    return (
        np.zeros((parts, _NF * _ROW)),
        np.full((steps, blocks + 1, _RES), -1.0),
        np.empty(_RES),
        np.array([np.inf, 1.0, -1.0, -1.0]),
    )


def member_workspace(n: int) -> tuple[np.ndarray, ...]:
    """The workspace of one :func:`rk4_members` call on rings of n agents: scratch, state rows
    (2, 3, n), arranged coefficients (blocks, 7, _ROW), block results (blocks, _RES), step
    result (_RES,), best (4,). Allocated by the caller, so that numba compiles no allocation
    in the kernels (one overload for each kind of array, as in ``lanes``)."""
    blocks = blocks_of(n)
    return (
        np.empty(SCRATCH),
        np.empty((2, 3, n)),
        np.empty((blocks, 7, _ROW)),
        np.empty((blocks, _RES)),
        np.empty(_RES),
        np.empty(4),
    )


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _member(b, y0, coef, same, beacon, sc, ys, cfw, res, best):  # pragma: no cover - compiled
    """Set up member b in the workspace: its state rows ys (3, n), its coefficient table
    (:func:`layout`, a view of cfw), a zero scratch, res without hints, best reset; returns
    the table and the beacon."""
    n = y0.shape[1]
    for i in range(n):
        for c in range(3):
            ys[c, i] = y0[b, i, c]
    one = same[b]  # every row the same: one block of the first row
    cfb = cfw[: 1 if one else cfw.shape[0]]
    arrange(coef[b], 1 if one else n, cfb)
    for q in range(sc.size):
        sc[q] = 0.0
    for k in range(res.shape[0]):
        for c in range(_RES):
            res[k, c] = -1.0
    best[0], best[1], best[2], best[3] = np.inf, 1.0, -1.0, -1.0
    return cfb, beacon[b, 0], beacon[b, 1]


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _run_ring(
    b0,
    b1,
    y0,
    coef,
    same,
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
    dist,
    sc,
    rows,
    cfw,
    res,
    g,
    best,
):  # pragma: no cover - compiled
    """Members b0 .. b1-1 whose rings fit a block: the state stays in the scratch between
    steps. The loop over members is here, not in a caller: every compiled level optimises
    and generates again the code it calls. The workspace from
    :func:`member_workspace` follows the outputs."""
    R = _ROW
    n = y0.shape[1]
    ys = rows[0]
    for b in range(b0, b1):
        cfb, bx, by = _member(b, y0, coef, same, beacon, sc, ys, cfw, res, best)
        y_rows = sc[: 3 * R].reshape(3, R)
        s_rows = sc[_S2 * R : (_S2 + 3) * R].reshape(3, R)
        guard_blocks(sc, ys, cfb, bx, by, res, np.int64(0), res.shape[0])
        s = guard_step(res, ys, ys, extra, thr2, g, best)
        save_rows(s_rows, n, frames, np.int64(0), b)
        frame, step = np.int64(1), 0  # not literals: one compiled save_rows
        while s == 0 and step < n_steps:
            if step > 0:  # y = S2 and its trig; the first step has them from the load
                for c in range(3):
                    for r in range(n + 1):
                        sc[c * R + r] = sc[(_S2 + c) * R + r]
                _trig2(sc, n + 1)
            _ring_stages(sc, n, bx, by, dt)
            _candidates(sc, n, bx, by)
            _reduce(sc, n, np.int64(0), n, res[0])
            s = guard_step(res, y_rows, s_rows, extra, thr2, g, best)
            if s != 0:
                break
            step += 1
            if step % every == 0 or step == n_steps:
                save_rows(s_rows, n, frames, frame, b)
                frame += 1
        last = s_rows if s == 0 else y_rows
        for f in range(frame, frames.shape[0]):
            save_rows(last, n, frames, f, b)
        status[b], stop[b] = s, step
        agents[b, 0], agents[b, 1] = int(best[2]), int(best[3])
        dist[b] = math.sqrt(best[0] / best[1])


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _run_blocks(
    b0,
    b1,
    y0,
    coef,
    same,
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
    dist,
    sc,
    rows,
    cfw,
    res,
    g,
    best,
):  # pragma: no cover - compiled
    """Members b0 .. b1-1, each block after block on one thread (the loop over members here,
    as in :func:`_run_ring`; the workspace as there).

    One step at a time: the batches of steps in tiles of ``blocks`` (the "blocks"
    kernel) would save memory traffic beyond the cache, at a longer cold compile and a
    return to Python per batch.
    """
    n = y0.shape[1]
    blocks = res.shape[0]
    for b in range(b0, b1):
        ys, ynews = rows[0], rows[1]
        cfb, bx, by = _member(b, y0, coef, same, beacon, sc, ys, cfw, res, best)
        guard_blocks(sc, ys, cfb, bx, by, res, np.int64(0), res.shape[0])
        s = guard_step(res, ys, ys, extra, thr2, g, best)
        save_rows(ys, n, frames, np.int64(0), b)
        frame, step = np.int64(1), 0
        guard = n > 0  # not a literal: the same compiled _block as the tiles'
        if cfb.shape[0] == 1:
            _load_coef(sc, cfb[0], np.int64(_ROW))
        while s == 0 and step < n_steps:
            for k in range(blocks):
                a = k * BLOCK
                _block(sc, ys, a, ynews, a, cfb, k, min(BLOCK, n - a), n, bx, by, dt, res[k], guard)
            s = guard_step(res, ys, ynews, extra, thr2, g, best)
            if s != 0:
                break
            ys, ynews = ynews, ys
            step += 1
            if step % every == 0 or step == n_steps:
                save_rows(ys, n, frames, frame, b)
                frame += 1
        for f in range(frame, frames.shape[0]):
            save_rows(ys, n, frames, f, b)
        status[b], stop[b] = s, step
        agents[b, 0], agents[b, 1] = int(best[2]), int(best[3])
        dist[b] = math.sqrt(best[0] / best[1])


def rk4_members(b0: int, b1: int, y0: np.ndarray, *args) -> None:
    """Members b0 .. b1-1, one after another (a thread's share of an ensemble).

    Arguments as ``lanes.rk4_groups`` up to its outputs (not its workspace): y0
    (B, n, 3), folded coef (B, n, 7), ...,
    and ``same`` (B,) from :func:`uniform`. Rings of at most BLOCK agents stay in one block's
    scratch, larger ones go block by block; two compiled drivers, chosen here, so that the
    first run of a small ring does not also compile the block path (and the other way round).
    """
    run = _run_ring if y0.shape[1] <= BLOCK else _run_blocks
    run(b0, b1, y0, *args, *member_workspace(y0.shape[1]))
