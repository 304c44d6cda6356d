r"""A deployable controller: sensed bearings -> unicycle commands, actuator limits, sample and hold.

The law `u_i_shape` (Sec. `sec:CL_Dyna`) needs no range. By the remark after it, its last term is
the rate at which the line of sight from agent i to agent i+1 turns:

.. math::
    u_i = \lambda\mu_i^b\sin(\kappa_{ib} - \alpha_{ib}) + (1-\lambda)\mu_i\sin(\kappa_i - \alpha_i)
          + \frac{1-\lambda}{\nu_i}\,\dot\psi_i,
    \qquad \dot\psi_i = \frac{\mathbf r_{i+1,i}\times\dot{\mathbf r}_{i+1,i}}{\rho_i^2}
          = \frac{\sin\kappa_i + (\nu_{i+1}/\nu_i)\sin\theta_{i+1}}{\rho_i}\,\nu_i,

where kappa_i and kappa_ib are the bearings of the neighbour and the beacon measured from the
robot's heading (body frame, counter-clockwise) and psi_i is the world angle of the line of sight.
A robot commands the unicycle pair (v, omega) = (nu_i, nu_i u_i).

Robots sample: :class:`BeaconController` holds each command for one period (zero-order hold)
and estimates the line-of-sight rate from two successive bearings and its own turn in between,

.. math:: \dot\psi_i(t_k) \approx
          \frac{\operatorname{wrap}(\kappa_i(t_k) - \kappa_i(t_{k-1})) + \Delta h_i}{T},

which is first-order accurate in T (the tests measure the order). :class:`ActuatorLimits` scales
(v, omega) together, so the commanded curvature omega / v is kept, until every limit holds
(linear speed, turn rate, each wheel of a differential drive).

Arrays: poses (n, 3) = (x, y, heading) as everywhere in the package (the Robotarium's 3 x N is
converted by :mod:`beaconpursuit.robots.robotarium`); per-robot values (n,); angles in radians.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import numpy.typing as npt

from .._types import FloatArray, wrap_angle
from ..checks import instance, positive, readonly, real
from ..errors import InvalidParameterError, ShapeError
from ..params import PursuitParams
from ..system.control import u_top_level
from ..system.model import as_state

__all__ = [
    "ActuatorLimits",
    "BeaconController",
    "Bearings",
    "Commands",
    "ControllerMemory",
    "Saturation",
    "SaturationStats",
    "sense_bearings",
    "steering_from_bearings",
    "steering_from_poses",
    "unicycle_commands",
]

# Scale factors within this of 1 count as "not saturated" (round-off of the limit itself).
_SCALE_RTOL = 1e-12


def _per_robot(name: str, value: npt.ArrayLike, n: int) -> FloatArray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ShapeError(f"`{name}` must have shape ({n},) (one per robot), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ShapeError(f"`{name}` must be finite, got {arr}")
    return arr


# -- sensing and the law ---------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class Bearings:
    """What robot i senses: two bearings and the line-of-sight rate; no range.

    Attributes
    ----------
    neighbour : ndarray, shape (n,)
        kappa_i: bearing of agent i+1 from robot i's heading (radians, counter-clockwise).
    beacon : ndarray, shape (n,)
        kappa_ib: bearing of the beacon from robot i's heading.
    los_rate : ndarray, shape (n,)
        d psi_i / dt: the world-frame rate (rad/s) at which the line of sight to agent i+1 turns.
    """

    neighbour: FloatArray
    beacon: FloatArray
    los_rate: FloatArray

    def __post_init__(self) -> None:
        k = np.asarray(self.neighbour, dtype=float)
        if k.ndim != 1:
            raise ShapeError(f"`neighbour` must have shape (n,), got {k.shape}")
        n = k.shape[0]
        for name in ("neighbour", "beacon", "los_rate"):
            object.__setattr__(self, name, readonly(_per_robot(name, getattr(self, name), n)))

    @property
    def n(self) -> int:
        return int(self.neighbour.shape[0])


def body_bearings(poses: FloatArray, beacon: FloatArray) -> tuple[FloatArray, FloatArray]:
    """kappa_i and kappa_ib of `Scalar_Shape_DEFN` from poses (..., n, 3) and beacon (..., 2)."""
    r = poses[..., :2]
    h = poses[..., 2]
    d = np.roll(r, -1, axis=-2) - r
    db = beacon[..., None, :] - r
    kappa = wrap_angle(np.arctan2(d[..., 1], d[..., 0]) - h)
    kappa_b = wrap_angle(np.arctan2(db[..., 1], db[..., 0]) - h)
    return kappa, kappa_b


def _los_rate(poses: FloatArray, speed: FloatArray) -> FloatArray:
    """d psi_i / dt = (r x dr) / |r|^2: r = r_{i+1} - r_i, dr = nu_{i+1} x_{i+1} - nu_i x_i."""
    r = poses[..., :2]
    h = poses[..., 2]
    vel = np.stack([speed * np.cos(h), speed * np.sin(h)], axis=-1)
    d = np.roll(r, -1, axis=-2) - r
    dv = np.roll(vel, -1, axis=-2) - vel
    return (d[..., 0] * dv[..., 1] - d[..., 1] * dv[..., 0]) / (d[..., 0] ** 2 + d[..., 1] ** 2)


def sense_bearings(
    poses: npt.ArrayLike,
    params: PursuitParams,
    *,
    beacon: npt.ArrayLike | None = None,
) -> Bearings:
    """The ideal sensor: bearings and the exact line-of-sight rate from poses and speeds.

    Parameters
    ----------
    poses : array_like, shape (n, 3)
        (x, y, heading) of every robot.
    params : PursuitParams
        Supplies the speeds nu_i (the line-of-sight rate needs the neighbour's velocity).
    beacon : array_like, shape (2,), optional
        Where the beacon is now; default ``params.beacon``.

    Returns
    -------
    Bearings

    Examples
    --------
    >>> p = PursuitParams.from_common(2, lam=0.5, mu=1.0, alpha0=0.0, alpha=0.0)
    >>> b = sense_bearings([[1.0, 0.0, np.pi / 2], [-1.0, 0.0, -np.pi / 2]], p)
    >>> np.round(b.beacon, 12).tolist(), np.round(b.los_rate, 12).tolist()
    ([1.570796326795, 1.570796326795], [1.0, 1.0])
    """
    s = as_state(poses, params.n)
    if s.ndim != 2:
        raise ShapeError(f"`poses` must have shape (n, 3), got {s.shape}")
    b = params.beacon if beacon is None else np.asarray(beacon, dtype=float)
    kappa, kappa_b = body_bearings(s, b)
    return Bearings(kappa, kappa_b, _los_rate(s, params.speed))


def _law(
    params: PursuitParams,
    kappa: FloatArray,
    kappa_b: FloatArray,
    los_rate: FloatArray,
    speed: FloatArray,
) -> FloatArray:
    lam = params.lam
    return (
        lam * params.mu_b * np.sin(kappa_b - params.alpha_b)
        + (1.0 - lam) * params.mu * np.sin(kappa - params.alpha)
        + (1.0 - lam) * los_rate / speed
    )


def steering_from_bearings(bearings: Bearings, params: PursuitParams) -> FloatArray:
    r"""The curvature u_i from sensed quantities only (`u_i_shape` with the remark's rate).

    .. math:: u_i = \lambda\mu_i^b\sin(\kappa_{ib}-\alpha_{ib}) + (1-\lambda)\mu_i
              \sin(\kappa_i-\alpha_i) + (1-\lambda)\dot\psi_i/\nu_i

    Returns
    -------
    ndarray, shape (n,)
        Curvatures (1/length).
    """
    if bearings.n != params.n:
        raise ShapeError(f"`bearings` hold {bearings.n} robots, `params` has n = {params.n}")
    return _law(params, bearings.neighbour, bearings.beacon, bearings.los_rate, params.speed)


def steering_from_poses(
    poses: npt.ArrayLike, params: PursuitParams, *, beacon: npt.ArrayLike | None = None
) -> FloatArray:
    """The same curvature from poses: the vector form `u_i_top_level` (`u_CB_i`, `u_Beacon_i`).

    ``beacon`` overrides ``params.beacon`` (a moving beacon). Shape (n,) (or the batch of
    ``poses``).
    """
    p = params if beacon is None else params.replace(beacon=beacon)
    return u_top_level(poses, p)


@dataclasses.dataclass(frozen=True, eq=False)
class Commands:
    """Unicycle commands of n robots, with the curvature asked for.

    Attributes
    ----------
    v : ndarray, shape (n,)
        Linear speeds (length/time).
    omega : ndarray, shape (n,)
        Turn rates (rad/time).
    u : ndarray, shape (n,)
        The curvature the law asked for (before any saturation).
    saturation : Saturation or None
        What the actuator limits did, when there were limits.
    """

    v: FloatArray
    omega: FloatArray
    u: FloatArray
    saturation: Saturation | None = None

    def __post_init__(self) -> None:
        for name in ("v", "omega", "u"):
            object.__setattr__(self, name, readonly(getattr(self, name)))

    @property
    def dxu(self) -> FloatArray:
        """The Robotarium's layout: shape (2, n), rows v and omega."""
        return np.stack([self.v, self.omega])


def unicycle_commands(
    u: npt.ArrayLike, params: PursuitParams, *, limits: ActuatorLimits | None = None
) -> Commands:
    """(v, omega) = (nu_i, nu_i u_i), then the actuator limits if given.

    Examples
    --------
    >>> p = PursuitParams.from_common(2, lam=0.5, mu=1.0, alpha0=0.0, alpha=0.0, speed=0.1)
    >>> c = unicycle_commands([2.0, -1.0], p)
    >>> c.v.tolist(), c.omega.tolist()
    ([0.1, 0.1], [0.2, -0.1])
    """
    uu = _per_robot("u", u, params.n)
    v = params.speed.copy()
    omega = params.speed * uu
    if limits is None:
        return Commands(v, omega, uu)
    sat = limits.saturate(v, omega)
    return Commands(sat.v, sat.omega, uu, sat)


# -- actuator limits --------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class Saturation:
    """The commands after the limits, and how they were changed.

    Attributes
    ----------
    v, omega : ndarray, shape (n,)
        Commands within every limit.
    scale : ndarray, shape (n,)
        The common factor applied to (v, omega), in (0, 1]; 1 where nothing was limited.
    saturated : ndarray of bool, shape (n,)
        A limit was active.
    curvature_kept : ndarray of bool, shape (n,)
        omega / v equals the requested curvature (false only where ``min_speed`` stopped the
        scaling and the turn rate had to be clipped instead).
    """

    v: FloatArray
    omega: FloatArray
    scale: FloatArray
    saturated: npt.NDArray[np.bool_]
    curvature_kept: npt.NDArray[np.bool_]


@dataclasses.dataclass(frozen=True, eq=False)
class ActuatorLimits:
    r"""Limits of a (differential-drive) unicycle; None means unlimited.

    Wheel speeds (rad/s) of a differential drive with wheel radius r and axle length L:

    .. math:: \omega_{L,R} = (v \mp \omega L / 2) / r.

    Parameters
    ----------
    max_speed : float, optional
        Largest abs(v).
    max_turn_rate : float, optional
        Largest abs(omega) (rad/s).
    max_wheel_speed : float, optional
        Largest wheel speed (rad/s); needs ``wheel_radius`` and ``axle_length``.
    wheel_radius, axle_length : float, optional
    min_speed : float
        Do not scale abs(v) below this (a robot that must keep moving, or the law's constant-speed
        assumption A1); past it the turn rate is clipped and the curvature is lost. 0: always
        scale, so the curvature is always kept.

    Raises
    ------
    InvalidParameterError
        A limit that is not positive, wheel limits without the geometry, or a ``min_speed``
        that the other limits cannot hold.

    Examples
    --------
    >>> lim = ActuatorLimits.robotarium()
    >>> s = lim.saturate(np.array([0.2]), np.array([2.0]))
    >>> bool(s.saturated[0]), bool(s.curvature_kept[0]), float(s.omega[0] / s.v[0])
    (True, True, 10.0)
    """

    max_speed: float | None = None
    max_turn_rate: float | None = None
    max_wheel_speed: float | None = None
    wheel_radius: float | None = None
    axle_length: float | None = None
    min_speed: float = 0.0

    def __post_init__(self) -> None:
        for name in ("max_speed", "max_turn_rate", "max_wheel_speed", "wheel_radius",
                     "axle_length"):  # fmt: skip
            object.__setattr__(self, name, positive(name, getattr(self, name), or_none=True))
        if self.max_wheel_speed is not None and (
            self.wheel_radius is None or self.axle_length is None
        ):
            raise InvalidParameterError(
                "`max_wheel_speed` needs `wheel_radius` and `axle_length` (the drive geometry), "
                f"got wheel_radius={self.wheel_radius}, axle_length={self.axle_length}"
            )
        vmin = real("min_speed", self.min_speed, at_least=0.0)
        top = self.speed_limit
        if vmin > 0 and top is not None and not vmin < top:
            raise InvalidParameterError(
                f"`min_speed` = {vmin:g} must be below the largest straight-line speed the "
                f"limits allow, {top:g}"
            )
        object.__setattr__(self, "min_speed", vmin)

    @classmethod
    def robotarium(cls, *, min_speed: float = 0.0) -> ActuatorLimits:
        """The GRITSBot limits: 0.2 m/s, wheels 12.5 rad/s, r = 0.016 m, L = 0.11 m."""
        return cls(
            max_speed=0.2,
            max_wheel_speed=12.5,
            wheel_radius=0.016,
            axle_length=0.11,
            min_speed=min_speed,
        )

    @property
    def wheel_rim_speed(self) -> float | None:
        """r * max_wheel_speed: the largest ground speed of one wheel."""
        if self.max_wheel_speed is None:
            return None
        return self.max_wheel_speed * float(self.wheel_radius)  # type: ignore[arg-type]

    @property
    def speed_limit(self) -> float | None:
        """The largest abs(v) when going straight."""
        vals = [x for x in (self.max_speed, self.wheel_rim_speed) if x is not None]
        return min(vals) if vals else None

    def turn_rate_limit(self, v: npt.ArrayLike) -> FloatArray:
        """The largest abs(omega) allowed at linear speed v.

        That is min(max_turn_rate, 2 (r W - abs(v)) / L).
        """
        a = np.abs(np.asarray(v, dtype=float))
        cap = np.full(a.shape, np.inf)
        if self.max_turn_rate is not None:
            cap = np.minimum(cap, self.max_turn_rate)
        rim = self.wheel_rim_speed
        if rim is not None:
            cap = np.minimum(cap, np.maximum(2.0 * (rim - a) / float(self.axle_length), 0.0))
        return cap

    def wheel_speeds(self, v: npt.ArrayLike, omega: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(left, right) wheel speeds in rad/s, each of the shape of v."""
        if self.wheel_radius is None or self.axle_length is None:
            raise InvalidParameterError(
                "`wheel_radius` and `axle_length` are needed for wheel speeds, got None"
            )
        v = np.asarray(v, dtype=float)
        w = np.asarray(omega, dtype=float)
        half = 0.5 * self.axle_length * w
        return (v - half) / self.wheel_radius, (v + half) / self.wheel_radius

    def saturate(self, v: npt.ArrayLike, omega: npt.ArrayLike) -> Saturation:
        """Scale (v, omega) by one factor until every limit holds; keep the curvature.

        The limits are homogeneous in (v, omega) (abs(v) <= V, abs(omega) <= W,
        abs(v) + abs(omega) L/2 <= r W_wheel), so the largest common factor s in (0, 1] is the
        smallest of the ratios, and omega / v is unchanged. Only ``min_speed`` breaks this:
        when s abs(v) would fall below it, abs(v) stays at ``min(abs(v), min_speed)`` and omega is
        clipped to :meth:`turn_rate_limit` there.
        """
        v = np.asarray(v, dtype=float)
        w = np.asarray(omega, dtype=float)
        av, aw = np.abs(v), np.abs(w)
        scale = np.ones(np.broadcast(v, w).shape)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            if self.max_speed is not None:
                scale = np.minimum(scale, np.where(av > 0, self.max_speed / av, np.inf))
            if self.max_turn_rate is not None:
                scale = np.minimum(scale, np.where(aw > 0, self.max_turn_rate / aw, np.inf))
            rim = self.wheel_rim_speed
            if rim is not None:
                need = av + 0.5 * float(self.axle_length) * aw
                scale = np.minimum(scale, np.where(need > 0, rim / need, np.inf))
        v_out = scale * v
        w_out = scale * w
        kept = np.ones(scale.shape, dtype=bool)
        if self.min_speed > 0:
            floor = np.minimum(av, self.min_speed)
            low = np.abs(v_out) < floor * (1.0 - _SCALE_RTOL)
            if low.any():
                v_out = np.where(low, np.sign(v) * floor, v_out)
                cap = self.turn_rate_limit(v_out)
                w_low = np.clip(w, -cap, cap)
                w_out = np.where(low, w_low, w_out)
                kept = ~low | (np.abs(w_low - w) <= _SCALE_RTOL * np.abs(w))
                scale = np.where(low, np.abs(v_out) / np.where(av > 0, av, 1.0), scale)
        saturated = scale < 1.0 - _SCALE_RTOL
        return Saturation(readonly(v_out), readonly(w_out), readonly(scale), saturated, kept)


# -- statistics -------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class SaturationStats:
    """How often, and how hard, the limits acted over a run.

    Attributes
    ----------
    steps : int
        Control steps counted.
    saturated_steps : ndarray of int, shape (n,)
        Steps at which robot i's command was limited.
    curvature_lost_steps : ndarray of int, shape (n,)
        Steps at which robot i's curvature could not be kept (``min_speed``).
    min_scale : ndarray, shape (n,)
        The smallest common factor applied to robot i's (v, omega).
    """

    steps: int
    saturated_steps: npt.NDArray[np.int64]
    curvature_lost_steps: npt.NDArray[np.int64]
    min_scale: FloatArray

    @classmethod
    def empty(cls, n: int) -> SaturationStats:
        z = np.zeros(n, dtype=np.int64)
        return cls(0, z, z, np.ones(n))

    def add(self, sat: Saturation | None) -> SaturationStats:
        """These counts with one more step."""
        if sat is None:
            return dataclasses.replace(self, steps=self.steps + 1)
        return SaturationStats(
            self.steps + 1,
            self.saturated_steps + sat.saturated,
            self.curvature_lost_steps + ~sat.curvature_kept,
            np.minimum(self.min_scale, sat.scale),
        )

    @property
    def fraction(self) -> float:
        """Share of (robot, step) pairs with a limit active."""
        total = self.steps * len(self.saturated_steps)
        return float(self.saturated_steps.sum()) / total if total else 0.0

    @property
    def first_saturated(self) -> bool:
        """Whether any command was limited."""
        return bool(self.saturated_steps.any())

    def to_dict(self) -> dict[str, Any]:
        return {
            "steps": int(self.steps),
            "fraction": self.fraction,
            "saturated_steps": [int(x) for x in self.saturated_steps],
            "curvature_lost_steps": [int(x) for x in self.curvature_lost_steps],
            "min_scale": [float(x) for x in self.min_scale],
        }

    def summary(self) -> str:
        """One line: how often the limits acted."""
        if not self.steps:
            return "no steps"
        lost = int(self.curvature_lost_steps.sum())
        return (
            f"limits active in {self.fraction:.1%} of robot-steps "
            f"({int(self.saturated_steps.sum())} of {self.steps * len(self.min_scale)}), "
            f"smallest scale {float(self.min_scale.min()):.3g}, curvature lost in {lost}"
        )


# -- the sampled controller -------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class ControllerMemory:
    """What :class:`BeaconController` keeps between samples (read-only; each step makes a new one).

    Attributes
    ----------
    neighbour : ndarray, shape (n,), or None
        The previous neighbour bearings (None before the first sample).
    omega : ndarray, shape (n,)
        The turn rates applied over the last period.
    speed : ndarray, shape (n,)
        The linear speeds applied over the last period (the nominal ones before the first).
    los_rate : ndarray, shape (n,)
        The current (filtered) line-of-sight rate estimate.
    stats : SaturationStats
    """

    neighbour: FloatArray | None
    omega: FloatArray
    speed: FloatArray
    los_rate: FloatArray
    stats: SaturationStats


@dataclasses.dataclass(frozen=True, eq=False)
class BeaconController:
    """The law at a sample period with zero-order hold, the LOS rate from successive bearings.

    Parameters
    ----------
    params : PursuitParams
        The law; ``params.speed`` are the robots' own cruise speeds (each robot knows its own).
    period : float
        Sample period T > 0 (commands are held for T).
    limits : ActuatorLimits, optional
        Applied to every command.
    los_filter : float
        Time constant (>= 0) of a first-order low-pass filter on the rate estimate; 0: none.
        A filter trades lag for less amplified bearing noise (the difference quotient
        multiplies noise by sqrt(2) / T).

    Examples
    --------
    >>> p = PursuitParams.from_common(2, lam=0.5, mu=1.0, alpha0=0.0, alpha=0.0)
    >>> ctl = BeaconController(p, period=0.01)
    >>> cmd, mem = ctl.step(ctl.start(), np.array([np.pi / 2] * 2), np.array([np.pi / 2] * 2))
    >>> cmd.omega.round(12).tolist()  # no rate estimate yet at the first sample
    [1.0, 1.0]
    """

    params: PursuitParams
    period: float
    limits: ActuatorLimits | None = None
    los_filter: float = 0.0

    def __post_init__(self) -> None:
        instance("params", self.params, PursuitParams)
        object.__setattr__(self, "period", positive("period", self.period))
        object.__setattr__(self, "los_filter", real("los_filter", self.los_filter, at_least=0.0))
        instance("limits", self.limits, ActuatorLimits, or_none=True)

    def start(self, los_rate: npt.ArrayLike | None = None) -> ControllerMemory:
        """Memory before the first sample; ``los_rate`` seeds the estimate (default 0)."""
        n = self.params.n
        rate = np.zeros(n) if los_rate is None else _per_robot("los_rate", los_rate, n)
        return ControllerMemory(
            None, np.zeros(n), self.params.speed, readonly(rate), SaturationStats.empty(n)
        )

    def step(
        self,
        memory: ControllerMemory,
        neighbour: npt.ArrayLike,
        beacon: npt.ArrayLike,
        *,
        turned: npt.ArrayLike | None = None,
    ) -> tuple[Commands, ControllerMemory]:
        """One sample: bearings in, held commands out.

        Parameters
        ----------
        memory : ControllerMemory
            From :meth:`start` or the previous step.
        neighbour, beacon : array_like, shape (n,)
            Body-frame bearings kappa_i and kappa_ib now (radians).
        turned : array_like, shape (n,), optional
            Each robot's own heading change since the previous sample (a gyro or odometry);
            default: the applied turn rate times the period, exact under zero-order hold.

        Returns
        -------
        (Commands, ControllerMemory)
        """
        n, T = self.params.n, self.period
        kappa = _per_robot("neighbour", neighbour, n)
        kappa_b = _per_robot("beacon", beacon, n)
        rate = memory.los_rate
        if memory.neighbour is not None:
            dh = memory.omega * T if turned is None else _per_robot("turned", turned, n)
            raw = (wrap_angle(kappa - memory.neighbour) + dh) / T
            gain = T / (self.los_filter + T)
            rate = rate + gain * (raw - rate)
        # The rate term is psidot / nu_i with the robot's own speed (`u_i_shape`): the speed it
        # moved at while the rate was measured, which the limits may have lowered.
        u = _law(self.params, kappa, kappa_b, rate, memory.speed)
        cmd = unicycle_commands(u, self.params, limits=self.limits)
        moved = np.where(cmd.v > 0, cmd.v, self.params.speed)
        new = ControllerMemory(
            readonly(kappa), cmd.omega, readonly(moved), readonly(rate),
            memory.stats.add(cmd.saturation),
        )  # fmt: skip
        return cmd, new

    def step_poses(
        self,
        memory: ControllerMemory,
        poses: npt.ArrayLike,
        *,
        beacon: npt.ArrayLike | None = None,
        previous_poses: npt.ArrayLike | None = None,
    ) -> tuple[Commands, ControllerMemory]:
        """One sample from poses (n, 3): bearings computed, the own turn from the headings.

        With ``previous_poses`` the heading change is taken from the two poses (what a tracked
        robot's odometry gives), otherwise from the applied turn rate.
        """
        s = as_state(poses, self.params.n)
        b = self.params.beacon if beacon is None else np.asarray(beacon, dtype=float)
        kappa, kappa_b = body_bearings(s, b)
        turned = None
        if previous_poses is not None:
            prev = as_state(previous_poses, self.params.n)
            turned = wrap_angle(s[:, 2] - prev[:, 2])
        return self.step(memory, kappa, kappa_b, turned=turned)
