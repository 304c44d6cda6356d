r"""Dormand-Prince 5(4) with per-member step control, compiled (private; method "dopri5").

Each member runs its own adaptive loop (one member per thread at a time), with the classical
pair of Dormand and Prince (Hairer, Norsett and Wanner, *Solving ODEs I*, Sec. II.5): seven
stages, the last evaluated at the new state (first same as last), a fifth-order solution, an
embedded fourth-order error estimate, and the free-parameter dense output of order four that
scipy's ``RK45`` uses. Step control follows scipy: error norm the RMS of
err / (atol + rtol max(|y|, |y_new|)), safety 0.9, factors clipped to [0.2, 10] (at most 1
right after a rejection), first step by Hairer's heuristic. Non-finite trial steps are
rejected like too large ones; a step below ``10 eps max(1, |t|)`` fails the member, and so does a
step size or end time that is not finite (from a non-finite state, coefficient or tolerance).

Termination. Every comparison that ends the loop is written so that NaN fails it. Then each
attempt either stops the member, or is accepted (t grows by ``h > 10 eps max(1, |t|)``, so by at
least one ulp of t), or is rejected (h shrinks by 0.9 or more: at most ~7,100 rejections in a
row take the largest float below the smallest step): the loop ends for any input. A bound on
the attempts would only duplicate this argument, and one low enough to matter could stop an
ordinary long run.

The field is :func:`~.member.field_ring` (vectorised over agents), so this kernel
shares its arithmetic with the RK4 kernels.

Guard. A collision is possible within a step only if a guarded distance at one of its ends
is below the threshold plus half the distance the pair can close in the step (speeds are
constant, so |d/dt (r_j - r_i)| <= nu_i + nu_j). Only then the step is resampled at 16
points of the dense output: a sample inside the threshold is narrowed by bisection to the
time the distance crosses it, which is where the member stops (the event of scipy's
methods); a straight segment between two samples that dips inside (agents passing each other
between samples) is resampled the same way, up to three levels deeper. So agents cannot pass
through each other unseen, which scipy's event on the point distance can miss. The closest
approach reported is the smallest distance along the straight segments between step ends.

The functions that :func:`dopri5_members` calls once (the stages, the first step, the error
norm, the meeting test and its location) are inlined by numba (``inline="always"``): each
compiled level optimises and code-generates again the code it calls.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .arith import sweep_min2
from .member import _ROW, SCRATCH, arrange, blocks_of, field_ring, save_rows

__all__ = ["STEP_NOT_FINITE", "STEP_TOO_SMALL", "dopri5_members", "workspace"]

STEP_TOO_SMALL, STEP_NOT_FINITE = 2, 3
"""Why a member failed, in the kernel's ``why`` output (keys of ``integrate.FAILURES``; 0: it
did not fail, 1 is RK4's non-finite state): the step control took the step below
``10 eps max(1, |t|)``; the step size or the end time is not finite."""

_A21 = 1 / 5
_A31, _A32 = 3 / 40, 9 / 40
_A41, _A42, _A43 = 44 / 45, -56 / 15, 32 / 9
_A51, _A52, _A53, _A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
_A61, _A62, _A63, _A64, _A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
_B1, _B3, _B4, _B5, _B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
_E1, _E3, _E4, _E5, _E6, _E7 = (
    -71 / 57600, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40,
)  # fmt: skip
# Dense output y(t + theta h) = y + h sum_j K_j theta (P_j0 + theta (P_j1 + theta (...))).
_P10, _P11, _P12, _P13 = (
    1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432,
)  # fmt: skip
_P31, _P32, _P33 = 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799
_P41, _P42, _P43 = -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072
_P51, _P52, _P53 = (
    127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632,
)  # fmt: skip
_P61, _P62, _P63 = -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844
_P71, _P72, _P73 = 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_SAMPLES = 16
_EPS = 2.220446049250313e-16
_BIG = 1.7976931348623157e308


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _copy(src, dst):  # pragma: no cover - compiled
    """dst = src for flat arrays of one size. A slice assignment would compile numba's
    shape-mismatch error message (str, join, repr) into the kernel."""
    for q in range(src.size):
        dst[q] = src[q]


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _stages(
    yf, kf, h, sc, cf, bx, by, nf, tf, tmp, yn, k1, k2, k3, k4, k5, k6
):  # pragma: no cover - compiled
    """Stages 2-7 of a step h from the state yf (3n,) with kf[0] = f(y): the fifth-order
    state into nf and kf[6] = f(yn). kf (7, 3n) holds the stages flat, k1 .. k6 are the
    (3, n) views of its rows 1-6 and tmp, yn those of tf, nf (made once, by the caller: a view
    made in the step loop costs two atomic reference counts, a reshape a C call)."""
    N = yf.size
    for q in range(N):
        tf[q] = yf[q] + h * (_A21 * kf[0, q])
    field_ring(sc, tmp, cf, bx, by, k1)
    for q in range(N):
        tf[q] = yf[q] + h * (_A31 * kf[0, q] + _A32 * kf[1, q])
    field_ring(sc, tmp, cf, bx, by, k2)
    for q in range(N):
        tf[q] = yf[q] + h * (_A41 * kf[0, q] + _A42 * kf[1, q] + _A43 * kf[2, q])
    field_ring(sc, tmp, cf, bx, by, k3)
    for q in range(N):
        tf[q] = yf[q] + h * (_A51 * kf[0, q] + _A52 * kf[1, q] + _A53 * kf[2, q] + _A54 * kf[3, q])
    field_ring(sc, tmp, cf, bx, by, k4)
    for q in range(N):
        tf[q] = yf[q] + h * (
            _A61 * kf[0, q] + _A62 * kf[1, q] + _A63 * kf[2, q] + _A64 * kf[3, q] + _A65 * kf[4, q]
        )
    field_ring(sc, tmp, cf, bx, by, k5)
    for q in range(N):
        nf[q] = yf[q] + h * (
            _B1 * kf[0, q] + _B3 * kf[2, q] + _B4 * kf[3, q] + _B5 * kf[4, q] + _B6 * kf[5, q]
        )
    field_ring(sc, yn, cf, bx, by, k6)


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _error_norm(yf, nf, kf, h, rtol, atol):  # pragma: no cover - compiled
    """RMS of h sum_j E_j k_j / (atol + rtol max(|y|, |yn|)); inf if anything is not finite.
    States flat (3n,), kf (7, 3n)."""
    acc = 0.0
    for q in range(yf.size):
        e = h * (
            _E1 * kf[0, q]
            + _E3 * kf[2, q]
            + _E4 * kf[3, q]
            + _E5 * kf[4, q]
            + _E6 * kf[5, q]
            + _E7 * kf[6, q]
        )
        s = atol + rtol * max(abs(yf[q]), abs(nf[q]))
        acc += (e / s) ** 2
    norm = math.sqrt(acc / yf.size)
    return norm if abs(norm) <= _BIG else np.inf


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _dense(yf, kf, h, theta, of):  # pragma: no cover - compiled
    """The dense output at t + theta h of the step from yf (3n,) with stages kf (7, 3n), into
    of (3n,)."""
    t = theta
    b1 = t * (_P10 + t * (_P11 + t * (_P12 + t * _P13)))
    b3 = t * t * (_P31 + t * (_P32 + t * _P33))
    b4 = t * t * (_P41 + t * (_P42 + t * _P43))
    b5 = t * t * (_P51 + t * (_P52 + t * _P53))
    b6 = t * t * (_P61 + t * (_P62 + t * _P63))
    b7 = t * t * (_P71 + t * (_P72 + t * _P73))
    for q in range(yf.size):
        of[q] = yf[q] + h * (
            b1 * kf[0, q]
            + b3 * kf[2, q]
            + b4 * kf[3, q]
            + b5 * kf[4, q]
            + b6 * kf[5, q]
            + b7 * kf[6, q]
        )


@nb.njit(cache=True, nogil=True, error_model="numpy")
def _sweep(y0, y1, bx, by, extra):  # pragma: no cover - compiled
    """Closest approach along the straight path y0 -> y1: (num, den, i, j), j = -1 beacon.

    Candidates in the order of the RK4 kernels: beacon 0, pair (0, 1), ..., pair (n-1, 0),
    then the pairs of ``extra``.
    """
    n = y0.shape[1]
    bn, bd, bi, bj = np.inf, 1.0, -1, -1
    for i in range(n):
        num, den = sweep_min2(bx - y0[0, i], by - y0[1, i], bx - y1[0, i], by - y1[1, i])
        if num * bd < bn * den:
            bn, bd, bi, bj = num, den, i, -1
        j = i + 1 if i + 1 < n else 0
        num, den = sweep_min2(
            y0[0, j] - y0[0, i], y0[1, j] - y0[1, i], y1[0, j] - y1[0, i], y1[1, j] - y1[1, i]
        )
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


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _may_meet(y0, y1, nu, h, bx, by, thr, extra):  # pragma: no cover - compiled
    """False when no guarded distance can reach thr within the step (see the module notes).

    The tests are counted, not returned at the first that holds: a loop without an exit and
    with its neighbour at i + 1 (the pair (n-1, 0) apart) vectorises."""
    n = y0.shape[1]
    half = 0.5 * h
    hits = 0
    for i in range(n):
        reach = thr + half * nu[i]
        r2 = reach * reach
        dx, dy = bx - y0[0, i], by - y0[1, i]
        hits += dx * dx + dy * dy < r2
        dx, dy = bx - y1[0, i], by - y1[1, i]
        hits += dx * dx + dy * dy < r2
    for i in range(n - 1):
        reach = thr + half * (nu[i] + nu[i + 1])
        r2 = reach * reach
        dx, dy = y0[0, i + 1] - y0[0, i], y0[1, i + 1] - y0[1, i]
        hits += dx * dx + dy * dy < r2
        dx, dy = y1[0, i + 1] - y1[0, i], y1[1, i + 1] - y1[1, i]
        hits += dx * dx + dy * dy < r2
    pairs = extra.shape[0]
    for p in range(-1, pairs):  # -1: the pair (n-1, 0) that closes the ring
        i, j = (n - 1, 0) if p < 0 else (extra[p, 0], extra[p, 1])
        reach = thr + half * (nu[i] + nu[j])
        r2 = reach * reach
        dx, dy = y0[0, j] - y0[0, i], y0[1, j] - y0[1, i]
        hits += dx * dx + dy * dy < r2
        dx, dy = y1[0, j] - y1[0, i], y1[1, j] - y1[1, i]
        hits += dx * dx + dy * dy < r2
    return hits > 0


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _locate(yf, kf, h, bx, by, thr2, extra, ya, yb, af, bf):  # pragma: no cover - compiled
    """Where in the step the guard first fires: (theta, num, den, i, j), theta < 0 if never.

    The step is sampled at _SAMPLES points of the dense output. A sample inside the threshold
    is narrowed by bisection to the crossing; a straight segment between two samples that
    dips inside it (agents passing each other) is resampled the same way, three levels deep,
    and if still no sample is inside, the member stops at the segment's start. The member's
    last good state is left in ya. yf (3n,) and kf (7, 3n) as in :func:`_dense`; af, bf
    are the flat views of ya, yb (3, n).
    """
    lo, hi = 0.0, 1.0
    sn, sd, si, sj = np.inf, 1.0, -1, -1
    for _ in range(4):
        prev = lo
        _dense(yf, kf, h, prev, af)
        inside = False
        for s in range(1, _SAMPLES + 1):
            th = lo + (hi - lo) * s / _SAMPLES
            _dense(yf, kf, h, th, bf)
            pn, pd, _, _ = _sweep(yb, yb, bx, by, extra)
            if pn < thr2 * pd:  # the distance crosses thr in (prev, th]: bisect on it
                a, b = prev, th
                for _ in range(60):
                    mid = 0.5 * (a + b)
                    if mid <= a or mid >= b:
                        break
                    _dense(yf, kf, h, mid, bf)
                    mn, md, _, _ = _sweep(yb, yb, bx, by, extra)
                    if mn < thr2 * md:
                        b = mid
                    else:
                        a = mid
                _dense(yf, kf, h, a, af)
                mn, md, mi, mj = _sweep(ya, ya, bx, by, extra)
                return a, mn, md, mi, mj
            sn, sd, si, sj = _sweep(ya, yb, bx, by, extra)
            if sn < thr2 * sd:  # they pass each other between prev and th: look closer
                lo, hi = prev, th
                inside = True
                break
            _copy(bf, af)
            prev = th
        if not inside:
            return -1.0, np.inf, 1.0, -1, -1
    _dense(yf, kf, h, lo, af)
    return lo, sn, sd, si, sj


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _first_step(y, f0, sc, cf, bx, by, t_end, rtol, atol, tmp, f1):  # pragma: no cover - compiled
    """Hairer's heuristic for the first step (scipy's select_initial_step, order 4)."""
    yf, ff, tf = y.reshape(-1), f0.reshape(-1), tmp.reshape(-1)
    N = yf.size
    d0, d1 = 0.0, 0.0
    for q in range(N):
        s = atol + abs(yf[q]) * rtol
        d0 += (yf[q] / s) ** 2
        d1 += (ff[q] / s) ** 2
    d0, d1 = math.sqrt(d0 / N), math.sqrt(d1 / N)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, t_end)
    for q in range(N):
        tf[q] = yf[q] + h0 * ff[q]
    field_ring(sc, tmp, cf, bx, by, f1)
    f1f = f1.reshape(-1)
    d2 = 0.0
    for q in range(N):
        s = atol + abs(yf[q]) * rtol
        d2 += ((f1f[q] - ff[q]) / s) ** 2
    d2 = math.sqrt(d2 / N) / h0
    flat = d1 <= 1e-15 and d2 <= 1e-15
    h1 = max(1e-6, h0 * 1e-3) if flat else (0.01 / max(d1, d2)) ** 0.2
    return min(100 * h0, h1, t_end)


def workspace(n: int) -> tuple[np.ndarray, ...]:
    """The workspace of one :func:`dopri5_members` call on rings of n agents."""
    return (
        np.empty((5, 3, n)),
        np.empty((7, 3, n)),
        np.empty(SCRATCH),
        np.empty(n),
        np.empty((blocks_of(n), 7, _ROW)),
    )


@nb.njit(cache=True, nogil=True, error_model="numpy")
def dopri5_members(
    b0,
    b1,
    y0,
    coef,
    beacon,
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
    rows,
    k,
    sc,
    nu,
    cf,
):  # pragma: no cover - compiled
    """Members b0 .. b1-1 (a thread's share of an ensemble).

    y0 (B, n, 3), folded coef (B, n, 7), beacon (B, 2), grid (S,) output times from t0 = 0
    (increasing, grid[0] = 0); writes frames (S, B, n, 3), status (B,), stop_time (B,),
    counts (B, 3) = (nfev, accepted, rejected), agents (B, 2), dist (B,), why (B,) (0, or
    STEP_TOO_SMALL or STEP_NOT_FINITE where status is 2). The thread's
    workspace, from :func:`workspace`: state rows (5, 3, n), stages k (7, 3, n), scratch
    (SCRATCH,), speeds (n,), arranged coefficients (blocks, 7, _ROW) (:func:`arrange`);
    allocated by the caller, so that numba compiles no allocation here.
    """
    # The member's loop is written here, not in a callee: every compiled level re-optimises
    # the code it calls, so one level fewer shortens the cold compile.
    n = y0.shape[1]
    # Every view of the workspace is made here, once: in the step loop each view cost two
    # atomic reference counts and each reshape a C call, as much time as the arithmetic for
    # rings of 10 agents. The accepted state is copied into y (no swap of y and yn).
    y, yn, tmp, ya, yb = rows[0], rows[1], rows[2], rows[3], rows[4]
    flat = rows.reshape(5, 3 * n)
    yf, nf, tf, af, bf = flat[0], flat[1], flat[2], flat[3], flat[4]
    kf = k.reshape(7, 3 * n)
    k0, k1, k2, k3, k4, k5, k6 = k[0], k[1], k[2], k[3], k[4], k[5], k[6]
    for b in range(b0, b1):
        arrange(coef[b], n, cf)
        bx, by = beacon[b, 0], beacon[b, 1]
        thr2 = thr * thr
        t_end = grid[-1]
        for j in range(7):
            for q in range(3 * n):
                kf[j, q] = 0.0
        for q in range(sc.size):
            sc[q] = 0.0
        for i in range(n):
            nu[i] = coef[b, i, 0]
            for c in range(3):
                y[c, i] = y0[b, i, c]
        bn, bd, bi, bj = _sweep(y, y, bx, by, extra)
        save_rows(y, n, frames, np.int64(0), b)
        nfev, nacc, nrej = 0, 0, 0
        t = 0.0
        f = np.int64(1)  # not a literal: one compiled version of save_rows
        s = 1 if bn < thr2 * bd else 0
        h = 0.0
        if s == 0:
            field_ring(sc, y, cf, bx, by, k0)
            h = _first_step(y, k0, sc, cf, bx, by, t_end, rtol, atol, tmp, k1)
            nfev += 2
        rejected = False
        w = 0
        if s == 0 and not t_end <= _BIG:  # NaN or inf: no step reaches it
            s, w = 2, STEP_NOT_FINITE
        while s == 0 and t < t_end:
            if not abs(h) <= _BIG:  # NaN or inf (a first step from non-finite input)
                s, w = 2, STEP_NOT_FINITE
                break
            h = min(h, t_end - t)
            if not h > 10.0 * _EPS * max(abs(t), 1.0):
                s, w = 2, STEP_TOO_SMALL
                break
            _stages(yf, kf, h, sc, cf, bx, by, nf, tf, tmp, yn, k1, k2, k3, k4, k5, k6)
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
            if thr > 0.0 and _may_meet(y, yn, nu, h, bx, by, thr, extra):
                theta, mn, md, mi, mj = _locate(yf, kf, h, bx, by, thr2, extra, ya, yb, af, bf)
                if theta >= 0.0:
                    s = 1
                    bn, bd, bi, bj = mn, md, mi, mj
                    t_new = t + theta * h
            if s == 0:
                sn, sd, si, sj = _sweep(y, yn, bx, by, extra)
                if sn * bd < bn * sd:
                    bn, bd, bi, bj = sn, sd, si, sj
            # frames on the grid that this step covers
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
            for q in range(3 * n):
                kf[0, q] = kf[6, q]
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
