"""Numbers behind the outcome labels of :mod:`beaconpursuit.simulation.classify`.

Private: vectorised over the members of a batch. States are (S, B, n, 3), time first; shapes
(..., n, 5) in the order of `Scalar_Shape_DEFN`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numba as nb
import numpy as np

from .._types import KAPPA, KAPPA_B, RHO, RHO_B, THETA, FloatArray, wrap_angle
from ..errors import BeaconPursuitError
from ..params import PursuitParams
from ..system.shape import shape_from_state
from ..theory.equilibria import Equilibrium, identify_equilibrium
from ..theory.pure_shape import manifold_distance, pure_shape_from_shape

__all__ = [
    "candidate_keys",
    "identify_settled",
    "min_pair_distance",
    "period_of",
    "shape_distance",
    "window_numbers",
    "window_start",
]


def window_start(times: FloatArray, window: float, min_frames: int) -> int:
    """Index of the first frame of the tail window (a fraction of the span, >= min_frames)."""
    t0, t1 = float(times[0]), float(times[-1])
    start = int(np.searchsorted(times, t1 - window * (t1 - t0), side="left"))
    return max(0, min(start, times.size - min_frames))


@nb.njit(cache=True, nogil=True)
def _min_pairs(r):  # pragma: no cover - compiled
    S, B, n = r.shape[0], r.shape[1], r.shape[2]
    out = np.empty(B)
    for b in range(B):
        best = np.inf
        for s in range(S):
            for i in range(n):
                for j in range(i + 1, n):
                    dx = r[s, b, j, 0] - r[s, b, i, 0]
                    dy = r[s, b, j, 1] - r[s, b, i, 1]
                    best = min(best, dx * dx + dy * dy)
        out[b] = np.sqrt(best)
    return out


def min_pair_distance(r: FloatArray) -> FloatArray:
    """Smallest distance between any two agents over the frames; r (S, B, n, 2) -> (B,)."""
    return _min_pairs(np.asarray(r, dtype=np.float64))


def window_numbers(t: FloatArray, states: FloatArray, beacon: FloatArray) -> dict[str, np.ndarray]:
    """Spreads, growth and pure-shape numbers over the window.

    ``states`` are member-major, shape (B', L, n, 3), and C-contiguous: every reduction runs
    over one member's own trailing axes, so a member's numbers are the same bits whatever else
    is in the batch (and however a sweep is cut into chunks).
    """
    rel = np.array(states, dtype=float, order="C")
    rel[..., :2] -= beacon[:, None, None, :]
    sh = _shapes(rel)  # (B', L, n, 5)
    B, L, n = sh.shape[:3]
    final = sh[:, -1]  # (B', n, 5)
    rb = np.ascontiguousarray(sh[..., RHO_B])  # (B', L, n)
    scale = np.ascontiguousarray(final[..., RHO_B]).mean(axis=-1)
    diff = sh - final[:, None]
    ang = np.abs(wrap_angle(diff[..., [KAPPA, THETA, KAPPA_B]])).max(axis=(1, 2, 3))
    lengths = np.abs(diff[..., [RHO, RHO_B]]).max(axis=(1, 2, 3)) / scale
    rb_range = (rb.max(axis=1) - rb.min(axis=1)).max(axis=-1) / rb.mean(axis=(1, 2))
    logm = np.log(rb.mean(axis=-1))  # (B', L)
    thirds = np.array_split(np.arange(L), 3)
    g = np.stack([np.ascontiguousarray(logm[:, idx]).mean(axis=-1) for idx in thirds])
    growth = g[2] - g[0]
    ordered = np.sign(g[1] - g[0]) * np.sign(g[2] - g[1]) > 0
    # Share of the frame-to-frame changes that go the way of the growth: near 1 for a spiral,
    # near 1/2 for an oscillation that a short window cuts unevenly.
    steps = np.sign(np.diff(logm, axis=-1)) == np.sign(growth)[:, None]
    monotonicity = steps.mean(axis=-1) if L > 1 else np.zeros(B)
    pure_spread, k_near, k_dist = np.full(B, np.nan), np.full(B, -1), np.full(B, np.nan)
    good = np.flatnonzero(np.isfinite(sh).all(axis=(1, 2, 3)))
    if good.size:
        z = pure_shape_from_shape(sh[good])[..., 2:].reshape(good.size, L, n, 5)
        dz = z - z[:, -1:]
        dz[..., :3] = wrap_angle(dz[..., :3])
        dz[..., 3:] /= np.abs(z[:, -1:, :, 3:])
        pure_spread[good] = np.abs(dz).max(axis=(1, 2, 3))
        dist = np.stack([manifold_distance(final[good], k) for k in range(1, n)], axis=-1)
        k_near[good] = np.argmin(dist, axis=-1) + 1
        k_dist[good] = dist.min(axis=-1)
    return {
        "shape": sh,
        "shape_spread": np.maximum(ang, lengths),
        "rho_b_spread": rb_range,
        "final_radius": scale,
        "growth": growth,
        "ordered": ordered,
        "monotonicity": monotonicity,
        "pure_shape_spread": pure_spread,
        "manifold_k": k_near,
        "manifold_distance": k_dist,
    }


def _shapes(rel: FloatArray) -> FloatArray:
    """Shape variables of states relative to the beacon at the origin; NaN where undefined."""
    try:
        return shape_from_state(rel)
    except BeaconPursuitError:
        pass
    # Some frame has coincident agents (or an agent on the beacon): do it member by member.
    out = np.full((*rel.shape[:-1], 5), np.nan)
    for b in range(rel.shape[0]):
        try:
            out[b] = shape_from_state(rel[b])
        except BeaconPursuitError:
            continue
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


def period_of(signal: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
    """Period and autocorrelation of signals (B', n, L): every agent's rho_ib together.

    The unbiased autocorrelation r(k) = [sum_t x_t x_{t+k} / (L - k)] / [sum_t x_t^2 / L] of
    the mean-free signals, summed over agents; the period is the highest peak of r after its
    first zero crossing, within half the window (so that two periods fit), refined by a
    parabola through the peak and its neighbours. Member by member along trailing axes, like
    :func:`window_numbers`.
    """
    x = np.array(signal, dtype=float, order="C")
    B, _, L = x.shape
    x -= x.mean(axis=-1)[..., None]
    half = L // 2
    acf = np.empty((B, half + 1))
    for k in range(half + 1):
        acf[:, k] = (x[..., : L - k] * x[..., k:]).sum(axis=(1, 2))
    period, corr = np.full(B, np.nan), np.zeros(B)
    for b in np.flatnonzero(acf[:, 0] > 0):
        r = acf[b] / (L - np.arange(half + 1)) / (acf[b, 0] / L)
        neg = np.flatnonzero(r < 0)
        if neg.size == 0 or neg[0] >= half - 1:
            continue
        k = int(neg[0] + np.argmax(r[neg[0] :]))
        corr[b] = r[k]
        shift = 0.0
        if 0 < k < half:
            y0, y1, y2 = r[k - 1], r[k], r[k + 1]
            denom = y0 - 2.0 * y1 + y2
            shift = 0.5 * (y0 - y2) / denom if denom < 0 else 0.0
        period[b] = (k + shift) * dt
    return period, corr
