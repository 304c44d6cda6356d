r"""The engine's kernels generated from a law (:class:`~beaconpursuit.system.laws.Law`).

The kernels ("lanes", "member", "blocks", "dopri5", and the "general" ones of any graph and
beacons) and their drivers are written once, in ``lanes``, ``member``, ``blocks``,
``dopri5``, ``general`` and ``drivers``, against two module globals: the field of one agent
(``agent_rate``) and the function that folds the coefficient tables
(``folded_coefficients``), both those of :data:`~beaconpursuit.system.laws.PAPER_LAW`; the
general kernels place the beacons with ``system.beacons.position_at``, which calls the
module global ``custom_path`` for a ``Custom`` beacon. :func:`kernels` binds a law, and a
custom beacon's function, to them: every function of those modules whose code reaches a
global that the law replaces (directly or through another such function) is made again from
its own code with the law's objects in its globals (``types.FunctionType``), and compiled as
the original was; the others are the originals. For the paper's law nothing is replaced, so
its kernels are the module functions themselves, which the wheel's cache holds. Another law's
(and a custom path's) are compiled on their first use, without a file cache: numba keys its
cache by the source file, the qualified name and the bytecode, not by the globals, so a cached
copy would load the paper's machine code.
"""

from __future__ import annotations

import dataclasses
import functools
import types
from collections.abc import Callable, Iterator
from typing import Any

import numba as nb
from numba.core.registry import CPUDispatcher

from ...numba_cache import seed_shipped
from ...system import beacons
from ...system.laws import PAPER_LAW, Law
from . import blocks, dopri5, drivers, general, lanes, member

__all__ = ["Kernels", "kernels"]

_MODULES = (lanes, member, blocks, dopri5, drivers, general, beacons)  # where they are read
_BOUND = ("field", "fold")  # the Law fields the modules read as globals


@dataclasses.dataclass(frozen=True)
class Kernels:
    """The drivers of one law (and custom beacon path): ``run_rk4`` and ``run_dopri5``, as
    ``drivers``' own, and ``general_rk4``, ``general_dopri5``, as ``general``'s
    ``run_rk4`` and ``run_dopri5``."""

    law: Law
    run_rk4: Callable[..., None]
    run_dopri5: Callable[..., None]
    general_rk4: Callable[..., None]
    general_dopri5: Callable[..., None]
    path: Any = None


@functools.cache
def kernels(law: Law = PAPER_LAW, path: Any = None) -> Kernels:
    """The engine's drivers with ``law`` bound to every kernel and, if given, the compiled
    function ``path`` (``path(t, p0, ..., p5) -> (x, y)``, a ``Custom`` beacon's) in place of
    ``system.beacons.custom_path`` (made once per law and path)."""
    seed_shipped()
    swap = {
        id(getattr(PAPER_LAW, f)): getattr(law, f)
        for f in _BOUND
        if getattr(law, f) is not getattr(PAPER_LAW, f)
    }
    if path is not None and path is not beacons.custom_path:
        swap[id(beacons.custom_path)] = path
    made = _rebind(swap)

    def pick(f: Any) -> Any:
        return made.get(id(f), f)

    return Kernels(law, pick(drivers.run_rk4), pick(drivers.run_dopri5), pick(general.run_rk4),
                   pick(general.run_dopri5), path)  # fmt: skip


def _names(code: types.CodeType) -> Iterator[str]:
    """The global (and attribute) names that code and the functions nested in it read."""
    yield from code.co_names
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            yield from _names(c)


def _own(module: types.ModuleType) -> Iterator[Any]:
    """The functions and dispatchers defined in module."""
    for obj in vars(module).values():
        fn = obj.py_func if isinstance(obj, CPUDispatcher) else obj
        if isinstance(fn, types.FunctionType) and fn.__module__ == module.__name__:
            yield obj


def _rebind(swap: dict[int, Any]) -> dict[int, Any]:
    """New functions for those of _MODULES that reach an object of ``swap`` (by id): id of
    the original -> its copy."""
    funcs = [(m, f) for m in _MODULES for f in _own(m)]
    reach = set(swap)
    grown = True
    while grown:  # a fixed point: functions that call functions that reach
        grown = False
        for m, f in funcs:
            code = (f.py_func if isinstance(f, CPUDispatcher) else f).__code__
            if id(f) not in reach and any(id(vars(m).get(n)) in reach for n in _names(code)):
                reach.add(id(f))
                grown = True
    made: dict[int, Any] = dict(swap)
    scopes = []
    for m in _MODULES:
        # the replaced objects themselves (a module's own custom_path) are not copied
        mine = [f for mm, f in funcs if mm is m and id(f) in reach and id(f) not in swap]
        if not mine:
            continue
        scope = dict(vars(m))  # filled below, once every copy exists
        scopes.append(scope)
        for f in mine:
            py = f.py_func if isinstance(f, CPUDispatcher) else f
            new = types.FunctionType(py.__code__, scope, py.__name__, py.__defaults__)
            new.__qualname__, new.__doc__ = py.__qualname__, py.__doc__
            made[id(f)] = nb.jit(**f.targetoptions)(new) if isinstance(f, CPUDispatcher) else new
    for scope in scopes:
        for k, v in scope.items():
            if id(v) in made:
                scope[k] = made[id(v)]
    return made
