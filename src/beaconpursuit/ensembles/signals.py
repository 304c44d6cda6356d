"""Numbers behind the outcome labels of :mod:`beaconpursuit.ensembles.classify`.

Private. States are (S, B, n, 3), time first, as the batched engine saves them; shapes
(..., n, 5) in the order of `Scalar_Shape_DEFN`. The window statistics, the settle time, the
period and the closest pair are compiled kernels, member after member with plain sequential
loops, so a member's numbers are the same bits whatever else is in the batch (and however a
sweep is cut into chunks). They run on one thread (no thread pool to wake on a busy machine)
and release the GIL. The shape variables in the kernels are those
of :func:`beaconpursuit.system.shape.shape_from_state` and the pure-shape variables those of
:func:`beaconpursuit.theory.pure_shape.pure_shape_from_shape` (tests compare them).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numba as nb
import numpy as np

from .._types import KAPPA, KAPPA_B, RHO, RHO_B, THETA, FloatArray, wrap_angle
from ..errors import BeaconPursuitError
from ..params import PursuitParams
from ..system.shape import shape_from_state
from ..theory.equilibria import Equilibrium, identify_equilibrium

__all__ = [
    "WINDOW_FIELDS",
    "candidate_keys",
    "final_shapes",
    "identify_settled",
    "min_pair_distance",
    "period_of",
    "settle_index",
    "shape_distance",
    "window_numbers",
    "window_start",
]

WINDOW_FIELDS = (
    "shape_spread",
    "rho_b_spread",
    "final_radius",
    "growth",
    "ordered",
    "monotonicity",
    "pure_shape_spread",
    "manifold_k",
    "manifold_distance",
)
"""Columns of the window kernel's output, in order."""

_TWO_PI = 2.0 * math.pi


_MIN_PER_THREAD = 32  # members per thread below which splitting the work costs more than it saves


def split_members(
    kernel: Callable[..., None], members: np.ndarray, out: np.ndarray, *args: Any
) -> None:
    """Run ``kernel(*args, members, out)`` over slices of the members on numba's thread count.

    The kernels release the GIL and fill one row of ``out`` per member, so each slice runs on
    its own Python thread; a member's row does not depend on the slicing.
    """
    threads = max(1, min(nb.get_num_threads(), members.size // _MIN_PER_THREAD))
    if threads == 1:
        kernel(*args, members, out)
        return
    kernel(*args, members[:0], out[:0])  # compile (or load) here, not in two threads at once
    edges = np.linspace(0, members.size, threads + 1).astype(int)
    with ThreadPoolExecutor(threads) as pool:
        jobs = [
            pool.submit(kernel, *args, members[lo:hi], out[lo:hi])
            for lo, hi in itertools.pairwise(edges)
        ]
        for job in jobs:
            job.result()


def window_start(times: FloatArray, window: float, min_frames: int) -> int:
    """Index of the first frame of the tail window (a fraction of the span, >= min_frames)."""
    t0, t1 = float(times[0]), float(times[-1])
    start = int(np.searchsorted(times, t1 - window * (t1 - t0), side="left"))
    return max(0, min(start, times.size - min_frames))


@nb.njit(cache=True, nogil=True)
def wrap_compiled(a):  # pragma: no cover - compiled
    return (a + np.pi) % _TWO_PI - np.pi  # wrap_angle: [-pi, pi), for any angle


@nb.njit(cache=True, nogil=True)
def near_angle(a):  # pragma: no cover - compiled
    """wrap_angle for a difference of two wrapped angles, in [-2 pi, 2 pi]: no fmod."""
    if a >= np.pi:
        return a - _TWO_PI
    if a < -np.pi:
        return a + _TWO_PI
    return a


@nb.njit(cache=True, nogil=True)
def _frame(st, t, b, bx, by, ang, head, out):  # pragma: no cover - compiled
    """Shape variables (n, 5) of frame t of member b into ``out``; False if undefined."""
    n = st.shape[2]
    for i in range(n):
        j = (i + 1) % n
        dx, dy = st[t, b, j, 0] - st[t, b, i, 0], st[t, b, j, 1] - st[t, b, i, 1]
        ex, ey = bx - st[t, b, i, 0], by - st[t, b, i, 1]
        out[i, 0] = np.hypot(dx, dy)
        out[i, 3] = np.hypot(ex, ey)
        if out[i, 0] == 0.0 or out[i, 3] == 0.0 or not np.isfinite(out[i, 0] + out[i, 3]):
            return False
        ang[i] = np.arctan2(dy, dx)
        # The heading is unwrapped (it grows while the agents circle): wrap it once, then every
        # difference below lies within 2 pi of [-pi, pi).
        head[i] = wrap_compiled(st[t, b, i, 2])
        out[i, 4] = near_angle(np.arctan2(ey, ex) - head[i])
    for i in range(n):
        out[i, 1] = near_angle(ang[i] - head[i])
        out[i, 2] = near_angle(near_angle(ang[(i - 1) % n] + np.pi) - head[i])
    return True


@nb.njit(cache=True, nogil=True)
def _pure(sh, z):  # pragma: no cover - compiled
    """Per-agent pure-shape variables (kappa_tilde, psi, phi_b, rho_tilde, rho_tilde_b)."""
    n = sh.shape[0]
    rho1 = sh[0, 0]
    for i in range(n):
        z[i, 0] = near_angle(sh[i, 1] - sh[(i + 1) % n, 1])
        z[i, 1] = near_angle(sh[i, 2] - sh[i, 1])
        z[i, 2] = near_angle(sh[i, 4] - sh[i, 1])
        z[i, 3] = sh[i, 0] / rho1
        z[i, 4] = sh[i, 3] / rho1


@nb.njit(cache=True, nogil=True)
def sign_of(x):  # pragma: no cover - compiled
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


@nb.njit(cache=True, nogil=True)
def track_frame(cur, fin, rb_min, rb_max, max_ang, max_len):  # pragma: no cover - compiled
    """Fold one frame's variables ``cur`` (n, 5) into a window's running numbers.

    Returns the largest angle change (columns 1, 2, 4) and length change (columns 0, 3)
    against the last frame ``fin`` so far, and the frame's sum of rho_b; widens the per-agent
    range of rho_b in ``rb_min`` and ``rb_max`` in place.
    """
    n = cur.shape[0]
    total = 0.0
    for i in range(n):
        for c in (1, 2, 4):
            max_ang = max(max_ang, abs(near_angle(cur[i, c] - fin[i, c])))
        for c in (0, 3):
            max_len = max(max_len, abs(cur[i, c] - fin[i, c]))
        rb_min[i] = min(rb_min[i], cur[i, 3])
        rb_max[i] = max(rb_max[i], cur[i, 3])
        total += cur[i, 3]
    return max_ang, max_len, total


@nb.njit(cache=True, nogil=True)
def window_row(row, logm, max_ang, max_len, scale, rb_min, rb_max, rb_sum):  # pragma: no cover
    """Columns 0-5 of :data:`WINDOW_FIELDS` into ``row``, from a window's running numbers and
    the log of its mean rho_b per frame ``logm`` (L,)."""
    L, n = logm.size, rb_min.size
    rb_range = 0.0
    for i in range(n):
        rb_range = max(rb_range, rb_max[i] - rb_min[i])
    # Means over the thirds of the window, split as numpy.array_split does.
    q, r = divmod(L, 3)
    g = np.zeros(3)
    start = 0
    for k in range(3):
        size = q + 1 if k < r else q
        for t in range(start, start + size):
            g[k] += logm[t]
        g[k] /= max(size, 1)
        start += size
    growth = g[2] - g[0]
    ordered = sign_of(g[1] - g[0]) * sign_of(g[2] - g[1]) > 0
    same = 0
    for t in range(L - 1):
        same += sign_of(logm[t + 1] - logm[t]) == sign_of(growth)
    row[0] = max(max_ang, max_len / scale)
    row[1] = rb_range / (rb_sum / (L * n))
    row[2] = scale
    row[3] = growth
    row[4] = 1.0 if ordered else 0.0
    row[5] = same / (L - 1) if L > 1 else 0.0


@nb.njit(cache=True, nogil=True)
def _window_member(st, b, bx, by, row):  # pragma: no cover - compiled
    L, n = st.shape[0], st.shape[2]
    ang, head = np.empty(n), np.empty(n)
    fin, cur = np.empty((n, 5)), np.empty((n, 5))
    zf, z = np.empty((n, 5)), np.empty((n, 5))
    row[:] = np.nan
    if not _frame(st, L - 1, b, bx, by, ang, head, fin):
        return
    scale = 0.0
    for i in range(n):
        scale += fin[i, 3]
    scale /= n
    _pure(fin, zf)
    rb_min, rb_max = fin[:, 3].copy(), fin[:, 3].copy()
    logm = np.empty(L)
    max_ang, max_len, max_pure, rb_sum = 0.0, 0.0, 0.0, 0.0
    for t in range(L):
        if not _frame(st, t, b, bx, by, ang, head, cur):
            return
        max_ang, max_len, total = track_frame(cur, fin, rb_min, rb_max, max_ang, max_len)
        rb_sum += total
        logm[t] = np.log(total / n)
        _pure(cur, z)
        for i in range(n):
            for c in range(3):
                max_pure = max(max_pure, abs(near_angle(z[i, c] - zf[i, c])))
            for c in range(3, 5):
                max_pure = max(max_pure, abs(z[i, c] - zf[i, c]) / abs(zf[i, c]))
    # Nearest pure-shape manifold M_k (eqn:invariantManifoldDefn) of the last frame.
    best_k, best_d = -1, np.inf
    for k in range(1, n):
        psi = (n - 2 * k) * np.pi / n
        d2 = 0.0
        for i in range(n):
            d2 += zf[i, 0] ** 2 + near_angle(zf[i, 1] - psi) ** 2
            d2 += near_angle(zf[i, 2] - 0.5 * psi) ** 2 + (zf[i, 3] - 1.0) ** 2
            d2 += (zf[i, 4] - 1.0 / (2.0 * np.sin(k * np.pi / n))) ** 2
        if np.sqrt(d2) < best_d:
            best_k, best_d = k, np.sqrt(d2)
    window_row(row, logm, max_ang, max_len, scale, rb_min, rb_max, rb_sum)
    row[6] = max_pure
    row[7] = best_k
    row[8] = best_d


@nb.njit(cache=True, nogil=True)
def _window(st, bx, by, members, out):  # pragma: no cover - compiled
    for jj in range(members.size):
        b = members[jj]
        _window_member(st, b, bx[b], by[b], out[jj])


def window_numbers(states: FloatArray, beacon: FloatArray, members: np.ndarray) -> dict:
    """Spreads, growth, monotonicity and pure-shape numbers of members over the window.

    Parameters
    ----------
    states : ndarray, shape (L, B, n, 3)
        The window's frames.
    beacon : ndarray, shape (B, 2)
    members : ndarray of int, shape (B',)
        Which members.

    Returns
    -------
    dict
        One array (B',) per name of :data:`WINDOW_FIELDS` (NaN for a member whose shape is
        undefined somewhere in the window).
    """
    st = np.ascontiguousarray(states, dtype=np.float64)
    bc = np.ascontiguousarray(beacon, dtype=np.float64)
    out = np.empty((members.size, len(WINDOW_FIELDS)))
    split_members(_window, np.asarray(members, np.int64), out, st, bc[:, 0].copy(), bc[:, 1].copy())
    numbers = {name: out[:, k] for k, name in enumerate(WINDOW_FIELDS)}
    numbers["ordered"] = out[:, 4] > 0.5
    numbers["manifold_k"] = np.where(np.isfinite(out[:, 7]), out[:, 7], -1).astype(np.int64)
    return numbers


def final_shapes(state: FloatArray, beacon: FloatArray) -> FloatArray:
    """Shape variables (B', n, 5) of last frames (B', n, 3); NaN where undefined."""
    try:
        return shape_from_state(state, beacon)
    except BeaconPursuitError:
        pass
    out = np.full((*state.shape[:-1], 5), np.nan)
    for b in range(state.shape[0]):
        try:
            out[b] = shape_from_state(state[b], beacon[b])
        except BeaconPursuitError:
            continue
    return out


@nb.njit(cache=True, nogil=True)
def _settle(st, bx, by, radius, tol, members, out):  # pragma: no cover - compiled
    S, n = st.shape[0], st.shape[2]
    for jj in range(members.size):
        out[jj] = 0
        b = members[jj]
        for t in range(S - 1, -1, -1):
            dev = 0.0
            for i in range(n):
                d = np.hypot(bx[b] - st[t, b, i, 0], by[b] - st[t, b, i, 1])
                dev = max(dev, abs(d / radius[jj] - 1.0))
            if dev > tol:
                out[jj] = min(t + 1, S - 1)
                break


def settle_index(
    states: FloatArray, beacon: FloatArray, members: np.ndarray, radius: FloatArray, tol: float
) -> np.ndarray:
    """First frame from which every rho_ib stays within ``tol`` (relative) of ``radius``."""
    st = np.ascontiguousarray(states, dtype=np.float64)
    bc = np.ascontiguousarray(beacon, dtype=np.float64)
    out = np.zeros(len(members), np.int64)
    rad = np.asarray(radius, np.float64)
    _settle(st, bc[:, 0].copy(), bc[:, 1].copy(), rad, float(tol), np.asarray(members, np.int64),
            out)  # fmt: skip
    return out


@nb.njit(cache=True, nogil=True)
def _min_pairs(r, members, out):  # pragma: no cover - compiled
    S, n = r.shape[0], r.shape[2]
    for jj in range(members.size):
        b = members[jj]
        best = np.inf
        for s in range(S):
            for i in range(n):
                for j in range(i + 1, n):
                    dx = r[s, b, j, 0] - r[s, b, i, 0]
                    dy = r[s, b, j, 1] - r[s, b, i, 1]
                    best = min(best, dx * dx + dy * dy)
        out[jj] = np.sqrt(best)


def min_pair_distance(states: FloatArray) -> FloatArray:
    """Smallest distance between any two agents over the frames; states (S, B, n, >=2) -> (B,)."""
    st = np.ascontiguousarray(states, dtype=np.float64)
    out = np.empty(st.shape[1])
    split_members(_min_pairs, np.arange(st.shape[1], dtype=np.int64), out, st)
    return out


def identify_settled(
    final_states: FloatArray,
    final_shapes: FloatArray,
    params: Sequence[PursuitParams],
    tol: float,
) -> list[tuple[Equilibrium | None, float, bool]]:
    """(equilibrium, distance, is a circle about the beacon) per settled member.

    Members sharing parameters and the candidate read off their shape (the reading of
    :func:`identify_equilibrium`: direction, sigma, m) share one identification; each member is
    then measured against that equilibrium, and only a member that does not match it is
    identified on its own.
    """
    results: list[tuple[Equilibrium | None, float, bool]] = [(None, math.inf, False)] * len(params)
    groups: dict[Any, list[int]] = {}
    for j, p in enumerate(params):
        groups.setdefault(p, []).append(j)
    for p, members in groups.items():
        sh = final_shapes[members]
        if not p.satisfies_a1_a3():
            # Theorem 1 needs A1-A3; without it, a settled run counts as circling when every
            # agent is at one distance from the beacon and moves tangentially.
            rb = sh[..., RHO_B]
            circle = (np.ptp(rb, axis=-1) / rb.mean(axis=-1) <= tol) & (
                np.abs(np.abs(wrap_angle(sh[..., KAPPA_B])) - 0.5 * math.pi).max(axis=-1) <= tol
            )
            for j, c in zip(members, circle.tolist(), strict=True):
                results[j] = (None, math.inf, bool(c))
            continue
        keys = candidate_keys(sh, p)
        by_key: dict[Any, list[int]] = {}
        for pos, key in enumerate(keys):
            by_key.setdefault(key, []).append(pos)
        for positions in by_key.values():
            rep = members[positions[0]]
            eq = identify_equilibrium(final_states[rep], p, tol=tol).equilibrium
            if eq is None:
                dists = np.full(len(positions), np.inf)
            elif eq.in_family:
                dists = np.full(len(positions), np.nan)  # a continuum: alpha* is per state
            else:
                dists = shape_distance(sh[positions], eq)
            for pos, d in zip(positions, dists.tolist(), strict=True):
                j = members[pos]
                if d <= tol or eq is None:
                    results[j] = (eq, d, False)
                else:  # not the group's equilibrium (or a family member): identify it alone
                    own = identify_equilibrium(final_states[j], p, tol=tol)
                    results[j] = (own.equilibrium, own.distance, False)
    return results


def candidate_keys(shapes: FloatArray, p: PursuitParams) -> list[tuple[Any, ...]]:
    """The (direction, sigma, m) that identify_equilibrium reads off each shape (G, n, 5)."""
    n = p.n
    s = np.where(np.sin(shapes[..., KAPPA_B]).mean(axis=-1) >= 0, 1, -1)
    beta = shapes[..., KAPPA] - p.alpha
    sig = np.where(np.cos(beta) >= 0, 1, -1)
    flip = 2 * (sig == 1).sum(axis=-1) < n
    sig[flip] = -sig[flip]
    M = (sig == 1).sum(axis=-1)
    folded = np.where(sig > 0, beta, math.pi - beta)
    a_est = np.arctan2(np.sin(folded).mean(axis=-1), np.cos(folded).mean(axis=-1))
    m0 = np.round(((2 * M - n) * a_est + float(p.alpha.sum())) / math.pi) - M + n
    m0 = np.where(n == 2 * M, 0, m0).astype(np.int64)
    return [
        (int(a), row.tobytes(), int(b))
        for a, row, b in zip(s, sig.astype(np.int8), m0, strict=True)
    ]


def shape_distance(shapes: FloatArray, eq: Equilibrium) -> FloatArray:
    """The metric of identify_equilibrium for shapes (G, n, 5) against one equilibrium."""
    diff = shapes - eq.shape
    ang = np.abs(wrap_angle(diff[..., [KAPPA, THETA, KAPPA_B]])).max(axis=(-2, -1))
    lengths = np.abs(diff[..., [RHO, RHO_B]]).max(axis=(-2, -1)) / eq.rho_b
    return np.maximum(ang, lengths)


@nb.njit(cache=True, nogil=True)
def autocorr_period(x, dt, res):  # pragma: no cover - compiled
    """Period and autocorrelation (``res[0]``, ``res[1]``) of signals ``x`` (n, L) sampled every
    ``dt``, as :func:`period_of` reads them; ``x`` is made mean-free in place."""
    n, L = x.shape
    for i in range(n):
        mean = 0.0
        for t in range(L):
            mean += x[i, t]
        mean /= L
        for t in range(L):
            x[i, t] -= mean
    half = L // 2
    r = np.empty(half + 1)
    for k in range(half + 1):
        s = 0.0
        for i in range(n):
            for t in range(L - k):
                s += x[i, t] * x[i, t + k]
        r[k] = s
    res[0], res[1] = np.nan, 0.0
    if not r[0] > 0:
        return
    var = r[0] / L
    for k in range(half + 1):
        r[k] = r[k] / (L - k) / var
    first = -1
    for k in range(half + 1):
        if r[k] < 0:
            first = k
            break
    if first < 0 or first >= half - 1:
        return
    k = first
    for j in range(first, half + 1):
        if r[j] > r[k]:
            k = j
    shift = 0.0
    if 0 < k < half:
        denom = r[k - 1] - 2.0 * r[k] + r[k + 1]
        if denom < 0:
            shift = 0.5 * (r[k - 1] - r[k + 1]) / denom
    res[0], res[1] = (k + shift) * dt, r[k]


@nb.njit(cache=True, nogil=True)
def _period_member(st, b, bx, by, dt, res):  # pragma: no cover - compiled
    L, n = st.shape[0], st.shape[2]
    x = np.empty((n, L))
    for i in range(n):
        for t in range(L):
            x[i, t] = np.hypot(bx - st[t, b, i, 0], by - st[t, b, i, 1])
    autocorr_period(x, dt, res)


@nb.njit(cache=True, nogil=True)
def _periods(st, bx, by, dt, members, out):  # pragma: no cover - compiled
    for jj in range(members.size):
        b = members[jj]
        _period_member(st, b, bx[b], by[b], dt, out[jj])


def period_of(
    states: FloatArray, beacon: FloatArray, members: np.ndarray, dt: float
) -> tuple[FloatArray, FloatArray]:
    """Period and autocorrelation of every agent's rho_ib over the window (L, B, n, 3).

    The unbiased autocorrelation r(k) = [sum_t x_t x_{t+k} / (L - k)] / [sum_t x_t^2 / L] of
    the mean-free signals, summed over agents; the period is the highest peak of r after its
    first zero crossing, within half the window (so that two periods fit), refined by a
    parabola through the peak and its neighbours. NaN and 0 where there is no such peak.
    """
    st = np.ascontiguousarray(states, dtype=np.float64)
    bc = np.ascontiguousarray(beacon, dtype=np.float64)
    out = np.empty((len(members), 2))
    args = (st, bc[:, 0].copy(), bc[:, 1].copy(), float(dt))
    split_members(_periods, np.asarray(members, np.int64), out, *args)
    return out[:, 0], out[:, 1]
