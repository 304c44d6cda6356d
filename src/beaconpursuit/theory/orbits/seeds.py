"""Seeds for the shooting: a candidate period read off a run that does not settle.

The shape variables of a relative periodic orbit repeat with its period T (relabelled by its
index shift k). For a run that approaches such an orbit, the distance between the shape of
its last frame and the shapes of earlier frames (relabelled by k) dips to nearly 0 at lags T,
2T, ...: the smallest lag with a deep dip is the seed's period, and the last frame the seed's
state. The run is the caller's: theory never runs the simulation.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from ..._types import FloatArray
from ...checks import instance, real
from ...errors import InvalidParameterError, ShapeError
from ...params import PursuitParams
from ...system.model import as_state
from ...system.shape import shape_from_state
from .symmetry import shift_allowed

__all__ = ["OrbitSeed", "orbit_seed", "shape_features"]

#: A dip counts when the distance falls below this share of its largest value in the window.
DIP = 0.1


class OrbitSeed(NamedTuple):
    """A guess for :func:`~beaconpursuit.theory.orbits.shooting.find_periodic_orbit`.

    Unpacks as ``state, period, index_shift = orbit_seed(...)``.

    Attributes
    ----------
    state : ndarray, shape (n, 3)
        The run's last frame.
    period : float
        The lag of the first deep return of the shape.
    index_shift : int
        The relabelling under which the shape returns.
    distance : float
        The shape distance at that lag, relative to the largest in the window.
    """

    state: FloatArray
    period: float
    index_shift: int
    distance: float


def shape_features(shape: npt.ArrayLike) -> FloatArray:
    """Shape variables (..., n, 5) as (..., n, 8) numbers free of the wrap of the angles:
    rho, rho_b, then the cosines and the sines of kappa, theta, kappa_b."""
    sh = np.asarray(shape, float)
    ang = sh[..., [1, 2, 4]]
    return np.concatenate([sh[..., [0, 3]], np.cos(ang), np.sin(ang)], axis=-1)


def orbit_seed(
    params: PursuitParams,
    trajectory_states: npt.ArrayLike,
    times: npt.ArrayLike,
    *,
    window: float | None = None,
) -> OrbitSeed:
    """A seed (state, period guess, index shift) from a run that does not settle.

    Parameters
    ----------
    params : PursuitParams
    trajectory_states : array_like, shape (S, n, 3)
        The run's frames, equally spaced in time (a :class:`Trajectory`'s ``states``).
    times : array_like, shape (S,)
        Their times, increasing.
    window : float or None
        How far back from the last frame to look (time units); None: the second half of the
        run. It must hold the period with room to spare.

    Returns
    -------
    OrbitSeed

    Raises
    ------
    ShapeError
        States of the wrong shape, or times that do not match them.
    InvalidParameterError
        When the shape never returns near its last value within the window: the run may
        approach an equilibrium, drift, or need a longer span.
    """
    instance("params", params, PursuitParams)
    states = as_state(trajectory_states, params.n)
    t = np.asarray(times, dtype=float)
    if states.ndim != 3 or t.shape != states.shape[:1] or t.size < 8:
        raise ShapeError(
            f"`trajectory_states` (S, n, 3) and `times` (S,) must match with S >= 8, got "
            f"{states.shape} and {t.shape}"
        )
    if not (np.diff(t) > 0).all():
        raise ShapeError("`times` must increase")
    span = float(t[-1] - t[0])
    w = 0.5 * span if window is None else real("window", window, above=0.0, at_most=span)
    first = int(np.searchsorted(t, t[-1] - w))
    feats = shape_features(shape_from_state(states[first:], params.beacon))
    ref = feats[-1]
    lags = t[-1] - t[first:]
    best: tuple[float, int, float] | None = None
    for k in (k for k in range(params.n) if shift_allowed(params, k)):
        target = np.roll(ref, k, axis=0)
        dist = np.sqrt(np.mean((feats - target) ** 2, axis=(1, 2)))
        found = _first_dip(dist, lags)
        if found is not None and (best is None or found[0] < best[0] - 1e-9):
            best = (found[0], k, found[1])
    if best is None:
        raise InvalidParameterError(
            f"`trajectory_states` show no return of the shape within the last {w:.4g} time "
            "units: the run does not approach a periodic orbit there (try a longer run)"
        )
    period, k, depth = best
    return OrbitSeed(state=np.array(states[-1]), period=period, index_shift=k, distance=depth)


def _first_dip(dist: FloatArray, lags: FloatArray) -> tuple[float, float] | None:
    """The smallest lag (interpolated) of a local minimum of ``dist`` below DIP of its peak,
    after ``dist`` has first risen above half its peak; with its relative depth."""
    top = float(np.max(dist))
    if not top > 0 or not math.isfinite(top):
        return None
    rel = dist / top
    # frames run forward in time, lags backward: walk from the last frame back
    r, lag = rel[::-1], lags[::-1]
    risen = np.flatnonzero(r > 0.5)
    if risen.size == 0:
        return None
    for j in range(int(risen[0]) + 1, r.size - 1):
        if r[j] < DIP and r[j] <= r[j - 1] and r[j] <= r[j + 1]:
            a, b, c = r[j - 1], r[j], r[j + 1]
            denom = a - 2 * b + c
            shift = 0.5 * (a - c) / denom if denom > 0 else 0.0
            step = lag[j + 1] - lag[j]
            return float(lag[j] + shift * step), float(b)
    return None
