"""Disturbances beyond the paper's assumptions: noisy, late and sampled sensing, unequal speeds,
and a beacon that moves (the paper's future work) or jumps.

:class:`Disturbances` is frozen and validated; :meth:`Disturbances.from_mapping` reads the
``[robustness]`` table of a scenario (``docs/scenario.md``) as the ``files`` wing resolved it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from .._types import FloatArray
from ..checks import instance, point, real
from ..errors import InvalidParameterError, show_value
from .controller import ActuatorLimits

__all__ = ["BeaconMotion", "Disturbances"]


@dataclasses.dataclass(frozen=True, eq=False)
class BeaconMotion:
    """Where the beacon is at time t, relative to where it starts (``params.beacon``).

    It moves at a constant ``velocity``, or along ``waypoints`` (offsets from the start,
    visited in order at ``waypoint_speed``, then it stays at the last), and it may ``jump`` by
    a fixed offset at ``jump_time``. Everything zero: the paper's stationary beacon.

    Examples
    --------
    >>> m = BeaconMotion(waypoints=[[1.0, 0.0], [1.0, 1.0]], waypoint_speed=0.5)
    >>> m.offset(3.0).tolist()
    [1.0, 0.5]
    >>> BeaconMotion(velocity=(0.1, 0.0), jump=(0.0, 2.0), jump_time=5.0).offset(6.0).tolist()
    [0.6000000000000001, 2.0]
    """

    velocity: FloatArray = dataclasses.field(default=(0.0, 0.0))  # type: ignore[assignment]
    waypoints: FloatArray | None = None
    waypoint_speed: float = 0.0
    jump: FloatArray = dataclasses.field(default=(0.0, 0.0))  # type: ignore[assignment]
    jump_time: float = 0.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "velocity", point("velocity", self.velocity))
        set_(self, "jump", point("jump", self.jump))
        set_(self, "waypoint_speed", real("waypoint_speed", self.waypoint_speed, at_least=0.0))
        set_(self, "jump_time", real("jump_time", self.jump_time))
        if self.waypoints is not None:
            w = np.array(self.waypoints, dtype=float)
            if w.ndim != 2 or w.shape[1] != 2 or len(w) == 0 or not np.isfinite(w).all():
                raise InvalidParameterError(
                    f"`waypoints` must be a list of finite points [x, y], got "
                    f"{show_value(self.waypoints)}"
                )
            if self.waypoint_speed <= 0:
                raise InvalidParameterError(
                    f"`waypoint_speed` must be > 0 with waypoints, got {self.waypoint_speed}"
                )
            if np.any(self.velocity != 0):
                raise InvalidParameterError(
                    "give `velocity` or `waypoints`, not both "
                    f"(velocity = {self.velocity.tolist()})"
                )
            path = np.vstack([np.zeros((1, 2)), w])
            path.setflags(write=False)
            set_(self, "waypoints", path)
            legs = np.hypot(*np.diff(path, axis=0).T)
            set_(self, "_arc", np.concatenate([[0.0], np.cumsum(legs)]))

    @property
    def is_stationary(self) -> bool:
        return not np.any(self.velocity) and self.waypoints is None and not np.any(self.jump)

    @property
    def speed(self) -> float:
        """Nominal speed of the beacon (|velocity| or the waypoint speed)."""
        if self.waypoints is not None:
            return self.waypoint_speed
        return float(np.hypot(*self.velocity))

    def offset(self, t: float) -> FloatArray:
        """Displacement of the beacon from its start at time t >= 0, shape (2,)."""
        t = max(float(t), 0.0)
        out = self.velocity * t
        if self.waypoints is not None:
            s = min(self.waypoint_speed * t, float(self._arc[-1]))  # type: ignore[attr-defined]
            out = np.array(
                [np.interp(s, self._arc, self.waypoints[:, k]) for k in (0, 1)]  # type: ignore[attr-defined]
            )
        if t >= self.jump_time and np.any(self.jump):
            out = out + self.jump
        return out

    def last_event(self) -> float:
        """The time after which the beacon's motion no longer changes (jump, end of the path)."""
        t = self.jump_time if np.any(self.jump) else 0.0
        if self.waypoints is not None:
            t = max(t, float(self._arc[-1]) / self.waypoint_speed)  # type: ignore[attr-defined]
        return t

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "velocity": self.velocity.tolist(),
            "jump": self.jump.tolist(),
            "jump_time": self.jump_time,
        }
        if self.waypoints is not None:
            out["waypoints"] = self.waypoints[1:].tolist()
            out["waypoint_speed"] = self.waypoint_speed
        return out


@dataclasses.dataclass(frozen=True, eq=False)
class Disturbances:
    """Everything a robot run adds to the paper's ideal setting; the defaults add nothing.

    Parameters
    ----------
    noise : float
        Standard deviation (radians) of independent Gaussian noise on every bearing sample.
    delay : float
        Sensing delay (time): the sample at t_k sees the world at t_k - delay.
    period : float or None
        Sample-and-hold period; None: the caller's default (a scenario's ``integrator.dt``).
    speed_spread : float
        Relative speed heterogeneity (A1 relaxed): nu_i = nu_i (1 + speed_spread z_i) with z_i
        uniform in [-1, 1], seeded; must stay below 1.
    speeds : array_like, shape (n,), optional
        Explicit speeds instead (overrides ``speed_spread``).
    beacon : BeaconMotion
    los_filter : float
        Time constant of the line-of-sight rate filter (:class:`BeaconController`).
    limits : ActuatorLimits or None
    """

    noise: float = 0.0
    delay: float = 0.0
    period: float | None = None
    speed_spread: float = 0.0
    speeds: FloatArray | None = None
    beacon: BeaconMotion = dataclasses.field(default_factory=BeaconMotion)
    los_filter: float = 0.0
    limits: ActuatorLimits | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("noise", "delay", "speed_spread", "los_filter"):
            set_(self, name, real(name, getattr(self, name), at_least=0.0))
        if self.speed_spread >= 1.0:
            raise InvalidParameterError(
                f"`speed_spread` must be < 1 (speeds stay positive), got {self.speed_spread}"
            )
        if self.period is not None:
            T = real("period", self.period, at_least=0.0)
            if T == 0:
                raise InvalidParameterError("`period` must be > 0, got 0")
            set_(self, "period", T)
        if self.speeds is not None:
            s = np.array(self.speeds, dtype=float)
            if s.ndim != 1 or not np.isfinite(s).all() or (s <= 0).any():
                raise InvalidParameterError(
                    f"`speeds` must be a list of finite speeds > 0, got {show_value(self.speeds)}"
                )
            s.setflags(write=False)
            set_(self, "speeds", s)
        instance("beacon", self.beacon, BeaconMotion)
        instance("limits", self.limits, ActuatorLimits, or_none=True)

    def replace(self, **changes: Any) -> Disturbances:
        return dataclasses.replace(self, **changes)

    def robot_speeds(self, nominal: npt.ArrayLike, rng: np.random.Generator) -> FloatArray:
        """The robots' actual speeds: ``speeds``, or the nominal ones spread (one draw of rng)."""
        nom = np.asarray(nominal, dtype=float)
        if self.speeds is not None:
            if self.speeds.shape != nom.shape:
                raise InvalidParameterError(
                    f"`speeds` must hold {nom.shape[0]} values (one per robot), got "
                    f"{self.speeds.shape[0]}"
                )
            return self.speeds
        z = rng.uniform(-1.0, 1.0, size=nom.shape)
        return nom * (1.0 + self.speed_spread * z)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None) -> Disturbances:
        """From a scenario's resolved ``[robustness]`` table (keys as in ``docs/scenario.md``).

        Keys that are not disturbances (``seed``, ``window``, ``tolerance``, ``sweep``) are
        ignored here.
        """
        if not data:
            return cls()
        beacon = data.get("beacon") or {}
        limits = data.get("limits") or {}
        motion = BeaconMotion(
            velocity=beacon.get("velocity", (0.0, 0.0)),
            waypoints=beacon.get("waypoints"),
            waypoint_speed=beacon.get("waypoint_speed", 0.0),
            jump=beacon.get("jump", (0.0, 0.0)),
            jump_time=beacon.get("jump_time", 0.0),
        )
        lim = None
        if limits:
            preset = limits.get("preset")
            fields = {k: v for k, v in limits.items() if k != "preset" and v is not None}
            if preset == "robotarium":
                base = ActuatorLimits.robotarium()
                lim = dataclasses.replace(base, **fields)
            elif preset not in (None, "none"):
                raise InvalidParameterError(
                    f"`limits.preset` must be 'robotarium' or 'none', got {show_value(preset)}"
                )
            elif fields:
                lim = ActuatorLimits(**fields)
        return cls(
            noise=data.get("noise", 0.0),
            delay=data.get("delay", 0.0),
            period=data.get("period"),
            speed_spread=data.get("speed_spread", 0.0),
            speeds=data.get("speeds"),
            beacon=motion,
            los_filter=data.get("los_filter", 0.0),
            limits=lim,
        )

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "noise": self.noise,
            "delay": self.delay,
            "period": self.period,
            "speed_spread": self.speed_spread,
            "los_filter": self.los_filter,
            "beacon": self.beacon.to_dict(),
        }
        if self.speeds is not None:
            out["speeds"] = self.speeds.tolist()
        if self.limits is not None:
            out["limits"] = {
                f.name: getattr(self.limits, f.name) for f in dataclasses.fields(self.limits)
            }
        return out
