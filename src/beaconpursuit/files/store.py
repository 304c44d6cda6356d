"""Trajectories and ensembles on disk: NetCDF (xarray, h5netcdf), CSV and Zarr, with provenance.

A NetCDF file holds the dataset of :meth:`Trajectory.to_xarray
<beaconpursuit.simulation.trajectory.Trajectory.to_xarray>`: dimensions (time, agent), the
state variables x, y, heading and the shape variables rho, kappa, theta, rho_b, kappa_b of
`Scalar_Shape_DEFN`, and global attributes with the package version
(``beaconpursuit_version``), the parameters, the integrator settings, the status and the
caller's provenance (for a scenario run: ``scenario``, the resolved scenario, and ``seed``).
Non-scalar attributes are JSON strings; :func:`decode_attrs` turns them back into Python.

A sweep store (:func:`open_sweep_store`) is a Zarr (format 3) group that an ensemble fills
chunk by chunk: one array per per-run result over (point, replicate), chunked exactly like the
work, and a completion mask over chunks. A chunk's arrays are written (region writes; every
file is replaced atomically) before its mask entry, so an interrupted sweep leaves finished
chunks intact and marked, and nothing half-written marked. The group's attributes hold the
sweep's canonical form and its digest: a store is only ever continued by the same sweep.

xarray and zarr are imported inside the functions that need them, so importing this module
stays cheap.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import shutil
import signal
import types
from collections.abc import Mapping
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from .._atomic import atomic_path, write_bytes
from .._types import SHAPE_NAMES, STATE_NAMES
from ..errors import BeaconPursuitError, MissingDependencyError, ShapeError, SweepStoreError
from ..params import PursuitParams
from ..simulation.trajectory import CollisionInfo, Trajectory

__all__ = [
    "CSV_COLUMNS",
    "SWEEP_STORE_FORMAT",
    "MissingDependencyError",
    "StoredSweep",
    "SweepLayout",
    "SweepStore",
    "SweepStoreError",
    "decode_attrs",
    "open_sweep_store",
    "read_netcdf",
    "read_sweep_store",
    "read_trajectory",
    "write_csv",
    "write_dataset",
    "write_netcdf",
]

ENGINE = "h5netcdf"
"""The xarray backend used for NetCDF files (NetCDF4/HDF5, pure Python, no netCDF4-C)."""

CSV_COLUMNS: tuple[str, ...] = ("time", "agent", *STATE_NAMES, *SHAPE_NAMES)
"""Columns of :func:`write_csv`, one row per (time, agent)."""

# Attributes that Trajectory.to_xarray always writes; the rest are the caller's provenance.
_RUN_ATTRS = frozenset(
    {"beaconpursuit_version", "params", "settings", "status", "message", "method", "collision"}
)


def _write_netcdf_bytes(dataset: Any, path: str | PathLike[str]) -> Path:
    # The file is built in memory and then written atomically (beaconpursuit._atomic): HDF5
    # never meets a full disk itself, because a failed close of an HDF5 file leaves an object
    # whose later clean-up crashes the interpreter (h5py 3.16, HDF5 2.0).
    return write_bytes(path, dataset.to_netcdf(engine=ENGINE))


def write_netcdf(trajectory: Trajectory, path: str | PathLike[str]) -> Path:
    """Write a trajectory to a NetCDF4 file (engine ``"h5netcdf"``); returns the path.

    Parameters
    ----------
    trajectory : Trajectory
        The run; states (T, n, 3) become the variables x, y, heading on dims (time, agent),
        and the shape variables (T, n, 5) are stored beside them.
    path : path-like
        The file (conventionally ``.nc``); missing folders are created, an existing file is
        replaced atomically: a failed or interrupted write leaves it as it was.

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> import tempfile, beaconpursuit as bp
    >>> p = bp.PursuitParams.from_common(2, lam=0.5, mu=1.0, alpha0=0.0, alpha=0.0)
    >>> s = np.array([[[1.0, 0.0, 1.5708], [-1.0, 0.0, -1.5708]]] * 2)
    >>> traj = Trajectory(np.array([0.0, 1.0]), s, p, "success", attrs={"seed": 7})
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     ds = read_netcdf(write_netcdf(traj, f"{tmp}/run.nc"))
    >>> ds.sizes["time"], ds.sizes["agent"], int(ds.attrs["seed"])
    (2, 2, 7)
    """
    return _write_netcdf_bytes(trajectory.to_xarray(), path)


def read_netcdf(path: str | PathLike[str]) -> Any:
    """Read a NetCDF file written by :func:`write_netcdf` into memory.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    xarray.Dataset
        Loaded into memory; the file is closed. Attributes are as stored (JSON strings for
        the non-scalar ones; see :func:`decode_attrs`).

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    """
    import xarray as xr

    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no NetCDF file at {str(p)!r}")
    with xr.open_dataset(p, engine=ENGINE) as dataset:
        return dataset.load()


def decode_attrs(dataset: Any) -> dict[str, Any]:
    """The dataset's attributes with the JSON-encoded ones decoded into Python objects.

    Parameters
    ----------
    dataset : xarray.Dataset

    Returns
    -------
    dict
        E.g. ``params`` and ``scenario`` as dicts, ``seed`` as an int.
    """
    out: dict[str, Any] = {}
    for key, value in dataset.attrs.items():
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, str) and (value[:1] in "[{" or value == "null") and value:
            with contextlib.suppress(json.JSONDecodeError):
                value = json.loads(value)
        out[key] = value
    return out


def read_trajectory(path: str | PathLike[str]) -> Trajectory:
    """Read a NetCDF file written by :func:`write_netcdf` back into a :class:`Trajectory`.

    The times, states, parameters, status, message, method, settings, collision record and
    provenance attributes are restored; the shape variables are recomputed from the states.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ShapeError
        If the file lacks a variable or attribute of a trajectory.
    """
    dataset = read_netcdf(path)
    attrs = decode_attrs(dataset)
    try:
        states = np.stack([dataset[name].to_numpy() for name in STATE_NAMES], axis=-1)
        params = PursuitParams(**attrs["params"])
        collision = attrs.get("collision")
        return Trajectory(
            times=dataset["time"].to_numpy(),
            states=states,
            params=params,
            status=str(attrs["status"]),
            message=str(attrs.get("message", "")),
            method=str(attrs.get("method", "")),
            settings=attrs.get("settings") or {},
            collision=(
                CollisionInfo(collision["time"], tuple(collision["agents"]), collision["distance"])
                if isinstance(collision, Mapping)
                else None
            ),
            attrs={k: v for k, v in attrs.items() if k not in _RUN_ATTRS},
        )
    except (KeyError, TypeError, BeaconPursuitError) as err:
        raise ShapeError(f"{str(path)!r} is not a beaconpursuit trajectory file: {err}") from None


def write_csv(trajectory: Trajectory, path: str | PathLike[str]) -> Path:
    """Write a trajectory as a long CSV table, one row per (time, agent); returns the path.

    Columns: time, agent, x, y, heading, rho, kappa, theta, rho_b, kappa_b (see
    :data:`CSV_COLUMNS`); agents are 0-based, angles in radians, floats with 17 significant
    digits so the values read back exactly.

    Parameters
    ----------
    trajectory : Trajectory
    path : path-like
        Missing folders are created; an existing file is replaced atomically: a failed or
        interrupted write leaves it as it was.
    """
    T, n = trajectory.times.size, trajectory.n
    table = np.empty((T, n, len(CSV_COLUMNS)))
    table[..., 0] = trajectory.times[:, None]
    table[..., 1] = np.arange(n)[None, :]
    table[..., 2:5] = trajectory.states
    table[..., 5:] = trajectory.shape_variables()
    fmt = ["%.17g", "%d"] + ["%.17g"] * (len(CSV_COLUMNS) - 2)
    with atomic_path(path) as part:
        np.savetxt(
            part, table.reshape(T * n, -1), fmt=fmt, delimiter=",",
            header=",".join(CSV_COLUMNS), comments="",
        )  # fmt: skip
    return Path(path)


# -- ensembles: NetCDF export and the resumable Zarr sweep store ------------------------------

SWEEP_STORE_FORMAT = "beaconpursuit-sweep-store/1"
"""Value of the ``format`` attribute of a sweep store; a store of another format is refused."""

# Keys of a sweep's canonical form that do not change its results.
_LABEL_KEYS = frozenset({"name", "description"})


def _require(module: str, what: str) -> Any:
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingDependencyError(
            f"{what} needs the optional dependency `{module.split('.')[0]}`, which is not "
            "installed; install it with: pip install 'beaconpursuit[distributed]'"
        ) from None


def write_dataset(dataset: Any, path: str | PathLike[str]) -> Path:
    """Write an xarray dataset (e.g. a sweep's results) to a NetCDF4 file; returns the path.

    Parameters
    ----------
    dataset : xarray.Dataset
        Attributes must be strings or numbers (JSON strings for structures), as the datasets
        of beaconpursuit are.
    path : path-like
        Missing folders are created; an existing file is replaced atomically: a failed or
        interrupted write leaves it as it was.
    """
    return _write_netcdf_bytes(dataset, path)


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
        (points, replicates) per chunk: the unit of work and of the completion mask.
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


@dataclasses.dataclass(frozen=True, eq=False)
class StoredSweep:
    """The contents of a sweep store, read into memory.

    Attributes
    ----------
    path : pathlib.Path
    spec : dict
        The sweep's canonical form.
    digest : str
    attrs : dict
        Every attribute of the group, JSON decoded.
    arrays : Mapping
        Per-run result -> array, shape (points, replicates); fill values where not computed.
    coords : Mapping
        Per-point coordinate -> array, shape (points,).
    done : ndarray of bool, shape (chunks,)
        The completion mask.
    chunks : (int, int)
    """

    path: Path
    spec: Mapping[str, Any]
    digest: str
    attrs: Mapping[str, Any]
    arrays: Mapping[str, np.ndarray]
    coords: Mapping[str, np.ndarray]
    done: np.ndarray
    chunks: tuple[int, int]

    @property
    def complete(self) -> bool:
        """Every chunk is done."""
        return bool(self.done.all())


_DONE = "done"
_COORD_PREFIX = "point_"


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


class SweepStore:
    """An open sweep store (from :func:`open_sweep_store`): region writes and a completion mask.

    One process writes a store at a time (the driver of the sweep); workers only compute.
    """

    def __init__(self, path: Path, layout: SweepLayout, group: Any) -> None:
        self.path = path
        self.layout = layout
        self._group = group
        # Open every array once: a lookup per write would cost as much as the write.
        self._arrays = {name: group[name] for name in layout.fields}
        self._done = group[_DONE]

    def __repr__(self) -> str:
        done = int(self.done().sum())
        return f"SweepStore({str(self.path)!r}, {done}/{self.layout.n_chunks} chunks done)"

    def done(self) -> np.ndarray:
        """The completion mask, shape (chunks,): True where a chunk's results are stored."""
        return np.asarray(self._done[:], dtype=bool)

    def write_chunk(self, chunk: int, arrays: Mapping[str, Any]) -> None:
        """Store one chunk's results (every field, shape of its region), then mark it done.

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
        with _interrupt_after():
            for name, value in values.items():
                self._arrays[name][ps, rs] = value
            # The mark goes last: a chunk stopped before this line is simply computed again.
            self._done[chunk] = True

    def read(self) -> StoredSweep:
        """Everything in the store (see :class:`StoredSweep`)."""
        return read_sweep_store(self.path)


@contextlib.contextmanager
def _interrupt_after() -> Any:
    """Ctrl-C (SIGINT) within the block takes effect at its end, in the main thread.

    zarr writes through asyncio: a KeyboardInterrupt inside a write left its coroutines never
    awaited (warnings on stderr as the process exits) and the chunk written but not marked.
    Elsewhere (another thread, no signal handling) the block runs as it is.
    """
    got: list[int] = []
    try:
        previous = signal.signal(signal.SIGINT, lambda signum, frame: got.append(signum))
    except ValueError:  # not the main thread
        yield
        return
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


def _create_store(path: Path, layout: SweepLayout) -> None:
    """Create the store in a sibling folder, then move it into place (atomic on one disk)."""
    zarr = _require("zarr", "a sweep store")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.creating-{os.getpid()}")
    if tmp.exists():
        shutil.rmtree(tmp)
    attrs = {
        **{str(k): _json_attr(v) for k, v in layout.attrs.items()},
        "format": SWEEP_STORE_FORMAT,
        "beaconpursuit_version": __version__,
        "sweep": json.dumps(dict(layout.spec), sort_keys=True),
        "sweep_digest": layout.digest,
        "shape": list(layout.shape),
        "chunks": list(layout.chunks),
        "fields": json.dumps({k: [d, f] for k, (d, f) in layout.fields.items()}, default=str),
    }
    try:
        group = zarr.open_group(str(tmp), mode="w-", zarr_format=3, attributes=attrs)
        dims = ("point", "replicate")
        for name, (dtype, fill) in layout.fields.items():
            group.create_array(
                name,
                shape=layout.shape,
                chunks=layout.chunks,
                dtype=dtype,
                fill_value=fill,
                dimension_names=dims,
            )
        for name, values in layout.coords.items():
            arr = group.create_array(
                _COORD_PREFIX + name,
                shape=values.shape,
                chunks=values.shape,
                dtype=values.dtype,
                dimension_names=("point",),
            )
            arr[...] = values
        n = layout.n_chunks
        group.create_array(
            _DONE,
            shape=(n,),
            chunks=(min(n, 4096),),
            dtype="bool",
            fill_value=False,
            dimension_names=("chunk",),
        )
        os.rename(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _open_existing(path: Path) -> tuple[Any, dict[str, Any]]:
    zarr = _require("zarr", "a sweep store")
    where = f"`out` = {str(path)!r}"
    try:
        group = zarr.open_group(str(path), mode="r")
        attrs = dict(group.attrs)
    except Exception:
        raise SweepStoreError(
            f"{where} exists and is not a beaconpursuit sweep store; choose another path"
        ) from None
    if attrs.get("format") != SWEEP_STORE_FORMAT:
        raise SweepStoreError(
            f"{where} is not a sweep store of format {SWEEP_STORE_FORMAT!r} "
            f"(found {attrs.get('format')!r}); choose another path"
        )
    return group, attrs


def open_sweep_store(
    path: str | PathLike[str], layout: SweepLayout, *, resume: bool = False
) -> SweepStore:
    """Create a sweep store, or open an existing one of the same sweep to continue it.

    Parameters
    ----------
    path : path-like
        A folder (conventionally ``.zarr``). Missing: it is created (atomically, so a store that
        exists is complete).
    layout : SweepLayout
    resume : bool
        Continue an existing store of this sweep. Without it an existing store is refused, so
        that a finished sweep is never silently reused.

    Returns
    -------
    SweepStore

    Raises
    ------
    SweepStoreError
        If the path exists and is not a sweep store; if it holds another sweep (a different
        digest: the message names the keys that changed) or was written by another version of
        beaconpursuit; or, without ``resume``, if it holds this sweep. Nothing is written then.
    MissingDependencyError
        If zarr is not installed.
    """
    p = Path(path)
    where = f"`out` = {str(p)!r}"
    if not p.exists():
        _create_store(p, layout)
    else:
        _, attrs = _open_existing(p)
        if attrs.get("sweep_digest") != layout.digest:
            try:
                old = json.loads(attrs.get("sweep", "{}"))
            except json.JSONDecodeError:
                old = {}
            changed = _differences(old, dict(layout.spec)) or ["the sweep"]
            shown = ", ".join(changed[:4]) + (", ..." if len(changed) > 4 else "")
            raise SweepStoreError(
                f"{where} holds a different sweep (changed: {shown}); refusing to mix results: "
                "use another output path, or delete the store to start again"
            )
        if attrs.get("beaconpursuit_version") != __version__:
            raise SweepStoreError(
                f"{where} was written by beaconpursuit {attrs.get('beaconpursuit_version')}, "
                f"this is {__version__}; results would not be comparable: use another output path"
            )
        if not resume:
            zarr = _require("zarr", "a sweep store")
            done = np.asarray(zarr.open_group(str(p), mode="r")[_DONE][:], dtype=bool)
            raise SweepStoreError(
                f"{where} already holds this sweep ({int(done.sum())}/{done.size} chunks done); "
                "resume it (--resume) or choose another output path"
            )
    zarr = _require("zarr", "a sweep store")
    return SweepStore(p, layout, zarr.open_group(str(p), mode="r+"))


def read_sweep_store(path: str | PathLike[str]) -> StoredSweep:
    """Read a sweep store into memory, finished or not.

    Raises
    ------
    SweepStoreError
        If the path is not a sweep store (or is missing).
    MissingDependencyError
        If zarr is not installed.
    """
    p = Path(path)
    if not p.exists():
        raise SweepStoreError(f"no sweep store at {str(p)!r}")
    group, attrs = _open_existing(p)
    decoded = {}
    for key, value in attrs.items():
        if isinstance(value, str) and value[:1] in "[{":
            with contextlib.suppress(json.JSONDecodeError):
                value = json.loads(value)
        decoded[key] = value
    fields = decoded.get("fields", {})
    arrays = {name: np.asarray(group[name][...]) for name in fields}
    coords = {
        key[len(_COORD_PREFIX) :]: np.asarray(group[key][...])
        for key in sorted(group.array_keys())
        if key.startswith(_COORD_PREFIX)
    }
    return StoredSweep(
        path=p,
        spec=decoded.get("sweep", {}),
        digest=str(decoded.get("sweep_digest", "")),
        attrs=decoded,
        arrays=types.MappingProxyType(arrays),
        coords=types.MappingProxyType(coords),
        done=np.asarray(group[_DONE][...], dtype=bool),
        chunks=tuple(decoded.get("chunks", (1, 1))),
    )
