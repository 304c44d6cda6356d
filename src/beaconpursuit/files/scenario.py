"""TOML scenarios: parameters, initial condition, time span, integrator and output settings.

A scenario file is read with :mod:`tomllib` and validated into a frozen :class:`Scenario`; every
failure is a :class:`~beaconpursuit.errors.ScenarioError` whose message starts with the key path
(``params.lam: must lie in the closed interval [0, 1], got 1.2``). The format is documented key
by key in ``docs/scenario.md``; in short::

    name = "circling"
    [params]      n, lam, mu, mu_b, alpha, alpha0 | alpha_b, speed, beacon
    [law]         name, graph, beacon_of; [[law.beacons]] motion and its keys
    [initial]     kind = "random" | "ring" | "explicit", and that kind's arguments
    [time]        t0, t_end
    [integrator]  method, dt, save_every, rtol, atol, collision_distance, collision_pairs,
                  kernel
    [output]      dir, name, netcdf, png, svg, csv
    [robustness]  seed, period, noise, delay, speed_spread | speeds, los_filter, window,
                  tolerance; [robustness.beacon], [robustness.limits], [robustness.sweep]

Angles (``alpha``, ``alpha0``, ``alpha_b``, ``initial.phase``, ``initial.heading_offset`` and the
headings of an explicit state) may be numbers or strings such as ``"7*pi/12"``.

:meth:`Scenario.to_dict` gives the resolved scenario (every default filled in, every angle a
number, the seed drawn if the file had none): loading it back with :func:`scenario_from_dict`
gives the same scenario, which is what results carry as provenance.
The optional ``[law]`` table (:mod:`.law_table`) names the law, the pursuit graph and the
beacons beyond the paper's; it is read into :attr:`Scenario.setup`, a
:class:`~beaconpursuit.system.laws.LawSetup` (the paper's system when the file has none).
The optional ``[robustness]`` table (disturbances beyond the paper's assumptions, for the robot
runs of :mod:`beaconpursuit.robots`) is validated here and kept, resolved, as the read-only
mapping :attr:`Scenario.robustness`; ``robots.Disturbances.from_mapping`` reads it.
:meth:`Scenario.simulate_arguments` gives the arguments of
:func:`beaconpursuit.simulation.simulate.simulate`; this module does not run anything itself
(the ``files`` wing sits below ``simulation`` in DESIGN.md).
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import re
import secrets
import types
from collections.abc import Callable, Mapping
from os import PathLike
from pathlib import Path
from typing import Any

from ..errors import BeaconPursuitError, ScenarioError, show_value
from ..params import PursuitParams
from ..simulation.initial import INITIAL_KINDS, InitialCondition, initial_from_spec
from ..system.laws import LawSetup
from .law_table import read_law_table
from .toml import (
    BACKTICKED,
    REQUIRED,
    Table,
    dumps_toml,
    loads_toml,
    read_angle,
    read_angles,
    read_bool,
    read_int,
    read_levels,
    read_number,
    read_numbers,
    read_point,
    read_points,
    read_string,
    read_text_file,
    scenario_error,
)

__all__ = [
    "INTEGRATOR_DEFAULTS",
    "OUTPUT_DEFAULTS",
    "Scenario",
    "load_scenario",
    "parse_scenario",
    "scenario_error",
    "scenario_from_dict",
    "simulate_error",
]

_TOP_KEYS = (
    "name", "description", "params", "law", "initial", "time", "integrator", "output",
    "robustness",
)  # fmt: skip
_PARAM_KEYS = ("n", "lam", "mu", "mu_b", "alpha", "alpha0", "alpha_b", "speed", "beacon")

INTEGRATOR_DEFAULTS: Mapping[str, Any] = types.MappingProxyType(
    {
        "method": "rk4",
        "dt": 0.01,
        "save_every": 1,
        "rtol": 1e-9,
        "atol": 1e-12,
        "collision_distance": 1e-3,
        "collision_pairs": "pursuit",
        "kernel": "auto",
    }
)
"""Defaults of the ``[integrator]`` table (those of ``simulate``)."""

_INTEGRATOR_READERS: dict[str, Callable[[Any, str], Any]] = {
    "method": read_string,
    "dt": read_number,
    "save_every": read_int,
    "rtol": read_number,
    "atol": read_number,
    "collision_distance": read_number,
    "collision_pairs": read_string,
    "kernel": read_string,
}
# Rules checked here; the method, collision_pairs and kernel names are checked by simulate and
# mapped back to their keys by scenario_error.
_INTEGRATOR_RULES: dict[str, tuple[Callable[[Any], bool], str]] = {
    "dt": (lambda v: v > 0, "must be > 0"),
    "save_every": (lambda v: v >= 1, "must be >= 1"),
    "rtol": (lambda v: v > 0, "must be > 0"),
    "atol": (lambda v: v > 0, "must be > 0"),
    "collision_distance": (lambda v: v >= 0, "must be >= 0"),
}

OUTPUT_DEFAULTS: Mapping[str, Any] = types.MappingProxyType(
    {"dir": None, "name": None, "netcdf": True, "png": True, "svg": False, "csv": False}
)
"""Defaults of the ``[output]`` table; ``dir`` None means the caller's choice, ``name`` None the
scenario name."""

# Readers for the keyword arguments of the initial-condition kinds (simulation.initial);
# an argument not listed here is read as a number.
_INITIAL_READERS: dict[str, Callable[[Any, str], Any]] = {
    "seed": read_int,
    "max_tries": read_int,
    "direction": read_int,
    "phase": read_angle,
    "heading_offset": read_angle,
}
# Arguments of the kinds that a scenario does not set in [initial]: n and beacon come from
# [params]; a generator cannot be written in TOML.
_INITIAL_FROM_PARAMS = frozenset({"n", "beacon", "rng"})

# Tolerance of the whole-number-of-steps rule, as in simulation.simulate.
_STEP_RTOL = 1e-9
_NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*")


@dataclasses.dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario: everything needed to repeat one run and store its results.

    Attributes
    ----------
    name : str
        Used for the output folder and file names; letters, digits, ``_ . + -``.
    description : str
    params : PursuitParams
    initial : InitialCondition
        The initial state (n, 3) with its recipe (kind, seed, arguments).
    t_span : tuple of float
        (t0, t_end), t_end > t0.
    integrator : Mapping
        method, dt, save_every, rtol, atol, collision_distance, collision_pairs, kernel.
    output : Mapping
        dir (str or None), name (str), netcdf, png, svg, csv (bool).
    source : str or None
        Where the scenario was read from.
    robustness : Mapping or None
        The resolved ``[robustness]`` table (nested read-only mappings, every default filled
        in, the seed drawn), or None when the file has none.
    setup : LawSetup
        The law, the pursuit graph and the beacons of the ``[law]`` table (the paper's system,
        ``LawSetup()``, when the file has none).
    law_table : Mapping or None
        The resolved ``[law]`` table (read-only; every angle a number, the graph spelled
        out), or None when the file has none.
    """

    name: str
    description: str
    params: PursuitParams
    initial: InitialCondition
    t_span: tuple[float, float]
    integrator: Mapping[str, Any]
    output: Mapping[str, Any]
    source: str | None = None
    robustness: Mapping[str, Any] | None = None
    setup: LawSetup = dataclasses.field(default_factory=LawSetup)
    law_table: Mapping[str, Any] | None = None

    def __repr__(self) -> str:
        return (
            f"Scenario(name={self.name!r}, n={self.params.n}, t_span={self.t_span}, "
            f"initial={self.initial.kind!r}, seed={self.seed}, "
            f"method={self.integrator['method']!r})"
        )

    def __post_init__(self) -> None:
        object.__setattr__(self, "integrator", types.MappingProxyType(dict(self.integrator)))
        object.__setattr__(self, "output", types.MappingProxyType(dict(self.output)))
        if self.robustness is not None:
            object.__setattr__(self, "robustness", _freeze(self.robustness))
        if self.law_table is not None:
            object.__setattr__(self, "law_table", _freeze(self.law_table))

    @property
    def seed(self) -> int | None:
        """The seed of the initial condition (drawn at parse time if the file had none)."""
        return self.initial.seed

    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario as plain Python, in the TOML layout.

        Every default is filled in and every angle is a number (radians); loading the result
        with :func:`scenario_from_dict` gives the same scenario.
        """
        initial: dict[str, Any] = {"kind": self.initial.kind}
        if self.initial.seed is not None:
            initial["seed"] = self.initial.seed
        for key, value in self.initial.arguments.items():
            if key not in _INITIAL_FROM_PARAMS:
                initial[key] = value.tolist() if hasattr(value, "tolist") else value
        if self.initial.kind == "explicit":
            initial["state"] = self.initial.state.tolist()
        output = {k: v for k, v in self.output.items() if v is not None}
        params = self.params.to_dict()
        law: dict[str, Any] = {}
        if self.law_table is not None:
            law = {"law": _thaw(self.law_table)}
            if "beacons" in self.law_table:
                del params["beacon"]  # the beacons are those of [[law.beacons]]
        out = {
            "name": self.name,
            "description": self.description,
            "params": params,
            **law,
            "initial": initial,
            "time": {"t0": self.t_span[0], "t_end": self.t_span[1]},
            "integrator": dict(self.integrator),
            "output": output,
        }
        if self.robustness is not None:
            out["robustness"] = _thaw(self.robustness)
        return out

    def to_toml(self) -> str:
        """The resolved scenario (:meth:`to_dict`) as TOML text; :func:`parse_scenario` reads
        it back to the same scenario."""
        return dumps_toml(self.to_dict())

    def simulate_arguments(self) -> dict[str, Any]:
        """Keyword arguments for :func:`beaconpursuit.simulation.simulate.simulate`.

        ``params``, ``initial`` (the :class:`InitialCondition`, from which ``simulate`` records
        ``attrs["initial"]`` and ``attrs["seed"]``), ``t_span``, the integrator settings and
        ``attrs`` carrying the provenance: ``scenario`` (the resolved scenario,
        :meth:`to_dict`, with its ``[law]`` table), ``scenario_name`` and
        ``scenario_source``; and, when :attr:`setup` is not the paper's system, its ``law``,
        ``graph``, ``beacons`` and ``beacon_of``. Run it with
        ``simulate(**scenario.simulate_arguments())``.

        Examples
        --------
        >>> s = parse_scenario('''
        ... [params]
        ... n = 3
        ... lam = 0.5
        ... mu = 1.0
        ... alpha = "pi/6"
        ... alpha0 = "pi/4"
        ... [initial]
        ... kind = "ring"
        ... radius = 2.0
        ... [time]
        ... t_end = 1.0
        ... ''')
        >>> sorted(s.simulate_arguments())[:4]
        ['atol', 'attrs', 'collision_distance', 'collision_pairs']
        """
        attrs: dict[str, Any] = {
            "scenario": self.to_dict(),
            "scenario_name": self.name,
            "scenario_source": self.source or "",
        }
        setup = self.setup
        law: dict[str, Any] = {}
        if not setup.is_default():
            law = {"law": setup.law, "graph": setup.graph, "beacons": setup.beacons,
                   "beacon_of": setup.beacon_of}  # fmt: skip
        return {
            "params": self.params,
            "initial": self.initial,
            "t_span": self.t_span,
            **self.integrator,
            **law,
            "attrs": attrs,
        }


def _params_error(error: BeaconPursuitError, raw: Mapping[str, Any]) -> ScenarioError:
    """Map a PursuitParams error to the [params] key the user wrote."""
    match = BACKTICKED.match(str(error))
    if match is None:
        return ScenarioError(str(error), key="params")
    name, index = match["name"], match["index"] or ""
    if name == "alpha_b" and "alpha0" in raw:
        name = "alpha0"
    elif name == "mu_b" and "mu_b" not in raw:
        name = "mu"  # mu_b defaults to mu
    if not isinstance(raw.get(name), list):
        index = ""  # the user gave one value for every agent
    return ScenarioError(match["rest"], key=f"params.{name}{index}")


def read_params_table(data: Any) -> PursuitParams:
    """The [params] table of a scenario (or of a sweep) as validated parameters."""
    table = Table(data, "params", _PARAM_KEYS)
    n = table.get("n", read_int)
    per_agent = n if n >= 2 else None
    if "alpha0" in table and "alpha_b" in table:
        raise ScenarioError(
            "give alpha0 (one beacon offset for every agent, A3) or alpha_b, not both",
            key="params.alpha_b",
        )
    if "alpha0" not in table and "alpha_b" not in table:
        raise ScenarioError(
            "required key is missing (the beacon bearing offset; or give alpha_b)",
            key="params.alpha0",
        )

    def numbers(v: Any, k: str) -> Any:
        return read_numbers(v, k, per_agent)

    def angles(v: Any, k: str) -> Any:
        return read_angles(v, k, per_agent)

    mu = table.get("mu", numbers)
    values = {
        "n": n,
        "lam": table.get("lam", read_number),
        "mu": mu,
        "mu_b": table.get("mu_b", numbers, mu),
        "alpha": table.get("alpha", angles),
        "alpha_b": table.get("alpha0", read_angle, None)
        if "alpha0" in table
        else table.get("alpha_b", angles),
        "speed": table.get("speed", numbers, 1.0),
        "beacon": table.get("beacon", read_point, [0.0, 0.0]),
    }
    try:
        return PursuitParams(**values)
    except BeaconPursuitError as err:
        raise _params_error(err, table.data) from None


def _read_initial(data: Any, params: PursuitParams, beacon: Any) -> InitialCondition:
    raw = {"kind": "random"} if data is None else data
    if not isinstance(raw, Mapping):
        Table(raw, "initial", ())  # raises the type error
    kind = Table({"kind": raw.get("kind", "random")}, "initial", ("kind",)).get("kind", read_string)
    if kind not in INITIAL_KINDS:
        raise ScenarioError(
            f"must be one of {', '.join(repr(k) for k in INITIAL_KINDS)}, got {show_value(kind)}",
            key="initial.kind",
        )
    signature = inspect.signature(INITIAL_KINDS[kind]).parameters
    arguments = {k: p for k, p in signature.items() if k not in _INITIAL_FROM_PARAMS}
    table = Table(raw, "initial", {"kind", *arguments})
    kwargs: dict[str, Any] = {}
    for name, parameter in arguments.items():
        reader = _INITIAL_READERS.get(name, read_number)
        if name == "state":

            def reader(v: Any, k: str) -> Any:
                return _read_state(v, k, params.n)

        required = parameter.default is inspect.Parameter.empty
        # Defaults are filled in so that the resolved scenario spells out the whole recipe.
        value = table.get(name, reader, REQUIRED if required else parameter.default)
        if value is not None:
            kwargs[name] = value
    if kwargs.get("seed", 0) < 0:
        raise ScenarioError(f"must be >= 0, got {kwargs['seed']}", key="initial.seed")
    try:
        return initial_from_spec(kind, params.n, beacon=beacon, **kwargs)
    except BeaconPursuitError as err:
        raise scenario_error(err, "initial", aliases={"initial": "state"}) from None


def _read_state(value: Any, key: str, n: int) -> list[list[float]]:
    if not isinstance(value, list) or len(value) != n:
        got = f"a list of {len(value)}" if isinstance(value, list) else repr(value)
        raise ScenarioError(f"must list n = {n} rows [x, y, heading], got {got}", key=key)
    rows = []
    for i, row in enumerate(value):
        if not isinstance(row, list) or len(row) != 3:
            raise ScenarioError(
                f"must be a row [x, y, heading], got {show_value(row)}", key=f"{key}[{i}]"
            )
        rows.append(
            [
                read_number(row[0], f"{key}[{i}][0]"),
                read_number(row[1], f"{key}[{i}][1]"),
                read_angle(row[2], f"{key}[{i}][2]"),
            ]
        )
    return rows


def _read_time(data: Any) -> tuple[float, float]:
    table = Table(data, "time", ("t0", "t_end"))
    t0 = table.get("t0", read_number, 0.0)
    t_end = table.get("t_end", read_number)
    if not t_end > t0:
        raise ScenarioError(f"must be greater than t0 = {t0:g}, got {t_end:g}", key="time.t_end")
    return t0, t_end


def _check_whole_steps(t_span: tuple[float, float], dt: float) -> None:
    """simulate's rule: every method saves on the grid t0 + k dt, so t_end - t0 = N dt."""
    steps = (t_span[1] - t_span[0]) / dt
    if not steps <= 2.0**53:  # also inf; simulate's own bound on the steps
        raise ScenarioError(
            f"(t_end - t0) / integrator.dt = {steps:.3g} steps, more than 2^53 = 9.01e+15 (the "
            "float64 grid t0 + k dt cannot count them): take a larger integrator.dt or a "
            "shorter t_end",
            key="time.t_end",
        )
    if abs(steps - round(steps)) > _STEP_RTOL * max(1.0, steps):
        raise ScenarioError(
            f"t_end - t0 = {t_span[1] - t_span[0]:g} must be a whole number of steps "
            f"integrator.dt = {dt:g}, got {steps:.12g} steps",
            key="time.t_end",
        )


def _read_integrator(data: Any) -> dict[str, Any]:
    table = Table({} if data is None else data, "integrator", INTEGRATOR_DEFAULTS)
    out = {}
    for name, default in INTEGRATOR_DEFAULTS.items():
        value = table.get(name, _INTEGRATOR_READERS[name], default)
        rule = _INTEGRATOR_RULES.get(name)
        if rule is not None and not rule[0](value):
            raise ScenarioError(f"{rule[1]}, got {show_value(value)}", key=table.key(name))
        out[name] = value
    return out


def _read_output(data: Any, name: str) -> dict[str, Any]:
    table = Table({} if data is None else data, "output", OUTPUT_DEFAULTS)
    out: dict[str, Any] = {}
    for key, default in OUTPUT_DEFAULTS.items():
        reader = read_string if key in ("dir", "name") else read_bool
        out[key] = table.get(key, reader, default)
    if out["name"] is None:
        out["name"] = name
    elif not _NAME_PATTERN.fullmatch(out["name"]):
        raise ScenarioError(_name_rule(out["name"]), key="output.name")
    return out


def _name_rule(value: str) -> str:
    return (
        "must start with a letter or digit and hold only letters, digits and _ . + - "
        f"(it names files), got {show_value(value)}"
    )


# -- [robustness] -----------------------------------------------------------------------------

# The sweepable disturbances of beaconpursuit.robots.DISTURBANCE_KINDS (files does not import
# robots; a test keeps the two lists equal).
SWEEP_KINDS = ("noise", "delay", "period", "speed_spread", "beacon_speed", "beacon_jump")
_ROBUSTNESS_KEYS = (
    "seed", "period", "noise", "delay", "speed_spread", "speeds", "los_filter", "window",
    "tolerance", "beacon", "limits", "sweep",
)  # fmt: skip
_LIMIT_KEYS = (
    "max_speed", "max_turn_rate", "max_wheel_speed", "wheel_radius", "axle_length", "min_speed"
)  # fmt: skip
_LIMIT_PRESETS = ("none", "robotarium")


def _freeze(value: Any) -> Any:
    if isinstance(value, Mapping):
        return types.MappingProxyType({k: _freeze(v) for k, v in value.items()})
    if isinstance(value, list | tuple):
        return tuple(_freeze(v) for v in value)
    return value


def _thaw(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _thaw(v) for k, v in value.items()}
    if isinstance(value, tuple | list):
        return [_thaw(v) for v in value]
    return value


def _checked(table: Table, name: str, read: Callable[[Any, str], Any], default: Any,
             rule: Callable[[Any], bool], text: str) -> Any:  # fmt: skip
    value = table.get(name, read, default)
    if value is not None and not rule(value):
        raise ScenarioError(f"{text}, got {show_value(value)}", key=table.key(name))
    return value


def _read_robustness(
    data: Any, params: PursuitParams, t_span: tuple[float, float], integrator: Mapping[str, Any]
) -> dict[str, Any]:
    """The ``[robustness]`` table, resolved: every default filled in, the seed drawn."""
    table = Table(data, "robustness", _ROBUSTNESS_KEYS)
    duration = t_span[1] - t_span[0]
    positive = (lambda v: v > 0, "must be > 0")
    nonneg = (lambda v: v >= 0, "must be >= 0")
    out: dict[str, Any] = {
        "seed": _checked(table, "seed", read_int, None, *nonneg),
        "period": _checked(table, "period", read_number, integrator["dt"], *positive),
        "noise": _checked(table, "noise", read_angle, 0.0, *nonneg),
        "delay": _checked(table, "delay", read_number, 0.0, *nonneg),
        "speed_spread": _checked(
            table, "speed_spread", read_number, 0.0, lambda v: 0 <= v < 1,
            "must lie in [0, 1) (speeds stay positive)",
        ),
        "los_filter": _checked(table, "los_filter", read_number, 0.0, *nonneg),
        "window": _checked(table, "window", read_number, 0.25 * duration, *positive),
        "tolerance": _checked(table, "tolerance", read_number, 0.02, *positive),
    }  # fmt: skip
    if out["seed"] is None:
        out["seed"] = secrets.randbelow(2**63 - 1)
    if "speeds" in table:
        if "speed_spread" in table:
            raise ScenarioError("give speeds or speed_spread, not both", key="robustness.speeds")
        speeds = table.get("speeds", lambda v, k: read_numbers(v, k, params.n))
        speeds = speeds if isinstance(speeds, list) else [speeds] * params.n
        for i, v in enumerate(speeds):
            if not v > 0:
                raise ScenarioError(
                    f"must be > 0, got {show_value(v)}", key=f"robustness.speeds[{i}]"
                )
        out["speeds"] = speeds
        del out["speed_spread"]  # the resolved table names one of the two
    out["beacon"] = _read_beacon_motion(table.data.get("beacon", {}), duration)
    if "limits" in table:
        out["limits"] = _read_limits(table.data["limits"])
    if "sweep" in table:
        sweep = Table(table.data["sweep"], "robustness.sweep", ("disturbance", "levels"))
        kind = sweep.get("disturbance", read_string)
        if kind not in SWEEP_KINDS:
            raise ScenarioError(
                f"must be one of {', '.join(map(repr, SWEEP_KINDS))}, got {show_value(kind)}",
                key="robustness.sweep.disturbance",
            )
        levels = sweep.get("levels", read_levels)
        low = 0.0 if kind != "period" else math.ulp(0.0)
        for i, v in enumerate(levels):
            if v < low:
                rule = "> 0" if kind == "period" else ">= 0"
                raise ScenarioError(
                    f"must be {rule}, got {show_value(v)}", key=f"robustness.sweep.levels[{i}]"
                )
        out["sweep"] = {"disturbance": kind, "levels": levels}
    return out


def _read_beacon_motion(data: Any, duration: float) -> dict[str, Any]:
    keys = ("velocity", "waypoints", "waypoint_speed", "jump", "jump_time")
    table = Table(data, "robustness.beacon", keys)
    out: dict[str, Any] = {"velocity": table.get("velocity", read_point, [0.0, 0.0])}
    if "waypoints" in table:
        if any(out["velocity"]):
            raise ScenarioError(
                "give velocity or waypoints, not both", key="robustness.beacon.waypoints"
            )
        out["waypoints"] = table.get("waypoints", read_points)
        out["waypoint_speed"] = _checked(
            table, "waypoint_speed", read_number, REQUIRED, lambda v: v > 0, "must be > 0"
        )
    elif "waypoint_speed" in table:
        raise ScenarioError(
            "needs waypoints (the path to follow)", key="robustness.beacon.waypoint_speed"
        )
    out["jump"] = table.get("jump", read_point, [0.0, 0.0])
    out["jump_time"] = _checked(
        table, "jump_time", read_number, 0.5 * duration, lambda v: v >= 0,
        "must be >= 0 (time since the start of the run)",
    )  # fmt: skip
    return out


def _read_limits(data: Any) -> dict[str, Any]:
    table = Table(data, "robustness.limits", ("preset", *_LIMIT_KEYS))
    preset = table.get("preset", read_string, "none")
    if preset not in _LIMIT_PRESETS:
        raise ScenarioError(
            f"must be one of {', '.join(map(repr, _LIMIT_PRESETS))}, got {show_value(preset)}",
            key="robustness.limits.preset",
        )
    out: dict[str, Any] = {"preset": preset}
    for name in _LIMIT_KEYS:
        rule = (lambda v: v >= 0, "must be >= 0") if name == "min_speed" else (
            lambda v: v > 0, "must be > 0")  # fmt: skip
        value = _checked(table, name, read_number, None, *rule)
        if value is not None:
            out[name] = value
    if preset == "none" and "max_wheel_speed" in out:
        for name in ("wheel_radius", "axle_length"):
            if name not in out:
                raise ScenarioError(
                    "required with max_wheel_speed (the drive geometry)",
                    key=f"robustness.limits.{name}",
                )
    return out


def _required_table(root: Table, name: str) -> Any:
    if name not in root:
        raise ScenarioError("required table is missing", key=name)
    return root.data[name]


def scenario_from_dict(
    data: Mapping[str, Any], *, source: str | None = None, default_name: str = "scenario"
) -> Scenario:
    """Validate a scenario given as a mapping in the TOML layout (e.g. from ``tomllib``).

    Parameters
    ----------
    data : Mapping
        Top-level keys name, description, params, law, initial, time, integrator, output,
        robustness.
    source : str, optional
        Where it came from, for messages and provenance.
    default_name : str
        The name if ``data`` has none.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Naming the key path, the rule and the value.
    """
    root = Table(data, "", _TOP_KEYS)
    name = root.get("name", read_string, default_name)
    if not _NAME_PATTERN.fullmatch(name):
        raise ScenarioError(_name_rule(name), key="name")
    description = root.get("description", read_string, "")
    params = read_params_table(_required_table(root, "params"))
    t_span = _read_time(_required_table(root, "time"))
    setup, law_table = LawSetup(), None
    beacon = params.beacon
    if "law" in data:
        folder = Path(source).resolve().parent if source else None
        setup, law_table = read_law_table(
            data["law"], params, params_beacon="beacon" in data["params"], folder=folder
        )
        if setup.beacons is not None:
            # The random and ring starts centre on the first beacon where the run starts.
            beacon = setup.beacons[0].position(t_span[0])
    integrator = _read_integrator(data.get("integrator"))
    _check_whole_steps(t_span, integrator["dt"])
    output = _read_output(data.get("output"), name)
    initial = _read_initial(data.get("initial"), params, beacon)
    robustness = (
        _read_robustness(data["robustness"], params, t_span, integrator)
        if "robustness" in data
        else None
    )
    return Scenario(
        name, description, params, initial, t_span, integrator, output, source, robustness,
        setup, law_table,
    )  # fmt: skip


def parse_scenario(
    text: str, *, source: str | None = None, default_name: str = "scenario"
) -> Scenario:
    """Parse and validate the text of a TOML scenario.

    Parameters
    ----------
    text : str
        TOML.
    source : str, optional
        Where the text came from (a file name), used in messages and provenance.
    default_name : str
        The scenario name when the text sets none.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        For malformed TOML (with line and column), unknown or missing keys, wrong types and
        values that break a rule; the message starts with the key path.

    Examples
    --------
    >>> parse_scenario('''
    ... [params]
    ... n = 3
    ... lam = 1.2
    ... mu = 1.0
    ... alpha = "pi/6"
    ... alpha0 = "pi/4"
    ... ''')
    Traceback (most recent call last):
    ...
    beaconpursuit.errors.ScenarioError: params.lam: must lie in the closed interval [0, 1], got 1.2
    """
    data = loads_toml(text, source=source)
    return scenario_from_dict(data, source=source, default_name=default_name)


def load_scenario(path: str | PathLike[str]) -> Scenario:
    """Read and validate a TOML scenario file.

    The scenario name defaults to the file name without its suffix.

    Raises
    ------
    ScenarioError
        If the file cannot be read, or as :func:`parse_scenario`.
    """
    p = Path(path)
    text = read_text_file(p, "scenario")
    stem = p.stem if _NAME_PATTERN.fullmatch(p.stem) else "scenario"
    return parse_scenario(text, source=str(p), default_name=stem)


_SIMULATE_KEYS = {
    "`t_span`": "time.t_end", "`dt`": "integrator.dt", "`save_every`": "integrator.save_every",
}  # fmt: skip
"""Arguments of ``simulate`` that the integrator's size and step-count rules name, and their
scenario keys (:func:`scenario_error` knows only one section)."""

_LAW_ARGUMENTS = ("`law`", "`graph`", "`beacons`", "`beacon_of`")
"""simulate's arguments that come from the scenario's [law] table."""


def simulate_error(error: BeaconPursuitError) -> str:
    """The one line for an error that ``simulate`` raised on :meth:`Scenario.simulate_arguments`,
    with the scenario's key paths (what ``beaconpursuit run`` prints after ``error:``).

    Examples
    --------
    >>> from beaconpursuit.errors import InvalidParameterError
    >>> simulate_error(InvalidParameterError("`graph` must be a PursuitGraph, got 3"))
    'law.graph: must be a PursuitGraph, got 3'
    """
    from ..errors import ResourceError

    text = str(error)
    if text.startswith(_LAW_ARGUMENTS):
        return str(scenario_error(error, "law"))
    if isinstance(error, ResourceError) or text.startswith("`dt` = "):
        for arg, key in _SIMULATE_KEYS.items():
            text = text.replace(arg, key)
        return text
    return str(scenario_error(error, "integrator"))
