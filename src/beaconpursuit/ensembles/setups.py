"""The law family in a sweep: a :class:`~beaconpursuit.system.laws.LawSetup` as plain data,
and the grid axes over its options.

Private: the public names are listed in :mod:`beaconpursuit.ensembles`.

A sweep's canonical form (what its digest hashes and what a worker rebuilds the sweep from)
holds the setup as the scenario's ``[law]`` table (``docs/scenario.md``):

.. code-block:: text

    name = "paper" | "package.module:NAME"     (a module-level Law object)
    graph = "ring" | "chain" | {step = k} | {cycles = [...]} | {successor = [...]}
    beacon_of = [...]                           (with several beacons)
    beacons = [{motion = "circle", center = [...], radius = ..., omega = ..., phase = ...}, ...]

:data:`SETUP_AXES` are the grid axes over the setup. ``beacon_speed`` is the linear speed
``|v|`` of every moving beacon (:func:`with_beacon_speed`).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import types
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import InvalidParameterError, ScenarioError, show_value
from ..files.law_table import read_law
from ..params import PursuitParams, PursuitParamsBatch
from ..system.beacons import Circle, ConstantVelocity, Custom, Fixed, Waypoints, path_of
from ..system.laws import PAPER_LAW, Law, LawSetup

__all__ = [
    "SETUP_AXES",
    "check_beacon_speed",
    "law_reference",
    "member_setup",
    "setup_from_table",
    "setup_keywords",
    "setup_to_table",
    "start_beacon",
    "with_beacon_speed",
]

SETUP_AXES: Mapping[str, str] = types.MappingProxyType(
    {
        "beacon_speed": "the linear speed |v| of every moving beacon (>= 0)",
    }
)
"""Grid axes over the law setup -> what each sets (see :func:`with_beacon_speed`)."""


def _bad(key: str, rule: str, value: Any) -> InvalidParameterError:
    return InvalidParameterError(f"`{key}` {rule}, got {show_value(value)}")


def law_reference(law: Law) -> str:
    """The name of ``law`` in a sweep's canonical form: "paper" or "module:NAME".

    A user law is found as a module-level name: of the module that defines its field or its
    ``fold`` first, then of any imported module, so that a worker process can import it
    again.

    Raises
    ------
    InvalidParameterError
        If the law is not a module-level name there.
    """
    if law is PAPER_LAW:
        return "paper"
    first = [getattr(fn, "__module__", None) for fn in (law.field.py_func, law.fold)]
    names = [m for m in (*first, "__main__") if m] + sorted(set(sys.modules) - set(first))
    for name in names:
        module = sys.modules.get(name)
        try:
            found = [attr for attr, value in vars(module).items() if value is law]
        except TypeError:  # a module without a namespace
            continue
        if found:
            return f"{name}:{sorted(found)[0]}"
    raise InvalidParameterError(
        f"the law {law.name!r} must be a module-level name of an imported module (module:NAME),"
        " so that a sweep can record it and its workers import it"
    )


def setup_from_table(table: Mapping[str, Any] | None, n: int | None = None) -> LawSetup | None:
    """The LawSetup of a ``[law]`` table (the layout of the module notes); None for none.

    Read by the scenario's reader, :func:`beaconpursuit.files.law_table.read_law`, for n
    agents (None: sizes unchecked).

    Raises
    ------
    InvalidParameterError
        Naming the key (``law.beacons[1].radius``), the rule and the value.
    """
    if table is None:
        return None
    try:
        setup, _ = read_law(table, n)
    except ScenarioError as err:
        raise InvalidParameterError(str(err)) from None
    return None if _trivial(setup) else setup


def _trivial(setup: LawSetup) -> bool:
    return setup.is_default() and setup.beacon_of is None


def setup_to_table(setup: LawSetup | None) -> dict[str, Any] | None:
    """The canonical ``[law]`` table of a setup (None for the paper's system)."""
    if setup is None or _trivial(setup):
        return None
    out: dict[str, Any] = {"name": law_reference(setup.law)}
    out["graph"] = "ring" if setup.graph is None else {"successor": list(setup.graph.successor)}
    if setup.beacon_of is not None:
        out["beacon_of"] = list(setup.beacon_of)
    if setup.beacons is not None:
        out["beacons"] = [_plain(b.to_dict()) for b in setup.beacons]
    return out


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _moving(setup: LawSetup | None) -> list[int]:
    if setup is None or setup.beacons is None:
        return []
    return [k for k, b in enumerate(setup.beacons) if not isinstance(b, Fixed)]


def check_beacon_speed(setup: LawSetup | None, values: tuple[float, ...]) -> None:
    """Refuse a ``beacon_speed`` axis that cannot apply to ``setup`` (see
    :func:`with_beacon_speed`).

    Raises
    ------
    InvalidParameterError
    """
    if not _moving(setup):
        raise InvalidParameterError(
            "`grid.beacon_speed` needs a moving beacon in the sweep's [law] beacons "
            "(constant_velocity, circle or waypoints)"
        )
    for i, v in enumerate(values):
        if v < 0:
            raise _bad(f"grid.beacon_speed[{i}]", "must be >= 0", v)
        with_beacon_speed(setup, v)  # type: ignore[arg-type]


def with_beacon_speed(setup: LawSetup, speed: float) -> LawSetup:
    r"""``setup`` with every moving beacon at linear speed ``speed`` (``|v|``, length per time).

    A :class:`Circle` keeps its centre, radius, phase and sense of rotation: omega = +-speed /
    radius. A :class:`ConstantVelocity` keeps its start and direction: velocity = ``speed v / |v|``.
    :class:`Waypoints` keep their points and loop: their speed is ``speed``. At ``speed`` 0
    each of them is a :class:`Fixed` beacon where it is at t = 0 (it rests there for good).
    Fixed beacons are left as they are.

    Raises
    ------
    InvalidParameterError
        For a negative speed, a custom beacon (its path has no speed to set), a circle of
        radius 0 or a constant velocity of 0 given a speed > 0 (no direction to keep).
    """
    if not speed >= 0 or not math.isfinite(speed):
        raise _bad("beacon_speed", "must be a finite number >= 0", speed)
    out = []
    for k, b in enumerate(setup.beacons or ()):
        if isinstance(b, Fixed):
            out.append(b)
        elif isinstance(b, Custom):
            raise InvalidParameterError(
                f"`beacon_speed` does not apply to beacon {k + 1}, a custom path: vary its "
                "parameters in the path function instead"
            )
        elif speed == 0.0:
            out.append(Fixed(b.position(0.0)))
        elif isinstance(b, Circle):
            if b.radius == 0.0:
                raise InvalidParameterError(
                    f"`beacon_speed` needs beacon {k + 1} (a circle) to have a radius > 0"
                )
            sense = -1.0 if b.omega < 0 else 1.0
            out.append(dataclasses.replace(b, omega=sense * speed / b.radius))
        elif isinstance(b, ConstantVelocity):
            norm = float(np.hypot(*b.velocity))
            if norm == 0.0:
                raise InvalidParameterError(
                    f"`beacon_speed` needs beacon {k + 1} (constant_velocity) to have a "
                    "nonzero velocity: its direction"
                )
            out.append(dataclasses.replace(b, velocity=b.velocity * (speed / norm)))
        elif isinstance(b, Waypoints):
            out.append(dataclasses.replace(b, speed=speed))
        else:  # pragma: no cover - every motion is one of the above
            raise InvalidParameterError(f"`beacon_speed` does not apply to beacon {k + 1}")
    return dataclasses.replace(setup, beacons=tuple(out))


def member_setup(
    params: PursuitParams, setup: LawSetup | None
) -> tuple[PursuitParams, LawSetup | None]:
    """The (params, setup) a run is simulated with: one fixed beacon goes to ``params.beacon``.

    A setup whose only beacon is :class:`Fixed` (a sweep's moving beacon at ``beacon_speed``
    0, say) is the same system as the fixed beacon of ``params``: it is run that way, so that
    it takes the paper's kernels on the ring and gives the bits of a sweep without the setup.
    """
    if setup is None:
        return params, None
    if (
        setup.beacons is not None
        and len(setup.beacons) == 1
        and isinstance(setup.beacons[0], Fixed)
    ):
        params = params.replace(beacon=setup.beacons[0].at)
        setup = dataclasses.replace(setup, beacons=None, beacon_of=None)
    return params, (None if _trivial(setup) else setup)


def setup_keywords(setup: LawSetup | None) -> dict[str, Any]:
    """``simulate_batch`` keywords of a setup (none for the paper's system)."""
    if setup is None:
        return {}
    return {
        "law": setup.law,
        "graph": setup.graph,
        "beacons": setup.beacons,
        "beacon_of": setup.beacon_of,
    }


def start_beacon(
    params: PursuitParams | PursuitParamsBatch, setup: LawSetup | None, t0: float
) -> np.ndarray:
    """Where a run's random start is centred, shape (2,): ``params.beacon``, or the setup's
    beacon at t0, or (several beacons) the mean of the agents' beacons at t0."""
    if setup is None or setup.beacons is None:
        return np.asarray(params.beacon, dtype=float).reshape(-1, 2)[0]
    at = path_of(setup.beacons, [t0])[0]
    if len(at) == 1:
        return at[0]
    of = np.zeros(params.n, np.int64) if setup.beacon_of is None else np.array(setup.beacon_of)
    return at[of].mean(axis=0)
