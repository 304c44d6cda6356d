r"""Numbers behind the outcome labels for any pursuit graph and any beacons: each agent's
shape in the frame of its own (moving) beacon.

Private. The kernels of :mod:`.signals` read the paper's ring and one fixed beacon per member;
these read a successor map s(i) and, per saved frame, the position of each agent's beacon b(i)
at that frame's time. Per agent i the variables are

.. math::
    \rho_i = |\mathbf r_{s(i)} - \mathbf r_i|, \quad
    \kappa_i = \angle(\mathbf r_{s(i)} - \mathbf r_i) - h_i, \quad
    \phi_i = h_{s(i)} - h_i, \quad
    \rho_{ib} = |\mathbf b_{b(i)}(t) - \mathbf r_i|, \quad
    \kappa_{ib} = \angle(\mathbf b_{b(i)}(t) - \mathbf r_i) - h_i

(an agent without a target reads its virtual target one unit ahead on its heading: rho_i = 1,
kappa_i = phi_i = 0). They are invariant under a rotation of the whole picture, and taken
relative to each agent's beacon: they stay constant exactly when every agent circles its
beacon (at a constant distance, hence moving tangentially in the beacon's frame) in a
formation that turns rigidly. Member after member with plain sequential loops, as in
:mod:`.signals`: a member's numbers do not depend on the rest of the batch.

Agent beacons are given as ``ab`` (T, n, 2) with T = 1 (at rest) or one row per frame, plus a
per-member offset ``off`` (B, 2): the beacon of agent i in frame t of member b is
``ab[t or 0, i] + off[b]``.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .._types import FloatArray
from .signals import (
    autocorr_period,
    near_angle,
    split_members,
    track_frame,
    window_row,
    wrap_compiled,
)

__all__ = ["general_period", "general_settle", "general_window"]

# Columns of the window kernel's output, as signals.WINDOW_FIELDS minus the pure shape.
_FIELDS = ("shape_spread", "rho_b_spread", "final_radius", "growth", "ordered", "monotonicity")


@nb.njit(cache=True, nogil=True)
def _beacon(ab, off, t, b, i):  # pragma: no cover - compiled
    tt = t if ab.shape[0] > 1 else 0
    return ab[tt, i, 0] + off[b, 0], ab[tt, i, 1] + off[b, 1]


@nb.njit(cache=True, nogil=True)
def _frame(st, t, b, ab, off, succ, head, out):  # pragma: no cover - compiled
    """Variables (n, 5) = (rho, kappa, phi, rho_b, kappa_b) of frame t of member b; False if
    undefined (an agent on its target or on its beacon)."""
    n = st.shape[2]
    for i in range(n):
        head[i] = wrap_compiled(st[t, b, i, 2])
    for i in range(n):
        j = succ[i]
        if j >= 0:
            dx, dy = st[t, b, j, 0] - st[t, b, i, 0], st[t, b, j, 1] - st[t, b, i, 1]
            out[i, 0] = np.hypot(dx, dy)
            out[i, 1] = near_angle(np.arctan2(dy, dx) - head[i])
            out[i, 2] = near_angle(head[j] - head[i])
        else:
            out[i, 0], out[i, 1], out[i, 2] = 1.0, 0.0, 0.0
        bx, by = _beacon(ab, off, t, b, i)
        ex, ey = bx - st[t, b, i, 0], by - st[t, b, i, 1]
        out[i, 3] = np.hypot(ex, ey)
        out[i, 4] = near_angle(np.arctan2(ey, ex) - head[i])
        if out[i, 0] == 0.0 or out[i, 3] == 0.0 or not np.isfinite(out[i, 0] + out[i, 3]):
            return False
    return True


@nb.njit(cache=True, nogil=True)
def _window_member(st, b, ab, off, succ, row):  # pragma: no cover - compiled
    L, n = st.shape[0], st.shape[2]
    head = np.empty(n)
    fin, cur = np.empty((n, 5)), np.empty((n, 5))
    row[:] = np.nan
    if not _frame(st, L - 1, b, ab, off, succ, head, fin):
        return
    scale = 0.0
    for i in range(n):
        scale += fin[i, 3]
    scale /= n
    rb_min, rb_max = fin[:, 3].copy(), fin[:, 3].copy()
    logm = np.empty(L)
    max_ang, max_len, rb_sum = 0.0, 0.0, 0.0
    for t in range(L):
        if not _frame(st, t, b, ab, off, succ, head, cur):
            return
        max_ang, max_len, total = track_frame(cur, fin, rb_min, rb_max, max_ang, max_len)
        rb_sum += total
        logm[t] = np.log(total / n)
    window_row(row, logm, max_ang, max_len, scale, rb_min, rb_max, rb_sum)


@nb.njit(cache=True, nogil=True)
def _window(st, ab, off, succ, members, out):  # pragma: no cover - compiled
    for jj in range(members.size):
        _window_member(st, members[jj], ab, off, succ, out[jj])


def general_window(
    states: FloatArray, ab: FloatArray, off: FloatArray, succ: np.ndarray, members: np.ndarray
) -> dict[str, np.ndarray]:
    """Spreads, growth and monotonicity of members over the window, in the beacon frame.

    Parameters
    ----------
    states : ndarray, shape (L, B, n, 3)
        The window's frames.
    ab : ndarray, shape (L, n, 2) or (1, n, 2)
        Each agent's beacon at those frames (one row: at rest).
    off : ndarray, shape (B, 2)
        Per-member offset of the beacons.
    succ : ndarray of int, shape (n,)
        The successor map (-1: no target).
    members : ndarray of int, shape (B',)

    Returns
    -------
    dict
        One array (B',) per name of :data:`.signals.WINDOW_FIELDS`; the pure-shape numbers
        are NaN (and ``manifold_k`` -1): the manifolds M_k are the ring's.
    """
    st = np.ascontiguousarray(states, dtype=np.float64)
    out = np.empty((members.size, len(_FIELDS)))
    split_members(
        _window,
        np.asarray(members, np.int64),
        out,
        st,
        np.ascontiguousarray(ab, dtype=np.float64),
        np.ascontiguousarray(off, dtype=np.float64),
        np.ascontiguousarray(succ, dtype=np.int64),
    )
    numbers = {name: out[:, k] for k, name in enumerate(_FIELDS)}
    numbers["ordered"] = out[:, 4] > 0.5
    numbers["pure_shape_spread"] = np.full(members.size, np.nan)
    numbers["manifold_distance"] = np.full(members.size, np.nan)
    numbers["manifold_k"] = np.full(members.size, -1, np.int64)
    return numbers


@nb.njit(cache=True, nogil=True)
def _settle(st, ab, off, tol, members, out):  # pragma: no cover - compiled
    S, n = st.shape[0], st.shape[2]
    radius = np.empty(n)
    for jj in range(members.size):
        out[jj] = 0
        b = members[jj]
        for i in range(n):
            bx, by = _beacon(ab, off, S - 1, b, i)
            radius[i] = np.hypot(bx - st[S - 1, b, i, 0], by - st[S - 1, b, i, 1])
        for t in range(S - 1, -1, -1):
            dev = 0.0
            for i in range(n):
                bx, by = _beacon(ab, off, t, b, i)
                d = np.hypot(bx - st[t, b, i, 0], by - st[t, b, i, 1])
                dev = max(dev, abs(d / radius[i] - 1.0))
            if dev > tol:
                out[jj] = min(t + 1, S - 1)
                break


def general_settle(
    states: FloatArray, ab: FloatArray, off: FloatArray, members: np.ndarray, tol: float
) -> np.ndarray:
    """First frame from which every agent's distance to its beacon stays within ``tol``
    (relative) of its value at the last frame; states (S, B, n, 3), ``ab`` (S or 1, n, 2)."""
    out = np.zeros(len(members), np.int64)
    _settle(
        np.ascontiguousarray(states, dtype=np.float64),
        np.ascontiguousarray(ab, dtype=np.float64),
        np.ascontiguousarray(off, dtype=np.float64),
        float(tol),
        np.asarray(members, np.int64),
        out,
    )
    return out


@nb.njit(cache=True, nogil=True)
def _period_member(st, b, ab, off, dt, res):  # pragma: no cover - compiled
    L, n = st.shape[0], st.shape[2]
    x = np.empty((n, L))
    for i in range(n):
        for t in range(L):
            bx, by = _beacon(ab, off, t, b, i)
            x[i, t] = np.hypot(bx - st[t, b, i, 0], by - st[t, b, i, 1])
    autocorr_period(x, dt, res)


@nb.njit(cache=True, nogil=True)
def _periods(st, ab, off, dt, members, out):  # pragma: no cover - compiled
    for jj in range(members.size):
        _period_member(st, members[jj], ab, off, dt, out[jj])


def general_period(
    states: FloatArray, ab: FloatArray, off: FloatArray, members: np.ndarray, dt: float
) -> tuple[FloatArray, FloatArray]:
    """Period and autocorrelation of every agent's distance to its own beacon over the
    window, as :func:`.signals.period_of` (states (L, B, n, 3), ``ab`` (L or 1, n, 2))."""
    out = np.empty((len(members), 2))
    split_members(
        _periods,
        np.asarray(members, np.int64),
        out,
        np.ascontiguousarray(states, dtype=np.float64),
        np.ascontiguousarray(ab, dtype=np.float64),
        np.ascontiguousarray(off, dtype=np.float64),
        float(dt),
    )
    return out[:, 0], out[:, 1]
