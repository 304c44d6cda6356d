r"""Compiled kernels behind :mod:`beaconpursuit.theory.stability` (private).

One pass over a flat batch of parameter points evaluates, for the leftmost-branch circling
equilibrium of each point, everything a stability map needs: whether it exists, the largest real
part of its 3n - 1 shape-space eigenvalues, which mode k carries it, that eigenvalue's imaginary
part, and the corrected conditions of Theorem `THM:MAIN_Stability`.

Per point it solves the k = 0 quadratic :math:`y^2 + b y + \lambda a^2` and the cubic factors of
`Char_Poly_k_Factor` for k = 1..floor(n/2) (k and n - k have conjugate roots, so the same real
parts) in closed form (Cardano, then two Newton steps on the cubic to polish), in units of mu.
"""

from __future__ import annotations

import cmath
import math

import numba as nb
import numpy as np

__all__ = [
    "PARALLEL_MIN",
    "conditions_kernel",
    "conditions_point",
    "conditions_serial",
    "cubic_roots",
    "cubic_roots_batch",
    "hurwitz3",
    "leading_root",
    "leftmost_frame",
    "margin_kernel",
    "margin_point",
    "margin_scalar",
    "margin_serial",
    "mode_constants",
]

# Newton steps that polish the Cardano roots; two take them to rounding on simple roots.
_NEWTON_STEPS = 2
_OMEGA3 = complex(-0.5, math.sqrt(3.0) / 2.0)


@nb.njit(cache=True, nogil=True)
def leftmost_frame(m, n, alpha, alpha0):  # pragma: no cover - compiled
    """Mirror a clockwise equilibrium onto a counter-clockwise one.

    Returns (s, beta, alpha_e, alpha0_e): s = sign sin(m pi / n) (0 when there is no
    equilibrium), beta = m' pi / n in (0, pi) with m' = s m mod 2n, and the bearing offsets of
    the mirror image (the plane reflected: every angle changes sign).
    """
    mm = m % (2 * n)
    if mm == 0 or mm == n:
        return 0, 0.0, alpha, alpha0
    if mm < n:
        return 1, mm * math.pi / n, alpha, alpha0
    return -1, (2 * n - mm) * math.pi / n, -alpha, -alpha0


@nb.njit(cache=True, nogil=True)
def _polish(y, A, B, C):  # pragma: no cover - compiled
    """Newton steps on the cubic, each kept only if it lowers |p| (safe near multiple roots)."""
    p = ((y + A) * y + B) * y + C
    for _ in range(_NEWTON_STEPS):
        dp = (3.0 * y + 2.0 * A) * y + B
        if dp == 0j:
            break
        z = y - p / dp
        q = ((z + A) * z + B) * z + C
        if not abs(q) < abs(p):
            break
        y = z
        p = q
    return y


@nb.njit(cache=True, nogil=True)
def cubic_roots(A, B, C):  # pragma: no cover - compiled
    """The three roots of y^3 + A y^2 + B y + C (complex coefficients), by Cardano."""
    A3 = A / 3.0
    p = B - A * A3
    q = 2.0 * A3 * A3 * A3 - A3 * B + C
    disc = cmath.sqrt(0.25 * q * q + p * p * p / 27.0)
    w = -0.5 * q + disc
    w2 = -0.5 * q - disc
    if abs(w2) > abs(w):
        w = w2
    r = abs(w)
    if r == 0.0:  # a triple root
        return -A3, -A3, -A3
    # u = w^(1/3) in polar form; v = -p / (3u) = -p conj(u) / (3 |u|^2), without a division.
    c = r ** (1.0 / 3.0)
    t = math.atan2(w.imag, w.real) / 3.0
    e = complex(math.cos(t), math.sin(t))
    u = c * e
    v = (-p / (3.0 * c)) * e.conjugate()
    w1 = _OMEGA3.conjugate()
    return u + v - A3, _OMEGA3 * u + w1 * v - A3, w1 * u + _OMEGA3 * v - A3


@nb.njit(cache=True, nogil=True)
def leading_root(A, B, C):  # pragma: no cover - compiled
    """The root of y^3 + A y^2 + B y + C with the largest real part, polished."""
    r0, r1, r2 = cubic_roots(A, B, C)
    r = r0
    if r1.real > r.real:
        r = r1
    if r2.real > r.real:
        r = r2
    return _polish(r, A, B, C)


@nb.njit(cache=True, nogil=True, inline="always")
def hurwitz3(A, B, C):  # pragma: no cover - compiled
    """Whether every root of y^3 + A y^2 + B y + C (complex) has a negative real part.

    The conditions of `NeCeSSaRy_CONDn_MAIN` with a = 1, c~ - j c^ = A, d~ + j d^ = B,
    e~ - j e^ = C; they hold for any complex cubic. Checked against ``np.roots`` on 200,000
    seeded complex cubics, half of them with the leading real part between 1e-6 and 1e-2 from
    0 on either side (tests/test_errata_claims.py,
    ``test_hurwitz3_agrees_with_np_roots_on_random_complex_cubics``).
    """
    ct = A.real
    ch = -A.imag
    dt = B.real
    dh = B.imag
    et = C.real
    eh = -C.imag
    gam = ct * (ct * dt - ch * dh) - (dh * dh + ct * et)
    lmb = ct * (ch * et - ct * eh) + dh * et
    c2 = ct * (ct * dt - et) - dh * (ct * ch + dh)
    c3 = gam * gam * et + gam * lmb * dh - lmb * lmb * ct
    return ct > 0.0 and c2 > 0.0 and c3 > 0.0


@nb.njit(cache=True, nogil=True, inline="always")
def _mode_cubic(sk, ck, a, b, d, L, ca, cot):  # pragma: no cover - compiled
    """Cubic factor of `Char_Poly_k_Factor` (mu = 1) and the conditions, for one mode."""
    one = 1.0 - L
    s2 = sk * sk
    sc = sk * ck
    ct = b + a * one * s2 * cot
    ch = a * one * sc * cot
    dt = d * s2 + L * a * ck * ck
    dh = (L * a - d) * sc
    et = one * ca * s2
    eh = one * ca * sc
    gam = ct * (ct * dt - ch * dh) - a * (dh * dh + ct * et)
    lmb = ct * (ch * et - ct * eh) + a * dh * et
    c2 = ct * (ct * dt - a * et) - dh * (ct * ch + a * dh)
    c3 = gam * gam * et + gam * lmb * dh - lmb * lmb * ct
    ok = ct > 0.0 and c2 > 0.0 and c3 > 0.0
    return complex(ct, -ch), a * complex(dt, dh), a * a * complex(et, -eh), ok


@nb.njit(cache=True, nogil=True, inline="always")
def mode_constants(m, nn, hint):  # pragma: no cover - compiled
    """Trigonometry that depends only on (m, n, hint): cot(beta), sin/cos(pi/n), of hint."""
    s, beta, _, _ = leftmost_frame(m, nn, 0.0, 0.0)
    t = hint * math.pi / nn
    return (
        math.cos(beta) / math.sin(beta) if s != 0 else 0.0,  # s = 0: no equilibrium, unused
        math.sin(math.pi / nn),
        math.cos(math.pi / nn),
        math.sin(t),
        math.cos(t),
    )


@nb.njit(cache=True, nogil=True, inline="always")
def margin_point(L, alpha, alpha0, m, nn, hint, guess, consts):  # pragma: no cover - compiled
    """(margin, mode, freq, holds) of one point, in units of mu; margin NaN if no equilibrium.

    The leading eigenvalue over the k = 0 quadratic and the cubics k = 1..floor(n/2); holds is
    the corrected `NeCeSSaRy_CONDn_MAIN` (b > 0 at k = 0, the three inequalities at k >= 1).
    Mode ``hint`` is solved first (the neighbour's leading mode on a grid), by Newton from
    ``guess`` (the neighbour's root, in units of mu) when that lands on the leading root, which
    a shifted Hurwitz test certifies, else by Cardano; a later cubic whose shift by the best real
    part so far is Hurwitz cannot lead and is not solved. The last return value is the leading
    root of mode ``hint``, the next point's guess. ``consts`` is :func:`mode_constants`.
    """
    s, beta, al, a0 = leftmost_frame(m, nn, alpha, alpha0)
    ast = beta - al
    ca = math.cos(ast)
    a = math.cos(a0) + (1.0 / L - 1.0) * math.sin(ast)
    if s == 0 or not a > 0.0:
        return np.nan, -1, np.nan, False, 0j
    b = L * math.sin(a0) + (1.0 - L) * ca
    cot, s1, c1, s_hint, c_hint = consts
    d = a + (1.0 - L) * ca * cot
    # k = 0: x (x^2 + b x + lam a^2); the root 0 is the closure constraint g_0.
    disc = b * b - 4.0 * L * a * a
    if disc >= 0.0:
        best = 0.5 * (-b + math.sqrt(disc))
        best_im = 0.0
    else:
        best = -0.5 * b
        best_im = 0.5 * math.sqrt(-disc)
    best_k = 0
    ok = b > 0.0
    half = nn // 2
    lead = 0j
    if 1 <= hint <= half:
        A, B, C, _ = _mode_cubic(s_hint, c_hint, a, b, d, L, ca, cot)
        r = _newton_leading(guess, A, B, C) if guess != 0j else complex(np.nan, 0.0)
        if r != r:  # NaN: Newton did not certify a leading root
            r = leading_root(A, B, C)
        lead = r
        if r.real > best:
            best = r.real
            best_im = abs(r.imag)
            best_k = hint
    # (sin, cos)(k pi / n) by rotation: exact enough (error ~ k eps) and no trigonometry.
    sk = 0.0
    ck = 1.0
    for k in range(1, half + 1):
        sk, ck = sk * c1 + ck * s1, ck * c1 - sk * s1
        A, B, C, ok_k = _mode_cubic(sk, ck, a, b, d, L, ca, cot)
        ok = ok and ok_k
        if k == hint:
            continue
        # Skip the roots when the cubic shifted by the best so far is Hurwitz: then every root
        # lies left of it (a few flops instead of Cardano's transcendentals).
        sh = best
        As = A + 3.0 * sh
        Bs = B + sh * (2.0 * A + 3.0 * sh)
        Cs = C + sh * (B + sh * (A + sh))
        if not hurwitz3(As, Bs, Cs):
            r = leading_root(A, B, C)
            if r.real > best:
                best = r.real
                best_im = abs(r.imag)
                best_k = k
    return best, best_k, best_im, ok, lead


@nb.njit(cache=True, nogil=True, inline="always")
def _newton_leading(y, A, B, C):  # pragma: no cover - compiled
    """Newton from y; the root if it is the leading one (certified), else NaN."""
    for _ in range(8):
        p = ((y + A) * y + B) * y + C
        dp = (3.0 * y + 2.0 * A) * y + B
        if dp == 0j:
            return complex(np.nan, 0.0)
        step = p / dp
        y = y - step
        if abs(step) <= 1e-14 * (1.0 + abs(y)):
            break
    else:
        return complex(np.nan, 0.0)
    # every root left of Re y + delta <=> y leads (to delta)
    sh = y.real + 1e-12 * (1.0 + abs(y))
    As = A + 3.0 * sh
    Bs = B + sh * (2.0 * A + 3.0 * sh)
    Cs = C + sh * (B + sh * (A + sh))
    if hurwitz3(As, Bs, Cs):
        return y
    return complex(np.nan, 0.0)


@nb.njit(cache=True, parallel=True, nogil=True)
def margin_kernel(lam, alpha, alpha0, m, n, margin, mode, freq, holds):  # pragma: no cover
    """Leftmost-branch stability of a flat batch of points (units of mu; nu = 1).

    Inputs (P,) float64 lam, alpha, alpha0 and int64 m, n. Outputs (P,): margin (NaN where no
    equilibrium exists), mode (the k <= n/2 of the leading eigenvalue, -1 if none), freq (its
    imaginary part, taken >= 0), holds (see :func:`margin_point`). Contiguous chunks carry the
    leading mode from point to point as the hint.
    """
    P = lam.size
    chunks = min(P, 256)
    for c in nb.prange(chunks):
        _margin_run(lam, alpha, alpha0, m, n, margin, mode, freq, holds,
                    c * P // chunks, (c + 1) * P // chunks)  # fmt: skip


@nb.njit(cache=True, nogil=True, inline="always")
def conditions_point(L, alpha, alpha0, m, nn):  # pragma: no cover - compiled
    """(exists, holds) of one point: the corrected `NeCeSSaRy_CONDn_MAIN`, no roots."""
    s, beta, al, a0 = leftmost_frame(m, nn, alpha, alpha0)
    ast = beta - al
    ca = math.cos(ast)
    a = math.cos(a0) + (1.0 / L - 1.0) * math.sin(ast)
    if s == 0 or not a > 0.0:
        return False, False
    b = L * math.sin(a0) + (1.0 - L) * ca
    cot = math.cos(beta) / math.sin(beta)
    d = a + (1.0 - L) * ca * cot
    ok = b > 0.0
    s1 = math.sin(math.pi / nn)
    c1 = math.cos(math.pi / nn)
    sk = 0.0
    ck = 1.0
    for _k in range(1, nn // 2 + 1):
        if not ok:
            break
        sk, ck = sk * c1 + ck * s1, ck * c1 - sk * s1
        # inlined: LLVM drops the cubic's coefficients, which only the verdict does not need
        ok = _mode_cubic(sk, ck, a, b, d, L, ca, cot)[3]
    return True, ok


@nb.njit(cache=True, parallel=True, nogil=True)
def conditions_kernel(lam, alpha, alpha0, m, n, exists, holds):  # pragma: no cover - compiled
    """Only the corrected conditions of `THM:MAIN_Stability` (no roots): exists, holds (P,)."""
    for idx in nb.prange(lam.size):
        exists[idx], holds[idx] = conditions_point(
            lam[idx], alpha[idx], alpha0[idx], m[idx], n[idx]
        )


@nb.njit(cache=True, nogil=True)
def conditions_serial(lam, alpha, alpha0, m, n, exists, holds):  # pragma: no cover - compiled
    """:func:`conditions_kernel` on one thread (small batches: no thread start-up)."""
    for idx in range(lam.size):
        exists[idx], holds[idx] = conditions_point(
            lam[idx], alpha[idx], alpha0[idx], m[idx], n[idx]
        )


@nb.njit(cache=True, nogil=True)
def margin_serial(lam, alpha, alpha0, m, n, margin, mode, freq, holds):  # pragma: no cover
    """:func:`margin_kernel` on one thread (small batches: no thread start-up)."""
    _margin_run(lam, alpha, alpha0, m, n, margin, mode, freq, holds, 0, lam.size)


@nb.njit(cache=True, nogil=True)
def margin_scalar(L, alpha, alpha0, m, nn):  # pragma: no cover - compiled
    """(margin, mode, freq, holds) of one point (units of mu), for scalar callers."""
    g, k, w, ok, _ = margin_point(L, alpha, alpha0, m, nn, 1, 0j, mode_constants(m, nn, 1))
    return g, k, w, ok


@nb.njit(cache=True, nogil=True, inline="always")
def _margin_run(lam, alpha, alpha0, m, n, margin, mode, freq, holds, lo, hi):  # pragma: no cover
    """Points lo..hi-1 in order, carrying the leading mode and root from one to the next."""
    hint = 1
    guess = 0j
    last_m = -1
    last_n = -1
    consts = (0.0, 0.0, 0.0, 0.0, 0.0)
    for idx in range(lo, hi):
        if m[idx] != last_m or n[idx] != last_n:
            last_m = m[idx]
            last_n = n[idx]
            consts = mode_constants(last_m, last_n, hint)
            guess = 0j
        g, k, w, ok, lead = margin_point(
            lam[idx], alpha[idx], alpha0[idx], last_m, last_n, hint, guess, consts
        )
        margin[idx] = g
        mode[idx] = k
        freq[idx] = w
        holds[idx] = ok
        if k > 0 and k != hint:
            hint = k
            guess = 0j
            consts = mode_constants(last_m, last_n, hint)
        elif k >= 0:
            guess = lead


#: Batches smaller than this run on one thread.
PARALLEL_MIN = 4096


@nb.njit(cache=True, nogil=True)
def cubic_roots_batch(A, B, C, out):  # pragma: no cover - compiled
    """Roots of y^3 + A y^2 + B y + C for flat complex arrays; out (3, P), polished."""
    for i in range(A.size):
        r0, r1, r2 = cubic_roots(A[i], B[i], C[i])
        out[0, i] = _polish(r0, A[i], B[i], C[i])
        out[1, i] = _polish(r1, A[i], B[i], C[i])
        out[2, i] = _polish(r2, A[i], B[i], C[i])
