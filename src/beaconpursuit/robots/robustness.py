"""Robustness sweeps: one disturbance at a list of levels, each run measured against the ideal run.

For every level the scenario is run with :func:`~beaconpursuit.robots.unicycle.simulate_robots`
(the scenario's ``[robustness]`` settings as the base, the swept disturbance set to the level)
and compared with the *reference*: the same robots, start and period with no disturbance, which
settles on the circling orbit of the paper. Over the final ``window`` of each run:

* ``radius_error``: RMS over robots and samples of (rho_ib - R) / R, R the reference radius
  (distances to where the beacon is at that time);
* ``spacing_error``: RMS of the angular spacing about the beacon, wrap(phi_{i+1} - phi_i),
  minus the reference spacing (radians);
* ``settling_time``: from when on every robot stays within ``tolerance`` of R (NaN: never);
* the share of robot-samples where an actuator limit acted.

The same seed drives every level (common random numbers), so the curves are smooth in the level.
"""

from __future__ import annotations

import dataclasses
import math
import types
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from .._types import FloatArray, wrap_angle
from ..checks import positive, readonly
from ..errors import InvalidParameterError, show_value
from ..params import PursuitParams
from .disturbances import Disturbances
from .unicycle import RobotRun, simulate_robots

__all__ = [
    "DISTURBANCE_KINDS",
    "DisturbanceKind",
    "RobustnessResult",
    "parse_levels",
    "robustness_sweep",
    "scenario_disturbances",
    "scenario_sweep",
]

# Defaults of the measurement (a [robustness] table may set window and tolerance).
_WINDOW_FRACTION = 0.25
_TOLERANCE = 0.02
# The reference counts as settled when its radii spread less than this (relative) in the window.
_SETTLED_RTOL = 1e-3


@dataclasses.dataclass(frozen=True)
class DisturbanceKind:
    """One sweepable disturbance: how a level changes the base disturbances."""

    name: str
    unit: str
    description: str
    apply: Callable[[Disturbances, float, float], Disturbances]
    positive: bool = False


def _direction(vec: FloatArray) -> FloatArray:
    norm = float(np.hypot(*vec))
    return vec / norm if norm > 0 else np.array([1.0, 0.0])


def _beacon_speed(base: Disturbances, level: float, duration: float) -> Disturbances:
    m = base.beacon
    if m.waypoints is not None:
        motion = (
            dataclasses.replace(m, waypoint_speed=level)
            if level > 0
            else dataclasses.replace(m, waypoints=None, waypoint_speed=0.0)
        )
    else:
        motion = dataclasses.replace(m, velocity=level * _direction(m.velocity))
    return base.replace(beacon=motion)


def _beacon_jump(base: Disturbances, level: float, duration: float) -> Disturbances:
    m = base.beacon
    when = m.jump_time if np.any(m.jump) else 0.5 * duration
    return base.replace(
        beacon=dataclasses.replace(m, jump=level * _direction(m.jump), jump_time=when)
    )


def _kinds() -> Mapping[str, DisturbanceKind]:
    kinds = [
        DisturbanceKind(
            "noise", "rad", "std of Gaussian noise on every bearing sample",
            lambda b, x, d: b.replace(noise=x),
        ),
        DisturbanceKind(
            "delay", "time", "sensing delay", lambda b, x, d: b.replace(delay=x)
        ),
        DisturbanceKind(
            "period", "time", "sample-and-hold period", lambda b, x, d: b.replace(period=x),
            positive=True,
        ),
        DisturbanceKind(
            "speed_spread", "relative", "speeds nu (1 + s z), z uniform in [-1, 1] (A1 relaxed)",
            lambda b, x, d: b.replace(speed_spread=x, speeds=None),
        ),
        DisturbanceKind(
            "beacon_speed", "length/time",
            "beacon speed (constant velocity, or along the waypoints)", _beacon_speed,
        ),
        DisturbanceKind(
            "beacon_jump", "length", "distance the beacon jumps (at jump_time, default mid-run)",
            _beacon_jump,
        ),
    ]  # fmt: skip
    return types.MappingProxyType({k.name: k for k in kinds})


DISTURBANCE_KINDS: Mapping[str, DisturbanceKind] = _kinds()
"""Registry of sweepable disturbances: name -> :class:`DisturbanceKind`."""


def parse_levels(text: str) -> FloatArray:
    """Levels from ``"start:stop:count"`` (inclusive, like numpy.linspace) or ``"a,b,c"``.

    Examples
    --------
    >>> parse_levels("0:0.1:3").tolist()
    [0.0, 0.05, 0.1]
    >>> parse_levels("0.01, 0.02").tolist()
    [0.01, 0.02]
    """
    raw = str(text).strip()
    try:
        if ":" in raw:
            parts = raw.split(":")
            if len(parts) != 3:
                raise ValueError
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
            if count < 1:
                raise ValueError
            levels = np.linspace(start, stop, count)
        else:
            levels = np.array([float(x) for x in raw.split(",") if x.strip()])
    except ValueError:
        raise InvalidParameterError(
            f"`levels` must be 'start:stop:count' (count >= 1) or 'a,b,c', got {show_value(text)}"
        ) from None
    if levels.size == 0 or not np.isfinite(levels).all():
        raise InvalidParameterError(f"`levels` must be finite numbers, got {show_value(text)}")
    return levels


@dataclasses.dataclass(frozen=True, eq=False)
class RobustnessResult:
    """A sweep of one disturbance: the measured errors at each level.

    Attributes
    ----------
    disturbance : str
        Key of :data:`DISTURBANCE_KINDS`.
    unit : str
    levels : ndarray, shape (L,)
    radius_error, max_radius_error : ndarray, shape (L,)
        RMS and largest relative radius error over the window (NaN where the run failed).
    spacing_error : ndarray, shape (L,)
        RMS spacing error (radians).
    settling_time : ndarray, shape (L,)
        When every robot entered the ``tolerance`` band for good (NaN: never).
    saturation : ndarray, shape (L,)
        Share of robot-samples with an actuator limit active.
    status : tuple of str
        Per level: "ok", "collision", "failed".
    messages : tuple of str
    reference_radius : float
        Mean final radius of the undisturbed run.
    reference_spacing : ndarray, shape (n,)
    reference_settled : bool
        Whether the undisturbed run held its radius to 1e-3 over the window; if not, the
        errors measure distance from a formation that is itself still moving.
    seed : int
    settings : Mapping
        period, duration, window, tolerance, the base disturbances, the scenario's name.
    runs : tuple of RobotRun
        The runs, when asked for (``keep_runs=True``).
    """

    disturbance: str
    unit: str
    levels: FloatArray
    radius_error: FloatArray
    max_radius_error: FloatArray
    spacing_error: FloatArray
    settling_time: FloatArray
    saturation: FloatArray
    status: tuple[str, ...]
    messages: tuple[str, ...]
    reference_radius: float
    reference_spacing: FloatArray
    reference_settled: bool
    seed: int
    settings: Mapping[str, Any]
    runs: tuple[RobotRun, ...] = ()

    COLUMNS = (
        "level", "radius_error", "max_radius_error", "spacing_error", "settling_time",
        "saturation", "status",
    )  # fmt: skip

    def rows(self) -> list[dict[str, Any]]:
        """One dict per level, keys :attr:`COLUMNS` (for a printed table or a CSV)."""
        return [
            {
                "level": float(self.levels[i]),
                "radius_error": float(self.radius_error[i]),
                "max_radius_error": float(self.max_radius_error[i]),
                "spacing_error": float(self.spacing_error[i]),
                "settling_time": float(self.settling_time[i]),
                "saturation": float(self.saturation[i]),
                "status": self.status[i],
            }
            for i in range(len(self.levels))
        ]

    def breaking_level(self, threshold: float = 0.1, metric: str = "max_radius_error") -> float:
        """The smallest level whose ``metric`` exceeds ``threshold`` or that failed (NaN: none)."""
        values = getattr(self, metric)
        bad = ~(values <= threshold) | np.array([s != "ok" for s in self.status])
        return float(self.levels[np.argmax(bad)]) if bad.any() else math.nan

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: settings, the reference and the rows."""

        def num(x: float) -> float | None:
            return None if not math.isfinite(x) else float(x)

        return {
            "disturbance": self.disturbance,
            "unit": self.unit,
            "seed": self.seed,
            "settings": dict(self.settings),
            "reference": {
                "radius": self.reference_radius,
                "spacing": [float(s) for s in self.reference_spacing],
                "settled": self.reference_settled,
            },
            "rows": [
                {k: (num(v) if isinstance(v, float) else v) for k, v in row.items()}
                | {"message": self.messages[i]}
                for i, row in enumerate(self.rows())
            ],
        }


def _scenario_parts(scenario: Any) -> dict[str, Any]:
    """What a sweep needs from a Scenario (duck-typed: ``robots`` does not import ``files``)."""
    try:
        params = scenario.params
        initial = getattr(scenario.initial, "state", scenario.initial)
        t0, t1 = scenario.t_span
        integrator = scenario.integrator
    except AttributeError as err:
        raise InvalidParameterError(
            "`scenario` must be a Scenario (params, initial, t_span, integrator, robustness), "
            f"got {type(scenario).__name__}: {err}"
        ) from None
    if not isinstance(params, PursuitParams):
        raise InvalidParameterError(
            f"`scenario.params` must be PursuitParams, got {show_value(params)}"
        )
    return {
        "params": params,
        "initial": np.asarray(initial, dtype=float),
        "duration": float(t1) - float(t0),
        "dt": float(integrator.get("dt", 0.01)),
        "collision_distance": float(integrator.get("collision_distance", 1e-3)),
        "collision_pairs": str(integrator.get("collision_pairs", "pursuit")),
        "robustness": dict(getattr(scenario, "robustness", None) or {}),
        "name": str(getattr(scenario, "name", "scenario")),
    }


def scenario_disturbances(scenario: Any) -> Disturbances:
    """The base disturbances of a scenario's ``[robustness]`` table (none if it has no table)."""
    return Disturbances.from_mapping(_scenario_parts(scenario)["robustness"])


def scenario_sweep(scenario: Any) -> tuple[str, FloatArray] | None:
    """The sweep a scenario's ``[robustness.sweep]`` asks for: (disturbance, levels), or None."""
    sweep = _scenario_parts(scenario)["robustness"].get("sweep")
    if not sweep:
        return None
    return str(sweep["disturbance"]), np.array(sweep["levels"], dtype=float)


def _metrics(
    run: RobotRun, radius: float, spacing: FloatArray, window: float, tol: float
) -> tuple[float, float, float, float]:
    rel = run.beacon_distances() / radius - 1.0
    sp = wrap_angle(run.spacings() - spacing)
    late = run.times >= run.times[-1] - window - 1e-12
    outside = np.abs(rel).max(axis=1) >= tol
    if outside[-1]:
        settle = math.nan
    else:
        bad = np.nonzero(outside)[0]
        settle = float(run.times[bad[-1] + 1]) if bad.size else float(run.times[0])
    return (
        float(np.sqrt(np.mean(rel[late] ** 2))),
        float(np.abs(rel[late]).max()),
        float(np.sqrt(np.mean(sp[late] ** 2))),
        settle,
    )


def robustness_sweep(
    scenario: Any,
    disturbance: str,
    levels: Sequence[float] | npt.ArrayLike | str,
    *,
    seed: int | None = None,
    duration: float | None = None,
    period: float | None = None,
    window: float | None = None,
    tolerance: float | None = None,
    record_every: int = 1,
    keep_runs: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> RobustnessResult:
    """Run a scenario at each level of one disturbance and measure it against the ideal run.

    Parameters
    ----------
    scenario : Scenario
        A loaded scenario (``files.scenario``); its ``[robustness]`` table gives the base
        disturbances, period, window, tolerance and seed.
    disturbance : str
        Key of :data:`DISTURBANCE_KINDS`: "noise", "delay", "period", "speed_spread",
        "beacon_speed", "beacon_jump".
    levels : sequence of float or str
        The levels (units of the kind), or a string for :func:`parse_levels`.
    seed : int, optional
        Overrides ``robustness.seed``; with neither, one is drawn and recorded.
    duration, period, window, tolerance : float, optional
        Override the scenario's run time (t_end - t0), sample period (``robustness.period``,
        else ``integrator.dt``), measurement window (default the last quarter) and settling
        band (default 0.02).
    record_every : int
        Keep every k-th sample of each run (the metrics use the kept samples).
    keep_runs : bool
        Keep every :class:`RobotRun` in the result (for plots of the paths).
    progress : callable or None
        ``progress(done, total)`` after each run: the undisturbed one, then one per level
        (``total`` = levels + 1).

    Returns
    -------
    RobustnessResult

    Raises
    ------
    InvalidParameterError
        For an unknown disturbance, a bad level (negative, or a period <= 0) or a bad setting.
    """
    if disturbance not in DISTURBANCE_KINDS:
        raise InvalidParameterError(
            f"`disturbance` must be one of {', '.join(map(repr, DISTURBANCE_KINDS))}, "
            f"got {show_value(disturbance)}"
        )
    if progress is not None and not callable(progress):
        raise InvalidParameterError(f"`progress` must be callable or None, got {progress!r}")
    kind = DISTURBANCE_KINDS[disturbance]
    lv = parse_levels(levels) if isinstance(levels, str) else np.array(levels, dtype=float)
    if lv.ndim != 1 or lv.size == 0 or not np.isfinite(lv).all():
        raise InvalidParameterError(
            f"`levels` must be a non-empty list of numbers, got {show_value(levels)}"
        )
    if (lv < 0).any() or (kind.positive and (lv <= 0).any()):
        rule = "> 0" if kind.positive else ">= 0"
        raise InvalidParameterError(
            f"`levels` of {show_value(disturbance)} must be {rule}, got {lv.tolist()}"
        )
    parts = _scenario_parts(scenario)
    rob = parts["robustness"]
    base = Disturbances.from_mapping(rob)
    dur = float(duration) if duration is not None else parts["duration"]
    T = float(period) if period is not None else (base.period or parts["dt"])
    win = float(window) if window is not None else rob.get("window") or _WINDOW_FRACTION * dur
    tol = float(tolerance) if tolerance is not None else rob.get("tolerance") or _TOLERANCE
    for name, value in (("duration", dur), ("period", T), ("window", win), ("tolerance", tol)):
        positive(name, value)
    if seed is None:
        seed = rob.get("seed")
    if seed is None:
        seed = int(np.random.SeedSequence().entropy % (2**63))
    run_kw = {
        "seed": int(seed),
        "record_every": record_every,
        "collision_distance": parts["collision_distance"],
        "collision_pairs": parts["collision_pairs"],
    }
    p, s0 = parts["params"], parts["initial"]
    ref_T = min(T, float(lv.min())) if disturbance == "period" else T
    reference = simulate_robots(
        p, s0, dur, period=ref_T, disturbances=Disturbances(limits=base.limits), **run_kw
    )
    total = lv.size + 1
    if progress is not None:
        progress(1, total)
    if not reference.success:
        raise InvalidParameterError(
            f"the undisturbed run of `scenario` {show_value(parts['name'])} does not complete "
            f"({reference.message}): nothing to measure against"
        )
    late = reference.times >= reference.times[-1] - win - 1e-12
    rho_ref = reference.beacon_distances()[late]
    radius = float(rho_ref[-1].mean())
    settled = bool(np.ptp(rho_ref) <= _SETTLED_RTOL * radius)
    spacing = reference.spacings()[-1]
    out: dict[str, list[Any]] = {k: [] for k in ("re", "mre", "se", "st", "sat", "status", "msg")}
    runs = []
    for done, level in enumerate(lv, start=2):  # the undisturbed run was the first
        dist = kind.apply(base, float(level), dur)
        run = simulate_robots(p, s0, dur, period=dist.period or T, disturbances=dist, **run_kw)
        if progress is not None:
            progress(done, total)
        if keep_runs:
            runs.append(run)
        if run.success:
            re, mre, se, st = _metrics(run, radius, spacing, win, tol)
        else:
            re = mre = se = st = math.nan
        for key, val in zip(
            ("re", "mre", "se", "st", "sat", "status", "msg"),
            (re, mre, se, st, run.stats.fraction, run.status, run.message),
            strict=True,
        ):
            out[key].append(val)
    settings = {
        "scenario": parts["name"],
        "period": T,
        "duration": dur,
        "window": win,
        "tolerance": tol,
        "base": base.to_dict(),
        "description": kind.description,
    }
    arr = {k: readonly(out[k]) for k in ("re", "mre", "se", "st", "sat")}
    lv.setflags(write=False)
    return RobustnessResult(
        disturbance,
        kind.unit,
        lv,
        arr["re"],
        arr["mre"],
        arr["se"],
        arr["st"],
        arr["sat"],
        tuple(out["status"]),
        tuple(out["msg"]),
        radius,
        spacing,
        settled,
        int(seed),
        types.MappingProxyType(settings),
        tuple(runs),
    )
