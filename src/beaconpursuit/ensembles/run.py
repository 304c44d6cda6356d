"""Ensembles: parameter grids x replicates -> labelled outcomes, basins of attraction.

A sweep (:class:`SweepSpec`) is a Cartesian grid, or an explicit list, of parameter points
times ``replicates`` initial conditions per point. Run (point p, replicate r) starts from the
seed :func:`run_seed` (root, p, r), a pure function of its indices, so results never depend on
how the work is split or how many workers run it. The work is cut into chunks (a rectangle of
points x replicates); each chunk runs on the batched engine
(:func:`~beaconpursuit.simulation.simulate.simulate_batch`, one member per run with its own
parameters) and is classified (:func:`~beaconpursuit.ensembles.classify.classify_batch`).

:func:`run_sweep` runs the chunks in this process (the engine uses every core) or on Dask
distributed (``scheduler="local:N"`` starts a :class:`distributed.LocalCluster` of N worker
processes on 127.0.0.1; ``"tcp://host:port"`` joins a running scheduler; a
:class:`distributed.Client` is used as it is). With an output path the results go to a Zarr
store as chunks finish (:func:`beaconpursuit.files.sweep_store.open_sweep_store`); an interrupted
sweep run again with ``resume=True`` computes only the chunks not stored yet and ends with the
same dataset, bit for bit, as an uninterrupted run.

:func:`basins` is the one-point case: which fraction of random starts settles on which
circling equilibrium, which spirals, which never settles, with Wilson score intervals.

Dask is optional (``pip install 'beaconpursuit[distributed]'``) and imported only when asked
for; so are xarray and zarr. See ``docs/ensembles.md``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from .._types import html_summary, text_summary
from ..errors import InvalidParameterError, MissingDependencyError, SweepStoreError, show_value
from ..files.store import write_dataset
from ..files.sweep_store import StoredSweep, SweepLayout, open_sweep_store, read_sweep_store
from ..params import PursuitParams
from ..system.laws import LawSetup
from .chunks import RESULT_FIELDS as RESULT_FIELDS
from .chunks import run_chunk
from .classify import ClassifyOptions, NamedOrbit, classify_batch, name_orbits, orbits_apply
from .distributed import check_scheduler as check_scheduler
from .distributed import run_on_dask
from .results import PENDING as PENDING
from .results import results_dataset, with_orbit_names
from .results import wilson_interval as wilson_interval
from .setups import setup_keywords, setup_to_table
from .spec import DEFAULT_CHUNK_SIZE as DEFAULT_CHUNK_SIZE
from .spec import SWEEP_AXES as SWEEP_AXES
from .spec import SWEEP_METHODS as SWEEP_METHODS
from .spec import SWEEP_PARAMETERS as SWEEP_PARAMETERS
from .spec import SweepSpec as SweepSpec
from .spec import run_seed as run_seed

__all__ = [
    "DEFAULT_CHUNK_SIZE",
    "PENDING",
    "RESULT_FIELDS",
    "SWEEP_AXES",
    "SWEEP_METHODS",
    "SWEEP_PARAMETERS",
    "BasinResult",
    "SweepProgress",
    "SweepRun",
    "SweepSpec",
    "basins",
    "check_scheduler",
    "read_sweep",
    "run_seed",
    "run_sweep",
    "sweep_layout",
    "sweep_to_netcdf",
    "wilson_interval",
]


@dataclasses.dataclass(frozen=True)
class SweepProgress:
    """Where a running sweep stands; passed to ``progress`` after every chunk (and at start).

    Attributes
    ----------
    chunks_done, chunks_total : int
        Chunks stored (those of earlier sessions included) and in all.
    runs_done, runs_total : int
        Runs stored and in all.
    runs_computed : int
        Runs computed in this session.
    elapsed : float
        Seconds since this session started.
    agent_steps_per_run : int
        n x fixed steps of one run (0 for "dopri5", whose steps are each run's own).
    """

    chunks_done: int
    chunks_total: int
    runs_done: int
    runs_total: int
    runs_computed: int
    elapsed: float
    agent_steps_per_run: int

    @property
    def rate(self) -> float:
        """Runs computed per second in this session (0 before the first chunk)."""
        return self.runs_computed / self.elapsed if self.elapsed > 0 else 0.0

    @property
    def agent_steps_per_s(self) -> float:
        """Agent-steps computed per second in this session."""
        return self.rate * self.agent_steps_per_run

    @property
    def fraction(self) -> float:
        """runs_done / runs_total."""
        return self.runs_done / self.runs_total

    @property
    def eta(self) -> float:
        """Seconds left at the current rate (inf before the first chunk)."""
        left = self.runs_total - self.runs_done
        return left / self.rate if self.rate > 0 else (0.0 if left == 0 else math.inf)


@dataclasses.dataclass(frozen=True, eq=False)
class SweepRun:
    """What :func:`run_sweep` returns.

    Attributes
    ----------
    dataset : xarray.Dataset
        Every run's results and the basin summary per point (see :func:`read_sweep`).
    spec : SweepSpec
    path : pathlib.Path or None
        The store (None for a sweep kept in memory).
    chunks_total, chunks_skipped : int
        Chunks in all; chunks found already stored (not computed again).
    computed : tuple of int
        Chunks computed in this session, in the order they finished.
    wall_time : float
        Seconds this session took.
    scheduler : str
        "in-process", "local:N", or the scheduler's address.
    repaired : tuple of int
        Chunks that were marked done in the store but whose data was missing or damaged (their
        checksum failed): computed again in this session (they are also in ``computed``).
    notes : tuple of str
        One line each for what opening the store did besides opening it and checking its
        chunks: metadata rebuilt, a stale lock taken over, leftovers of a killed driver removed.
    """

    dataset: Any
    spec: SweepSpec
    path: Path | None
    chunks_total: int
    chunks_skipped: int
    computed: tuple[int, ...]
    wall_time: float
    scheduler: str
    repaired: tuple[int, ...] = ()
    notes: tuple[str, ...] = ()

    def _summary(self) -> list[tuple[str, str]]:
        return [
            ("points", str(self.spec.n_points)),
            ("replicates", str(self.spec.replicates)),
            ("n", str(self.spec.base.n)),
            ("method", repr(self.spec.method)),
            ("chunks", str(self.chunks_total)),
            ("computed", str(len(self.computed))),
            ("skipped", str(self.chunks_skipped)),
            ("wall_time", f"{self.wall_time:.3g} s"),
            ("store", str(self.path) if self.path is not None else "in memory"),
        ]

    def __repr__(self) -> str:
        return text_summary("SweepRun", self._summary())

    def _repr_html_(self) -> str:
        """A small table for Jupyter: points, replicates, n, method, chunks, time, store."""
        return html_summary("SweepRun", self._summary())

    @property
    def runs_computed(self) -> int:
        """Runs computed in this session."""
        return sum(_chunk_runs(self.spec, c) for c in self.computed)

    @property
    def agent_steps_per_s(self) -> float:
        """Agent-steps computed per wall second in this session: n x (t_end - t0) / dt per run
        (0 for "dopri5", whose steps are each run's own)."""
        steps = self.runs_computed * _agent_steps_per_run(self.spec)
        return steps / self.wall_time if self.wall_time > 0 else 0.0


def _agent_steps_per_run(spec: SweepSpec) -> int:
    return spec.base.n * spec.n_steps if spec.method == "rk4" else 0


def _chunk_runs(spec: SweepSpec, chunk: int) -> int:
    ps, rs = spec.chunk_region(chunk)
    return (ps.stop - ps.start) * (rs.stop - rs.start)


def _as_spec(spec: Any) -> SweepSpec:
    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, Mapping):
        return SweepSpec.from_dict(spec)
    raise InvalidParameterError(
        f"`spec` must be a SweepSpec or a mapping in the sweep layout (load_sweep), got "
        f"{show_value(spec)}"
    )


def sweep_layout(spec: SweepSpec) -> SweepLayout:
    """The store layout of a sweep: fields, (points, replicates), chunks, digest, coordinates."""
    coords = {
        name: np.array([spec.point_values(p)[name] for p in range(spec.n_points)])
        for name in spec.names
    }
    return SweepLayout(
        spec=spec.to_dict(),
        digest=spec.digest(),
        shape=(spec.n_points, spec.replicates),
        chunks=spec.chunk_shape,
        fields=RESULT_FIELDS,
        coords=coords,
        attrs={"sweep_name": spec.name},
    )


# -- Dask ----------------------------------------------------------------------------------


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise MissingDependencyError(
            "running a sweep on Dask needs the optional dependency `distributed`, which is not "
            "installed; install it with: pip install 'beaconpursuit[distributed]'"
        ) from None
    return distributed


# -- running a sweep ---------------------------------------------------------------------------


def run_sweep(
    spec: SweepSpec | Mapping[str, Any],
    out: str | PathLike[str] | None = None,
    *,
    scheduler: Any = None,
    resume: bool = False,
    progress: Callable[[SweepProgress], None] | None = None,
    confidence: float = 0.95,
) -> SweepRun:
    """Run a sweep: every chunk not stored yet, then the labelled dataset.

    Parameters
    ----------
    spec : SweepSpec or Mapping
        The sweep, or its canonical form (what ``load_sweep`` reads from a TOML file).
    out : path-like or None
        The Zarr store the results go to, chunk by chunk; None keeps them in memory only.
    scheduler : None, str or distributed.Client
        None: in this process. ``"local:N"``: a LocalCluster of N worker processes on
        127.0.0.1, closed at the end. ``"tcp://host:port"``: a running Dask scheduler (e.g. one
        started by dask-jobqueue on a cluster). A Client: used as it is, left open.
    resume : bool
        Continue the store at ``out``: chunks stored and matching their checksum are not
        computed again; chunks whose data is missing or damaged are, and metadata the sweep
        contradicts is rebuilt (see ``SweepRun.repaired`` and ``notes``). Without it an
        existing store is refused. A missing store is created either way.
    progress : callable or None
        Called with a :class:`SweepProgress` at start and after every chunk is stored.
    confidence : float
        Of the Wilson intervals of the basin fractions.

    Returns
    -------
    SweepRun

    Raises
    ------
    InvalidParameterError
        For a bad spec, scheduler or option; or when a worker runs another version.
    SweepStoreError
        When ``out`` holds another sweep, is not a store, is being written by another driver
        (it holds the store's lock), or (without ``resume``) already holds this one. The store
        is left untouched. The lock is taken for the whole call and released at its end,
        whether it returns or raises (Ctrl-C included).
    MissingDependencyError
        When zarr (for ``out``) or distributed (for a scheduler) is not installed.
    DistributedError
        When Dask loses the scheduler, or the workers running a chunk die on each of its tries
        (3 on ``local:N``). The chunks stored before are kept: ``resume=True`` continues.

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    >>> spec = SweepSpec(p, axes=[("lam", [0.4, 0.6])], replicates=2, t_span=(0.0, 20.0),
    ...                  dt=0.05, initial={"kind": "random", "radius": 2.0})
    >>> run = run_sweep(spec)
    >>> run.dataset["outcome"].dims, int(run.dataset["runs"].sum())
    (('lam', 'replicate'), 4)
    """
    spec = _as_spec(spec)
    where = check_scheduler(scheduler)
    if not isinstance(resume, bool):
        raise InvalidParameterError(f"`resume` must be True or False, got {show_value(resume)}")
    if progress is not None and not callable(progress):
        raise InvalidParameterError(
            f"`progress` must be callable or None, got {show_value(progress)}"
        )
    start = time.perf_counter()
    if out is not None:
        # The store's lock is held until the sweep ends, however it ends.
        with open_sweep_store(out, sweep_layout(spec), resume=resume) as store:
            return _run(spec, store, scheduler, where, progress, confidence, start)
    return _run(spec, None, scheduler, where, progress, confidence, start)


def _run(
    spec: SweepSpec,
    store: Any,
    scheduler: Any,
    where: str | None,
    progress: Callable[[SweepProgress], None] | None,
    confidence: float,
    start: float,
) -> SweepRun:
    """The body of :func:`run_sweep`: the pending chunks into ``store`` (or memory)."""
    layout = store.layout if store is not None else sweep_layout(spec)
    if store is not None:
        done = store.done()
        memory: dict[str, np.ndarray] | None = None
    else:
        done = np.zeros(layout.n_chunks, dtype=bool)
        memory = {
            name: np.full(layout.shape, fill, dtype=dtype)
            for name, (dtype, fill) in RESULT_FIELDS.items()
        }
    pending = [int(c) for c in np.flatnonzero(~done)]
    skipped = layout.n_chunks - len(pending)
    state = {
        "chunks": skipped,
        "runs": sum(_chunk_runs(spec, c) for c in np.flatnonzero(done)),
        "computed": 0,
    }
    finished: list[int] = []
    per_run = _agent_steps_per_run(spec)

    def report() -> None:
        if progress is not None:
            progress(
                SweepProgress(
                    state["chunks"],
                    layout.n_chunks,
                    state["runs"],
                    spec.n_runs,
                    state["computed"],
                    time.perf_counter() - start,
                    per_run,
                )
            )

    def sink(result: dict[str, Any]) -> None:
        if result["version"] != __version__:
            raise InvalidParameterError(
                f"`scheduler`: a worker runs beaconpursuit {result['version']}, this process "
                f"{__version__}; install the same version everywhere"
            )
        chunk = int(result["chunk"])
        if store is not None:
            store.write_chunk(chunk, result["arrays"])
        else:
            ps, rs = layout.region(chunk)
            for name, value in result["arrays"].items():
                memory[name][ps, rs] = value
        finished.append(chunk)
        state["chunks"] += 1
        state["runs"] += int(result["runs"])
        state["computed"] += int(result["runs"])
        report()

    report()
    description = "in-process"
    if pending:
        if where is None and scheduler is None:  # in this process, chunk after chunk
            payload = spec.to_json()
            for chunk in pending:
                sink(run_chunk(payload, chunk))
        else:
            description = run_on_dask(_distributed(), scheduler, spec, pending, sink)
    if store is not None:
        dataset = _stored_dataset(spec, store.read(), confidence)
    else:
        dataset = results_dataset(spec, memory, confidence=confidence)
    return SweepRun(
        dataset=dataset,
        spec=spec,
        path=None if store is None else store.path,
        chunks_total=layout.n_chunks,
        chunks_skipped=skipped,
        computed=tuple(finished),
        wall_time=time.perf_counter() - start,
        scheduler=description,
        repaired=() if store is None else store.repaired,
        notes=() if store is None else store.notes,
    )


def _stored_dataset(spec: SweepSpec, stored: StoredSweep, confidence: float) -> Any:
    """The dataset of a store's verified chunks; damaged ones are named in ``damaged_chunks``."""
    attrs = {"damaged_chunks": list(stored.damaged)} if stored.damaged else None
    return results_dataset(spec, stored.arrays, confidence=confidence, attrs=attrs)


def read_sweep(path: str | PathLike[str], *, confidence: float = 0.95) -> Any:
    """The dataset of a sweep store, finished or not (runs not computed yet are ``PENDING``).

    Every chunk is checked against its checksum first: only chunks whose stored data matches
    count as computed. A chunk marked done whose data is missing or damaged reads as not
    computed (``PENDING``, fill values), never as results; ``complete`` is then 0 and the
    attribute ``damaged_chunks`` (JSON list) names them. ``run_sweep(..., resume=True)``
    computes them again.

    Returns
    -------
    xarray.Dataset
        Per run (the grid's parameters..., replicate): ``outcome``, ``equilibrium``, ``status``,
        ``eq_direction``, ``eq_m``, ``eq_sigma``, ``eq_distance``, ``final_radius``,
        ``settle_time``, ``min_distance`` and the rest of :data:`RESULT_FIELDS`; per point and
        basin: ``basin_count``, ``basin_fraction``, ``basin_ci_low``, ``basin_ci_high``; per
        point: ``runs``. Attributes: the version, the sweep's canonical form (JSON), its digest,
        the root seed, ``complete`` (1 when every chunk is stored and matches its checksum) and,
        for a damaged store, ``damaged_chunks``.

    Raises
    ------
    SweepStoreError
        If there is no sweep store at ``path``, or its metadata is damaged beyond reading (the
        stored sweep does not match its own digest): resume it to repair it.
    """
    stored = read_sweep_store(path)
    try:
        spec = SweepSpec.from_dict(stored.spec)
        same = spec.digest() == stored.digest
    except (InvalidParameterError, TypeError, KeyError):
        same = False
    if not same:
        raise SweepStoreError(
            f"`out` = {str(path)!r} is a sweep store whose metadata is damaged (its sweep does "
            "not match its digest); resume the sweep (--resume) to repair it"
        )
    return _stored_dataset(spec, stored, confidence)


def sweep_to_netcdf(source: Any, path: str | PathLike[str]) -> Path:
    """Export a sweep's dataset (or the store at ``source``) to a NetCDF4 file; returns the path."""
    dataset = source if hasattr(source, "data_vars") else read_sweep(source)
    return write_dataset(dataset, path)


# -- basins of attraction of one parameter point ----------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class BasinResult:
    """Basin fractions of one parameter point (from :func:`basins`).

    Attributes
    ----------
    labels : tuple of str
        Basins: circling equilibria by name ("ccw sigma=(+,+,+) m=1"), then the other outcomes
        ("spiral_out", "periodic", "collision", "not_settled", ...).
    counts : ndarray of int, shape (K,)
    fractions, ci_low, ci_high : ndarray, shape (K,)
        Fraction of the runs per basin and its Wilson score interval at ``confidence``.
    radius : ndarray, shape (K,)
        Mean final radius (mean rho_ib of the last frame) of each basin's runs.
    settle_time : ndarray, shape (K,)
        Median settle time of each basin's runs (NaN for those that do not settle).
    replicates, seed : int
    confidence : float
    params : PursuitParams
    dataset : xarray.Dataset
        Every run (dims replicate; basin for the summary).
    setup : LawSetup or None
        The law, pursuit graph and beacons of the runs (None: the paper's system).
    orbits : tuple of NamedOrbit
        With ``basins(..., orbits=True)``: the periodic orbits that the periodic runs
        approach, P1 first (their labels are among ``labels``); else empty.
    """

    labels: tuple[str, ...]
    counts: np.ndarray
    fractions: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    radius: np.ndarray
    settle_time: np.ndarray
    replicates: int
    seed: int
    confidence: float
    params: PursuitParams
    dataset: Any
    setup: LawSetup | None = None
    orbits: tuple[NamedOrbit, ...] = ()

    def _summary(self) -> list[tuple[str, str]]:
        rows = [("runs", str(self.replicates)), ("n", str(self.params.n)),
                ("seed", str(self.seed))]  # fmt: skip
        pct = 100 * self.confidence
        for k, label in enumerate(self.labels):
            rows.append((
                label,
                f"{self.fractions[k]:.3f} ({self.counts[k]} runs; {pct:g} % CI "
                f"{self.ci_low[k]:.3f}-{self.ci_high[k]:.3f})",
            ))  # fmt: skip
        return rows

    def _repr_html_(self) -> str:
        """A small table for Jupyter: runs, n, seed, and each basin's fraction, count and
        Wilson interval."""
        return html_summary("BasinResult", self._summary())

    def fraction(self, label: str) -> float:
        """The fraction of one basin (0 if no run reached it)."""
        return float(self.fractions[self.labels.index(label)]) if label in self.labels else 0.0

    @property
    def settled(self) -> float:
        """Fraction of the runs that settle on some circling equilibrium."""
        outcome = self.dataset["outcome"].to_numpy()
        return float(np.mean(outcome == "circling"))

    @property
    def never_settled(self) -> float:
        """Fraction that neither settles nor collides (spirals, periodic, not settled)."""
        outcome = self.dataset["outcome"].to_numpy()
        return float(
            np.mean(np.isin(outcome, ["spiral_out", "spiral_in", "periodic", "not_settled"]))
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: one entry per basin, and the totals."""

        def num(v: float) -> float | None:
            return float(v) if math.isfinite(v) else None

        return {
            "replicates": self.replicates,
            "seed": self.seed,
            "confidence": self.confidence,
            "params": self.params.to_dict(),
            **({"law": setup_to_table(self.setup)} if self.setup is not None else {}),
            **({"orbits": [o.to_dict() for o in self.orbits]} if self.orbits else {}),
            "settled": self.settled,
            "never_settled": self.never_settled,
            "basins": [
                {
                    "basin": label,
                    "count": int(c),
                    "fraction": float(f),
                    "ci_low": float(lo),
                    "ci_high": float(hi),
                    "radius": num(r),
                    "settle_time": num(t),
                }
                for label, c, f, lo, hi, r, t in zip(
                    self.labels,
                    self.counts,
                    self.fractions,
                    self.ci_low,
                    self.ci_high,
                    self.radius,
                    self.settle_time,
                    strict=True,
                )
            ],
        }

    def __repr__(self) -> str:
        rows = ", ".join(f"{b}: {f:.3f}" for b, f in zip(self.labels, self.fractions, strict=True))
        return f"BasinResult(replicates={self.replicates}, {rows})"


def _from_scenario(obj: Any) -> dict[str, Any]:
    """Settings of a scenario-like object (files.scenario.Scenario): params, time, start."""
    initial = obj.initial
    kind = initial.kind
    args = {k: v for k, v in dict(initial.arguments).items() if k not in ("beacon", "state")}
    if kind == "explicit" or (kind == "ring" and not args.get("jitter")):
        raise InvalidParameterError(
            f"`params_or_scenario`: the scenario's initial condition (kind {show_value(kind)}) "
            f"is the same "
            "for every replicate; basins need a random one (kind 'random', or 'ring' with jitter)"
        )
    integ = dict(obj.integrator)
    method = integ.get("method", "rk4")
    if method not in SWEEP_METHODS:
        raise InvalidParameterError(
            f"`params_or_scenario`: the scenario's integrator.method {show_value(method)} is not "
            f"one of the "
            f"batched engine's {list(SWEEP_METHODS)}, which basins run on"
        )
    tolerances = {k: integ[k] for k in ("rtol", "atol") if k in integ and method != "rk4"}
    return {
        "params": obj.params,
        "t_span": tuple(obj.t_span),
        "method": method,
        **tolerances,
        "dt": integ.get("dt", 0.01),
        "collision_distance": integ.get("collision_distance", 1e-3),
        "collision_pairs": integ.get("collision_pairs", "pursuit"),
        "initial": {"kind": kind, **args},
        "seed": obj.initial.seed,
        "name": getattr(obj, "name", "basins"),
        "setup": getattr(obj, "setup", None),
    }


def basins(
    params_or_scenario: Any,
    replicates: int = 1000,
    *,
    seed: int | None = None,
    t_end: float | None = None,
    dt: float | None = None,
    save_every: int | None = None,
    initial: Mapping[str, Any] | None = None,
    classify: ClassifyOptions | None = None,
    chunk_size: int | None = None,
    scheduler: Any = None,
    out: str | PathLike[str] | None = None,
    resume: bool = False,
    progress: Callable[[SweepProgress], None] | None = None,
    confidence: float = 0.95,
    setup: LawSetup | None = None,
    orbits: bool = False,
) -> BasinResult:
    """Basins of attraction of one parameter point: the fraction of random starts per outcome.

    Parameters
    ----------
    params_or_scenario : PursuitParams or Scenario
        The point. A scenario also gives the time span, dt, collision guard, the method ("rk4"
        or "dopri5" with its tolerances), the initial condition's recipe (kind "random" or a
        jittered "ring", with its radius ...) and the seed.
    replicates : int
        Random starts, >= 1.
    seed : int or None
        Root seed; None: the scenario's seed, else fresh entropy (recorded in the result).
    t_end, dt, save_every : optional
        Override the time span end (default 200 for bare parameters), the RK4 step or the
        dopri5 output step (0.01) and the frames kept for classification (default: about 400
        per run).
    initial : Mapping or None
        Initial-condition recipe, e.g. ``{"kind": "random", "radius": 3.0}`` (default: the
        scenario's, or ``random_state``'s defaults).
    classify : ClassifyOptions or None
    chunk_size, scheduler, out, resume, progress, confidence
        As in :func:`run_sweep`.
    setup : LawSetup or None
        The law, pursuit graph and beacons (None: the scenario's ``[law]``, else the paper's
        system). Random starts are centred on the beacon at t0 (several beacons: the mean of
        the agents' beacons). A circling run is named by an equilibrium only where the
        paper's closed forms hold (:mod:`~beaconpursuit.ensembles.classify`).
    orbits : bool
        Name every ``periodic`` run by the relative periodic orbit it approaches
        (:func:`~beaconpursuit.ensembles.classify.name_orbits`): the periodic runs are run
        again (the same starts, the same frames) and their orbits refined; a named run's
        basin is e.g. ``periodic orbit P1 (T = 18.25, phi = 0.80)``, P1 the orbit most runs
        approach. Only for the paper's system with lambda in (0, 1)
        (:func:`~beaconpursuit.ensembles.classify.orbits_apply`); elsewhere the runs stay
        ``periodic``.

    Returns
    -------
    BasinResult

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    >>> res = basins(p, 4, seed=1, t_end=40.0, dt=0.05, initial={"kind": "random", "radius": 2.0})
    >>> int(res.counts.sum()), len(res.labels) >= 1
    (4, True)
    """
    if isinstance(params_or_scenario, PursuitParams):
        base: dict[str, Any] = {
            "params": params_or_scenario,
            "t_span": (0.0, 200.0),
            "initial": {"kind": "random"},
            "seed": None,
            "name": "basins",
        }
    elif all(hasattr(params_or_scenario, k) for k in ("params", "t_span", "integrator", "initial")):
        base = _from_scenario(params_or_scenario)
    else:
        raise InvalidParameterError(
            "`params_or_scenario` must be a PursuitParams or a Scenario, got "
            f"{show_value(params_or_scenario)}"
        )
    if seed is None:
        seed = base["seed"]
    if seed is None:
        seed = int(np.random.default_rng().integers(2**63 - 1))
    t0 = base["t_span"][0]
    spec = SweepSpec(
        base["params"],
        replicates=replicates,
        seed=seed,
        initial=dict(initial) if initial is not None else base["initial"],
        t_span=(t0, t_end) if t_end is not None else base["t_span"],
        dt=dt if dt is not None else base.get("dt", 0.01),
        save_every=save_every,
        collision_distance=base.get("collision_distance", 1e-3),
        collision_pairs=base.get("collision_pairs", "pursuit"),
        method=base.get("method", "rk4"),
        rtol=base.get("rtol"),
        atol=base.get("atol"),
        classify=classify if classify is not None else ClassifyOptions(),
        chunk_size=chunk_size,
        name=base["name"],
        setup=setup if setup is not None else base.get("setup"),
    )
    run = run_sweep(
        spec, out, scheduler=scheduler, resume=resume, progress=progress, confidence=confidence
    )
    ds = run.dataset
    named: tuple[NamedOrbit, ...] = ()
    basin = np.where(ds["equilibrium"].to_numpy() != PENDING, ds["equilibrium"].to_numpy(),
                     ds["outcome"].to_numpy())  # fmt: skip
    if orbits and orbits_apply(spec.base, spec.setup):
        found = _basin_orbits(spec, ds)
        if found is not None:
            ds = with_orbit_names(ds, found)
            named = found.orbits
            basin = np.where(ds["orbit"].to_numpy() != PENDING, ds["orbit"].to_numpy(), basin)
    labels = tuple(str(v) for v in ds["basin"].coords["basin"].to_numpy())
    radius = ds["final_radius"].to_numpy()
    settle = ds["settle_time"].to_numpy()
    radii, settles = [], []
    for label in labels:
        sel = basin == label
        radii.append(float(np.mean(radius[sel])) if sel.any() else math.nan)
        ok = sel & np.isfinite(settle)
        settles.append(float(np.median(settle[ok])) if ok.any() else math.nan)
    return BasinResult(
        labels=labels,
        counts=ds["basin_count"].to_numpy(),
        fractions=ds["basin_fraction"].to_numpy(),
        ci_low=ds["basin_ci_low"].to_numpy(),
        ci_high=ds["basin_ci_high"].to_numpy(),
        radius=np.array(radii),
        settle_time=np.array(settles),
        replicates=spec.replicates,
        seed=spec.seed,
        confidence=float(confidence),
        params=spec.base,
        dataset=ds,
        setup=spec.setup,
        orbits=named,
    )


def _basin_orbits(spec: SweepSpec, ds: Any) -> Any:
    """The orbits of the periodic runs of a one-point sweep (None without one): the runs
    again from their stored seeds, as their chunk ran them, classified and named."""
    from ..simulation.simulate import simulate_batch

    reps = np.flatnonzero(ds["outcome"].to_numpy() == "periodic")
    if reps.size == 0:
        return None
    seeds = ds["seed"].to_numpy()
    point = spec.batch_params(range(1))
    params = point[np.zeros(reps.size, dtype=np.int64)]
    starts = np.stack([
        spec.initial_state(0, int(r), spec.base, seed=int(seeds[r]), setup=spec.setup)
        for r in reps
    ])  # fmt: skip
    batch = simulate_batch(
        params, starts, spec.t_span, dt=spec.dt, save_every=spec.save_every,
        collision_distance=spec.collision_distance, collision_pairs=spec.collision_pairs,
        **spec.solver_options, **setup_keywords(spec.setup),
    )  # fmt: skip
    outcome = classify_batch(batch, spec.classify, setup=spec.setup)
    # one entry per stored periodic run (a run that the second classification did not call
    # periodic, which a deterministic engine never gives, would stay unnamed)
    return name_orbits(batch, outcome, setup=spec.setup)
