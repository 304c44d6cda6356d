"""A sweep's per-run arrays as a labelled xarray Dataset, with the basin summary per point.

Private: the public names are listed in :mod:`beaconpursuit.ensembles`.

The stored arrays are integer codes over (point, replicate) (:data:`RESULT_FIELDS`); here they
become readable variables over (the grid's parameters..., replicate): ``outcome`` and
``status`` as strings, the equilibrium as ``eq_sigma`` "(+,+,-)" and ``equilibrium`` (its
name, e.g. "ccw sigma=(+,+,+) m=1"), and per point and basin (an equilibrium's name for the
circling runs, the outcome for the others) the counts and fractions with Wilson score intervals.
"""

from __future__ import annotations

import json
import statistics
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from .. import __version__
from ..errors import InvalidParameterError, show_value
from .chunks import RESULT_FIELDS, STATUS_CODES
from .classify import LABELS
from .setups import setup_to_table
from .spec import SweepSpec

__all__ = ["PENDING", "results_dataset", "wilson_interval", "with_orbit_names"]

PENDING = ""
"""The outcome, status and basin of a run whose chunk is not computed yet."""

_DIRECTION_NAME = {1: "ccw", -1: "cw"}

_RUN_ATTRS: Mapping[str, tuple[str, str]] = {
    "outcome": ("outcome label (beaconpursuit.ensembles.classify.LABELS)", ""),
    "status": ("integrator status: success, collision, failed or step_too_large", ""),
    "equilibrium": ("name of the circling equilibrium reached, e.g. ccw sigma=(+,+) m=1", ""),
    "eq_direction": ("direction of the equilibrium reached: +1 ccw, -1 cw, 0 none", ""),
    "eq_m": ("m of the equilibrium reached (equation (29)), -1 none", ""),
    "eq_sigma": ("sigma of the equilibrium reached, e.g. (+,+,-); empty: none", ""),
    "eq_distance": ("shape-space distance of the last frame to that equilibrium", "1"),
    "final_radius": ("mean rho_ib of the last frame", "m"),
    "shape_spread": ("largest change of the shape over the tail window", "1"),
    "rho_b_spread": ("largest range of rho_ib over the window / mean rho_ib", "1"),
    "settle_time": ("time from which every rho_ib stays within tol of the orbit radius", "s"),
    "growth": ("change of log mean rho_ib from the first to the last third of the window", "1"),
    "monotonicity": ("share of the window's steps of log mean rho_ib with the growth's sign", "1"),
    "pure_shape_spread": ("largest change of the pure-shape variables over the window", "1"),
    "manifold_k": ("nearest pure-shape manifold M_k of the last frame", ""),
    "manifold_distance": ("distance of the last frame to M_k", "1"),
    "period": ("period of rho_ib of a periodic run", "s"),
    "periodicity": ("autocorrelation of rho_ib at its period", "1"),
    "collision_time": ("time of the last good state before a collision", "s"),
    "collision_i": ("agent of a collision, -1 none", ""),
    "collision_j": ("other agent of a collision, -1 the beacon", ""),
    "min_distance": ("smallest distance between two agents over the saved frames", "m"),
    "closest_approach": ("smallest guarded distance over every step (pairs, beacon)", "m"),
    "stop_time": ("time of the last good state", "s"),
    "seed": ("seed of the initial condition: initial_from_spec(kind, n, seed=...)", ""),
}


def wilson_interval(
    count: npt.ArrayLike, total: npt.ArrayLike, confidence: float = 0.95
) -> tuple[np.ndarray, np.ndarray]:
    r"""Wilson score interval of a binomial proportion count / total.

    .. math:: \frac{\hat p + z^2/2N \pm z\sqrt{\hat p(1-\hat p)/N + z^2/4N^2}}{1 + z^2/N}

    with z the two-sided normal quantile of ``confidence``. NaN where total = 0.

    Examples
    --------
    >>> lo, hi = wilson_interval(5, 10)
    >>> round(float(lo), 4), round(float(hi), 4)
    (0.2366, 0.7634)
    """
    if not 0.0 < float(confidence) < 1.0:
        raise InvalidParameterError(
            f"`confidence` must lie in (0, 1), got {show_value(confidence)}"
        )
    z = statistics.NormalDist().inv_cdf(0.5 + 0.5 * float(confidence))
    k = np.asarray(count, dtype=float)
    n = np.asarray(total, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = k / n
        denom = 1.0 + z * z / n
        centre = (p + z * z / (2.0 * n)) / denom
        half = z * np.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denom
    # At k = 0 and k = N the ends are exactly 0 and 1; rounding would leave 1e-17 off.
    low = np.where(k == 0, 0.0, np.clip(centre - half, 0.0, 1.0))
    high = np.where(k == n, 1.0, np.clip(centre + half, 0.0, 1.0))
    return np.where(n > 0, low, np.nan), np.where(n > 0, high, np.nan)


def _sigma_text(bits: np.ndarray, n: int) -> np.ndarray:
    out = np.full(bits.shape, PENDING, dtype=f"<U{2 * n + 1}")
    known = bits >= 0
    if known.any():
        uniq, inv = np.unique(bits[known], return_inverse=True)
        text = np.array(
            [
                "(" + ",".join("+" if (int(b) >> i) & 1 else "-" for i in range(n)) + ")"
                for b in uniq
            ]
        )
        out[known] = text[inv]
    return out


def _basins(outcome: np.ndarray, arrays: Mapping[str, np.ndarray], n: int):
    """Basin name per run and the sorted list of basin names (equilibria first)."""
    d, m, s = arrays["eq_direction"], arrays["eq_m"], arrays["eq_sigma"]
    named = d != 0
    keys = np.stack([d[named], m[named], s[named]], axis=-1).astype(np.int64)
    basin = np.where(outcome == PENDING, PENDING, outcome).astype(object)
    names: list[str] = []
    if keys.size:
        uniq, inv = np.unique(keys, axis=0, return_inverse=True)
        sigma = _sigma_text(uniq[:, 2], n)
        labels = [
            f"{_DIRECTION_NAME[int(a)]} sigma={sg} m={int(b)}"
            for (a, b, _), sg in zip(uniq, sigma, strict=True)
        ]
        plus = np.array([bin(int(v)).count("1") if v >= 0 else 0 for v in uniq[:, 2]])
        order = sorted(
            range(len(labels)), key=lambda i: (-uniq[i, 0], -plus[i], uniq[i, 1], -uniq[i, 2])
        )
        names = [labels[i] for i in order]
        basin[named] = np.asarray(labels, dtype=object)[inv.reshape(-1)]
    present = set(np.unique(outcome[~named]).tolist()) - {PENDING}
    names += [label for label in LABELS if label in present]
    width = max([1, *(len(v) for v in names)])
    return basin.astype(f"<U{width}"), names


def _setup_attrs(spec: SweepSpec) -> dict[str, Any]:
    """The law setup in attributes: the law's name, the graph and the beacons (JSON)."""
    table = setup_to_table(spec.setup) or {}
    setup = spec.setup
    n = spec.base.n
    ring = [(i + 1) % n for i in range(n)]
    return {
        "law": table.get("name", "paper"),
        "law_name": "paper" if setup is None else setup.law.name,
        "graph": json.dumps(
            ring if setup is None or setup.graph is None else list(setup.graph.successor)
        ),
        "beacons": json.dumps(
            table.get("beacons", [{"motion": "fixed", "at": spec.base.beacon.tolist()}])
        ),
        "beacon_of": json.dumps(table.get("beacon_of", [0] * spec.base.n)),
    }


def _summary(
    basin: np.ndarray,
    names: list[str],
    grid: tuple[int, ...],
    point_dims: tuple[str, ...],
    confidence: float,
) -> tuple[dict[str, Any], Any, np.ndarray]:
    """Per point and basin: counts, fractions and Wilson intervals of the runs' basin names
    (PENDING for a run not computed); with the basin coordinate and the computed runs' mask."""
    R = basin.shape[-1]
    P = int(np.prod(grid)) if grid else 1
    data: dict[str, Any] = {}
    K = len(names)
    index = {b: i for i, b in enumerate(names)}
    flat = np.array([index.get(b, -1) for b in basin.reshape(-1).tolist()], dtype=np.int64)
    flat = flat.reshape(P, R)
    done = flat >= 0
    point_of = np.broadcast_to(np.arange(P)[:, None], (P, R))
    counts = np.zeros((P, max(K, 1)), dtype=np.int64)
    np.add.at(counts, (point_of[done], flat[done]), 1)
    counts = counts[:, :K]
    runs = done.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        fraction = counts / runs[:, None]
    low, high = wilson_interval(counts, runs[:, None], confidence)
    summary_dims = (*point_dims, "basin")
    basin_coord = ("basin", np.array(names, dtype=f"<U{max([1, *map(len, names)])}"))
    level = f"{confidence:g}"
    data["basin_count"] = (summary_dims, counts.reshape(*grid, K), {"long_name": "runs per basin"})
    data["basin_fraction"] = (
        summary_dims,
        fraction.reshape(*grid, K),
        {"long_name": "fraction of the computed runs per basin"},
    )
    data["basin_ci_low"] = (
        summary_dims,
        low.reshape(*grid, K),
        {"long_name": f"Wilson score interval, lower end, confidence {level}"},
    )
    data["basin_ci_high"] = (
        summary_dims,
        high.reshape(*grid, K),
        {"long_name": f"Wilson score interval, upper end, confidence {level}"},
    )
    data["runs"] = (point_dims, runs.reshape(grid), {"long_name": "runs computed per point"})
    return data, basin_coord, done


def results_dataset(
    spec: SweepSpec,
    arrays: Mapping[str, np.ndarray],
    *,
    confidence: float = 0.95,
    attrs: Mapping[str, Any] | None = None,
) -> Any:
    """The sweep's results as an :class:`xarray.Dataset`.

    Parameters
    ----------
    spec : SweepSpec
    arrays : Mapping
        Per-run fields of :data:`RESULT_FIELDS`, each of shape (points, replicates); runs not
        computed yet hold the fill values and count nowhere in the summary.
    confidence : float
        Of the Wilson intervals.
    attrs : Mapping, optional
        More attributes (JSON-ready values).

    Returns
    -------
    xarray.Dataset
        Dims (the grid's parameters..., replicate) for a grid, (point, replicate) for a list of
        points (with one coordinate per parameter along ``point``), (replicate,) for a single
        point; plus ``basin`` for the summary: ``basin_count``, ``basin_fraction``,
        ``basin_ci_low``, ``basin_ci_high`` and ``runs`` (runs computed per point). A grid
        axis over the setup (``beacon_speed``) is a dimension and coordinate like a
        parameter's. Attributes record the setup: ``law`` ("paper" or "module:NAME"),
        ``law_name``, ``graph`` (the successor list, JSON, 0-based), ``beacons`` (JSON list
        of motion tables) and ``beacon_of`` (JSON).
    """
    import xarray as xr

    P, R = spec.n_points, spec.replicates
    n = spec.base.n
    coords: dict[str, Any] = {"replicate": ("replicate", np.arange(R))}
    if spec.points is not None:
        point_dims: tuple[str, ...] = ("point",)
        coords["point"] = ("point", np.arange(P))
        for j, name in enumerate(spec.names):
            coords[name] = ("point", np.array([row[j] for row in spec.points[1]]))
    else:
        point_dims = spec.names
        for name, values in spec.axes:
            coords[name] = (name, np.array(values))
    grid = spec.grid_shape
    run_dims = (*point_dims, "replicate")

    def shaped(a: np.ndarray) -> np.ndarray:
        return np.asarray(a).reshape(*grid, R)

    code = np.asarray(arrays["outcome"])
    outcome = np.where(code >= 0, np.asarray(LABELS)[np.clip(code, 0, None)], PENDING)
    st = np.asarray(arrays["status"])
    status = np.where(st >= 0, np.asarray(STATUS_CODES)[np.clip(st, 0, None)], PENDING)
    basin, names = _basins(outcome, arrays, n)
    data: dict[str, Any] = {}
    for name in RESULT_FIELDS:
        if name == "outcome":
            value = outcome
        elif name == "status":
            value = status
        elif name == "eq_sigma":
            value = _sigma_text(np.asarray(arrays[name]), n)
        else:
            value = np.asarray(arrays[name])
        long_name, units = _RUN_ATTRS[name]
        meta = {"long_name": long_name, **({"units": units} if units else {})}
        data[name] = (run_dims, shaped(value), meta)
    eq_name = np.where(np.asarray(arrays["eq_direction"]) != 0, basin, PENDING)
    data["equilibrium"] = (run_dims, shaped(eq_name), {"long_name": _RUN_ATTRS["equilibrium"][0]})

    summary, basin_coord, done = _summary(basin, names, grid, point_dims, confidence)
    data.update(summary)
    coords["basin"] = basin_coord
    meta = {
        "beaconpursuit_version": __version__,
        "sweep": spec.to_json(),
        "sweep_digest": spec.digest(),
        "seed": spec.seed,
        "replicates": R,
        "confidence": float(confidence),
        "labels": json.dumps(list(LABELS)),
        "complete": int(bool(done.all())),
        **_setup_attrs(spec),
    }
    for key, value in (attrs or {}).items():
        meta[str(key)] = value if isinstance(value, str | int | float) else json.dumps(value)
    return xr.Dataset(data, coords=coords, attrs=meta)


def with_orbit_names(dataset: Any, names: Any) -> Any:
    """A basins dataset with its periodic runs named by the orbits they approach.

    Parameters
    ----------
    dataset : xarray.Dataset
        From :func:`results_dataset` (dims ``replicate`` and ``basin``, one point).
    names : OrbitNames
        From :func:`~beaconpursuit.ensembles.classify.name_orbits` over the dataset's runs
        labelled ``periodic``, in replicate order (``names.index`` has one entry per such run).

    Returns
    -------
    xarray.Dataset
        The same runs with a variable ``orbit`` (the orbit's label per run, "" for none) and
        the basin summary counted again: a named periodic run counts under its orbit's label
        (``periodic orbit P1 (T = 18.25, phi = 0.80)``), after the equilibria, and a periodic
        run without an orbit under ``periodic``. The attribute ``periodic_orbits`` (JSON)
        lists each orbit: name, label, period, precession, index_shift, stable, largest
        multiplier modulus, residual, runs, state0.
    """
    outcome = dataset["outcome"].to_numpy()
    if outcome.ndim != 1:
        raise InvalidParameterError(
            f"`dataset` must hold one parameter point (dims replicate), got dims "
            f"{dataset['outcome'].dims}"
        )
    periodic = np.flatnonzero(outcome == "periodic")
    if names.index.shape != periodic.shape:
        raise InvalidParameterError(
            f"`names` must name the {periodic.size} periodic runs of `dataset`, got "
            f"{names.index.size}"
        )
    labels = np.full(outcome.shape, PENDING, dtype=object)
    labels[periodic] = np.asarray(names.labels(), dtype=object)
    eq_name = dataset["equilibrium"].to_numpy()
    basin = np.where(eq_name != PENDING, eq_name, np.where(labels != PENDING, labels, outcome))
    old = [str(b) for b in dataset["basin"].to_numpy()]
    orbit_labels = [o.label for o in names.orbits]
    keep_periodic = bool(np.any((outcome == "periodic") & (labels == PENDING)))
    new_names: list[str] = []
    for b in old:
        if b == "periodic":
            new_names += orbit_labels + (["periodic"] if keep_periodic else [])
        else:
            new_names.append(b)
    confidence = float(dataset.attrs.get("confidence", 0.95))
    summary, coord, _ = _summary(basin.astype(str)[None, :], new_names, (), (), confidence)
    ds = dataset.drop_vars([*summary, "basin"])
    for name, value in summary.items():
        ds[name] = value
    ds = ds.assign_coords(basin=coord)
    width = max([1, *map(len, orbit_labels)])
    ds["orbit"] = (
        ("replicate",),
        labels.astype(f"<U{width}"),
        {"long_name": "periodic orbit approached, e.g. periodic orbit P1 (T = 18.25, phi = 0.80)"},
    )
    ds.attrs["periodic_orbits"] = json.dumps([o.to_dict() for o in names.orbits])
    ds.attrs["periodic_unrefined"] = int(names.unrefined)
    return ds
