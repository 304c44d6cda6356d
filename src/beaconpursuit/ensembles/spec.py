"""What a sweep is: parameter points x replicates, run settings, seeds and the chunk layout.

Private: the public names are listed in :mod:`beaconpursuit.ensembles`.

A :class:`SweepSpec` is pure data, validated at construction; :meth:`SweepSpec.to_dict` gives
its canonical form (every default filled in, every angle a number) and :meth:`SweepSpec.digest`
the SHA-256 of the part that decides the results, which a store keeps to refuse a changed
sweep. The layout of the TOML file is in ``docs/ensembles.md``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
import math
import numbers
import types
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import BeaconPursuitError, InvalidParameterError, show_value
from ..params import PursuitParams, PursuitParamsBatch
from ..simulation.initial import INITIAL_KINDS, initial_from_spec
from ..simulation.integrate import COLLISION_PAIRS, RTOL_MIN
from ..simulation.simulate import simulate_batch
from ..system.laws import LawSetup
from .classify import ClassifyOptions
from .setups import (
    SETUP_AXES,
    check_beacon_speed,
    member_setup,
    setup_from_table,
    setup_to_table,
    start_beacon,
    with_beacon_speed,
)

__all__ = [
    "DEFAULT_CHUNK_SIZE",
    "DEFAULT_FRAMES",
    "SWEEP_AXES",
    "SWEEP_METHODS",
    "SWEEP_PARAMETERS",
    "SweepSpec",
    "run_seed",
]

SWEEP_PARAMETERS: Mapping[str, tuple[str, ...]] = types.MappingProxyType(
    {
        "lam": ("lam",),
        "mu": ("mu", "mu_b"),
        "mu_b": ("mu_b",),
        "alpha": ("alpha",),
        "alpha0": ("alpha_b",),
        "speed": ("speed",),
    }
)
"""Parameters a sweep may vary -> the :class:`PursuitParams` fields each sets (for every agent).

``mu`` is the common gain of A2 and sets ``mu_b`` too, unless ``mu_b`` is also varied;
``alpha0`` is the common beacon offset of A3; ``alpha`` the common neighbour offset of A4.
"""

SWEEP_AXES: tuple[str, ...] = (*SWEEP_PARAMETERS, *SETUP_AXES)
"""Every axis a sweep may vary: the parameters of :data:`SWEEP_PARAMETERS`, then those of the
law setup (``beacon_speed``: the linear speed of every moving beacon)."""

DEFAULT_CHUNK_SIZE = 500
"""Runs per chunk when the sweep does not say (fewer when a chunk's frames would not fit)."""
DEFAULT_FRAMES = 400
"""Saved frames per run when the sweep gives no ``save_every``: enough for the tail window."""
_CHUNK_BYTES = 256 * 2**20  # the frames of one chunk, (S, B, n, 3) float64, stay below this

_PARAM_ARRAYS = ("mu", "mu_b", "alpha", "alpha_b", "speed", "beacon")
# Kinds of initial condition that take a seed.
_SEEDED_KINDS = frozenset(
    k for k, fn in INITIAL_KINDS.items() if "seed" in inspect.signature(fn).parameters
)
# Keys of the canonical form that do not change the results (left out of the digest).
_LABEL_KEYS = ("name", "description")


def run_seed(root: int, point: int, replicate: int) -> int:
    """The seed of one run: a pure function of (root seed, point index, replicate index).

    ``SeedSequence(root, spawn_key=(point, replicate))`` is the run's own stream (the child
    that ``SeedSequence(root).spawn`` would give at that position of a 2-D spawn tree); its
    first 63 bits are an integer seed, so ``initial_from_spec(kind, n, seed=...)`` (or a
    scenario's ``[initial] seed``) rebuilds the run's start exactly. No run's seed depends on
    how the work is split.

    Examples
    --------
    >>> run_seed(7, 0, 0) == run_seed(7, 0, 0) != run_seed(7, 0, 1)
    True
    """
    ss = np.random.SeedSequence(int(root), spawn_key=(int(point), int(replicate)))
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


def _bad(key: str, rule: str, value: Any) -> InvalidParameterError:
    return InvalidParameterError(f"`{key}` {rule}, got {show_value(value)}")


def _int(key: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise _bad(key, f"must be an integer >= {minimum}", value)
    return int(value)


def _real(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise _bad(key, "must be a real number", value)
    v = float(value)
    if not math.isfinite(v):
        raise _bad(key, "must be finite", value)
    return v


def _check_axes(axes: Any) -> tuple[tuple[str, tuple[float, ...]], ...]:
    out = []
    seen: set[str] = set()
    for item in axes:
        name, values = item
        if name not in SWEEP_AXES:
            raise InvalidParameterError(
                f"`grid.{name}`: unknown parameter; a sweep varies {', '.join(SWEEP_AXES)}"
            )
        if name in seen:
            raise _bad(f"grid.{name}", "is given twice", name)
        seen.add(name)
        vals = tuple(_real(f"grid.{name}[{i}]", v) for i, v in enumerate(values))
        if not vals:
            raise _bad(f"grid.{name}", "must hold at least one value (an empty range)", [])
        out.append((str(name), vals))
    return tuple(out)


def _check_points(names: Any, values: Any) -> tuple[tuple[str, ...], tuple[tuple[float, ...], ...]]:
    names = tuple(str(v) for v in names)
    for name in names:
        if name not in SWEEP_AXES:
            raise InvalidParameterError(
                f"`points.{name}`: unknown parameter; a sweep varies {', '.join(SWEEP_AXES)}"
            )
    if len(set(names)) != len(names):
        raise _bad("points", "must name each parameter once", list(names))
    rows = []
    for i, row in enumerate(values):
        row = tuple(row)
        if len(row) != len(names):
            raise _bad(f"points[{i}]", f"must set {list(names)}", row)
        rows.append(tuple(_real(f"points[{i}].{k}", v) for k, v in zip(names, row, strict=True)))
    if not rows:
        raise _bad("points", "must list at least one point (an empty list)", [])
    return names, tuple(rows)


_INTEGRATOR_KEYS = ("dt", "save_every", "collision_distance", "collision_pairs")
# Of "dopri5" only, in the canonical form: an RK4 sweep's form (and digest) is as it was before
# sweeps could run "dopri5", so that stores written then still resume.
_ADAPTIVE_KEYS = ("method", "rtol", "atol")
SWEEP_METHODS = ("rk4", "dopri5")
"""The batched engine's methods that a sweep may run
(:func:`~beaconpursuit.simulation.simulate.simulate_batch`)."""
_ADAPTIVE_DEFAULTS = {  # simulate_batch's
    k: inspect.signature(simulate_batch).parameters[k].default for k in ("rtol", "atol")
}


@dataclasses.dataclass(frozen=True, eq=False)
class SweepSpec:
    """A sweep: parameter points (a Cartesian grid or an explicit list) x replicates.

    Parameters
    ----------
    base : PursuitParams
        The parameters every point starts from.
    axes : sequence of (str, sequence of float)
        The Cartesian grid: (parameter, values) per axis, the first axis varying slowest.
        Parameters are :data:`SWEEP_AXES`: the keys of :data:`SWEEP_PARAMETERS` and
        ``beacon_speed`` (the linear speed of every moving beacon of ``setup``,
        :func:`~beaconpursuit.ensembles.setups.with_beacon_speed`). Empty: one point, ``base``.
    points : (names, rows) or None
        An explicit list instead of a grid: ``names`` (parameters) and one row of values per
        point. Give ``axes`` or ``points``, not both.
    replicates : int
        Initial conditions per point, >= 1.
    seed : int
        Root of the seeds (:func:`run_seed`), >= 0.
    initial : Mapping
        ``kind`` (a key of :data:`~beaconpursuit.simulation.initial.INITIAL_KINDS`) and that
        kind's keyword arguments except ``n``, ``beacon`` and ``seed`` (which the sweep sets).
    t_span : (float, float)
        (t0, t_end).
    method : {"rk4", "dopri5"}
        Fixed-step RK4 (``dt`` the step), or Dormand-Prince 5(4) with each run's own step
        control (accuracy set by ``rtol`` and ``atol``; ``dt`` and ``save_every`` then set the
        frames the classifier sees only).
    dt, save_every, collision_distance, collision_pairs
        Of :func:`~beaconpursuit.simulation.simulate.simulate_batch`; ``save_every`` None keeps
        about :data:`DEFAULT_FRAMES` frames.
    rtol, atol : float or None
        Tolerances of "dopri5" (None: ``simulate_batch``'s, 1e-9 and 1e-12; ``rtol`` >= 100
        machine epsilons, ``atol`` > 0); "rk4" takes none.
    classify : ClassifyOptions
    chunk_size : int or None
        Runs per chunk (the unit of work, of storage and of resumption); None: the default.
    name, description : str
    setup : LawSetup or None
        The law, pursuit graph and beacons of every run (None: the paper's system). Runs of
        points with different setups (a ``beacon_speed`` axis) are simulated in separate
        batches, one setup each.

    Raises
    ------
    InvalidParameterError
        Naming the key, the rule and the value.
    """

    base: PursuitParams
    axes: tuple[tuple[str, tuple[float, ...]], ...] = ()
    points: tuple[tuple[str, ...], tuple[tuple[float, ...], ...]] | None = None
    replicates: int = 100
    seed: int = 0
    initial: Mapping[str, Any] = dataclasses.field(default_factory=lambda: {"kind": "random"})
    t_span: tuple[float, float] = (0.0, 200.0)
    dt: float = 0.01
    save_every: int | None = None
    collision_distance: float = 1e-3
    collision_pairs: str = "pursuit"
    method: str = "rk4"
    rtol: float | None = None
    atol: float | None = None
    classify: ClassifyOptions = dataclasses.field(default_factory=ClassifyOptions)
    chunk_size: int | None = None
    name: str = "sweep"
    description: str = ""
    setup: LawSetup | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.base, PursuitParams):
            raise _bad("params", "must be a PursuitParams", self.base)
        self._check_setup()
        set_(self, "axes", _check_axes(self.axes))
        if self.points is not None:
            if self.axes:
                raise InvalidParameterError("give `grid` or `points`, not both")
            set_(self, "points", _check_points(*self.points))
        set_(self, "replicates", _int("replicates", self.replicates, 1))
        set_(self, "seed", _int("seed", self.seed, 0))
        t0, t1 = (_real("time", v) for v in self.t_span)
        if not t1 > t0:
            raise _bad("time.t_end", f"must be greater than t0 = {t0:g}", t1)
        set_(self, "t_span", (t0, t1))
        dt = _real("integrator.dt", self.dt)
        if dt <= 0:
            raise _bad("integrator.dt", "must be > 0", self.dt)
        steps = (t1 - t0) / dt
        if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
            raise _bad("time.t_end", f"must lie a whole number of steps dt = {dt:g} after t0", t1)
        set_(self, "dt", dt)
        every = self.save_every
        if every is None:
            every = max(1, round(steps) // DEFAULT_FRAMES)
        set_(self, "save_every", _int("integrator.save_every", every, 1))
        cd = _real("integrator.collision_distance", self.collision_distance)
        if cd < 0:
            raise _bad("integrator.collision_distance", "must be >= 0", cd)
        set_(self, "collision_distance", cd)
        if self.collision_pairs not in COLLISION_PAIRS:
            raise _bad(
                "integrator.collision_pairs",
                f"must be one of {sorted(COLLISION_PAIRS)}",
                self.collision_pairs,
            )
        self._check_method()
        if not isinstance(self.classify, ClassifyOptions):
            raise _bad("classify", "must be a ClassifyOptions", self.classify)
        set_(self, "initial", types.MappingProxyType(self._check_initial(self.initial)))
        size = self.chunk_size
        if size is None:
            per_run = self.frames * self.base.n * 3 * 8
            size = max(1, min(DEFAULT_CHUNK_SIZE, _CHUNK_BYTES // per_run))
        set_(self, "chunk_size", _int("run.chunk_size", size, 1))
        for key in ("name", "description"):
            if not isinstance(getattr(self, key), str):
                raise _bad(key, "must be a string", getattr(self, key))
        # PursuitParams checks each field on its own, so checking every value of every axis
        # checks every point of the grid.
        if self.points is not None:
            checks = [dict(zip(self.points[0], row, strict=True)) for row in self.points[1]]
        else:
            checks = [{name: v} for name, vals in self.axes for v in vals]
        for name in SETUP_AXES:
            if name in self.names:
                values = [c[name] for c in checks if name in c]
                check_beacon_speed(self.setup, tuple(values))
        for values in checks:
            try:
                self._params_at(values)
            except BeaconPursuitError as err:
                where = ", ".join(f"{k} = {v:g}" for k, v in values.items())
                raise InvalidParameterError(f"point with {where}: {err}") from None

    def _check_setup(self) -> None:
        setup = self.setup
        if setup is None:
            return
        if not isinstance(setup, LawSetup):
            raise _bad("law", "must be a LawSetup or None", setup)
        # Canonical: the paper's system is None, so that its form and digest are as they were
        # before sweeps took a setup (and stores written then still resume).
        setup = setup_from_table(setup_to_table(setup), self.base.n)
        if setup is not None:
            try:
                setup.resolve(self.base)
            except BeaconPursuitError as err:
                raise InvalidParameterError(f"`law`: {err}") from None
        object.__setattr__(self, "setup", setup)

    def _check_initial(self, initial: Any) -> dict[str, Any]:
        if not isinstance(initial, Mapping):
            raise _bad("initial", "must be a mapping with a `kind`", initial)
        spec = dict(initial)
        kind = spec.pop("kind", "random")
        if kind not in INITIAL_KINDS:
            raise _bad("initial.kind", f"must be one of {sorted(INITIAL_KINDS)}", kind)
        for key in ("n", "beacon", "seed", "rng"):
            if key in spec:
                raise _bad(f"initial.{key}", "is set by the sweep (params, seed)", spec[key])
        fn = inspect.signature(INITIAL_KINDS[kind]).parameters
        args: dict[str, Any] = {}
        for key, par in fn.items():
            if key in ("n", "beacon", "seed", "rng"):
                continue
            if key in spec:
                args[key] = spec.pop(key)
            elif par.default is not inspect.Parameter.empty:
                args[key] = par.default
        if spec:
            allowed = sorted(k for k in fn if k not in ("n", "beacon", "seed", "rng"))
            key = sorted(spec)[0]
            raise _bad(
                f"initial.{key}", f"is not an argument of kind {show_value(kind)}; {allowed}", key
            )
        try:
            initial_from_spec(
                kind,
                self.base.n,
                beacon=start_beacon(self.base, self.setup, self.t_span[0]),
                **self._seed_argument(kind, 0),
                **args,
            )
        except BeaconPursuitError as err:
            raise InvalidParameterError(f"`initial`: {err}") from None
        return {"kind": kind, **args}

    def _check_method(self) -> None:
        if self.method not in SWEEP_METHODS:
            raise _bad(
                "integrator.method",
                f"sweeps run on the batched engine: must be one of {list(SWEEP_METHODS)}",
                self.method,
            )
        for key, default in _ADAPTIVE_DEFAULTS.items():
            value = getattr(self, key)
            if self.method == "rk4":
                if value is not None:
                    raise _bad(f"integrator.{key}", "applies to method 'dopri5' only", value)
                continue
            value = default if value is None else _real(f"integrator.{key}", value)
            if key == "rtol" and not value >= RTOL_MIN:
                raise _bad("integrator.rtol", f"must be >= {RTOL_MIN:.3g} (100 eps)", value)
            if key == "atol" and not value > 0:
                raise _bad("integrator.atol", "must be > 0", value)
            object.__setattr__(self, key, value)

    @property
    def solver_options(self) -> dict[str, Any]:
        """The method and its tolerances, as ``simulate_batch`` keywords."""
        if self.method == "rk4":
            return {"method": "rk4"}
        return {"method": self.method, "rtol": self.rtol, "atol": self.atol}

    @staticmethod
    def _seed_argument(kind: str, seed: int) -> dict[str, int]:
        return {"seed": seed} if "seed" in inspect.signature(INITIAL_KINDS[kind]).parameters else {}

    # -- the points ----------------------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        """The varied parameters, in order (grid axes or the columns of the point list)."""
        if self.points is not None:
            return self.points[0]
        return tuple(name for name, _ in self.axes)

    @property
    def grid_shape(self) -> tuple[int, ...]:
        """Points along each grid axis; ``(P,)`` for an explicit list, ``()`` for one point."""
        if self.points is not None:
            return (len(self.points[1]),)
        return tuple(len(values) for _, values in self.axes)

    @property
    def n_points(self) -> int:
        """Number of parameter points P."""
        return math.prod(self.grid_shape)

    @property
    def n_runs(self) -> int:
        """P x replicates."""
        return self.n_points * self.replicates

    @property
    def n_steps(self) -> int:
        """Fixed steps dt per run."""
        return round((self.t_span[1] - self.t_span[0]) / self.dt)

    @property
    def frames(self) -> int:
        """Saved frames per run."""
        return self.n_steps // self.save_every + 1 + (self.n_steps % self.save_every > 0)

    def point_values(self, point: int) -> dict[str, float]:
        """The varied parameters' values at point index ``point`` (C order over the axes)."""
        if not 0 <= point < self.n_points:
            raise IndexError(f"point index {point} out of range for {self.n_points} points")
        if self.points is not None:
            return dict(zip(self.points[0], self.points[1][point], strict=True))
        index = np.unravel_index(point, self.grid_shape) if self.axes else ()
        return {name: vals[int(i)] for (name, vals), i in zip(self.axes, index, strict=True)}

    def point_params(self, point: int) -> PursuitParams:
        """The parameters of point index ``point``."""
        return self._params_at(self.point_values(point))

    def batch_params(self, points: range) -> PursuitParamsBatch:
        """The parameters of the points of ``points`` (a range of point indices) as one batch,
        built vectorised: member k has the bits of :meth:`point_params` of point ``points[k]``."""
        index = np.arange(points.start, points.stop, points.step)
        if self.points is not None:
            table = np.array(self.points[1], dtype=float).reshape(-1, len(self.names))[index]
            values = dict(zip(self.names, table.T, strict=True))
        else:
            at = np.unravel_index(index, self.grid_shape) if self.axes else ()
            values = {
                name: np.array(vals, dtype=float)[i]
                for (name, vals), i in zip(self.axes, at, strict=True)
            }
        base = self.base
        fields: dict[str, Any] = {f: getattr(base, f) for f in ("lam", *_PARAM_ARRAYS)}
        for name, value in values.items():
            if name in SETUP_AXES:
                continue
            for field in SWEEP_PARAMETERS[name]:
                if field == "mu_b" and name == "mu" and "mu_b" in self.names:
                    continue
                fields[field] = value if field == "lam" else value[:, None]
        batch = PursuitParamsBatch(n=base.n, **fields)
        return batch if batch.size == index.size else batch[np.zeros(index.size, np.intp)]

    def point_setup(self, point: int) -> LawSetup | None:
        """The law setup of point index ``point`` (``setup`` with its ``beacon_speed``)."""
        return self._setup_at(self.point_values(point))

    def _setup_at(self, values: Mapping[str, float]) -> LawSetup | None:
        if "beacon_speed" in values and self.setup is not None:
            return with_beacon_speed(self.setup, values["beacon_speed"])
        return self.setup

    def point_member(self, point: int) -> tuple[PursuitParams, LawSetup | None]:
        """What the runs of point ``point`` are simulated with: (params, setup), a setup
        with one fixed beacon moved into ``params.beacon``
        (:func:`~beaconpursuit.ensembles.setups.member_setup`)."""
        values = self.point_values(point)
        return member_setup(self._params_at(values), self._setup_at(values))

    def _params_at(self, values: Mapping[str, float]) -> PursuitParams:
        fields: dict[str, float] = {}
        for name, value in values.items():
            if name in SETUP_AXES:
                continue
            for field in SWEEP_PARAMETERS[name]:
                if field == "mu_b" and name == "mu" and "mu_b" in self.names:
                    continue
                fields[field] = value
        return self.base.replace(**fields) if fields else self.base

    def initial_state(
        self,
        point: int,
        replicate: int,
        params: PursuitParams,
        *,
        seed: int | None = None,
        setup: LawSetup | None = None,
    ) -> np.ndarray:
        """The start (n, 3) of run (point, replicate), from its seed :func:`run_seed`.

        ``seed`` passes that seed when the caller has it already. The start is centred on
        ``params.beacon``, or on the beacon of ``setup`` (the point's, from
        :meth:`point_member`) at t0 (the mean of the agents' beacons when there are several).
        """
        spec = dict(self.initial)
        kind = spec.pop("kind")
        if seed is None:
            seed = run_seed(self.seed, point, replicate)
        if kind in _SEEDED_KINDS:
            spec["seed"] = seed
        # The recipe was checked at construction (through initial_from_spec, which this
        # matches): call the kind's function directly, it is once per run.
        beacon = start_beacon(params, setup, self.t_span[0])
        return INITIAL_KINDS[kind](params.n, beacon=beacon, **spec)

    # -- chunks --------------------------------------------------------------------------------
    @property
    def chunk_shape(self) -> tuple[int, int]:
        """(points, replicates) per chunk: whole points when a point's runs fit in a chunk."""
        R, C = self.replicates, int(self.chunk_size or DEFAULT_CHUNK_SIZE)
        if R >= C:
            return 1, C
        return max(1, min(self.n_points, C // R)), R

    @property
    def chunk_grid(self) -> tuple[int, int]:
        """Chunks along (points, replicates)."""
        cp, cr = self.chunk_shape
        return -(-self.n_points // cp), -(-self.replicates // cr)

    @property
    def n_chunks(self) -> int:
        """Number of chunks."""
        return math.prod(self.chunk_grid)

    def chunk_region(self, chunk: int) -> tuple[slice, slice]:
        """The (point, replicate) rectangle of chunk index ``chunk`` (point blocks slowest)."""
        if not 0 <= chunk < self.n_chunks:
            raise IndexError(f"chunk index {chunk} out of range for {self.n_chunks} chunks")
        (cp, cr), (_, nr) = self.chunk_shape, self.chunk_grid
        pb, rb = divmod(chunk, nr)
        return (
            slice(pb * cp, min(self.n_points, (pb + 1) * cp)),
            slice(rb * cr, min(self.replicates, (rb + 1) * cr)),
        )

    # -- canonical form ------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The canonical, JSON-ready form (the layout of the TOML file, values resolved)."""
        if self.points is not None:
            grid: dict[str, Any] = {
                "kind": "points",
                "names": list(self.points[0]),
                "values": [list(row) for row in self.points[1]],
            }
        else:
            grid = {"kind": "grid", "axes": [[name, list(vals)] for name, vals in self.axes]}
        initial = {k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in self.initial.items()}
        return {
            "name": self.name,
            "description": self.description,
            "params": self.base.to_dict(),
            "grid": grid,
            "replicates": self.replicates,
            "seed": self.seed,
            "initial": initial,
            "time": {"t0": self.t_span[0], "t_end": self.t_span[1]},
            "integrator": {
                **{k: getattr(self, k) for k in _INTEGRATOR_KEYS},
                **({k: getattr(self, k) for k in _ADAPTIVE_KEYS} if self.method != "rk4" else {}),
            },
            "classify": self.classify.to_dict(),
            "run": {"chunk_size": self.chunk_size},
            # Of a setup only: the form (and digest) of a sweep of the paper's system is as it
            # was before sweeps took a setup.
            **({"law": setup_to_table(self.setup)} if self.setup is not None else {}),
        }

    def digest(self) -> str:
        """SHA-256 (hex) of the canonical form without name and description."""
        data = {k: v for k, v in self.to_dict().items() if k not in _LABEL_KEYS}
        text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
        return hashlib.sha256(text.encode()).hexdigest()

    def to_json(self) -> str:
        """:meth:`to_dict` as compact JSON (what a task carries to a worker)."""
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SweepSpec:
        """Build from the canonical form (:meth:`to_dict`, or what ``load_sweep`` returns).

        Raises
        ------
        InvalidParameterError
            For a missing or bad key, naming it.
        """
        if isinstance(data, SweepSpec):
            return data
        if not isinstance(data, Mapping):
            raise _bad("spec", "must be a SweepSpec or a mapping in the sweep layout", data)
        allowed = {
            "name",
            "description",
            "params",
            "grid",
            "replicates",
            "seed",
            "initial",
            "time",
            "integrator",
            "classify",
            "run",
            "law",
        }
        unknown = sorted(set(data) - allowed)
        if unknown:
            raise _bad(unknown[0], f"is not a sweep key; expected {sorted(allowed)}", unknown[0])
        try:
            base = PursuitParams(**data["params"])
        except KeyError:
            raise InvalidParameterError("`params`: required key is missing") from None
        except TypeError as err:
            raise InvalidParameterError(f"`params`: {err}") from None
        grid = dict(data.get("grid") or {"kind": "grid", "axes": []})
        kind = grid.get("kind", "grid")
        axes: Sequence[Any] = ()
        points = None
        if kind == "grid":
            axes = [tuple(a) for a in grid.get("axes", [])]
        elif kind == "points":
            points = (grid.get("names", []), grid.get("values", []))
        else:
            raise _bad("grid.kind", "must be 'grid' or 'points'", kind)
        time = data.get("time", {})
        integ = dict(data.get("integrator", {}))
        keys = [*_INTEGRATOR_KEYS, *_ADAPTIVE_KEYS]
        unknown = sorted(set(integ) - set(keys))
        if unknown:
            raise _bad(f"integrator.{unknown[0]}", f"is not one of {keys}", 0)
        try:
            options = ClassifyOptions(**dict(data.get("classify", {})))
        except TypeError as err:
            raise InvalidParameterError(f"`classify`: {err}") from None
        except InvalidParameterError as err:
            raise InvalidParameterError(str(err).replace("`", "`classify.", 1)) from None
        return cls(
            base=base,
            axes=axes,
            points=points,
            replicates=data.get("replicates", 100),
            seed=data.get("seed", 0),
            initial=dict(data.get("initial", {"kind": "random"})),
            t_span=(time.get("t0", 0.0), time.get("t_end", 200.0)),
            classify=options,
            chunk_size=dict(data.get("run", {})).get("chunk_size"),
            name=data.get("name", "sweep"),
            description=data.get("description", ""),
            setup=setup_from_table(data.get("law"), base.n),
            **integ,
        )
