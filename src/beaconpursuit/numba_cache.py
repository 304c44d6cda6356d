"""The wheel's compiled functions, where numba looks when the install is read-only.

The wheel carries numba's cache files beside the sources (``__pycache__/*.nbi``, ``*.nbc``;
``hatch_build.py``) for every wing that compiles: the engine, the system's field, the theory
(stability maps and margins, the pure-shape flow) and the classifier. numba uses a package's
own ``__pycache__`` only where the process may also write there; otherwise (a system-wide or
shared install by another account, a read-only container image, a cluster's shared
environment) it caches under the user's cache directory (``~/.cache/numba/<folder>_<hash of
the path>``), finds nothing there, and compiles every function on its first use: seconds each,
in every account and on every worker node.

:func:`seed_shipped` is the one place that seeds, once a process, for every module of the
package whose ``__pycache__`` holds shipped files, and it must run before the first call of
any compiled function (numba reads its index then). Three doors reach it, so that every path
of a user does:

* the package's lazy table (``beaconpursuit.__getattr__``): the first public name whose module
  brings numba in (``bp.stability_map``, ``bp.simulate``, ``from beaconpursuit import ...``)
  seeds before the name is returned; names that need no compiled code (``bp.PursuitParams``)
  leave it for later, so that they stay light;
* the command line: every command that :func:`beaconpursuit.cli.common.command` builds seeds
  before its body runs (``--help`` does not);
* the engine: :func:`beaconpursuit.simulation.engine.generate.kernels`, for code that imports
  ``beaconpursuit.simulation`` modules directly.

Where numba may write beside the sources (the usual install) or ``NUMBA_CACHE_DIR`` is set,
the call imports nothing (not even numba) and costs a walk over the package's folders.

:func:`seed` copies a module's shipped files to the folder that numba chose for each of its
compiled functions, before their first use, so that numba loads them there. It copies nothing
when numba caches beside the sources (the usual install), when numba looks in a folder the
user chose (``NUMBA_CACHE_DIR``, a numba config file), when there is no shipped index or it
is one numba would not use (built by another numba version, or from sources that changed
since), or when the folder already holds an index numba would use (seeded before, or
compiled there: never overwritten, so its data files never change under it). A stale or
unreadable index there is replaced. The index is written last and every file atomically (a
temporary name, then a rename), so that another process seeding the same folder at the same
time never reads half a file. Any failure leaves numba to compile as it would have: a cache
is only ever a saving of time.

numba needs a writable folder for the account (``~/.cache/numba``, or ``XDG_CACHE_HOME``):
where there is none (an account whose home does not exist, in a read-only image), numba
itself refuses ``cache=True`` functions at import, before this module runs; set
``NUMBA_CACHE_DIR`` to a writable folder there (the shipped files are then not used).
"""

from __future__ import annotations

import functools
import importlib
import os
import pickle
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = ["seed", "seed_shipped"]

_PACKAGE = Path(__file__).resolve().parent  # src/beaconpursuit


@functools.cache
def seed_shipped() -> tuple[str, ...]:
    """:func:`seed` every module of the package that has shipped cache files, once a process.

    A module has them where its folder's ``__pycache__`` holds numba indexes named after it
    (``<module>.<function>-<line>.pyXY.nbi``). Where numba may write to that folder (the
    usual install) or ``NUMBA_CACHE_DIR`` is set, numba needs no copy and no module is
    imported here.

    Returns
    -------
    tuple of str
        The index files copied.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return ()
    copied: list[str] = []
    for folder in sorted(_PACKAGE.rglob("__pycache__")):
        if os.access(folder, os.W_OK):
            continue  # numba caches here: nothing to copy
        stems = {p.name.split(".", 1)[0] for p in folder.glob("*.nbi")}
        parts = folder.parent.relative_to(_PACKAGE.parent).parts
        for stem in sorted(stems):
            if not (folder.parent / f"{stem}.py").is_file():
                continue
            try:
                module = importlib.import_module(".".join((*parts, stem)))
            except ImportError:
                continue  # an optional module without its dependencies: nothing to seed
            copied += seed(vars(module))
    return tuple(copied)


def seed(namespace: Mapping[str, Any]) -> list[str]:
    """Copy the shipped cache files of the compiled functions defined in a module.

    Parameters
    ----------
    namespace
        A module's globals (``vars(module)``): its ``__file__``, its ``__name__`` and its
        numba dispatchers (``cache=True``).

    Returns
    -------
    list of str
        The index files copied (empty where there was nothing to do).
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return []
    import numba  # here: a writable install never needs it

    shipped = os.path.join(os.path.dirname(os.path.abspath(namespace["__file__"])), "__pycache__")
    copied = []
    for obj in list(namespace.values()):
        py_func = getattr(obj, "py_func", None)
        if py_func is None or getattr(py_func, "__module__", None) != namespace["__name__"]:
            continue  # not a dispatcher, or one imported from another module
        try:
            cache = obj._cache
            locator = cache._impl.locator
            folder = cache.cache_path
            # numba's name for it: <module>.<qualname>-<line>.pyXY.nbi
            index = cache._cache_file._index_name
        except AttributeError:
            continue  # a dispatcher without a file cache (cache=False)
        if not isinstance(folder, str):
            continue
        if os.path.abspath(folder) == shipped:
            return copied  # numba caches beside the sources: the usual install, nothing to do
        if type(locator).__name__ not in _USER_WIDE:
            continue  # a folder the user chose (NUMBA_CACHE_DIR, a config file), IPython, ...
        try:
            current = (numba.__version__, locator.get_source_stamp())
            if _copy_entry(shipped, folder, index, current):
                copied.append(os.path.join(folder, index))
        except (OSError, pickle.UnpicklingError, EOFError, ValueError, TypeError):
            continue  # numba compiles this one as it would have
    return copied


# numba's locator of the per-account folder (a leading underscore before numba 0.68)
_USER_WIDE = frozenset({"UserWideCacheLocator", "_UserWideCacheLocator"})
_UNREADABLE = object()


def _stamp(path: str) -> object:
    """(numba version, source stamp) of a cache index; None if there is none, _UNREADABLE if
    it cannot be read (a truncated or foreign file: numba would fail on it)."""
    try:
        with open(path, "rb") as f:
            version = pickle.load(f)
            stamp, _ = pickle.loads(f.read())
    except FileNotFoundError:
        return None
    except Exception:  # anything unpickling may raise: numba would fail too, so replace it
        return _UNREADABLE
    return version, stamp


def _copy_entry(shipped: str, folder: str, index: str, current: tuple[Any, Any]) -> bool:
    """Copy one function's index and data files from shipped to folder; True if copied.

    Only a shipped index that numba would use now (its version and the sources' current
    stamp) is copied, and only over an index that numba would not use (missing, stale or
    unreadable): an index valid now (seeded before, or compiled in that folder) is never
    touched, so its data files never change under it.
    """
    source = os.path.join(shipped, index)
    with open(source, "rb") as f:
        version = pickle.load(f)
        stamp, overloads = pickle.loads(f.read())
    if (version, stamp) != current:
        return False  # built by another numba or from other sources: numba would ignore it
    if _stamp(os.path.join(folder, index)) == current:
        return False  # seeded before, or numba compiled these sources there
    os.makedirs(folder, exist_ok=True)
    for name in sorted(set(overloads.values())):
        _atomic_copy(os.path.join(shipped, name), os.path.join(folder, name))
    _atomic_copy(source, os.path.join(folder, index))  # last: it names the data files
    return True


def _atomic_copy(source: str, target: str) -> None:
    """Copy source to target under a temporary name first, then rename it into place."""
    with open(source, "rb") as f:
        data = f.read()
    tmp = f"{target}.tmp.{uuid.uuid4().hex[:16]}"
    try:
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
