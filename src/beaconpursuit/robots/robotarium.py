"""The Robotarium (Georgia Tech's remote multi-robot testbed): a design that fits, and an adapter.

The Robotarium python simulator, ``rps.robotarium.Robotarium``, steps GRITSBots (differential
drive) at 0.033 s: per step ``poses = r.get_poses()`` (3 x N: x, y, heading),
``r.set_velocities(ids, dxu)`` (2 x N: v in m/s, omega in rad/s) and ``r.step()``; at the end
``r.debug()`` (v2.x, from its git repository) or ``r.call_at_scripts_end()`` (0.0.0 on PyPI)
reports boundary, collision and actuator errors. It clips each wheel separately, which bends
the commanded curvature; :class:`RobotariumAdapter` scales (v, omega) first
(:class:`~beaconpursuit.robots.controller.ActuatorLimits`), so the clip never acts.

:func:`design_for_robotarium` chooses an orbit radius and a speed that fit the arena and leave
wheel speed for transients, and parameters with the most negative spectral abscissa
(:func:`~beaconpursuit.theory.design.design_orbit`); :func:`fit_to_arena` does the same for the
shape parameters (lambda, alpha, alpha0) of a given scenario.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from .._types import FloatArray
from ..checks import integer, positive, real
from ..errors import InfeasibleDesignError, InvalidParameterError, ShapeError, show_value
from ..params import PursuitParams
from ..theory.design import Design, design_orbit
from .controller import ActuatorLimits, BeaconController, ControllerMemory, SaturationStats

__all__ = [
    "ROBOTARIUM",
    "RobotariumAdapter",
    "RobotariumRun",
    "RobotariumSpec",
    "design_for_robotarium",
    "fit_to_arena",
    "make_robotarium",
    "run_robotarium",
]


# The GRITSBot's actuator limits, owned by the controller that enforces them.
_GRITSBOT = ActuatorLimits.robotarium()


@dataclasses.dataclass(frozen=True)
class RobotariumSpec:
    """Constants of the Robotarium and its GRITSBots (SI units).

    ``axle_length`` is the 2026 figure (0.11 m; the PyPI 0.0.0 simulator uses 0.105 m, so
    0.11 is the safe side). ``max_turn_rate`` follows from the wheels: 2 r W / L.
    """

    time_step: float = 0.033
    max_speed: float = _GRITSBOT.max_speed  # type: ignore[assignment]
    max_wheel_speed: float = _GRITSBOT.max_wheel_speed  # type: ignore[assignment]
    wheel_radius: float = _GRITSBOT.wheel_radius  # type: ignore[assignment]
    axle_length: float = _GRITSBOT.axle_length  # type: ignore[assignment]
    robot_diameter: float = 0.11
    arena: tuple[float, float, float, float] = (-1.6, 1.6, -1.0, 1.0)

    @property
    def limits(self) -> ActuatorLimits:
        return ActuatorLimits(
            max_speed=self.max_speed,
            max_wheel_speed=self.max_wheel_speed,
            wheel_radius=self.wheel_radius,
            axle_length=self.axle_length,
        )

    @property
    def center(self) -> tuple[float, float]:
        x0, x1, y0, y1 = self.arena
        return (0.5 * (x0 + x1), 0.5 * (y0 + y1))

    @property
    def half_extent(self) -> float:
        """Distance from the arena's centre to its nearest wall."""
        x0, x1, y0, y1 = self.arena
        return 0.5 * min(x1 - x0, y1 - y0)


ROBOTARIUM = RobotariumSpec()

# Room kept between the orbit and the arena's wall, for transients (m).
_WALL_CLEARANCE = 0.25
# Share of the wheel speed the orbit may use; the rest is for transients.
_HEADROOM = 0.5


def _orbit_speed(radius: float, spec: RobotariumSpec, headroom: float) -> float:
    """The largest speed whose orbit uses ``headroom`` of the wheels: v (1 + L / 2R) <= h r W."""
    rim = spec.max_wheel_speed * spec.wheel_radius
    return headroom * min(spec.max_speed, rim / (1.0 + 0.5 * spec.axle_length / radius))


def _check_fit(design: Design, spec: RobotariumSpec) -> None:
    R, n = design.radius, design.params.n
    room = spec.half_extent - spec.robot_diameter / 2
    if room < R:
        raise InfeasibleDesignError(
            f"orbit radius {R:g} m does not fit the arena: the nearest wall is {room:g} m "
            "from the centre for a robot's centre"
        )
    gap = 2.0 * R * abs(math.sin(math.pi * design.m / n))
    if gap <= 2.0 * spec.robot_diameter:
        raise InfeasibleDesignError(
            f"n = {n} robots on radius {R:g} m with m = {design.m} are {gap:.3g} m apart, not "
            f"more than two robot diameters ({2 * spec.robot_diameter:g} m): choose a larger "
            "radius or fewer robots"
        )


def design_for_robotarium(
    n: int,
    *,
    radius: float | None = None,
    speed: float | None = None,
    headroom: float = _HEADROOM,
    spec: RobotariumSpec = ROBOTARIUM,
    **design: Any,
) -> Design:
    """A stable circling design about the arena's centre that fits the arena and the wheels.

    Parameters
    ----------
    n : int
        Number of robots.
    radius : float, optional
        Orbit radius (m); default min(0.5, the room to the wall less 0.25 m).
    speed : float, optional
        Cruise speed (m/s); default the speed whose orbit uses ``headroom`` of the wheel speed
        (0.09 m/s at 0.5 m).
    headroom : float
        In (0, 1].
    spec : RobotariumSpec
    **design
        Passed to :func:`~beaconpursuit.theory.design.design_orbit` (m, direction, lam, alpha,
        alpha0, max_gain).

    Returns
    -------
    Design
        ``params.beacon`` is the arena's centre.

    Raises
    ------
    InfeasibleDesignError
        If the orbit leaves the arena, packs the robots closer than two diameters, or needs
        more than the wheels can give.

    Examples
    --------
    >>> d = design_for_robotarium(4)
    >>> d.radius, round(d.params.speed_common, 4), d.report.verdict
    (0.5, 0.0901, 'stable')
    """
    headroom = real("headroom", headroom, above=0.0, at_most=1.0)
    room = spec.half_extent - spec.robot_diameter / 2 - _WALL_CLEARANCE
    R = min(0.5, room) if radius is None else positive("radius", radius)
    v = _orbit_speed(R, spec, float(headroom)) if speed is None else float(speed)
    lim = spec.limits
    top = lim.speed_limit or math.inf
    if not (math.isfinite(v) and 0 < v < top):
        raise InvalidParameterError(
            f"`speed` must lie in (0, {top:g}) m/s (the wheels' straight-line limit), got "
            f"{show_value(v)}"
        )
    w_max = float(lim.turn_rate_limit(v))
    d = design_orbit(n, R, speed=v, max_turn_rate=w_max, beacon=spec.center, **design)
    _check_fit(d, spec)
    return d


def fit_to_arena(
    params: PursuitParams,
    *,
    radius: float | None = None,
    speed: float | None = None,
    m: int | None = None,
    headroom: float = _HEADROOM,
    spec: RobotariumSpec = ROBOTARIUM,
) -> Design:
    """Scale a homogeneous parameter set to the arena: keep (lambda, alpha, alpha0), set R and nu.

    The orbit radius is 1 / (mu a) (`eqn:equilibriumValuesFromTheorem`), with a independent of
    mu, and stability depends on neither mu nor nu; so a new mu puts the same formation on the
    arena's radius, and a new speed only changes the time scale. Of the formations m that the
    parameters make stable, the one with the most negative spectral abscissa is kept (or ``m``).

    Raises
    ------
    InvalidParameterError
        If the parameters are not homogeneous (A1-A4).
    InfeasibleDesignError
        If no formation of these parameters is a stable circling equilibrium.
    """
    if not params.is_homogeneous():
        raise InvalidParameterError(
            "`params` must satisfy A1-A4 (one speed, mu = mu_b, one alpha, one alpha0) to be "
            "scaled to the arena; design from n with design_for_robotarium instead"
        )
    return design_for_robotarium(
        params.n,
        radius=radius,
        speed=speed,
        headroom=headroom,
        spec=spec,
        lam=params.lam,
        alpha=float(params.alpha[0]),
        alpha0=params.alpha0,
        m=m,
    )


# -- the adapter ------------------------------------------------------------------------------


def _as_poses_3xn(poses: npt.ArrayLike, n: int) -> FloatArray:
    p = np.array(poses, dtype=float)  # a copy: the simulator mutates its pose array in place
    if p.shape != (3, n):
        raise ShapeError(f"`poses` must be the Robotarium's 3 x N = (3, {n}), got {p.shape}")
    return p


@dataclasses.dataclass(frozen=True, eq=False)
class RobotariumAdapter:
    """The sampled controller in the Robotarium's layout (3 x N poses in, 2 x N commands out).

    Parameters
    ----------
    params : PursuitParams
        In metres and seconds; the beacon where it is in the arena.
    spec : RobotariumSpec
        Supplies the period (its ``time_step``) and, by default, the limits.
    limits : ActuatorLimits, optional
        Default ``spec.limits``.
    los_filter : float
        See :class:`~beaconpursuit.robots.controller.BeaconController`.
    """

    params: PursuitParams
    spec: RobotariumSpec = ROBOTARIUM
    limits: ActuatorLimits | None = None
    los_filter: float = 0.0

    @property
    def controller(self) -> BeaconController:
        lim = self.spec.limits if self.limits is None else self.limits
        return BeaconController(self.params, self.spec.time_step, lim, self.los_filter)

    def start(self) -> ControllerMemory:
        return self.controller.start()

    def step(
        self,
        memory: ControllerMemory,
        poses: npt.ArrayLike,
        previous: npt.ArrayLike | None = None,
    ) -> tuple[FloatArray, ControllerMemory]:
        """Commands (2, N) for the poses (3, N); ``previous`` poses give the own turn."""
        p = _as_poses_3xn(poses, self.params.n)
        prev = None if previous is None else _as_poses_3xn(previous, self.params.n).T
        cmd, mem = self.controller.step_poses(memory, p.T, previous_poses=prev)
        return cmd.dxu, mem


def make_robotarium(
    factory: Callable[..., Any], initial_poses: npt.ArrayLike, *, show_figure: bool = False
) -> Any:
    """Construct a Robotarium (either API) with the given initial poses (3, N).

    Arguments its constructor does not take (``skip_initialization`` before v2) are left out.
    """
    ic = np.array(initial_poses, dtype=float)
    if ic.ndim != 2 or ic.shape[0] != 3:
        raise ShapeError(f"`initial_poses` must have shape (3, N), got {ic.shape}")
    kwargs: dict[str, Any] = {
        "number_of_robots": int(ic.shape[1]),
        "show_figure": bool(show_figure),
        "initial_conditions": ic,
        "sim_in_real_time": False,
        "skip_initialization": True,
    }
    try:
        accepted = inspect.signature(factory).parameters
    except (TypeError, ValueError):  # pragma: no cover - builtins without a signature
        accepted = {}
    if accepted and not any(p.kind is p.VAR_KEYWORD for p in accepted.values()):
        kwargs = {k: v for k, v in kwargs.items() if k in accepted}
    return factory(**kwargs)


@dataclasses.dataclass(frozen=True, eq=False)
class RobotariumRun:
    """What a run through the adapter recorded.

    Attributes
    ----------
    times : ndarray, shape (K,)
    poses : ndarray, shape (K, n, 3)
        The poses the Robotarium returned (x, y, heading), the last after the final step.
    dxu : ndarray, shape (K - 1, 2, n)
        The commands sent.
    stats : SaturationStats
        How often the adapter scaled the commands.
    beacon : ndarray, shape (2,)
    errors : dict
        What the simulator counted (``_errors`` of the PyPI simulator), if it exposes it.
    """

    times: FloatArray
    poses: FloatArray
    dxu: FloatArray
    stats: SaturationStats
    beacon: FloatArray
    errors: dict[str, Any]

    def beacon_distances(self) -> FloatArray:
        d = self.poses[:, :, :2] - self.beacon
        return np.hypot(d[..., 0], d[..., 1])


def run_robotarium(
    robotarium: Any,
    adapter: RobotariumAdapter,
    iterations: int,
    *,
    finish: bool = True,
) -> RobotariumRun:
    """Drive a constructed Robotarium with the adapter for ``iterations`` steps.

    Each step reads the poses once, sends the scaled commands for every robot, and steps.
    ``finish`` calls ``debug()`` (v2.x) or ``call_at_scripts_end()`` (PyPI 0.0.0) at the end,
    which prints the simulator's error report and is required on the testbed.
    """
    iterations = integer("iterations", iterations, 1)
    n = adapter.params.n
    ids = np.arange(n)
    memory = adapter.start()
    previous = None
    poses, sent = [], []
    for _ in range(iterations):
        x = _as_poses_3xn(robotarium.get_poses(), n)
        dxu, memory = adapter.step(memory, x, previous)
        previous = x
        poses.append(x.T)
        sent.append(dxu)
        robotarium.set_velocities(ids, dxu.copy())  # the simulator clips in place
        robotarium.step()
    last = robotarium.get_poses()
    poses.append(_as_poses_3xn(last, n).T)
    if finish:
        end = getattr(robotarium, "debug", None) or robotarium.call_at_scripts_end
        end()
    dt = float(getattr(robotarium, "time_step", adapter.spec.time_step))
    errors = dict(getattr(robotarium, "_errors", {}) or {})
    return RobotariumRun(
        np.arange(iterations + 1) * dt,
        np.array(poses),
        np.array(sent),
        memory.stats,
        np.array(adapter.params.beacon),
        errors,
    )
