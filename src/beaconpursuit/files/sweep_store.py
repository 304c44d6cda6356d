"""The resumable Zarr sweep store: chunk by chunk, with checksums, repair and a lock.

A sweep store (:func:`open_sweep_store`) is a Zarr (format 3) group that an ensemble fills
chunk by chunk: one array per per-run result over (point, replicate), chunked exactly like the
work, one coordinate array per grid parameter, and a ``checksum`` array with one row per chunk.
A chunk is done when its row holds the checksum of its data: the arrays of a chunk are written
first (zarr replaces every file atomically), its checksum last, so an interrupted sweep leaves
finished chunks intact and marked, and nothing half-written marked.

The checksum of a chunk is a 128-bit BLAKE2b digest of its decoded values (every field, in
name order, little-endian, NaN in one canonical form), keyed by the sweep's digest and the
chunk index. Hashing the values rather than the files survives zarr's own choices: a chunk all
of whose values are the fill value has no file at all, and the compressor's bytes may change
between zarr versions while the values do not. Reading a store (:func:`read_sweep_store`)
checks every marked chunk against its checksum: a chunk whose file is missing, truncated,
emptied or altered, or whose checksum row cannot be read, is reported in
:attr:`StoredSweep.damaged` and its runs read as not computed. Opening a store to continue it
(``resume=True``) repairs what the layout of the sweep can rebuild (unreadable or altered
metadata, coordinates) and clears the marks of damaged chunks, so they are computed again.

The group's attributes hold the sweep's canonical form and its digest: a store is only ever
continued by the same sweep. A copy of them sits in the attributes of the ``checksum`` array,
and every array names the sweep's digest, so a store whose group metadata is damaged is still
known. While a driver writes a store it holds its lock (:mod:`.store_lock`: the file
``.NAME.lock`` beside the store, an exclusive ``flock`` with the holder's pid and host inside):
a second driver is refused. The lock is removed when the driver closes the store; a driver
killed with SIGKILL leaves the file, which the next driver takes over.

zarr is imported inside the functions that need it, so importing this module stays cheap.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import importlib
import json
import math
import os
import re
import shutil
import signal
import threading
import types
from collections.abc import Mapping
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..atomic import pid_alive, write_bytes
from ..errors import MissingDependencyError, ShapeError, SweepStoreError
from .store_lock import StoreLock, lock_path

__all__ = [
    "SWEEP_STORE_FORMAT",
    "StoredSweep",
    "SweepLayout",
    "SweepStore",
    "chunk_checksum",
    "lock_path",
    "open_sweep_store",
    "read_sweep_store",
]

SWEEP_STORE_FORMAT = "beaconpursuit-sweep-store/2"
"""Value of the ``format`` attribute of a sweep store. Format 1 (a completion mask without
checksums) is refused with a message saying so; a store of another format too."""

# Keys of a sweep's canonical form that do not change its results.
_LABEL_KEYS = frozenset({"name", "description"})
_CHECKSUM = "checksum"
_COORD_PREFIX = "point_"
# Attributes that identify the sweep (the rest of the group's are provenance and labels).
_IDENTITY = ("format", "beaconpursuit_version", "sweep_digest")
_SHAPE_KEYS = ("shape", "chunks", "fields")
# zarr's own temporary files (LocalStore writes NAME.<32 hex>.partial, then renames it).
_PARTIAL = re.compile(r"\.[0-9a-f]{32}\.partial$")


def _require(module: str, what: str) -> Any:
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingDependencyError(
            f"{what} needs the optional dependency `{module.split('.')[0]}`, which is not "
            "installed; install it with: pip install 'beaconpursuit[distributed]'"
        ) from None


def _zarr() -> Any:
    return _require("zarr", "a sweep store")


@dataclasses.dataclass(frozen=True, eq=False)
class SweepLayout:
    """What a sweep store holds, fixed when it is created.

    Attributes
    ----------
    spec : Mapping
        The sweep's canonical, JSON-ready form.
    digest : str
        Digest of the part of ``spec`` that decides the results; a store is continued only by
        a sweep with the same digest.
    shape : (int, int)
        (points, replicates).
    chunks : (int, int)
        (points, replicates) per chunk: the unit of work, of the checksums and of repair.
    fields : Mapping
        Per-run result -> (numpy dtype name, fill value of a run not computed yet).
    coords : Mapping
        Per-point coordinate -> values, shape (points,).
    attrs : Mapping
        More provenance (JSON-ready), stored with the group.
    """

    spec: Mapping[str, Any]
    digest: str
    shape: tuple[int, int]
    chunks: tuple[int, int]
    fields: Mapping[str, tuple[str, Any]]
    coords: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    attrs: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "shape", (int(self.shape[0]), int(self.shape[1])))
        set_(self, "chunks", (int(self.chunks[0]), int(self.chunks[1])))
        if min(self.shape) < 1 or min(self.chunks) < 1:
            raise ShapeError(
                f"`shape` and `chunks` must be positive, got {self.shape}, {self.chunks}"
            )
        set_(self, "fields", types.MappingProxyType(dict(self.fields)))
        set_(
            self,
            "coords",
            types.MappingProxyType({k: np.asarray(v) for k, v in self.coords.items()}),
        )
        set_(self, "attrs", types.MappingProxyType(dict(self.attrs)))

    @property
    def chunk_grid(self) -> tuple[int, int]:
        """Chunks along (points, replicates)."""
        return (-(-self.shape[0] // self.chunks[0]), -(-self.shape[1] // self.chunks[1]))

    @property
    def n_chunks(self) -> int:
        """Number of chunks; chunk c covers :meth:`region` (c)."""
        return math.prod(self.chunk_grid)

    def region(self, chunk: int) -> tuple[slice, slice]:
        """The (point, replicate) rectangle of chunk ``chunk``, point blocks varying slowest."""
        if not 0 <= chunk < self.n_chunks:
            raise IndexError(f"chunk index {chunk} out of range for {self.n_chunks} chunks")
        pb, rb = divmod(int(chunk), self.chunk_grid[1])
        (cp, cr), (P, R) = self.chunks, self.shape
        return slice(pb * cp, min(P, (pb + 1) * cp)), slice(rb * cr, min(R, (rb + 1) * cr))


def chunk_checksum(
    digest: str, chunk: int, arrays: Mapping[str, Any], fields: Mapping[str, tuple[str, Any]]
) -> np.ndarray:
    """The checksum of one chunk's results, as the store keeps it.

    Parameters
    ----------
    digest : str
        The sweep's digest (:attr:`SweepLayout.digest`): a chunk of another sweep never matches.
    chunk : int
    arrays : Mapping
        Field -> the chunk's values, shape of its region.
    fields : Mapping
        Field -> (dtype name, fill value), as in :attr:`SweepLayout.fields`.

    Returns
    -------
    ndarray of uint64, shape (2,)
        A 128-bit BLAKE2b digest of the decoded values (each field in name order: its name,
        dtype, shape, then its values little-endian, NaN in one canonical form); never (0, 0),
        which marks a chunk not done.
    """
    h = hashlib.blake2b(digest_size=16, key=str(digest).encode()[:64])
    h.update(f"{SWEEP_STORE_FORMAT}:{int(chunk)}".encode())
    for name in sorted(fields):
        dtype = np.dtype(fields[name][0]).newbyteorder("<")
        values = np.ascontiguousarray(arrays[name], dtype=dtype)
        if values.dtype.kind == "f":  # a kernel's NaN and zarr's fill NaN differ in their bits
            values = np.where(np.isnan(values), np.array(np.nan, dtype), values)
        h.update(f"{name}:{dtype.str}:{values.shape}".encode())
        h.update(values.tobytes())
    out = np.frombuffer(h.digest(), dtype="<u8").astype(np.uint64)
    return out if out.any() else np.array([1, 0], dtype=np.uint64)


@dataclasses.dataclass(frozen=True, eq=False)
class StoredSweep:
    """The contents of a sweep store, read into memory and checked against its checksums.

    Attributes
    ----------
    path : pathlib.Path
    spec : dict
        The sweep's canonical form.
    digest : str
    attrs : dict
        Every attribute of the group, JSON decoded.
    arrays : Mapping
        Per-run result -> array, shape (points, replicates). Only chunks in ``done`` hold
        results; every other run holds the fill value (a damaged chunk's values are not shown).
    coords : Mapping
        Per-point coordinate -> array, shape (points,) (those that could be read).
    done : ndarray of bool, shape (chunks,)
        Chunks whose results are stored and match their checksum.
    chunks : (int, int)
    damaged : tuple of int
        Chunks marked done whose data is missing or does not match its checksum, or whose
        checksum cannot be read: not in ``done``; resuming the sweep computes them again.
    """

    path: Path
    spec: Mapping[str, Any]
    digest: str
    attrs: Mapping[str, Any]
    arrays: Mapping[str, np.ndarray]
    coords: Mapping[str, np.ndarray]
    done: np.ndarray
    chunks: tuple[int, int]
    damaged: tuple[int, ...] = ()

    @property
    def complete(self) -> bool:
        """Every chunk is done and matches its checksum."""
        return bool(self.done.all())


def _differences(old: Any, new: Any, prefix: str = "") -> list[str]:
    if isinstance(old, Mapping) and isinstance(new, Mapping):
        out: list[str] = []
        for key in sorted(set(old) | set(new)):
            if not prefix and key in _LABEL_KEYS:
                continue
            where = f"{prefix}.{key}" if prefix else str(key)
            if key not in old or key not in new:
                out.append(where)
            else:
                out.extend(_differences(old[key], new[key], where))
        return out
    return [] if old == new else [prefix or "sweep"]


# -- what killed drivers left ----------------------------------------------------------


def _remove_leftovers(path: Path) -> list[str]:
    """Remove the ``.NAME.creating-PID`` folders of a creation or repair whose process is gone
    (called under the lock, so nobody else is creating the store)."""
    notes = []
    gone = []
    for tmp in path.parent.glob(f".{_glob_escape(path.name)}.creating-*"):
        pid = tmp.name.rpartition("-")[2]
        if pid.isdigit() and (int(pid) == os.getpid() or not pid_alive(int(pid))):
            shutil.rmtree(tmp, ignore_errors=True)
            gone.append(tmp.name)
    if gone:
        notes.append(
            f"removed {len(gone)} folder{'s' * (len(gone) > 1)} left by an interrupted store "
            f"creation ({', '.join(gone)})"
        )
    return notes


def _remove_partials(path: Path) -> None:
    """Remove zarr's temporary ``*.partial`` files that a killed driver left in the store
    (called under the lock, so no write is in flight)."""
    for folder, _, files in os.walk(path):
        for name in files:
            if _PARTIAL.search(name):
                with contextlib.suppress(OSError):
                    os.unlink(os.path.join(folder, name))


def _glob_escape(name: str) -> str:
    """``name`` with the glob metacharacters ``*?[`` escaped."""
    return re.sub(r"([*?\[])", r"[\1]", name)


# -- the store -----------------------------------------------------------------------------


class SweepStore:
    """An open sweep store (from :func:`open_sweep_store`): region writes and checksums.

    One driver writes a store at a time: it holds the store's lock until :meth:`close` (or the
    end of a ``with`` block). Workers only compute.

    Attributes
    ----------
    path : pathlib.Path
    layout : SweepLayout
    repaired : tuple of int
        Chunks that were marked done but failed their checksum when the store was opened; their
        marks are cleared, so they count as pending.
    notes : tuple of str
        One line per thing opening the store did besides opening it and checking its chunks:
        metadata rebuilt, a stale lock taken over, leftovers of a killed driver removed.
    """

    def __init__(
        self, path: Path, layout: SweepLayout, group: Any, lock: StoreLock | None = None
    ) -> None:
        self.path = path
        self.layout = layout
        self._group = group
        self._lock = lock
        # Open every array once: a lookup per write would cost as much as the write.
        self._arrays = {name: group[name] for name in layout.fields}
        self._checksum = group[_CHECKSUM]
        self._done = np.zeros(layout.n_chunks, dtype=bool)
        self.repaired: tuple[int, ...] = ()
        self.notes: tuple[str, ...] = ()

    def __repr__(self) -> str:
        done = int(self.done().sum())
        return f"SweepStore({str(self.path)!r}, {done}/{self.layout.n_chunks} chunks done)"

    def __enter__(self) -> SweepStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Release the store's lock (idempotent); the store stays as it is on disk."""
        if self._lock is not None:
            self._lock.release()

    def done(self) -> np.ndarray:
        """The chunks stored and verified, shape (chunks,): what a resumed sweep skips."""
        return self._done.copy()

    def _verify(self) -> None:
        """Check every marked chunk against its checksum; clear the marks that fail."""
        _, done, damaged = _check(self._group.__getitem__, self.layout)
        self._done = done
        if damaged:
            with _interrupt_after():
                for c in damaged:
                    self._checksum[c] = np.zeros(2, dtype=np.uint64)
        self.repaired = tuple(damaged)

    def write_chunk(self, chunk: int, arrays: Mapping[str, Any]) -> None:
        """Store one chunk's results (every field, shape of its region), then its checksum.

        Raises
        ------
        ShapeError
            If a field is missing or an array does not match the chunk's region.
        """
        ps, rs = self.layout.region(chunk)
        shape = (ps.stop - ps.start, rs.stop - rs.start)
        values = {}
        for name, (dtype, _) in self.layout.fields.items():
            if name not in arrays:
                raise ShapeError(f"`arrays` lacks the field {name!r} of chunk {chunk}")
            value = np.asarray(arrays[name], dtype=dtype)
            if value.shape != shape:
                raise ShapeError(
                    f"`arrays[{name!r}]` must have the shape {shape} of chunk {chunk}, "
                    f"got {value.shape}"
                )
            values[name] = value
        checksum = chunk_checksum(self.layout.digest, chunk, values, self.layout.fields)
        with _interrupt_after():
            for name, value in values.items():
                self._arrays[name][ps, rs] = value
            # The checksum goes last: a chunk stopped before this line is computed again.
            self._checksum[chunk] = checksum
        self._done[chunk] = True

    def read(self) -> StoredSweep:
        """Everything in the store, checked (see :func:`read_sweep_store`)."""
        return read_sweep_store(self.path)


@contextlib.contextmanager
def _interrupt_after() -> Any:
    """Ctrl-C (SIGINT) within the block takes effect at its end, in the main thread.

    zarr writes through asyncio: a KeyboardInterrupt inside a write left its coroutines never
    awaited (warnings on stderr as the process exits) and the chunk written but not marked.
    Elsewhere (another thread, no signal handling) the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():  # no signal handling here
        yield
        return
    got: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: got.append(signum))
    if previous is None:  # a handler not installed from Python: restore the default
        previous = signal.SIG_DFL
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if got:
            if callable(previous):
                previous(signal.SIGINT, None)  # Python's own handler raises KeyboardInterrupt
            elif previous != signal.SIG_IGN:
                raise KeyboardInterrupt


def _json_attr(value: Any) -> Any:
    return value if isinstance(value, str | int | float) else json.dumps(value, sort_keys=True)


def _group_attrs(layout: SweepLayout) -> dict[str, Any]:
    return {
        **{str(k): _json_attr(v) for k, v in layout.attrs.items()},
        "format": SWEEP_STORE_FORMAT,
        "beaconpursuit_version": __version__,
        "sweep": json.dumps(dict(layout.spec), sort_keys=True),
        "sweep_digest": layout.digest,
        "shape": list(layout.shape),
        "chunks": list(layout.chunks),
        "fields": json.dumps({k: [d, f] for k, (d, f) in layout.fields.items()}, default=str),
    }


def _build(folder: Path, layout: SweepLayout) -> None:
    """Write a new, empty store of ``layout`` (metadata, coordinates) at ``folder``."""
    zarr = _zarr()
    attrs = _group_attrs(layout)
    identity = {k: attrs[k] for k in _IDENTITY}
    group = zarr.open_group(str(folder), mode="w-", zarr_format=3, attributes=attrs)
    dims = ("point", "replicate")
    for name, (dtype, fill) in layout.fields.items():
        group.create_array(
            name,
            shape=layout.shape,
            chunks=layout.chunks,
            dtype=dtype,
            fill_value=fill,
            dimension_names=dims,
            attributes=identity,
        )
    for name, values in layout.coords.items():
        arr = group.create_array(
            _COORD_PREFIX + name,
            shape=values.shape,
            chunks=values.shape,
            dtype=values.dtype,
            dimension_names=("point",),
            attributes=identity,
        )
        arr[...] = values
    # One checksum file per chunk: a damaged one costs that chunk alone.
    group.create_array(
        _CHECKSUM,
        shape=(layout.n_chunks, 2),
        chunks=(1, 2),
        dtype="uint64",
        fill_value=0,
        dimension_names=("chunk", "half"),
        attributes={**identity, "group": attrs},
    )


def _scratch(path: Path) -> Path:
    tmp = path.with_name(f".{path.name}.creating-{os.getpid()}")
    if tmp.exists():
        shutil.rmtree(tmp)
    return tmp


def _create_store(path: Path, layout: SweepLayout) -> None:
    """Create the store in a sibling folder, then move it into place (atomic on one disk)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _scratch(path)
    try:
        _build(tmp, layout)
        os.rename(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_bytes())
    except (OSError, ValueError):
        return None


def _decode(attrs: Mapping[str, Any]) -> dict[str, Any]:
    out = {}
    for key, value in attrs.items():
        if isinstance(value, str) and value[:1] in "[{":
            with contextlib.suppress(json.JSONDecodeError):
                value = json.loads(value)
        out[key] = value
    return out


def _identify(path: Path, digest: str | None = None) -> dict[str, Any]:
    """The group's attributes, or their copy with the checksums where the group's own
    metadata cannot be read.

    Raises
    ------
    SweepStoreError
        If neither can be read: naming the store as damaged when one of its arrays names a
        sweep (``digest``: and it is this sweep, for the caller to repair), else as not a store.
    """
    where = f"`out` = {str(path)!r}"
    meta = _read_json(path / "zarr.json")
    attrs = meta.get("attributes") if isinstance(meta, dict) else None
    if isinstance(attrs, dict) and "format" in attrs and meta.get("node_type") == "group":
        return attrs
    backup = _read_json(path / _CHECKSUM / "zarr.json")
    copy = backup.get("attributes", {}).get("group") if isinstance(backup, dict) else None
    if isinstance(copy, dict) and "format" in copy:
        return copy
    named = set()
    with contextlib.suppress(OSError):
        for child in path.iterdir():
            array = _read_json(child / "zarr.json") if child.is_dir() else None
            if isinstance(array, dict) and isinstance(array.get("attributes"), dict):
                found = array["attributes"].get("sweep_digest")
                if isinstance(found, str):
                    named.add(found)
    if digest is not None and digest in named:
        return {"format": SWEEP_STORE_FORMAT, "sweep_digest": digest}
    if named:
        raise SweepStoreError(
            f"{where} is a sweep store whose metadata is damaged beyond reading; resume it "
            "(--resume) with the sweep file that made it to repair it, or delete it"
        )
    raise SweepStoreError(
        f"{where} exists and is not a beaconpursuit sweep store; choose another path"
    )


def _check_format(path: Path, attrs: Mapping[str, Any]) -> None:
    where = f"`out` = {str(path)!r}"
    found = attrs.get("format")
    if found == SWEEP_STORE_FORMAT:
        return
    if found == "beaconpursuit-sweep-store/1":
        raise SweepStoreError(
            f"{where} is a sweep store of the older format 1, whose chunks carry no checksums, "
            "so this version cannot verify or continue it: run the sweep into another path"
        )
    raise SweepStoreError(
        f"{where} is not a sweep store of format {SWEEP_STORE_FORMAT!r} "
        f"(found {found!r}); choose another path"
    )


def _read_whole(array: Any, regions: list[tuple[slice, ...]], fill: Any) -> tuple[Any, set]:
    """All of ``array``, and the indices of the regions (its chunks) that cannot be read."""
    try:
        return np.asarray(array[...]), set()
    except Exception:  # a damaged chunk file: read chunk by chunk to find it
        pass
    values = np.full(array.shape, fill, dtype=array.dtype)
    bad = set()
    for c, region in enumerate(regions):
        try:
            values[region] = array[region]
        except Exception:
            bad.add(c)
    return values, bad


def _check(open_array: Any, layout: SweepLayout) -> tuple[dict[str, np.ndarray], np.ndarray, list]:
    """(arrays with every chunk not verified set to its fill values, done, damaged chunks).

    ``open_array(name)`` opens one array of the store. Raises ValueError if the checksums
    cannot be opened at all.
    """
    n = layout.n_chunks
    regions = [layout.region(c) for c in range(n)]
    unreadable: set[int] = set()
    arrays = {}
    for name, (dtype, fill) in layout.fields.items():
        try:
            array = open_array(name)
            if tuple(array.shape) != layout.shape or tuple(array.chunks) != layout.chunks:
                raise ValueError(name)
        except Exception:  # metadata missing or damaged: no chunk of this field can be read
            arrays[name] = np.full(layout.shape, fill, dtype=dtype)
            unreadable.update(range(n))
            continue
        arrays[name], bad = _read_whole(array, regions, fill)
        unreadable |= bad
    try:
        array = open_array(_CHECKSUM)
        if tuple(array.shape) != (n, 2):
            raise ValueError(_CHECKSUM)
    except Exception:
        raise ValueError(_CHECKSUM) from None
    sums, bad_sums = _read_whole(array, [(slice(c, c + 1),) for c in range(n)], 0)
    marked = sums.any(axis=1)
    done = np.zeros(n, dtype=bool)
    damaged = sorted(bad_sums)
    for c in np.flatnonzero(marked):
        c = int(c)
        if c in bad_sums:
            continue
        ps, rs = regions[c]
        if c not in unreadable:
            part = {name: values[ps, rs] for name, values in arrays.items()}
            if np.array_equal(chunk_checksum(layout.digest, c, part, layout.fields), sums[c]):
                done[c] = True
                continue
        damaged.append(c)
    for c in np.flatnonzero(~done):
        ps, rs = regions[int(c)]
        for name, (_, fill) in layout.fields.items():
            arrays[name][ps, rs] = fill
    return arrays, done, sorted(damaged)


def _layout_from(attrs: Mapping[str, Any]) -> SweepLayout:
    fields = attrs.get("fields")
    shape, chunks = attrs.get("shape"), attrs.get("chunks")
    if not isinstance(fields, Mapping) or not shape or not chunks:
        raise ValueError("fields")
    return SweepLayout(
        spec=attrs.get("sweep", {}),
        digest=str(attrs.get("sweep_digest", "")),
        shape=tuple(shape),
        chunks=tuple(chunks),
        fields={k: (str(v[0]), v[1]) for k, v in fields.items()},
    )


def _same_metadata(target: Path, expected: Mapping[str, Any], layout: SweepLayout) -> bool:
    """Whether the zarr.json at ``target`` says what ``expected`` (a fresh build) says, up to
    the labels of the sweep (its name and description), which do not change its results."""
    found = _read_json(target)
    if not isinstance(found, dict):
        return False
    strip = {k: v for k, v in expected.items() if k != "attributes"}
    if {k: v for k, v in found.items() if k != "attributes"} != strip:
        return False
    attrs, want = found.get("attributes"), expected.get("attributes", {})
    if not isinstance(attrs, dict):
        return False
    if "group" in want:  # the checksum array: its copy of the group's attributes
        attrs, want = attrs.get("group"), want["group"]
        if not isinstance(attrs, dict):
            return False
    keys = _IDENTITY + (_SHAPE_KEYS if "sweep" in want else ())
    if any(attrs.get(k) != want[k] for k in keys):
        return False
    if "sweep" in want:
        try:
            return not _differences(json.loads(attrs["sweep"]), dict(layout.spec))
        except (KeyError, TypeError, ValueError):
            return False
    return True


def _repair_metadata(path: Path, layout: SweepLayout) -> list[str]:
    """Rewrite every zarr.json of the store that a fresh build of ``layout`` contradicts, and
    coordinates that differ; returns a note naming what was rebuilt (or none)."""
    tmp = _scratch(path)
    rebuilt = []
    try:
        _build(tmp, layout)
        for meta in sorted(tmp.rglob("zarr.json")):
            rel = meta.relative_to(tmp)
            target = path / rel
            if _same_metadata(target, json.loads(meta.read_bytes()), layout):
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            write_bytes(target, meta.read_bytes())
            rebuilt.append(str(rel.parent) if rel.parent != Path(".") else "the group")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    group = _zarr().open_group(str(path), mode="r+")
    for name, values in layout.coords.items():
        array = group[_COORD_PREFIX + name]
        try:
            same = np.array_equal(np.asarray(array[...]), values)
        except Exception:
            same = False
        if not same:
            with _interrupt_after():
                array[...] = values
            rebuilt.append(_COORD_PREFIX + name)
    if not rebuilt:
        return []
    return [f"rebuilt damaged metadata of the store from the sweep: {', '.join(rebuilt)}"]


def open_sweep_store(
    path: str | PathLike[str], layout: SweepLayout, *, resume: bool = False
) -> SweepStore:
    """Create a sweep store, or open an existing one of the same sweep to continue it.

    The store's lock is taken first and held until :meth:`SweepStore.close`. With ``resume``
    the store is repaired before it is returned: metadata and coordinates that the layout
    contradicts are rebuilt, and every chunk marked done is checked against its checksum; those
    that fail lose their mark (:attr:`SweepStore.repaired`), so they are computed again.

    Parameters
    ----------
    path : path-like
        A folder (conventionally ``.zarr``). Missing: it is created (atomically, so a store that
        exists is complete). Its lock is the file ``.NAME.lock`` beside it.
    layout : SweepLayout
    resume : bool
        Continue an existing store of this sweep. Without it an existing store is refused, so
        that a finished sweep is never silently reused.

    Returns
    -------
    SweepStore
        Holding the lock; close it (or use it in a ``with`` block) to release it.

    Raises
    ------
    SweepStoreError
        If another driver holds the store's lock; if the path exists and is not a sweep store;
        if it holds another sweep (a different digest: the message names the keys that
        changed), was written by another version of beaconpursuit or in another store format;
        or, without ``resume``, if it holds this sweep. Nothing is written then.
    MissingDependencyError
        If zarr is not installed.
    """
    zarr = _zarr()
    p = Path(path)
    where = f"`out` = {str(p)!r}"
    lock = StoreLock.acquire(p, f"`out` = {str(p)!r}")
    try:
        notes = [lock.note] if lock.note else []
        notes += _remove_leftovers(p)
        if not p.exists():
            _create_store(p, layout)
        else:
            attrs = _identify(p, layout.digest)
            _check_format(p, attrs)
            if attrs.get("sweep_digest") != layout.digest:
                try:
                    old = json.loads(attrs.get("sweep", "{}"))
                except (TypeError, json.JSONDecodeError):
                    old = {}
                changed = _differences(old, dict(layout.spec)) or ["the sweep"]
                shown = ", ".join(changed[:4]) + (", ..." if len(changed) > 4 else "")
                raise SweepStoreError(
                    f"{where} holds a different sweep (changed: {shown}); refusing to mix "
                    "results: use another output path, or delete the store to start again"
                )
            version = attrs.get("beaconpursuit_version", __version__)
            if version != __version__:
                raise SweepStoreError(
                    f"{where} was written by beaconpursuit {version}, this is {__version__}; "
                    "results would not be comparable: use another output path"
                )
            if not resume:
                marks = _count_marks(p, layout.n_chunks)
                raise SweepStoreError(
                    f"{where} already holds this sweep ({marks}/{layout.n_chunks} chunks "
                    "done); resume it (--resume) or choose another output path"
                )
            _remove_partials(p)
            notes += _repair_metadata(p, layout)
        store = SweepStore(p, layout, zarr.open_group(str(p), mode="r+"), lock)
        store._verify()
        store.notes = tuple(notes)
        return store
    except BaseException:
        lock.release()
        raise


def _count_marks(path: Path, n: int) -> int:
    """Chunks marked done (unverified: what a refusal reports)."""
    try:
        array = _zarr().open_array(str(path / _CHECKSUM), mode="r")
        sums, _ = _read_whole(array, [(slice(c, c + 1),) for c in range(n)], 0)
        return int(np.asarray(sums).any(axis=1).sum())
    except Exception:
        return 0


def read_sweep_store(path: str | PathLike[str]) -> StoredSweep:
    """Read a sweep store into memory, finished or not, checking every chunk's checksum.

    Needs no lock: a chunk being written while it is read is not done yet (its checksum is
    written last).

    Returns
    -------
    StoredSweep
        Only chunks whose data matches their checksum are ``done``; chunks marked done that do
        not are listed in ``damaged``, and their runs read as not computed.

    Raises
    ------
    SweepStoreError
        If the path is not a sweep store (or is missing), is of another format, or its
        metadata is damaged beyond reading (resume the sweep to repair it).
    MissingDependencyError
        If zarr is not installed.
    """
    zarr = _zarr()
    p = Path(path)
    if not p.exists():
        raise SweepStoreError(f"no sweep store at {str(p)!r}")
    attrs = _identify(p)
    _check_format(p, attrs)
    decoded = _decode(attrs)

    def open_array(name: str) -> Any:
        return zarr.open_array(str(p / name), mode="r")

    try:  # each array on its own: a damaged group zarr.json leaves the arrays readable
        layout = _layout_from(decoded)
        arrays, done, damaged = _check(open_array, layout)
    except ValueError:
        raise SweepStoreError(
            f"`out` = {str(p)!r} is a sweep store whose metadata is damaged; resume the sweep "
            "(--resume) to repair it"
        ) from None
    coords = {}
    for child in sorted(p.glob(_COORD_PREFIX + "*")):
        with contextlib.suppress(Exception):
            coords[child.name[len(_COORD_PREFIX) :]] = np.asarray(open_array(child.name)[...])
    return StoredSweep(
        path=p,
        spec=decoded.get("sweep", {}),
        digest=str(decoded.get("sweep_digest", "")),
        attrs=decoded,
        arrays=types.MappingProxyType(arrays),
        coords=types.MappingProxyType(coords),
        done=done,
        chunks=tuple(layout.chunks),
        damaged=tuple(damaged),
    )
