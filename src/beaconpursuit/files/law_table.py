"""The ``[law]`` table of a scenario: the law, the pursuit graph and the beacons of a run.

Read into a :class:`~beaconpursuit.system.laws.LawSetup` by :func:`read_law_table`; the
format is documented key by key in ``docs/scenario.md``. In short::

    [law]
    name = "paper"                  # or "package.module:ATTRIBUTE" naming a Law object
    graph = "ring"                  # "ring" | "chain" | {step = 2} | {cycles = [3, 3]}
                                    #   | {successor = [1, 2, 0]}
    beacon_of = [0, 0, 0, 1, 1, 1]  # the beacon of each agent, with several beacons
    [[law.beacons]]                 # one table per beacon; none: one fixed beacon at
    motion = "circle"               #   [params] beacon
    center = [0.0, 0.0]
    radius = 2.0
    omega = 0.05

Every failure is a :class:`~beaconpursuit.errors.ScenarioError` naming the key path
(``law.beacons[1].radius: must be >= 0, got -1.0``). A user law or a custom beacon path is
named ``"module:attribute"`` and imported when the file is read: the module is looked for
in the scenario file's folder first, then in the working directory, then on ``sys.path``.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import sys
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

from ..errors import BeaconPursuitError, ScenarioError, show_value
from ..params import PursuitParams
from ..system.beacons import MOTIONS, BeaconMotion
from ..system.laws import PAPER_LAW, Law, LawSetup
from ..system.model import PursuitGraph
from .toml import (
    REQUIRED,
    Table,
    read_angle,
    read_bool,
    read_int,
    read_number,
    read_point,
    read_points,
    read_string,
    scenario_error,
)

__all__ = ["LAW_KEYS", "MOTION_KEYS", "read_law", "read_law_table"]

LAW_KEYS = ("name", "graph", "beacon_of", "beacons")
"""The keys of the ``[law]`` table."""
_GRAPH_KINDS = ("step", "cycles", "successor")
_GRAPH_WORDS = ("ring", "chain")


def _read_index_list(value: Any, key: str) -> list[int]:
    if not isinstance(value, list) or not value:
        raise ScenarioError(
            f"must be a non-empty list of integers, got {show_value(value)}", key=key
        )
    return [read_int(v, f"{key}[{i}]") for i, v in enumerate(value)]


def _read_numbers_list(value: Any, key: str) -> list[float]:
    if not isinstance(value, list):
        raise ScenarioError(f"must be a list of numbers, got {show_value(value)}", key=key)
    return [read_number(v, f"{key}[{i}]") for i, v in enumerate(value)]


# motion -> {key: (reader, default)}; the defaults are the motions' own. A motion's keys are
# its dataclass fields; ``path`` is a "module:function" string, imported by _import_attribute.
MOTION_KEYS: Mapping[str, Mapping[str, tuple[Callable[[Any, str], Any], Any]]] = {
    "fixed": {"at": (read_point, [0.0, 0.0])},
    "constant_velocity": {"start": (read_point, [0.0, 0.0]), "velocity": (read_point, REQUIRED)},
    "circle": {
        "center": (read_point, [0.0, 0.0]),
        "radius": (read_number, REQUIRED),
        "omega": (read_angle, REQUIRED),
        "phase": (read_angle, 0.0),
    },
    "waypoints": {
        "points": (read_points, REQUIRED),
        "speed": (read_number, REQUIRED),
        "loop": (read_bool, False),
    },
    "custom": {"path": (read_string, REQUIRED), "params": (_read_numbers_list, [])},
}
"""The keys of each beacon motion, with their readers and defaults (REQUIRED: no default)."""


@contextlib.contextmanager
def _search_path(folder: Path | None) -> Iterator[None]:
    """sys.path with the scenario's folder and the working directory in front, for one import."""
    front = [str(p) for p in (folder, Path(os.getcwd())) if p is not None]
    saved = list(sys.path)
    sys.path[:0] = [p for p in front if p not in sys.path]
    try:
        yield
    finally:
        sys.path[:] = saved


def _import_attribute(spec: str, key: str, folder: Path | None) -> Any:
    """The object that ``"module:attribute"`` names (the attribute may be dotted)."""
    module_name, sep, attribute = spec.partition(":")
    if not sep or not module_name or not attribute:
        raise ScenarioError(
            f'must read "module:attribute" (e.g. "mylaws:SATURATED"), got {show_value(spec)}',
            key=key,
        )
    with _search_path(folder):
        try:
            obj: Any = importlib.import_module(module_name)
        except Exception as err:  # an import runs user code: any failure is the file's
            reason = " ".join(str(err).split())  # one line, whatever the module raised
            raise ScenarioError(
                f"cannot import module {show_value(module_name)}: {type(err).__name__}: {reason}",
                key=key,
            ) from None
    for part in attribute.split("."):
        if not hasattr(obj, part):
            raise ScenarioError(
                f"module {show_value(module_name)} has no attribute {show_value(attribute)}",
                key=key,
            )
        obj = getattr(obj, part)
    return obj


def _read_law(table: Table, folder: Path | None) -> tuple[Law, str]:
    spec = table.get("name", read_string, "paper")
    if spec == "paper":
        return PAPER_LAW, spec
    if ":" not in spec:
        raise ScenarioError(
            f'must be "paper" or "module:ATTRIBUTE" naming a Law object, got {show_value(spec)}',
            key="law.name",
        )
    law = _import_attribute(spec, "law.name", folder)
    if not isinstance(law, Law):
        raise ScenarioError(
            f"{show_value(spec)} must name a beaconpursuit.Law object, got {type(law).__name__}",
            key="law.name",
        )
    return law, spec


def _need_n(n: int | None, what: str, key: str) -> int:
    if n is None:
        raise ScenarioError(f"{what} needs the number of agents n", key=key)
    return n


def _read_graph(value: Any, n: int | None) -> tuple[PursuitGraph | None, Any]:
    """The graph and its resolved spelling ("ring", "chain" or a one-key table); n None: the
    sizes are not checked against n, and "chain" and {step} are refused."""
    key = "law.graph"
    if isinstance(value, str):
        if value not in _GRAPH_WORDS:
            raise ScenarioError(
                f'must be "ring", "chain", {{step = k}}, {{cycles = [...]}} or '
                f"{{successor = [...]}}, got {show_value(value)}",
                key=key,
            )
        if value == "ring":
            return None, "ring"
        return PursuitGraph.chain(_need_n(n, '"chain"', key)), "chain"
    table = Table(value, key, _GRAPH_KINDS)
    if len(table.data) != 1:
        raise ScenarioError(
            f"must hold exactly one of step, cycles, successor, got {show_value(dict(value))}",
            key=key,
        )
    kind = next(iter(table.data))
    try:
        if kind == "step":
            step = table.get("step", read_int)
            graph = PursuitGraph.cyclic(_need_n(n, "{step = k}", key), step)
            spelling: Any = "ring" if graph.is_ring() else {"step": step}
            return (None if graph.is_ring() else graph), spelling
        if kind == "cycles":
            sizes = table.get("cycles", _read_index_list)
            if n is not None and sum(sizes) != n:
                raise ScenarioError(
                    f"the cycle sizes must add up to n = {n}, got {sizes} (sum {sum(sizes)})",
                    key=f"{key}.cycles",
                )
            return PursuitGraph.cycles(sizes), {"cycles": sizes}
        succ = table.get("successor", _read_index_list)
        if n is not None and len(succ) != n:
            raise ScenarioError(
                f"must list n = {n} successors (one per agent), got {len(succ)}",
                key=f"{key}.successor",
            )
        return PursuitGraph(succ), {"successor": succ}
    except ScenarioError:
        raise
    except BeaconPursuitError as err:
        raise scenario_error(err, key, aliases={"sizes": "cycles"}) from None


def _read_motion(data: Any, key: str, folder: Path | None) -> tuple[BeaconMotion, dict[str, Any]]:
    """One ``[[law.beacons]]`` table as a motion, and its resolved table."""
    if not isinstance(data, Mapping):
        Table(data, key, ())  # raises the type error
    if "motion" not in data:
        raise ScenarioError("required key is missing", key=f"{key}.motion")
    kind = read_string(data["motion"], f"{key}.motion")
    if kind not in MOTION_KEYS:
        raise ScenarioError(
            f"must be one of {', '.join(map(repr, MOTION_KEYS))}, got {show_value(kind)}",
            key=f"{key}.motion",
        )
    keys = MOTION_KEYS[kind]
    table = Table(data, key, ("motion", *keys))
    values = {name: table.get(name, read, default) for name, (read, default) in keys.items()}
    resolved: dict[str, Any] = {"motion": kind, **values}
    arguments = dict(values)
    if kind == "custom":
        arguments["path"] = _import_attribute(values["path"], f"{key}.path", folder)
        if not callable(getattr(arguments["path"], "py_func", None)):
            raise ScenarioError(
                f"{show_value(values['path'])} must name a numba-compiled function "
                f"(numba.njit), got {type(arguments['path']).__name__}",
                key=f"{key}.path",
            )
        arguments["params"] = tuple(values["params"])
    try:
        return MOTIONS[kind](**arguments), resolved
    except BeaconPursuitError as err:
        raise scenario_error(err, key) from None


def read_law(
    data: Any, n: int | None, *, params_beacon: bool = False, folder: Path | None = None
) -> tuple[LawSetup, dict[str, Any]]:
    """The ``[law]`` table as a setup, and the table resolved, without the parameters.

    The reader of :func:`read_law_table` (and of a sweep's ``[law]`` table): the same keys,
    rules and messages, but the setup is not checked against a parameter point
    (:meth:`~beaconpursuit.system.laws.LawSetup.resolve`).

    Parameters
    ----------
    data : Any
        The raw table (from ``tomllib``, or a sweep's canonical form).
    n : int or None
        The number of agents, for the graph and ``beacon_of``; None: their sizes are not
        checked, and the graphs that need n (``"chain"``, ``{step}``) are refused.
    params_beacon : bool, optional
        Whether ``[params]`` sets ``beacon`` (refused with beacons here).
    folder : pathlib.Path, optional
        Searched first for the modules of a user law or path.

    Returns
    -------
    setup : LawSetup
    resolved : dict
        As :func:`read_law_table`.

    Raises
    ------
    ScenarioError
        As :func:`read_law_table`.
    """
    table = Table(data, "law", LAW_KEYS)
    law, spec = _read_law(table, folder)
    graph, spelling = _read_graph(table.data.get("graph", "ring"), n)
    resolved: dict[str, Any] = {"name": spec, "graph": spelling}
    beacons = None
    if "beacons" in table:
        raw = table.data["beacons"]
        if not isinstance(raw, list) or not raw:
            raise ScenarioError(
                "must be one or more [[law.beacons]] tables, got " + show_value(raw),
                key="law.beacons",
            )
        if params_beacon:
            raise ScenarioError(
                "give the beacon either in [params] beacon or in [[law.beacons]], not both",
                key="params.beacon",
            )
        read = [_read_motion(b, f"law.beacons[{k}]", folder) for k, b in enumerate(raw)]
        beacons = tuple(m for m, _ in read)
        resolved["beacons"] = [r for _, r in read]
    beacon_of = None
    if "beacon_of" in table:
        beacon_of = table.get("beacon_of", _read_index_list)
        if n is not None and len(beacon_of) != n:
            raise ScenarioError(
                f"must list n = {n} beacons (one per agent), got {len(beacon_of)}",
                key="law.beacon_of",
            )
        k = 1 if beacons is None else len(beacons)
        for i, b in enumerate(beacon_of):
            if not 0 <= b < k:
                raise ScenarioError(
                    f"must be a beacon index in 0 .. {k - 1} (0-based, {k} beacon"
                    f"{'s' if k > 1 else ''} in [[law.beacons]]), got {b}",
                    key=f"law.beacon_of[{i}]",
                )
        resolved["beacon_of"] = beacon_of
    elif beacons is not None and len(beacons) > 1:
        raise ScenarioError(
            f"required with {len(beacons)} beacons (the beacon of each agent, 0-based)",
            key="law.beacon_of",
        )
    try:
        return LawSetup(law, graph, beacons, beacon_of), resolved
    except BeaconPursuitError as err:
        raise ScenarioError(str(err).replace("`", ""), key="law") from None


def read_law_table(
    data: Any, params: PursuitParams, *, params_beacon: bool, folder: Path | None = None
) -> tuple[LawSetup, dict[str, Any]]:
    """The ``[law]`` table as a validated setup, and the table resolved.

    Parameters
    ----------
    data : Any
        The raw table (from ``tomllib``).
    params : PursuitParams
        The scenario's parameters (n, the beacon).
    params_beacon : bool
        Whether the file's ``[params]`` table sets ``beacon`` (not allowed with beacons here).
    folder : pathlib.Path, optional
        The scenario file's folder, searched first for the modules of a user law or path.

    Returns
    -------
    setup : LawSetup
    resolved : dict
        The table with every angle a number and the graph spelled ``"ring"``, ``"chain"`` or
        one of ``{step}``, ``{cycles}``, ``{successor}``; reading it back gives the same setup.

    Raises
    ------
    ScenarioError
        Naming the key path, the rule and the value: an unknown key, a wrong type, an unknown
        motion, a module that cannot be imported, an attribute that is not a Law or not
        compiled, a ``beacon_of`` or graph not for n agents, or beacons given both here and
        in ``[params] beacon``.
    """
    setup, resolved = read_law(data, params.n, params_beacon=params_beacon, folder=folder)
    try:
        setup.resolve(params)
    except BeaconPursuitError as err:
        raise ScenarioError(str(err).replace("`", ""), key="law") from None
    return setup, resolved
