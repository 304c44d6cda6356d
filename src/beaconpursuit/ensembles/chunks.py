"""The unit of work of a sweep: one chunk of runs, simulated on the batched engine (RK4 or
Dormand-Prince 5(4)), classified.

Private: :func:`run_chunk` is what a Dask worker (or the local loop) executes. It lives in an
importable module and takes only plain data (the sweep's canonical JSON and a chunk index), so a
worker process rebuilds everything from its arguments and the result depends on nothing else:
not on the worker, not on how many there are, not on the order chunks run in.
"""

from __future__ import annotations

import dataclasses
import json
import types
from collections.abc import Mapping
from typing import Any

import numpy as np

from .. import __version__
from ..simulation.simulate import simulate_batch
from .classify import BatchOutcome, classify_batch
from .setups import setup_keywords, setup_to_table
from .spec import SweepSpec, run_seed

__all__ = ["RESULT_FIELDS", "STATUS_CODES", "run_chunk", "sigma_bits"]

RESULT_FIELDS: Mapping[str, tuple[str, Any]] = types.MappingProxyType(
    {
        # name: (dtype, fill value of a run not computed yet)
        "outcome": ("int8", -1),
        "status": ("int8", -1),
        "eq_direction": ("int8", 0),
        "eq_m": ("int32", -1),
        "eq_sigma": ("int64", -1),
        "eq_distance": ("float64", np.nan),
        "final_radius": ("float64", np.nan),
        "shape_spread": ("float64", np.nan),
        "rho_b_spread": ("float64", np.nan),
        "settle_time": ("float64", np.nan),
        "growth": ("float64", np.nan),
        "monotonicity": ("float64", np.nan),
        "pure_shape_spread": ("float64", np.nan),
        "manifold_k": ("int8", -1),
        "manifold_distance": ("float64", np.nan),
        "period": ("float64", np.nan),
        "periodicity": ("float64", np.nan),
        "collision_time": ("float64", np.nan),
        "collision_i": ("int32", -1),
        "collision_j": ("int32", -1),
        "min_distance": ("float64", np.nan),
        "closest_approach": ("float64", np.nan),
        "stop_time": ("float64", np.nan),
        "seed": ("int64", -1),
    }
)
"""Per-run results of a sweep, each an array over (point, replicate); see docs/ensembles.md."""

STATUS_CODES: tuple[str, ...] = ("success", "collision", "failed", "step_too_large")
"""Integrator statuses; the index is the stored code (the names and codes of ``STATUS_NAMES``)."""

_MAX_SIGMA_AGENTS = 62  # sigma is stored as the bits of an int64: bit i set for sigma_i = +1


def sigma_bits(sigma: tuple[int, ...]) -> int:
    """sigma as an integer, bit i set where sigma_i = +1 (-2 if n > 62: not stored).

    Examples
    --------
    >>> sigma_bits((1, -1, 1))
    5
    """
    if len(sigma) > _MAX_SIGMA_AGENTS:
        return -2
    return sum(1 << i for i, s in enumerate(sigma) if s > 0)


def run_chunk(spec_json: str, chunk: int, threads: int | None = None) -> dict[str, Any]:
    """Simulate and classify the runs of one chunk of a sweep.

    Parameters
    ----------
    spec_json : str
        The sweep's canonical form (:meth:`SweepSpec.to_json`).
    chunk : int
        Chunk index (:meth:`SweepSpec.chunk_region`).
    threads : int or None
        Threads for the compiled engine in this call (None: numba's default, every core).

    Returns
    -------
    dict
        ``chunk``, ``version`` (of beaconpursuit where it ran), ``runs`` and ``arrays``: one
        array of shape (points, replicates) of the chunk per entry of :data:`RESULT_FIELDS`.
    """
    spec = SweepSpec.from_dict(json.loads(spec_json))
    ps, rs = spec.chunk_region(chunk)
    points, reps = range(ps.start, ps.stop), range(rs.start, rs.stop)
    shape = (len(points), len(reps))
    at_points = spec.batch_params(points)
    params = at_points[np.repeat(np.arange(len(points)), len(reps))]  # point-major, as the runs
    # Points with different setups (a beacon_speed axis) run in separate batches, one setup
    # each: the engine sees one setup per call. Without a setup there is one group.
    groups: dict[str, list[int]] = {}
    members: list[tuple[Any, Any]] = []
    for k, p in enumerate(points):
        if spec.setup is None:
            members.append((at_points[k], None))
            groups.setdefault("", []).append(k)
            continue
        point, setup = spec.point_member(p)
        members.append((point, setup))
        key = json.dumps(setup_to_table(setup), sort_keys=True) + repr(point.beacon.tolist())
        groups.setdefault(key, []).append(k)
    starts, seeds = [], []
    for k, p in enumerate(points):
        point, setup = members[k]
        for r in reps:
            seed = run_seed(spec.seed, p, r)
            starts.append(spec.initial_state(p, r, point, seed=seed, setup=setup))
            seeds.append(seed)
    if threads is not None:
        import numba

        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    starts_all = np.stack(starts)
    R = len(reps)
    parts = []
    for ks in groups.values():
        runs = (np.asarray(ks)[:, None] * R + np.arange(R)).reshape(-1)
        point, setup = members[ks[0]]
        group = params[runs] if len(groups) > 1 else params
        if setup is None and spec.setup is not None:
            group = group.replace(beacon=point.beacon)
        batch = simulate_batch(
            group,
            starts_all[runs] if len(groups) > 1 else starts_all,
            spec.t_span,
            dt=spec.dt,
            save_every=spec.save_every,
            collision_distance=spec.collision_distance,
            collision_pairs=spec.collision_pairs,
            **spec.solver_options,
            **setup_keywords(setup),
        )
        parts.append((runs, batch, classify_batch(batch, spec.classify, setup=setup)))
    if len(parts) == 1:
        _, batch, out = parts[0]
        stop_time = batch.stop_time
    else:
        out = _merge([(runs, o) for runs, _, o in parts], len(params))
        stop_time = np.empty(len(params))
        for runs, batch, _ in parts:
            stop_time[runs] = batch.stop_time
    B = len(params)
    eq_direction = np.zeros(B, np.int8)
    eq_m = np.full(B, -1, np.int32)
    eq_sigma = np.full(B, -1, np.int64)
    for b, eq in enumerate(out.equilibria):
        if eq is not None:
            eq_direction[b], eq_m[b], eq_sigma[b] = eq.direction, eq.m, sigma_bits(eq.sigma)
    status = np.array([STATUS_CODES.index(s) for s in out.status.tolist()], np.int8)
    values = {
        "outcome": out.code,
        "status": status,
        "eq_direction": eq_direction,
        "eq_m": eq_m,
        "eq_sigma": eq_sigma,
        "collision_i": out.collision_agents[:, 0],
        "collision_j": out.collision_agents[:, 1],
        "stop_time": stop_time,
        "seed": np.array(seeds, np.int64),
    }
    arrays = {}
    for name, (dtype, _) in RESULT_FIELDS.items():
        value = values[name] if name in values else getattr(out, name)
        arrays[name] = np.ascontiguousarray(np.asarray(value).astype(dtype).reshape(shape))
    return {"chunk": int(chunk), "version": __version__, "runs": B, "arrays": arrays}


def _merge(parts: list[tuple[np.ndarray, BatchOutcome]], size: int) -> BatchOutcome:
    """One BatchOutcome of ``size`` runs from the outcomes of groups of them (their run
    indices and outcomes)."""
    first = parts[0][1]
    values: dict[str, Any] = {}
    for f in dataclasses.fields(BatchOutcome):
        if f.name in ("options", "equilibria"):
            continue
        proto = np.asarray(getattr(first, f.name))
        values[f.name] = np.empty((size, *proto.shape[1:]), dtype=proto.dtype)
        if proto.dtype.kind == "U":
            values[f.name] = np.empty(size, dtype=f"<U{max(len(s) for s in STATUS_CODES)}")
    equilibria: list[Any] = [None] * size
    for runs, o in parts:
        for name in values:
            values[name][runs] = getattr(o, name)
        for j, eq in zip(runs.tolist(), o.equilibria, strict=True):
            equilibria[j] = eq
    return BatchOutcome(equilibria=tuple(equilibria), options=first.options, **values)
