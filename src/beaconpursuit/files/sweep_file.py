"""Sweep files: a TOML grid (or list) of parameter points x replicates, read and checked.

A sweep file is read with :mod:`tomllib`; every failure is a
:class:`~beaconpursuit.errors.ScenarioError` whose message starts with the key path
(``grid.lam: empty range (num = 0)``). The result is the sweep's mapping in the layout of
:meth:`beaconpursuit.ensembles.SweepSpec.from_dict`, which builds the sweep (and
checks the ranges of the ``[classify]`` tolerances); this module does not run anything (the
``files`` wing sits below ``simulation`` in DESIGN.md). The format, key by key, is in
``docs/ensembles.md``; in short::

    name = "fig2-basins"         description = "..."
    replicates = 200             seed = 2024          (root of every run's seed)
    [params]      the base point, as in a scenario: n, lam, mu, mu_b, alpha, alpha0 | alpha_b,
                  speed, beacon
    [grid]        parameter = [values]  or  { start, stop, num }  or  { start, stop, step }
                  (Cartesian product, the first axis varying slowest), or instead
    [[points]]    one table per point, each setting the same parameters
    [initial]     kind = "random" (default) | "ring" (with jitter), and its arguments (no seed)
    [time]        t0, t_end
    [integrator]  dt, save_every, collision_distance, collision_pairs (RK4, the batched engine)
    [classify]    window, tol, growth, monotonicity, periodicity, pure_shape_tol, min_frames
    [run]         chunk_size
    [law]         the law, pursuit graph and beacons, as in a scenario (name, graph, beacon_of,
                  [[law.beacons]]); [grid] may then vary beacon_speed (every moving beacon's
                  linear speed)

Angles (``alpha``, ``alpha0``, ``alpha_b`` and their grid values, range ends included) may be
strings such as ``"7pi/12"``.
"""

from __future__ import annotations

import inspect
import math
import sys
from collections.abc import Callable, Mapping
from os import PathLike
from pathlib import Path
from typing import Any

from ..errors import BeaconPursuitError, ScenarioError, show_value
from ..params import PursuitParams
from ..simulation.initial import INITIAL_KINDS
from .law_table import read_law
from .scenario import read_params_table
from .toml import Table, loads_toml, read_angle, read_int, read_number, read_string, read_text_file

__all__ = ["SWEEP_KEYS", "load_sweep", "parse_sweep"]

SWEEP_KEYS: tuple[str, ...] = (
    "name",
    "description",
    "replicates",
    "seed",
    "params",
    "grid",
    "points",
    "initial",
    "time",
    "integrator",
    "classify",
    "run",
    "law",
)
"""Top-level keys of a sweep file."""

# Parameters a sweep varies -> the PursuitParams fields each sets, as in
# beaconpursuit.ensembles.SWEEP_PARAMETERS (a test keeps the two equal).
_SWEPT: dict[str, tuple[str, ...]] = {
    "lam": ("lam",),
    "mu": ("mu", "mu_b"),
    "mu_b": ("mu_b",),
    "alpha": ("alpha",),
    "alpha0": ("alpha_b",),
    "speed": ("speed",),
}
# Axes over the law setup, as beaconpursuit.ensembles.SETUP_AXES (a test keeps the two equal).
_SETUP_SWEPT = ("beacon_speed",)
_ANGLES = frozenset({"alpha", "alpha0"})
# The batched engine's methods, as beaconpursuit.ensembles.SWEEP_METHODS (a test
# keeps the two equal); the tolerances are of "dopri5" only.
_METHODS = ("rk4", "dopri5")
_RTOL_MIN = 100 * sys.float_info.epsilon
_INTEGRATOR: dict[str, Callable[[Any, str], Any]] = {
    "method": read_string,
    "rtol": read_number,
    "atol": read_number,
    "dt": read_number,
    "save_every": read_int,
    "collision_distance": read_number,
    "collision_pairs": read_string,
}
_CLASSIFY: dict[str, Callable[[Any, str], Any]] = {
    "window": read_number,
    "tol": read_number,
    "growth": read_number,
    "monotonicity": read_number,
    "periodicity": read_number,
    "pure_shape_tol": read_number,
    "min_frames": read_int,
}
_INITIAL_READERS: dict[str, Callable[[Any, str], Any]] = {
    "max_tries": read_int,
    "direction": read_int,
    "phase": read_angle,
    "heading_offset": read_angle,
}
_RANGE_KEYS = ("start", "stop", "num", "step")
_STEP_SLACK = 1e-9  # a range {start, stop, step} keeps stop when it is this close to a step
_MAX_POINTS = 10**7


def _read_params(data: Any) -> tuple[PursuitParams, dict[str, Any]]:
    """The base point: the [params] table of a scenario, read by the scenario's own reader."""
    params = read_params_table(data)
    return params, params.to_dict()


def _axis_values(name: str, raw: Any, key: str) -> list[float]:
    read = read_angle if name in _ANGLES else read_number
    if isinstance(raw, list):
        if not raw:
            raise ScenarioError("empty range: give at least one value", key=key)
        return [read(v, f"{key}[{i}]") for i, v in enumerate(raw)]
    if not isinstance(raw, Mapping):
        raise ScenarioError(
            f"must be a list of values or a range {{ start, stop, num }} / {{ start, stop, step }}"
            f", got {show_value(raw)}",
            key=key,
        )
    table = Table(raw, key, _RANGE_KEYS)
    start, stop = table.get("start", read), table.get("stop", read)
    if ("num" in table) == ("step" in table):
        raise ScenarioError("give num (points) or step (spacing), one of them", key=key)
    if "num" in table:
        num = table.get("num", read_int)
        if num < 1:
            raise ScenarioError(f"empty range: num must be >= 1, got {num}", key=f"{key}.num")
        if num == 1:
            if stop != start:
                raise ScenarioError(f"num = 1 needs stop = start, got {stop:g}", key=f"{key}.stop")
            return [start]
        return [start + (stop - start) * i / (num - 1) for i in range(num)]
    step = table.get("step", read)
    if not step > 0:
        raise ScenarioError(f"must be > 0, got {step:g}", key=f"{key}.step")
    if stop < start:
        raise ScenarioError(
            f"empty range: stop = {stop:g} lies below start = {start:g}", key=f"{key}.stop"
        )
    count = math.floor((stop - start) / step + _STEP_SLACK) + 1
    if count > _MAX_POINTS:
        raise ScenarioError(f"range of {count} values is too long", key=key)
    return [start + i * step for i in range(count)]


def _unknown_parameter(name: str, key: str) -> ScenarioError:
    import difflib

    names = [*_SWEPT, *_SETUP_SWEPT]
    close = difflib.get_close_matches(name, names, n=1)
    hint = f" (did you mean {close[0]}?)" if close else ""
    return ScenarioError(f"unknown parameter{hint}; a sweep varies {', '.join(names)}", key=key)


def _check_value(params: PursuitParams, values: Mapping[str, float], key: str) -> None:
    fields: dict[str, float] = {}
    for name, value in values.items():
        if name in _SETUP_SWEPT:
            if not value >= 0:
                raise ScenarioError(f"must be >= 0, got {value:g}", key=key)
            continue
        for field in _SWEPT[name]:
            fields[field] = value
    try:
        params.replace(**fields)
    except BeaconPursuitError as err:
        text = str(err)
        rest = text.split("`", 2)[2].strip().lstrip(":").strip() if text.startswith("`") else text
        raise ScenarioError(rest, key=key) from None


def _read_grid(data: Any, params: PursuitParams) -> dict[str, Any]:
    if not isinstance(data, Mapping):
        raise ScenarioError(f"must be a table [grid], got {show_value(data)}", key="grid")
    axes = []
    for name, raw in data.items():
        key = f"grid.{name}"
        if name not in _SWEPT and name not in _SETUP_SWEPT:
            raise _unknown_parameter(name, key)
        values = _axis_values(name, raw, key)
        for i, v in enumerate(values):
            _check_value(params, {name: v}, f"{key}[{i}]")
        axes.append([name, values])
    if not axes:
        raise ScenarioError("empty grid: name at least one parameter", key="grid")
    if math.prod(len(v) for _, v in axes) > _MAX_POINTS:
        raise ScenarioError(f"more than {_MAX_POINTS} points", key="grid")
    return {"kind": "grid", "axes": axes}


def _read_points(data: Any, params: PursuitParams) -> dict[str, Any]:
    if not isinstance(data, list) or not data:
        raise ScenarioError("empty list: give at least one [[points]] table", key="points")
    names: list[str] | None = None
    rows = []
    for i, raw in enumerate(data):
        key = f"points[{i}]"
        if not isinstance(raw, Mapping):
            raise ScenarioError(f"must be a table [[points]], got {show_value(raw)}", key=key)
        for name in raw:
            if name not in _SWEPT and name not in _SETUP_SWEPT:
                raise _unknown_parameter(name, f"{key}.{name}")
        if names is None:
            names = list(raw)
            if not names:
                raise ScenarioError("must set at least one parameter", key=key)
        elif sorted(raw) != sorted(names):
            raise ScenarioError(f"must set the same parameters as points[0]: {names}", key=key)
        row = {}
        for name in names:
            read = read_angle if name in _ANGLES else read_number
            row[name] = read(raw[name], f"{key}.{name}")
        _check_value(params, row, key)
        rows.append([row[name] for name in names])
    return {"kind": "points", "names": names, "values": rows}


def _read_initial(data: Any) -> dict[str, Any]:
    raw = {"kind": "random"} if data is None else data
    if not isinstance(raw, Mapping):
        raise ScenarioError(f"must be a table [initial], got {show_value(raw)}", key="initial")
    kind = Table({"kind": raw.get("kind", "random")}, "initial", ("kind",)).get("kind", read_string)
    if kind not in ("random", "ring"):
        hint = " (every replicate would start the same)" if kind in INITIAL_KINDS else ""
        raise ScenarioError(
            f"must be 'random' or 'ring', got {show_value(kind)}{hint}", key="initial.kind"
        )
    signature = inspect.signature(INITIAL_KINDS[kind]).parameters
    allowed = [k for k in signature if k not in ("n", "beacon", "seed", "rng")]
    if "seed" in raw:
        raise ScenarioError(
            "the seed of each run comes from the sweep's top-level seed; remove it",
            key="initial.seed",
        )
    table = Table(raw, "initial", {"kind", *allowed})
    out: dict[str, Any] = {"kind": kind}
    for name in allowed:
        required = signature[name].default is inspect.Parameter.empty
        if name in table or required:
            out[name] = table.get(name, _INITIAL_READERS.get(name, read_number))
    return out


def _read_law(data: Any, params: PursuitParams) -> dict[str, Any]:
    """The [law] table, read as a scenario's for the base point's n agents, as plain data (the
    resolved table); ``SweepSpec.from_dict`` builds the setup from it."""
    if not isinstance(data, Mapping):
        raise ScenarioError(f"must be a table [law], got {show_value(data)}", key="law")
    return read_law(data, params.n)[1]


def _read_section(data: Any, path: str, readers: Mapping[str, Callable[[Any, str], Any]]):
    table = Table({} if data is None else data, path, readers)
    return {name: table.get(name, reader) for name, reader in readers.items() if name in table}


def sweep_from_dict(data: Mapping[str, Any], *, source: str | None = None) -> dict[str, Any]:
    """Check a sweep given as a mapping in the TOML layout; the sweep's mapping.

    Raises
    ------
    ScenarioError
        Naming the key path, the rule and the value.
    """
    root = Table(data, "", SWEEP_KEYS)
    default_name = Path(source).stem if source else "sweep"
    name = root.get("name", read_string, default_name)
    description = root.get("description", read_string, "")
    replicates = root.get("replicates", read_int)
    if replicates < 1:
        raise ScenarioError(f"must be >= 1, got {replicates}", key="replicates")
    seed = root.get("seed", read_int, 0)
    if seed < 0:
        raise ScenarioError(f"must be >= 0, got {seed}", key="seed")
    if "params" not in root:
        raise ScenarioError("required table is missing", key="params")
    params, params_dict = _read_params(data["params"])
    if "grid" in root and "points" in root:
        raise ScenarioError("give [grid] or [[points]], not both", key="points")
    if "grid" in root:
        grid = _read_grid(data["grid"], params)
    elif "points" in root:
        grid = _read_points(data["points"], params)
    else:
        grid = {"kind": "grid", "axes": []}
    time = Table(data.get("time", {}), "time", ("t0", "t_end"))
    t0 = time.get("t0", read_number, 0.0)
    t_end = time.get("t_end", read_number)
    if not t_end > t0:
        raise ScenarioError(f"must be greater than t0 = {t0:g}, got {t_end:g}", key="time.t_end")
    integrator = _read_section(data.get("integrator"), "integrator", _INTEGRATOR)
    method = integrator.get("method", "rk4")
    if method not in _METHODS:
        raise ScenarioError(
            f"sweeps run on the batched engine: must be one of {list(_METHODS)}, got "
            f"{show_value(method)}",
            key="integrator.method",
        )
    if method == "rk4":
        integrator.pop("method", None)  # the canonical form of an RK4 sweep names no method
    for key in ("rtol", "atol"):
        if key in integrator and method == "rk4":
            raise ScenarioError("applies to method 'dopri5' only", key=f"integrator.{key}")
        if key in integrator and not integrator[key] > 0:
            raise ScenarioError(
                f"must be > 0, got {show_value(integrator[key])}", key=f"integrator.{key}"
            )
    if integrator.get("rtol", 1.0) < _RTOL_MIN:  # the engine's floor (integrate.RTOL_MIN)
        raise ScenarioError(
            f"must be >= {_RTOL_MIN:.3g} (100 eps), got {show_value(integrator['rtol'])}",
            key="integrator.rtol",
        )
    dt = integrator.get("dt", 0.01)
    if not dt > 0:
        raise ScenarioError(f"must be > 0, got {show_value(dt)}", key="integrator.dt")
    steps = (t_end - t0) / dt
    if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
        raise ScenarioError(
            f"t_end - t0 = {t_end - t0:g} must be a whole number of steps integrator.dt = "
            f"{dt:g}, got {steps:.12g} steps",
            key="time.t_end",
        )
    if integrator.get("save_every", 1) < 1:
        raise ScenarioError("must be >= 1", key="integrator.save_every")
    run = _read_section(data.get("run"), "run", {"chunk_size": read_int})
    if run.get("chunk_size", 1) < 1:
        raise ScenarioError(f"must be >= 1, got {run['chunk_size']}", key="run.chunk_size")
    return {
        "name": name,
        "description": description,
        "params": params_dict,
        "grid": grid,
        "replicates": replicates,
        "seed": seed,
        "initial": _read_initial(data.get("initial")),
        "time": {"t0": t0, "t_end": t_end},
        "integrator": integrator,
        "classify": _read_section(data.get("classify"), "classify", _CLASSIFY),
        "run": run,
        **({"law": _read_law(data["law"], params)} if "law" in root else {}),
    }


def parse_sweep(text: str, *, source: str | None = None) -> dict[str, Any]:
    """Parse and check the text of a TOML sweep file.

    Parameters
    ----------
    text : str
        TOML.
    source : str, optional
        Where the text came from (a file name): the default sweep name and message prefix.

    Returns
    -------
    dict
        The sweep's mapping, for :func:`beaconpursuit.ensembles.run_sweep` (or
        ``SweepSpec.from_dict``).

    Raises
    ------
    ScenarioError
        For malformed TOML, unknown or missing keys, an unknown parameter, an empty range, wrong
        types and values that break a rule; the message starts with the key path.

    Examples
    --------
    >>> sweep = parse_sweep('''
    ... replicates = 10
    ... [params]
    ... n = 3
    ... lam = 0.5
    ... mu = 1.0
    ... alpha = "pi/6"
    ... alpha0 = "pi/4"
    ... [grid]
    ... lam = { start = 0.2, stop = 0.8, num = 4 }
    ... [time]
    ... t_end = 100.0
    ... ''')
    >>> [round(v, 6) for v in sweep["grid"]["axes"][0][1]]
    [0.2, 0.4, 0.6, 0.8]
    >>> parse_sweep('''
    ... replicates = 10
    ... [params]
    ... n = 3
    ... lam = 0.5
    ... mu = 1.0
    ... alpha = "pi/6"
    ... alpha0 = "pi/4"
    ... [grid]
    ... lamda = [0.1, 0.2]
    ... [time]
    ... t_end = 100.0
    ... ''')  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    beaconpursuit.errors.ScenarioError: grid.lamda: unknown parameter (did you mean lam?); ...
    """
    data = loads_toml(text, source=source)
    return sweep_from_dict(data, source=source)


def load_sweep(path: str | PathLike[str]) -> dict[str, Any]:
    """Read and check a TOML sweep file (see :func:`parse_sweep`); the name defaults to its stem.

    Raises
    ------
    ScenarioError
        If the file cannot be read, or as :func:`parse_sweep`.
    """
    p = Path(path)
    text = read_text_file(p, "sweep")
    return parse_sweep(text, source=str(p))
