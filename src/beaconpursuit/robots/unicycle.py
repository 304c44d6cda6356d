r"""A discrete-time robot simulator: sampled controller, exact zero-order-hold unicycle arcs.

Between samples a robot holds (v, omega), so it moves on an exact circular arc:

.. math:: \mathbf r(t+\tau) = \mathbf r(t) + v\tau\,\operatorname{sinc}(\omega\tau/2)
          \,(\cos(h+\omega\tau/2), \sin(h+\omega\tau/2)), \qquad h(t+\tau) = h(t) + \omega\tau,

so the only discretisation is the controller's own (the sample-and-hold and the line-of-sight
rate from successive bearings). The poses between samples are known exactly, which is how a
sensing delay that is not a whole number of periods is served. This module is the robots'
own plant: the ``robots`` wing does not use ``simulation`` (DESIGN.md).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import numpy.typing as npt

from .._types import FloatArray, wrap_angle
from ..checks import choice, instance, integer, positive, readonly
from ..errors import ShapeError
from ..params import PursuitParams
from ..system.model import as_state
from .controller import BeaconController, SaturationStats, body_bearings
from .disturbances import Disturbances

__all__ = ["RobotRun", "arc_step", "simulate_robots"]

RUN_STATUSES = ("ok", "collision", "failed")


def arc_step(
    poses: npt.ArrayLike, v: npt.ArrayLike, omega: npt.ArrayLike, tau: float
) -> FloatArray:
    """Poses (..., n, 3) after holding (v, omega) (..., n) for time tau: the exact arc.

    Headings are not wrapped (a run keeps them continuous).

    Examples
    --------
    >>> p = arc_step([[1.0, 0.0, np.pi / 2]], [1.0], [1.0], np.pi)  # half a unit circle
    >>> np.round(p, 12).tolist()
    [[-1.0, 0.0, 4.712388980385]]
    """
    s = np.asarray(poses, dtype=float)
    v = np.asarray(v, dtype=float)
    w = np.asarray(omega, dtype=float)
    half = 0.5 * w * tau
    chord = v * tau * np.sinc(half / np.pi)
    mid = s[..., 2] + half
    out = np.empty(np.broadcast_shapes(s.shape, (*v.shape, 3)))
    out[..., 0] = s[..., 0] + chord * np.cos(mid)
    out[..., 1] = s[..., 1] + chord * np.sin(mid)
    out[..., 2] = s[..., 2] + w * tau
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class RobotRun:
    """A sampled robot run: poses, beacon and commands at the recorded samples.

    Attributes
    ----------
    times : ndarray, shape (K,)
    poses : ndarray, shape (K, n, 3)
        (x, y, heading), headings wrapped to [-pi, pi).
    beacon : ndarray, shape (K, 2)
        Where the beacon was.
    v, omega : ndarray, shape (K, n)
        The commands held from each recorded sample (the last row repeats the last command).
    stats : SaturationStats
        How often the actuator limits acted.
    status : str
        "ok", "collision" (a guarded distance fell below ``collision_distance``) or "failed"
        (a non-finite state).
    message : str
    params : PursuitParams
        The law, with the robots' actual speeds.
    period : float
    disturbances : Disturbances
    seed : int or None
    """

    times: FloatArray
    poses: FloatArray
    beacon: FloatArray
    v: FloatArray
    omega: FloatArray
    stats: SaturationStats
    status: str
    message: str
    params: PursuitParams
    period: float
    disturbances: Disturbances
    seed: int | None = None

    def __repr__(self) -> str:
        return (
            f"RobotRun(n={self.params.n}, samples={len(self.times)}, period={self.period:g}, "
            f"t_final={self.t_final:g}, status={self.status!r})"
        )

    @property
    def success(self) -> bool:
        return self.status == "ok"

    @property
    def t_final(self) -> float:
        return float(self.times[-1])

    @property
    def n(self) -> int:
        return int(self.poses.shape[1])

    def beacon_distances(self) -> FloatArray:
        """rho_ib(t) to the beacon where it was at each time, shape (K, n)."""
        d = self.poses[:, :, :2] - self.beacon[:, None, :]
        return np.hypot(d[..., 0], d[..., 1])

    def phases(self) -> FloatArray:
        """Angle of each robot about the beacon, shape (K, n)."""
        d = self.poses[:, :, :2] - self.beacon[:, None, :]
        return np.arctan2(d[..., 1], d[..., 0])

    def spacings(self) -> FloatArray:
        """wrap(phase_{i+1} - phase_i): the formation's angular spacing about the beacon, (K, n)."""
        phi = self.phases()
        return wrap_angle(np.roll(phi, -1, axis=1) - phi)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary (no arrays of samples)."""
        rho = self.beacon_distances()[-1]
        return {
            "status": self.status,
            "message": self.message,
            "n": self.n,
            "period": self.period,
            "t_final": self.t_final,
            "samples": len(self.times),
            "final_radius_mean": float(rho.mean()),
            "final_radius_spread": float(np.ptp(rho)),
            "saturation": self.stats.to_dict(),
            "disturbances": self.disturbances.to_dict(),
            "params": self.params.to_dict(),
            "seed": self.seed,
        }


def _pose_at(
    poses: FloatArray, v: FloatArray, w: FloatArray, k: int, T: float, t: float
) -> FloatArray:
    """The exact pose at time t <= k T from the stored samples (before 0: the initial pose)."""
    if t <= 0.0:
        return poses[0]
    j = min(math.floor(t / T + 1e-12), k)
    tau = t - j * T
    if j == k or tau <= 1e-15 * T:
        return poses[j]
    return arc_step(poses[j], v[j], w[j], tau)


def simulate_robots(
    params: PursuitParams,
    initial: npt.ArrayLike,
    duration: float,
    *,
    period: float,
    disturbances: Disturbances | None = None,
    seed: int | None = None,
    record_every: int = 1,
    collision_distance: float = 1e-3,
    collision_pairs: str = "pursuit",
) -> RobotRun:
    """Run n robots under :class:`BeaconController` with the given disturbances.

    Parameters
    ----------
    params : PursuitParams
        The law; its speeds are the nominal ones (``disturbances`` may change them).
    initial : array_like, shape (n, 3)
        Poses at t = 0.
    duration : float
        Run time > 0; the run has ``ceil(duration / period)`` samples.
    period : float
        Sample period T > 0 (``disturbances.period`` is not consulted here).
    disturbances : Disturbances, optional
        Bearing noise, sensing delay, unequal speeds, beacon motion, actuator limits.
    seed : int, optional
        Seeds the speed draw and then the bearing noise, in that order (one generator), so
        the same seed gives the same noise sequence at every noise level.
    record_every : int
        Keep every k-th sample (the last is always kept).
    collision_distance : float
        Stop with status "collision" when a guarded distance falls below it.
    collision_pairs : {"pursuit", "all"}
        Guard the pairs (i, i+1) or every pair; robot-beacon distances are always guarded.

    Returns
    -------
    RobotRun
    """
    instance("params", params, PursuitParams)
    instance("disturbances", disturbances, Disturbances, or_none=True)
    dist = Disturbances() if disturbances is None else disturbances
    s0 = as_state(initial, params.n)
    if s0.ndim != 2:
        raise ShapeError(f"`initial` must have shape (n, 3), got {s0.shape}")
    T = positive("period", period)
    dur = positive("duration", duration)
    record_every = integer("record_every", record_every, 1)
    choice("collision_pairs", collision_pairs, ("pursuit", "all"))
    guard = float(collision_distance)
    rng = np.random.default_rng(seed)
    n = params.n
    speeds = dist.robot_speeds(params.speed, rng)
    actual = params.replace(speed=speeds)
    controller = BeaconController(actual, T, dist.limits, dist.los_filter)
    steps = max(1, math.ceil(dur / T - 1e-9))
    poses = np.empty((steps + 1, n, 3))
    poses[0] = s0
    v = np.zeros((steps + 1, n))
    w = np.zeros((steps + 1, n))
    beacon0 = params.beacon
    motion = dist.beacon
    moving = not motion.is_stationary
    noise, delay = dist.noise, dist.delay
    pairs = (
        None
        if collision_pairs == "pursuit"
        else np.array([(i, j) for i in range(n) for j in range(i + 1, n)]).T
    )
    memory = controller.start()
    h_prev: FloatArray | None = None
    status, message, last = "ok", "", steps
    for k in range(steps + 1):
        t = k * T
        now = poses[k]
        b_now = beacon0 + motion.offset(t) if moving else beacon0
        if not np.isfinite(now).all():
            status, message, last = "failed", f"non-finite pose at t = {t:g}", k - 1
            break
        d = np.roll(now[:, :2], -1, axis=0) - now[:, :2]
        rho = np.hypot(d[:, 0], d[:, 1])
        if pairs is not None:
            dd = now[pairs[0], :2] - now[pairs[1], :2]
            rho = np.hypot(dd[:, 0], dd[:, 1])
        db = now[:, :2] - b_now
        rho_b = np.hypot(db[:, 0], db[:, 1])
        if rho.min() < guard or rho_b.min() < guard:
            which = "robot-beacon" if rho_b.min() < guard else "robot-robot"
            status, last = "collision", k
            message = f"{which} distance {min(rho.min(), rho_b.min()):.3g} < {guard:g} at t = {t:g}"
            break
        if k == steps:
            break
        seen_t = t - delay
        seen = now if delay == 0.0 else _pose_at(poses, v, w, k, T, seen_t)
        b_seen = beacon0 + motion.offset(seen_t) if moving else beacon0
        kappa, kappa_b = body_bearings(seen, b_seen)
        if noise > 0:
            kappa = kappa + noise * rng.standard_normal(n)
            kappa_b = kappa_b + noise * rng.standard_normal(n)
        turned = None if h_prev is None else seen[:, 2] - h_prev
        h_prev = seen[:, 2]
        cmd, memory = controller.step(memory, kappa, kappa_b, turned=turned)
        v[k], w[k] = cmd.v, cmd.omega
        poses[k + 1] = arc_step(now, cmd.v, cmd.omega, T)
    keep = list(range(0, last + 1, record_every))
    if keep[-1] != last:
        keep.append(last)
    idx = np.array(keep)
    if last >= 1:
        v[last], w[last] = v[last - 1], w[last - 1]
    times = idx * T
    rec = poses[idx].copy()
    rec[..., 2] = wrap_angle(rec[..., 2])
    beacon = (
        np.array([beacon0 + motion.offset(t) for t in times])
        if moving
        else np.broadcast_to(beacon0, (len(idx), 2))
    )
    return RobotRun(
        readonly(times),
        readonly(rec),
        readonly(beacon),
        readonly(v[idx]),
        readonly(w[idx]),
        memory.stats,
        status,
        message or f"ran {last} samples of period {T:g}",
        actual,
        T,
        dist,
        seed,
    )
