"""Trajectories and ensembles on disk: NetCDF (xarray, h5netcdf), CSV and Zarr, with provenance.

A NetCDF file holds the dataset of :meth:`Trajectory.to_xarray
<beaconpursuit.simulation.trajectory.Trajectory.to_xarray>`: dimensions (time, agent), the
state variables x, y, heading and the shape variables rho, kappa, theta, rho_b, kappa_b of
`Scalar_Shape_DEFN`, and global attributes with the package version
(``beaconpursuit_version``), the parameters, the integrator settings, the status and the
caller's provenance (for a scenario run: ``scenario``, the resolved scenario, and ``seed``).
Non-scalar attributes are JSON strings; :func:`decode_attrs` turns them back into Python.

The resumable Zarr sweep store of an ensemble (with checksums per chunk, repair and a lock)
lives in :mod:`beaconpursuit.files.sweep_store`.

xarray and zarr are imported inside the functions that need them, so importing this module
stays cheap.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Mapping
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from .._types import SHAPE_NAMES, STATE_NAMES
from ..atomic import atomic_path, write_bytes
from ..errors import BeaconPursuitError, ShapeError
from ..params import PursuitParams
from ..simulation.trajectory import CollisionInfo, Trajectory

__all__ = [
    "CSV_COLUMNS",
    "decode_attrs",
    "read_netcdf",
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
    {
        "Conventions", "beaconpursuit_version", "params", "settings", "status", "message",
        "method", "collision",
    }
)  # fmt: skip


def _write_netcdf_bytes(dataset: Any, path: str | PathLike[str]) -> Path:
    # The file is built in memory and then written atomically (beaconpursuit.atomic): HDF5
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


# -- ensembles: NetCDF export; the resumable Zarr sweep store is in sweep_store.py ----------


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
