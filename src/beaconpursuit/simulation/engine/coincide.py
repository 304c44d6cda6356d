r"""The start check's scan of the agents' positions (compiled): finite, coincident, on the beacon.

:func:`flag_members` reads a batch of states (B, n, 3) once and gives each member a code
(:data:`FINE`, :data:`NOT_FINITE`, :data:`COINCIDENT`, :data:`ON_BEACON` or :data:`UNSURE`);
``simulation.initial`` turns the first member that breaks a rule into its error. The test of
coincidence is exact and O(n): each position (x, y) is hashed from the bits of its coordinates,
-0.0 read as 0.0 (so the two compare as the same position, as ``==`` has them), and two
agents of the same hash are compared exactly.

* A member of fewer than :data:`LARGE_N` agents goes into one open-addressing table at most
  a quarter full (one pass over its agents). The members of a large batch are split among
  the threads.
* A larger member is scanned in two passes that stay in the caches: the agents are first
  bucketed by the top bits of their hashes (each thread its own share of the agents), then
  each bucket of about :data:`BUCKET` agents goes into a table of its own, in the core's
  cache (each thread its own share of the buckets). A bucket that fills up (only where many
  agents share a hash: in practice, share a position) leaves the member :data:`UNSURE`, for
  the caller's exact check.

The threads are plain Python threads over ``nogil`` functions, as in ``drivers``. Each function
is compiled for one signature: the states go in as a read-only C-contiguous view (a copy where
they are not C-contiguous), the beacons as a copy, so that the states of a frozen result or a
broadcast beacon compile nothing new.
"""

from __future__ import annotations

import contextlib
import math
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numba as nb
import numpy as np

__all__ = [
    "BUCKET",
    "COINCIDENT",
    "FINE",
    "LARGE_N",
    "NOT_FINITE",
    "ON_BEACON",
    "UNSURE",
    "flag_members",
]

FINE, NOT_FINITE, COINCIDENT, ON_BEACON, UNSURE = 0, 1, 2, 3, 4
"""Codes of a member: in this order of precedence, where a member breaks several rules.
UNSURE: finite, but neither coincident agents nor an agent on the beacon were ruled out."""

LARGE_N = 1 << 16
"""From this many agents a member is scanned in buckets (and on the threads)."""
BUCKET = 1 << 12
"""Agents per bucket (about) of a large member."""
THREAD_AGENTS = 1 << 17
"""Agents (over all members) per thread, at least: below, a thread costs more than it saves."""

_ZERO, _ONE, _TWO, _HALF = np.uint64(0), np.uint64(1), np.uint64(2), np.uint64(32)
_LOW32 = np.uint64(0xFFFFFFFF)
_LOW40 = (1 << 40) - 1


@nb.njit(cache=True, nogil=True, inline="always")
def _mix(z):  # pragma: no cover - compiled
    """splitmix64's finaliser: every bit of z moves every bit of the result."""
    z ^= z >> np.uint64(30)
    z *= np.uint64(0xBF58476D1CE4E5B9)
    z ^= z >> np.uint64(27)
    z *= np.uint64(0x94D049BB133111EB)
    z ^= z >> np.uint64(31)
    return z


@nb.njit(cache=True, nogil=True, inline="always")
def _hash(x, y):  # pragma: no cover - compiled
    """A 64-bit hash of the position (x, y), equal for equal positions (-0.0 as 0.0).

    The bits of y, turned by half a word, meet those of x: coordinates with few bits set (on
    a lattice) fill different halves, and (x, y) and (y, x) stay apart.
    """
    ux = np.float64(x + 0.0).view(np.uint64)  # -0.0 + 0.0 = 0.0
    uy = np.float64(y + 0.0).view(np.uint64)
    return _mix(ux ^ ((uy << np.uint64(32)) | (uy >> np.uint64(32))))


@nb.njit(cache=True, nogil=True, inline="always")
def _finite(x, y, h):  # pragma: no cover - compiled
    return np.isfinite(x) & np.isfinite(y) & np.isfinite(h)


@nb.njit(cache=True, nogil=True)
def scan_members(flat, n, beacon, codes, m0, m1):  # pragma: no cover - compiled
    """codes[m] for the members m0 <= m < m1 of the states ``flat`` (B n 3,), each member in
    one table.

    ``beacon`` (Bb, 2): Bb = 0 (no beacon test), 1 (one for all) or B (one per member). The
    table's entries carry the member's number beside the agent's, so that no member clears
    the one before.
    """
    k = 4
    while (1 << k) < 4 * n:
        k += 1
    mask = np.uint64((1 << k) - 1)
    table = np.zeros(1 << k, np.int64)
    nb_ = beacon.shape[0]
    for m in range(m0, m1):
        stamp = m + 1
        bx = beacon[min(m, nb_ - 1), 0] if nb_ else 0.0
        by = beacon[min(m, nb_ - 1), 1] if nb_ else 0.0
        base = np.uint64(3 * n * m)
        finite = True
        twin = False
        on = False
        for i in range(n):
            r = base + np.uint64(3 * i)
            x = flat[r]
            y = flat[r + _ONE]
            finite &= _finite(x, y, flat[r + _TWO])
            on |= (x == bx) & (y == by)
            if twin:
                continue
            j = _hash(x, y) & mask
            while True:
                q = table[j]
                if q >> 32 != stamp:
                    table[j] = (stamp << 32) | i
                    break
                a = base + np.uint64(3 * (q & 0xFFFFFFFF))
                if flat[a] == x and flat[a + _ONE] == y:
                    twin = True
                    break
                j = (j + _ONE) & mask
        if not finite:
            codes[m] = NOT_FINITE
        elif twin:
            codes[m] = COINCIDENT
        elif on and nb_:
            codes[m] = ON_BEACON


@nb.njit(cache=True, nogil=True)
def bucket_agents(flat, lo, hi, bx, by, keys, fill, part, bits, cap):  # pragma: no cover
    """Agents lo <= i < hi of one member's states ``flat`` (n 3,) into the buckets of ``part``:
    flags 1 (not finite), 2 (an agent at (bx, by)), 4 (a bucket overflowed: the buckets of
    the part are void).

    Bucket p of the part holds ``keys[(part 2**bits + p) cap + f]`` for f below its ``fill``:
    the low 32 bits of the hash (above) and i (below); p is the hash's top ``bits`` bits. A
    bucket that overflows writes on into the next (the last into its own last entry), so that
    the loop needs no test of its own. Unsigned indices: no test of a negative one either.
    """
    buckets = 1 << bits
    first = part * buckets
    for p in range(first, first + buckets):
        fill[p] = p * cap
    shift = np.uint64(64 - bits)
    start = np.uint64(first)
    last = np.uint64((first + buckets) * cap - 1)
    finite = True
    on = False
    for i in range(lo, hi):
        r = np.uint64(3 * i)
        x = flat[r]
        y = flat[r + _ONE]
        finite &= _finite(x, y, flat[r + _TWO])
        on |= (x == bx) & (y == by)
        z = _hash(x, y)
        p = start + (z >> shift if bits else _ZERO)
        f = fill[p]
        keys[min(f, last)] = (z << _HALF) | np.uint64(i)  # past its end: tested below
        fill[p] = f + _ONE
    full = False
    for p in range(first, first + buckets):
        full |= fill[p] > np.uint64((p + 1) * cap)
    return (0 if finite else 1) | (2 if on else 0) | (4 if full else 0)


@nb.njit(cache=True, nogil=True)
def bucket_twins(flat, keys, fill, parts, bits, cap, p0, p1, k):  # pragma: no cover
    """Whether two agents of one member's states ``flat`` (n 3,) in the buckets p0 <= p < p1
    (of every part) share a position: each bucket in a table of 2**k entries, stamped with the
    bucket's number."""
    buckets = 1 << bits
    mask = np.uint64((1 << k) - 1)
    table = np.zeros(1 << k, np.int64)
    for p in range(p0, p1):
        stamp = p + 1
        for part in range(parts):
            b = part * buckets + p
            for e in range(b * cap, np.int64(fill[b])):
                w = keys[e]
                tag = w >> _HALF
                j = tag & mask
                while True:
                    q = table[j]
                    if q >> 40 != stamp:
                        table[j] = (stamp << 40) | e
                        break
                    v = keys[np.uint64(q & _LOW40)]
                    if v >> _HALF == tag:
                        a = np.uint64(3) * (v & _LOW32)
                        i = np.uint64(3) * (w & _LOW32)
                        if a != i and flat[a] == flat[i] and flat[a + _ONE] == flat[i + _ONE]:
                            return True
                    j = (j + _ONE) & mask
    return False


def _large(flat: np.ndarray, beacon: np.ndarray, threads: int, pool: Any) -> int:
    """The code of one large member, its states ``flat`` (n 3,): bucketed, on ``threads``
    threads (``pool``: None for one)."""
    n = flat.size // 3
    bits = max(0, min(16, int(math.log2(n / BUCKET))))
    buckets = 1 << bits
    mean = n / (threads * buckets)
    cap = int(mean + 8.0 * math.sqrt(mean)) + 64  # a bucket overflows about 8 sigma out
    keys = np.empty(threads * buckets * cap, np.uint64)
    fill = np.empty(threads * buckets, np.uint64)
    k = max(4, math.ceil(math.log2(16.0 * n / buckets)))  # tables about 1/16 full
    bx, by = (float(beacon[0, 0]), float(beacon[0, 1])) if beacon.shape[0] else (math.nan,) * 2
    cuts = [n * t // threads for t in range(threads + 1)]
    split = [buckets * t // threads for t in range(threads + 1)]

    def agents(t: int) -> int:
        return int(bucket_agents(flat, cuts[t], cuts[t + 1], bx, by, keys, fill, t, bits, cap))

    def twins(t: int) -> bool:
        return bool(bucket_twins(flat, keys, fill, threads, bits, cap, split[t], split[t + 1], k))

    def run(fn: Any) -> list[Any]:  # part 0 in this thread, the others on the pool's
        if pool is None:
            return [fn(t) for t in range(threads)]
        futures = [pool.submit(fn, t) for t in range(1, threads)]
        return [fn(0), *(f.result() for f in futures)]

    flag = 0
    for f in run(agents):
        flag |= f
    if flag & 1:
        return NOT_FINITE
    if flag & 4:
        return UNSURE
    if any(run(twins)):
        return COINCIDENT
    return ON_BEACON if flag & 2 else FINE


def flag_members(s: np.ndarray, beacon: np.ndarray, threads: int | None = None) -> np.ndarray:
    """The code of each member of the states s (B, n, 3), shape (B,) int8.

    Parameters
    ----------
    s : ndarray, shape (B, n, 3)
        float64 (copied where it is not C-contiguous and aligned).
    beacon : ndarray, shape (0, 2), (1, 2) or (B, 2)
        float64: no beacon test, one beacon for all, or one per member.
    threads : int or None
        The most threads to use; None: numba's count (``numba.get_num_threads``).

    Returns
    -------
    ndarray, shape (B,), int8
        :data:`FINE`, :data:`NOT_FINITE`, :data:`COINCIDENT`, :data:`ON_BEACON` or
        :data:`UNSURE` for each member.
    """
    B, n = s.shape[0], s.shape[1]
    flat = (s.reshape(-1) if s.flags.c_contiguous and s.flags.aligned else s.flatten()).view()
    flat.flags.writeable = False  # one type for every input: read-only, C-contiguous
    points = np.array(beacon, dtype=np.float64, order="C").reshape(-1, 2)
    codes = np.zeros(B, np.int8)
    threads = nb.get_num_threads() if threads is None else threads
    use = max(1, min(threads, B * n // THREAD_AGENTS))
    large = n >= LARGE_N
    if not large and (use == 1 or B < 2):
        scan_members(flat, n, points, codes, 0, B)
        return codes
    with ThreadPoolExecutor(max_workers=use) if use > 1 else contextlib.nullcontext() as pool:
        if large:  # the threads share each member
            for m in range(B):
                member = flat[3 * n * m : 3 * n * (m + 1)]
                codes[m] = _large(member, points[min(m, points.shape[0] - 1) :][:1], use, pool)
        else:
            cuts = [B * t // use for t in range(use + 1)]
            list(pool.map(lambda t: scan_members(flat, n, points, codes, cuts[t], cuts[t + 1]),
                          range(use)))  # fmt: skip
    return codes
