"""The explorer's setting as a scenario file and a shell command, and back; the presets.

:func:`scenario_toml` writes the scenario file of a setting and :func:`scenario_of` reads it
back with :func:`~beaconpursuit.files.scenario.parse_scenario`, so that a bad value gets the
one-line message ``beaconpursuit run`` would print; :func:`command_text` is a shell command
that reproduces the run. :func:`setting_from_scenario` goes the other way, for
``beaconpursuit explore SCENARIO``; :func:`preset` gives the page's ready settings.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ....errors import InvalidParameterError, ScenarioError, show_value
from .setting import BEACONS, GRAPHS, MAP_RANGES, Setting, angle_word

if TYPE_CHECKING:  # pragma: no cover
    from ....files.scenario import Scenario


def _toml(value: Any, name: str) -> str:
    """A TOML literal; values of the wrong type are written as they are, so that the scenario
    reader refuses them with its own message."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise InvalidParameterError(f"`{name}` must be a number, got {show_value(value)}")


def _angle_toml(value: Any, name: str) -> str:
    if isinstance(value, float | np.floating) and math.isfinite(value):
        word = angle_word(float(value))
        if word is not None:
            return f'"{word}"'
    return _toml(value, name)


def _law_lines(s: Setting) -> list[str]:
    """The [law] table, or nothing for the paper's system (the ring, a beacon at rest)."""
    if s.graph not in GRAPHS:
        raise ScenarioError(
            f"must be one of {', '.join(map(repr, GRAPHS))}, got {show_value(s.graph)}",
            key="law.graph",
        )
    if s.beacon not in BEACONS:
        raise ScenarioError(
            f"must be one of {', '.join(map(repr, BEACONS))}, got {show_value(s.beacon)}",
            key="law.beacons[0].motion",
        )
    if s.graph == "ring" and s.beacon == "fixed":
        return []
    graph = {"ring": '"ring"', "chain": '"chain"'}.get(s.graph)
    if graph is None:
        graph = f"{{ step = {_toml(s.graph_step, 'graph_step')} }}"
    lines = ["", "[law]", 'name = "paper"', f"graph = {graph}"]
    if s.beacon == "circle":
        radius, speed = s.beacon_radius, s.beacon_speed
        if isinstance(radius, int | float) and radius == 0 and not isinstance(radius, bool):
            raise ScenarioError(
                "must be > 0 for a beacon going round a circle, got 0",
                key="law.beacons[0].radius",
            )
        omega = speed / radius if _is_number(speed) and _is_number(radius) else speed
        lines += [
            "",
            "[[law.beacons]]",
            'motion = "circle"',
            "center = [0.0, 0.0]",
            f"radius = {_toml(radius, 'beacon_radius')}",
            f"omega = {_toml(omega, 'beacon_speed')}  # rad per unit time: speed / radius",
        ]
    elif s.beacon == "drift":
        lines += [
            "",
            "[[law.beacons]]",
            'motion = "constant_velocity"',
            "start = [0.0, 0.0]",
            f"velocity = [{_toml(s.beacon_speed, 'beacon_speed')}, 0.0]",
        ]
    return lines


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)


def scenario_toml(setting: Setting) -> str:
    """The setting as the text of a scenario file named "explore".

    :func:`~beaconpursuit.files.scenario.parse_scenario` reads it back to the same parameters,
    initial condition, law setup, time span and integrator; ``beaconpursuit run`` on the saved
    file repeats :func:`motion_of`'s run. Angles that are exact multiples of pi are written
    as such (``"pi/6"``), other numbers with every digit.

    Raises
    ------
    ScenarioError
        For a beacon or graph the page does not offer, or a circling beacon of radius 0.
    InvalidParameterError
        For a value that is not a number at all (None, a list where a number goes).
    """
    s = setting
    alpha = s.alpha
    if isinstance(alpha, tuple):
        alpha_text = "[" + ", ".join(_angle_toml(a, "alpha") for a in alpha) + "]"
    else:
        alpha_text = _angle_toml(alpha, "alpha")
    law = _law_lines(s)
    moving = s.beacon != "fixed"
    lines = [
        "# Saved by beaconpursuit explore; run it with: beaconpursuit run explore.toml",
        'name = "explore"',
        f'description = "n = {s.n} agents, set in beaconpursuit explore"',
        "",
        "[params]",
        f"n = {_toml(s.n, 'n')}",
        f"lam = {_toml(s.lam, 'lam')}",
        f"mu = {_toml(s.mu, 'mu')}",
        f"alpha = {alpha_text}",
        f"alpha0 = {_angle_toml(s.alpha0, 'alpha0')}",
        *([] if moving else ["beacon = [0.0, 0.0]"]),
        *law,
        "",
        "[initial]",
    ]
    if s.initial == "ring":
        lines += [
            'kind = "ring"',
            f"radius = {_toml(s.radius, 'radius')}",
            f"direction = {_toml(s.direction, 'direction')}",
        ]
    elif s.initial == "random":
        lines += [
            'kind = "random"',
            f"seed = {_toml(s.seed, 'seed')}",
            f"radius = {_toml(s.radius, 'radius')}",
            f"min_separation = {_toml(s.min_separation, 'min_separation')}",
        ]
    else:
        lines.append(f"kind = {_toml(s.initial, 'initial')}")
    lines += [
        "",
        "[time]",
        f"t_end = {_toml(s.t_end, 't_end')}",
        "",
        "[integrator]",
        'method = "rk4"',
        f"dt = {_toml(s.dt, 'dt')}",
        f"save_every = {_toml(s.save_every, 'save_every')}",
        "",
        "[output]",
        "netcdf = true",
        "png = true",
        "",
    ]
    return "\n".join(lines)


def scenario_of(setting: Setting) -> Scenario:
    """The validated scenario of a setting: ``parse_scenario(scenario_toml(setting))``.

    Raises
    ------
    ScenarioError
        With the message ``beaconpursuit run`` prints for the same file
        (``params.lam: must lie in the closed interval [0, 1], got 1.2``).
    """
    from ....files.scenario import parse_scenario

    if not isinstance(setting, Setting):
        raise InvalidParameterError(f"`setting` must be a Setting, got {type(setting).__name__}")
    return parse_scenario(scenario_toml(setting), default_name="explore")


_HEREDOC = "BEACONPURSUIT_SCENARIO"


def command_text(setting: Setting) -> str:
    """A POSIX shell command that writes ``explore.toml`` and runs it.

    A here-document (quoted, so the shell expands nothing in it) writes the scenario of
    :func:`scenario_toml` to ``explore.toml`` in the working directory, then
    ``beaconpursuit run explore.toml`` runs it (results in ``out/explore``).

    Raises
    ------
    ScenarioError, InvalidParameterError
        As :func:`scenario_of`: the command is only given for a valid setting.
    """
    scenario_of(setting)
    text = scenario_toml(setting)
    return f"cat > explore.toml <<'{_HEREDOC}'\n{text}{_HEREDOC}\nbeaconpursuit run explore.toml\n"


# -- from a scenario -------------------------------------------------------------------------


def _refuse(what: str, key: str) -> ScenarioError:
    return ScenarioError(f"the explorer cannot show {what}", key=key)


def setting_from_scenario(scenario: Scenario, **overrides: Any) -> Setting:
    """The setting of a scenario, for ``beaconpursuit explore SCENARIO``.

    Parameters
    ----------
    scenario : Scenario
    **overrides
        Setting fields to set as well (e.g. the map axes).

    Raises
    ------
    ScenarioError
        One line naming the key of what the page cannot show: another law, a pursuit graph
        other than the ring, {step = k} or the chain, several beacons or a beacon motion other
        than those of :data:`BEACONS`, per-agent mu, speed or alpha_b, mu_b != mu, a beacon
        away from the origin, an explicit start, t0 != 0, an integrator other than rk4.
    """
    from ....files.scenario import Scenario
    from ....system.beacons import Circle, ConstantVelocity, Fixed
    from ....system.model import PursuitGraph

    if not isinstance(scenario, Scenario):
        raise InvalidParameterError(f"`scenario` must be a Scenario, got {type(scenario).__name__}")
    p, setup = scenario.params, scenario.setup
    n = p.n
    if setup.law.name != "paper":
        raise _refuse(f"the law {setup.law.name!r} (only the paper's)", "law.name")
    for name in ("mu", "mu_b", "speed", "alpha_b"):
        values = np.asarray(getattr(p, name))
        if not np.all(values == values[0]):
            raise _refuse(f"per-agent {name} (one value for every agent)", f"params.{name}")
    if not np.all(p.mu_b == p.mu):
        raise _refuse("mu_b different from mu", "params.mu_b")
    if p.speed[0] != 1.0:
        raise _refuse(f"the speed {p.speed[0]:g} (only 1)", "params.speed")
    if np.any(np.asarray(p.beacon) != 0.0):
        raise _refuse("a beacon away from the origin", "params.beacon")
    graph, step = "ring", 1
    if setup.graph is not None and not setup.graph.is_ring():
        if setup.graph == PursuitGraph.chain(n):
            graph = "chain"
        else:
            for k in range(2, n):
                if setup.graph == PursuitGraph.cyclic(n, k):
                    graph, step = "step", k
                    break
            else:
                raise _refuse(f"the pursuit graph ({setup.graph.describe()})", "law.graph")
    beacon, b_radius, b_speed = "fixed", 1.0, 0.0
    if setup.beacons is not None:
        if len(setup.beacons) > 1:
            raise _refuse(f"{len(setup.beacons)} beacons (only one)", "law.beacons")
        b = setup.beacons[0]
        at_origin = True
        if isinstance(b, Fixed):
            at_origin = not np.any(b.at)
        elif isinstance(b, Circle):
            at_origin = not np.any(b.center) and b.phase == 0.0 and b.radius > 0
            beacon, b_radius, b_speed = "circle", float(b.radius), float(b.omega * b.radius)
        elif isinstance(b, ConstantVelocity):
            at_origin = not np.any(b.start) and b.velocity[1] == 0.0
            beacon, b_speed = "drift", float(b.velocity[0])
        else:
            raise _refuse(f"a {b.kind!r} beacon", "law.beacons[0].motion")
        if not at_origin:
            raise _refuse(
                "this beacon motion (a circle about the origin from (radius, 0), a drift "
                "along x from the origin, or at rest at the origin)",
                "law.beacons[0]",
            )
    init = scenario.initial
    fields: dict[str, Any] = {}
    args = dict(init.arguments)
    if init.kind == "random":
        fields = {
            "initial": "random",
            "seed": int(init.seed),
            "radius": float(args.get("radius", 5.0)),
            "min_separation": float(args.get("min_separation", 0.1)),
        }
    elif init.kind == "ring":
        extra = [k for k in ("phase", "heading_offset", "jitter") if args.get(k, 0.0) != 0.0]
        if extra:
            raise _refuse(f"a ring start with {extra[0]}", f"initial.{extra[0]}")
        fields = {
            "initial": "ring",
            "radius": float(args["radius"]),
            "direction": int(args.get("direction", 1)),
        }
    else:
        raise _refuse(f"a {init.kind!r} start (only random and ring)", "initial.kind")
    if scenario.t_span[0] != 0.0:
        raise _refuse("a start time t0 != 0", "time.t0")
    integ = scenario.integrator
    if integ["method"] != "rk4":
        raise _refuse(f"the method {integ['method']!r} (only rk4)", "integrator.method")
    alpha = np.asarray(p.alpha, dtype=float)
    values: dict[str, Any] = {
        "n": n,
        "lam": float(p.lam),
        "mu": float(p.mu[0]),
        "alpha0": float(p.alpha_b[0]),
        "alpha": float(alpha[0]) if np.all(alpha == alpha[0]) else tuple(alpha.tolist()),
        "beacon": beacon,
        "beacon_radius": b_radius,
        "beacon_speed": b_speed,
        "graph": graph,
        "graph_step": step,
        "t_end": float(scenario.t_span[1]),
        "dt": float(integ["dt"]),
        "save_every": int(integ["save_every"]),
        **fields,
    }
    names = {f.name for f in dataclasses.fields(Setting)}
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise InvalidParameterError(f"`{unknown[0]}` is not a field of Setting")
    values.update(overrides)
    for axis in ("map_x", "map_y"):
        if f"{axis}_range" not in overrides:
            name = values.get(axis, Setting.__dataclass_fields__[axis].default)
            values[f"{axis}_range"] = _range_about(name, values)
    return Setting(**values)


def _range_about(name: str, values: dict[str, Any]) -> tuple[float, float]:
    """The default range of map axis ``name``, widened to hold the scenario's own value."""
    low, high = MAP_RANGES[name]
    value = values.get(name)
    if isinstance(value, tuple):  # per-agent alpha_i: the map's alpha is their mean
        value = float(np.mean(value))
    if value is None or low <= value <= high:
        return (low, high)
    pad = 0.1 * (high - low)
    return (min(low, value - pad), max(high, value + pad))


PRESETS = ("Figure 2", "Figure 4", "Moving beacon", "Pure pursuit (lambda = 0)")
"""Names of the settings :func:`preset` gives."""


def preset(name: str) -> Setting:
    """A ready setting: "Figure 2" (the defaults, ``circling.toml``), "Figure 4"
    (``spiral.toml``: three agents spiralling out on M_2), "Moving beacon" (six agents
    round a beacon that goes round a circle) or "Pure pursuit (lambda = 0)".

    Raises
    ------
    InvalidParameterError
        For another name.
    """
    if name == "Figure 2":
        return Setting()
    if name == "Figure 4":
        from ...figures.scenarios import shipped_scenario

        return setting_from_scenario(shipped_scenario("spiral"))
    if name == "Moving beacon":
        return Setting(
            n=6, alpha=math.pi / 6, beacon="circle", beacon_radius=2.0, beacon_speed=0.04,
            initial="ring", radius=1.2, t_end=200.0,
        )  # fmt: skip
    if name == "Pure pursuit (lambda = 0)":
        return Setting(n=5, lam=0.0, alpha=math.pi / 5, seed=4, min_separation=0.3, t_end=100.0)
    raise InvalidParameterError(f"`preset` must be one of {PRESETS}, got {show_value(name)}")
