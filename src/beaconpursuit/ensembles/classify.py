r"""The outcome of a run, decided from the tail of its trajectory with stated tolerances.

Labels (:data:`LABELS`; the index is the integer code stored in sweep results):

``circling``
    The shape is stationary over the tail window and the final state is a circling equilibrium
    of Theorem `prop:existenceProp` (named by direction, sigma, m; found with
    :func:`~beaconpursuit.theory.equilibria.identify_equilibrium`). Backed by ``shape_spread``
    (the largest change of any shape variable over the window) and ``eq_distance`` (the
    shape-space distance to the equilibrium), both <= ``tol``; ``settle_time`` is when every
    rho_ib entered, and stayed in, ``tol`` (relative) of the equilibrium radius.
``spiral_out`` / ``spiral_in``
    The mean beacon distance grows (shrinks) steadily over the window: ``growth``, the change of
    log(mean_i rho_ib) between the first and last thirds of the window, exceeds ``growth`` in
    magnitude, the three thirds are ordered, and ``monotonicity``, the share of frame-to-frame
    changes of log(mean_i rho_ib) that go the same way, is at least ``monotonicity``.
    ``pure_shape`` says whether the pure shape of Sec. `sec:Pure_Shape` stayed constant
    (``pure_shape_spread`` <= ``pure_shape_tol``);
    ``manifold_k`` and ``manifold_distance`` name the nearest M_k of `prop:invariantManifold`.
``periodic``
    Bounded (``|growth|`` <= ``growth``), not settled, and every rho_ib repeats: the
    autocorrelation ``periodicity`` at the lag ``period`` is >= ``periodicity``. This covers
    the rotating waves and precessing orbits the paper's last remark mentions.
    :func:`name_orbits` names a periodic run by the relative periodic orbit it approaches
    (refined from the run by :mod:`beaconpursuit.theory.orbits`), P1, P2, ... by the number
    of runs, as ``periodic orbit P1 (T = 18.25, phi = 0.80)``: period T and precession phi
    (rad) of the orbit (:func:`~beaconpursuit.ensembles.basins` with ``orbits=True``).
``collision``
    The integrator's guard stopped the run (``collision_time``, ``collision_agents``; j = -1
    is the beacon).
``failed``
    The integrator stopped on a non-finite state, or (status ``"step_too_large"``) on a
    fixed step that turned an agent by more than pi rad: the step was too large to trust.
``not_settled``
    Anything else: still moving at the end, aperiodic, or too short to tell.

Beyond the paper's system (a :class:`~beaconpursuit.system.laws.LawSetup`: another law,
pursuit graph, moving or several beacons), the same labels are read in each agent's own
beacon frame:

* A graph that is one cycle through all agents with one beacon at rest is the paper's ring
  with the agents relabelled in pursuit order: the numbers above are those of the relabelled
  run (sigma then lists the agents in pursuit order from agent 1).
* Any other graph, or a moving beacon, or several: the shape variables are, per agent, the
  distance and bearing of its target s(i), its heading relative to the target's, and the
  distance and bearing of its own beacon at each frame's time
  (:mod:`~beaconpursuit.ensembles.beacon_frame`); a target in another beacon's group does
  not count (circling is judged per beacon group). ``circling`` means that they are constant
  over the window (``shape_spread`` <= ``tol``): every agent keeps its distance to its own
  beacon, each beacon group turning rigidly about its beacon. ``spiral_*`` and ``periodic``
  read every agent's distance to its own beacon; the pure-shape numbers are the ring's and
  are NaN.
* A circling run is named by an equilibrium (direction, sigma, m) only where the paper's
  closed forms hold (``setup.closed_forms_apply(params)`` is None: the paper's law, lambda in
  (0, 1), one beacon at rest, one cycle through all agents) and A1-A3 hold; elsewhere it is
  ``circling`` without a name, its ``settle_time`` the time from which every agent's distance
  to its beacon stays within ``tol`` of its final value.

Every array of a :class:`BatchOutcome` has shape (B,); NaN (or -1 for integers) where a number
does not apply. Classifying a batch is vectorised over members: the equilibrium is identified
once per group of members that read off the same candidate (same parameters, direction, sigma,
m) and checked against each member with one array expression.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .._types import FloatArray
from ..checks import instance, integer, positive, readonly, real
from ..errors import InvalidParameterError, show_value
from ..params import PursuitParams, PursuitParamsBatch
from ..simulation.trajectory import BatchResult, CollisionInfo, Trajectory
from ..system.beacons import Fixed
from ..system.laws import LawSetup
from ..system.model import as_graph
from ..theory.equilibria import Equilibrium
from .beacon_frame import general_period, general_settle, general_window
from .signals import (
    final_shapes,
    identify_settled,
    min_pair_distance,
    period_of,
    settle_index,
    window_numbers,
    window_start,
)

__all__ = [
    "LABELS",
    "ORBIT_NEAR",
    "BatchOutcome",
    "ClassifyOptions",
    "NamedOrbit",
    "OrbitNames",
    "Outcome",
    "classify",
    "classify_batch",
    "label_code",
    "name_orbits",
    "orbits_apply",
]

LABELS: tuple[str, ...] = (
    "circling",
    "spiral_out",
    "spiral_in",
    "periodic",
    "collision",
    "failed",
    "not_settled",
)
"""Outcome labels; ``LABELS[code]`` is the name of an integer code."""

_CODE = {name: i for i, name in enumerate(LABELS)}
_CIRCLING, _OUT, _IN, _PERIODIC, _COLLISION, _FAILED, _NOT_SETTLED = range(len(LABELS))


def label_code(label: str) -> int:
    """The integer code of an outcome label (its index in :data:`LABELS`).

    Examples
    --------
    >>> label_code("periodic")
    3
    """
    try:
        return _CODE[label]
    except KeyError:
        raise InvalidParameterError(
            f"`label` must be one of {LABELS}, got {show_value(label)}"
        ) from None


@dataclasses.dataclass(frozen=True)
class ClassifyOptions:
    """Tolerances of :func:`classify`; validated at construction.

    Attributes
    ----------
    window : float
        Fraction of the run's span, at its end, that decides the outcome; in (0, 1].
    tol : float
        Shape-space tolerance for "settled" and for matching an equilibrium: the largest wrapped
        angle difference (radians) and distance difference divided by the orbit radius (the
        metric of :class:`~beaconpursuit.theory.equilibria.EquilibriumMatch`); > 0.
    growth : float
        Least change of log(mean rho_ib) across the window for a spiral; the most for a periodic
        run; > 0.
    monotonicity : float
        Least share of the frame-to-frame changes of log(mean rho_ib) with the sign of the growth
        for a spiral (an oscillation cut by a short window scores about 1/2); in (0, 1].
    periodicity : float
        Least autocorrelation of rho_ib at its period for a periodic run; in (0, 1].
    pure_shape_tol : float
        Largest change of the pure-shape variables over the window for a spiral that keeps its
        pure shape; > 0.
    min_frames : int
        Fewest saved frames the window may hold (it is widened to this many); >= 6.
    """

    window: float = 0.25
    tol: float = 1e-3
    growth: float = 0.05
    monotonicity: float = 0.8
    periodicity: float = 0.8
    pure_shape_tol: float = 1e-3
    min_frames: int = 12

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("window", "monotonicity", "periodicity"):
            set_(self, name, real(name, getattr(self, name), above=0.0, at_most=1.0))
        for name in ("tol", "growth", "pure_shape_tol"):
            set_(self, name, positive(name, getattr(self, name)))
        set_(self, "min_frames", integer("min_frames", self.min_frames, 6))

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form, for JSON and TOML."""
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True, eq=False)
class Outcome:
    """The outcome of one run (see the module docstring for the labels and their numbers).

    Attributes
    ----------
    label : str
        One of :data:`LABELS`.
    reason : str
        One line: the numbers that decided the label.
    status : str
        The integrator's status ("success", "collision", "failed", "step_too_large").
    t_window, t_final : float
        The window [t_window, t_final] that decided the label.
    shape_spread, rho_b_spread : float
        Largest change of the shape over the window (metric of ``tol``); largest range of any
        rho_ib over the window divided by the mean rho_ib.
    final_radius : float
        Mean rho_ib of the last frame.
    equilibrium : Equilibrium or None
        The circling equilibrium reached (label "circling" under A1-A3).
    eq_distance : float
        Shape-space distance of the last frame to ``equilibrium``.
    settle_time : float
        When every rho_ib came within ``tol`` (relative) of the orbit radius for good.
    growth : float
        log(mean rho_ib) over the last third of the window minus that over the first third.
    monotonicity : float
        Share of the frame-to-frame changes of log(mean rho_ib) over the window with the sign
        of ``growth``.
    pure_shape, pure_shape_spread : bool, float
        The pure-shape variables changed by at most ``pure_shape_tol`` over the window.
    manifold_k, manifold_distance : int, float
        Nearest pure-shape manifold M_k of the last frame and the distance to it.
    period, periodicity : float
        Period of rho_ib (time units) and the autocorrelation there.
    collision : CollisionInfo or None
        Time, agents (j = -1: the beacon) and distance of a collision.
    min_distance : float
        Smallest distance between any two agents over the saved frames.
    closest_approach : float
        Smallest guarded distance the integrator saw over every step (pursuit pairs and the
        beacon; NaN when unknown).
    """

    label: str
    reason: str
    status: str
    t_window: float
    t_final: float
    shape_spread: float
    rho_b_spread: float
    final_radius: float
    equilibrium: Equilibrium | None
    eq_distance: float
    settle_time: float
    growth: float
    monotonicity: float
    pure_shape: bool
    pure_shape_spread: float
    manifold_k: int
    manifold_distance: float
    period: float
    periodicity: float
    collision: CollisionInfo | None
    min_distance: float
    closest_approach: float

    @property
    def code(self) -> int:
        """The integer code of :attr:`label`."""
        return _CODE[self.label]

    @property
    def basin(self) -> str:
        """The equilibrium's label for a circling run, else the outcome label."""
        return self.equilibrium.label if self.equilibrium is not None else self.label

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form, for JSON."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["equilibrium"] = None if self.equilibrium is None else self.equilibrium.to_dict()
        out["collision"] = None if self.collision is None else self.collision.to_dict()
        for key, value in out.items():
            if isinstance(value, float) and not math.isfinite(value):
                out[key] = None
        return out


_FLOAT_FIELDS = (
    "t_window",
    "t_final",
    "shape_spread",
    "rho_b_spread",
    "final_radius",
    "eq_distance",
    "settle_time",
    "growth",
    "monotonicity",
    "pure_shape_spread",
    "manifold_distance",
    "period",
    "periodicity",
    "collision_time",
    "min_distance",
    "closest_approach",
)


@dataclasses.dataclass(frozen=True, eq=False)
class BatchOutcome:
    """Outcomes of B runs, one array per number, shape (B,) (``collision_agents``: (B, 2)).

    The fields are those of :class:`Outcome`, with ``code`` (int8, index into :data:`LABELS`)
    for the label, ``equilibria`` (one Equilibrium or None per run), ``status`` (str) and
    ``collision_time`` / ``collision_agents`` (NaN and (-1, -1) without a collision).
    """

    code: np.ndarray
    status: np.ndarray
    equilibria: tuple[Equilibrium | None, ...]
    t_window: FloatArray
    t_final: FloatArray
    shape_spread: FloatArray
    rho_b_spread: FloatArray
    final_radius: FloatArray
    eq_distance: FloatArray
    settle_time: FloatArray
    growth: FloatArray
    monotonicity: FloatArray
    pure_shape_spread: FloatArray
    manifold_k: np.ndarray
    manifold_distance: FloatArray
    period: FloatArray
    periodicity: FloatArray
    collision_time: FloatArray
    collision_agents: np.ndarray
    min_distance: FloatArray
    closest_approach: FloatArray
    options: ClassifyOptions

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in _FLOAT_FIELDS:
            set_(self, name, readonly(getattr(self, name), float))
        set_(self, "code", readonly(self.code, np.int8))
        set_(self, "manifold_k", readonly(self.manifold_k, np.int8))
        set_(self, "collision_agents", readonly(self.collision_agents, np.int64))
        set_(self, "status", readonly(self.status, np.str_))
        set_(self, "equilibria", tuple(self.equilibria))

    def __len__(self) -> int:
        return int(self.code.size)

    def __repr__(self) -> str:
        return f"BatchOutcome(size={len(self)}, {self.counts()})"

    @property
    def labels(self) -> np.ndarray:
        """The label of every run, shape (B,)."""
        return np.asarray(LABELS)[self.code]

    @property
    def pure_shape(self) -> np.ndarray:
        """Whether each run kept its pure shape over the window, shape (B,)."""
        return self.pure_shape_spread <= self.options.pure_shape_tol

    def basins(self) -> list[str]:
        """Per run: the equilibrium's label when circling, else the outcome label."""
        return [
            eq.label if eq is not None else LABELS[c]
            for eq, c in zip(self.equilibria, self.code.tolist(), strict=True)
        ]

    def counts(self) -> dict[str, int]:
        """How many runs got each label (labels with none left out)."""
        found = np.bincount(self.code, minlength=len(LABELS))
        return {LABELS[i]: int(c) for i, c in enumerate(found) if c}

    def member(self, b: int) -> Outcome:
        """Run b as an :class:`Outcome`."""
        if not -len(self) <= b < len(self):
            raise IndexError(f"member index {b} out of range for {len(self)} outcomes")
        b %= len(self)
        values = {name: float(getattr(self, name)[b]) for name in _FLOAT_FIELDS}
        ctime = values.pop("collision_time")
        code = int(self.code[b])
        collision = None
        if math.isfinite(ctime):
            i, j = (int(v) for v in self.collision_agents[b])
            collision = CollisionInfo(ctime, (i, j), values["closest_approach"])
        out = Outcome(
            label=LABELS[code],
            reason="",
            status=str(self.status[b]),
            equilibrium=self.equilibria[b],
            pure_shape=bool(self.pure_shape[b]),
            manifold_k=int(self.manifold_k[b]),
            collision=collision,
            **values,
        )
        return dataclasses.replace(out, reason=_reason(out, self.options))


def _reason(o: Outcome, opt: ClassifyOptions) -> str:
    window = f"over t in [{o.t_window:.4g}, {o.t_final:.4g}]"
    if o.label == "collision" and o.collision is not None:
        i, j = o.collision.agents
        who = f"agent {i + 1} and the beacon" if j == -1 else f"agents {i + 1} and {j + 1}"
        return f"collision of {who} at t = {o.collision.time:.6g}"
    if o.label == "failed" and o.status == "step_too_large":
        return (
            f"the fixed step was too large (an agent turned by more than pi rad in one step) "
            f"after t = {o.t_final:.6g}"
        )
    if o.label == "failed":
        return f"the integrator stopped on a non-finite state at t = {o.t_final:.6g}"
    if o.label == "circling":
        name = o.equilibrium.label if o.equilibrium is not None else "a circle about the beacon"
        return (
            f"{name}: shape spread {o.shape_spread:.2g} {window} and distance "
            f"{o.eq_distance:.2g} to it (tol {opt.tol:g}); radius {o.final_radius:.6g}, "
            f"settled at t = {o.settle_time:.6g}"
        )
    if o.label in ("spiral_out", "spiral_in"):
        kept = "kept" if o.pure_shape else "not kept"
        return (
            f"log mean rho_ib changed by {o.growth:+.3g} {window} (|growth| > {opt.growth:g}), "
            f"{o.monotonicity:.0%} of it steadily; "
            f"pure shape {kept} (spread {o.pure_shape_spread:.2g}), nearest M_{o.manifold_k} at "
            f"{o.manifold_distance:.2g}"
        )
    if o.label == "periodic":
        return (
            f"rho_ib repeats with period {o.period:.6g} (autocorrelation {o.periodicity:.3f} >= "
            f"{opt.periodicity:g}) {window}; bounded (growth {o.growth:+.2g}), shape spread "
            f"{o.shape_spread:.2g}"
        )
    if not math.isfinite(o.shape_spread):
        return "too few frames to decide"
    return (
        f"not settled {window}: shape spread {o.shape_spread:.2g} > tol {opt.tol:g}, growth "
        f"{o.growth:+.2g}, autocorrelation {o.periodicity:.2f} < {opt.periodicity:g}"
    )


# -- the classifier ----------------------------------------------------------------------------


def _check_options(options: ClassifyOptions | None) -> ClassifyOptions:
    instance("options", options, ClassifyOptions, or_none=True)
    return ClassifyOptions() if options is None else options


def classify(
    trajectory: Trajectory,
    options: ClassifyOptions | None = None,
    *,
    setup: LawSetup | None = None,
) -> Outcome:
    """The outcome of one run (see the module docstring for the labels and their numbers).

    Parameters
    ----------
    trajectory : Trajectory
        The run; its saved frames should be evenly spaced in time (every method's output grid).
    options : ClassifyOptions, optional
        Tolerances; the defaults when omitted.
    setup : LawSetup or None
        The run's law, graph and beacons; None: the trajectory's own (``trajectory.setup``),
        else the paper's system.

    Returns
    -------
    Outcome

    Examples
    --------
    >>> from beaconpursuit.theory.equilibria import leftmost_equilibria
    >>> from beaconpursuit.simulation.simulate import simulate
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    >>> eq = leftmost_equilibria(p)[0]
    >>> out = classify(simulate(p, eq.place(p.beacon), 20.0, dt=0.05))
    >>> out.label, out.equilibrium.label
    ('circling', 'ccw sigma=(+,+,+) m=1')
    """
    if not isinstance(trajectory, Trajectory):
        raise InvalidParameterError(
            f"`trajectory` must be a Trajectory, got {show_value(trajectory)}"
        )
    opt = _check_options(options)
    c = trajectory.collision
    agents = np.array([c.agents if c is not None else (-1, -1)], dtype=np.int64)
    closest = np.array([c.distance if c is not None else math.nan])
    batch = _classify_arrays(
        trajectory.times,
        trajectory.states[:, None],
        np.array([trajectory.status]),
        np.array([trajectory.t_final]),
        agents,
        closest,
        [trajectory.params],
        opt,
        _setup_of(trajectory, setup),
    )
    return batch.member(0)


def classify_batch(
    batch: BatchResult,
    options: ClassifyOptions | None = None,
    *,
    setup: LawSetup | None = None,
) -> BatchOutcome:
    """Outcomes of every member of a :class:`BatchResult`, vectorised over members.

    Parameters
    ----------
    batch : BatchResult
        From :func:`~beaconpursuit.simulation.simulate.simulate_batch`.
    options : ClassifyOptions, optional
    setup : LawSetup or None
        The batch's law, graph and beacons; None: the batch's own (``batch.setup``), else the
        paper's system.

    Returns
    -------
    BatchOutcome
        ``member(b)`` is what :func:`classify` gives for ``batch.member(b)``.
    """
    if not isinstance(batch, BatchResult):
        raise InvalidParameterError(f"`batch` must be a BatchResult, got {show_value(batch)}")
    opt = _check_options(options)
    return _classify_arrays(
        batch.times,
        batch.states,
        batch.status,
        batch.stop_time,
        batch.agents,
        batch.distances,
        batch.params,
        opt,
        _setup_of(batch, setup),
    )


def _setup_of(run: Any, setup: LawSetup | None) -> LawSetup | None:
    instance("setup", setup, LawSetup, or_none=True)
    if setup is None:
        setup = getattr(run, "setup", None)
    if setup is not None and setup.is_default() and setup.beacon_of is None:
        return None
    return setup


@dataclasses.dataclass(frozen=True)
class _Frames:
    """How the classifier reads a run of a law setup: each agent's beacon over the frames
    (``ab`` (S or 1, n, 2) plus ``off`` (B, 2)), the successor map, and which members may
    be named by an equilibrium."""

    ab: FloatArray
    off: FloatArray
    succ: np.ndarray
    nameable: np.ndarray

    def window(self, w0: int) -> FloatArray:
        return self.ab[w0:] if self.ab.shape[0] > 1 else self.ab


def _plan(
    setup: LawSetup,
    times: FloatArray,
    states: FloatArray,
    params: Sequence[PursuitParams],
) -> tuple[FloatArray, Sequence[PursuitParams], _Frames | None, np.ndarray]:
    """(states, params, frames, nameable) of a run of ``setup``: the ring's path on states
    relabelled in pursuit order when the graph is one cycle and the beacon one at rest
    (frames None), else the beacon frame's."""
    B = states.shape[1]
    members = list(params)
    nameable = np.array([setup.closed_forms_apply(p) is None for p in members], dtype=bool)
    resolved = setup.resolve(members[0])
    beacons = resolved.beacons
    off = np.stack([p.beacon for p in members]) if setup.beacons is None else np.zeros((B, 2))
    order = as_graph(setup.graph, resolved.n).ring_order()
    if order is not None and len(beacons) == 1 and isinstance(beacons[0], Fixed):
        at = beacons[0].at
        idx = np.asarray(order)
        if setup.beacons is None and np.array_equal(idx, np.arange(resolved.n)):
            return states, members, None, nameable
        moved = []
        for p in members:
            fields = {f: getattr(p, f)[idx] for f in ("mu", "mu_b", "alpha", "alpha_b", "speed")}
            if setup.beacons is not None:
                fields["beacon"] = at
            moved.append(p.replace(**fields))
        return states[:, :, idx], moved, None, nameable
    ab = (
        resolved.agent_beacons(times)
        if any(not isinstance(b, Fixed) for b in beacons)
        else (resolved.agent_beacons(times[:1]))
    )
    # Circling is judged per beacon group: a pursuit link to another beacon's group does not
    # count in the shape (its length changes when the groups turn at different rates).
    succ = resolved.successor
    of = resolved.beacon_of
    own = np.where(succ >= 0, of[np.maximum(succ, 0)] == of, False)
    frames = _Frames(ab, off, np.where(own, succ, -1), nameable)
    return states, members, frames, np.zeros(B, dtype=bool)


def _classify_arrays(
    times: FloatArray,
    states: FloatArray,
    status: np.ndarray,
    stop_time: FloatArray,
    agents: np.ndarray,
    closest: FloatArray,
    params: Sequence[PursuitParams],
    opt: ClassifyOptions,
    setup: LawSetup | None = None,
) -> BatchOutcome:
    """The classifier on arrays: times (S,), states (S, B, n, 3), per-member status etc. (B,)."""
    S, B = states.shape[0], states.shape[1]
    frames: _Frames | None = None
    nameable = None
    if setup is not None:
        states, params, frames, nameable = _plan(setup, times, states, params)
    nan = np.full(B, np.nan)
    # (B, 2); a batch holds them as one array
    beacon = (
        params.beacon
        if isinstance(params, PursuitParamsBatch)
        else np.stack([p.beacon for p in params])
    )
    if nameable is None:  # the paper's system: its closed forms need lambda in (0, 1)
        lam = np.asarray([p.lam for p in params] if not isinstance(params, PursuitParamsBatch)
                         else params.lam, dtype=float)  # fmt: skip
        nameable = (lam > 0.0) & (lam < 1.0)
    code = np.full(B, _NOT_SETTLED, dtype=np.int8)
    status = np.asarray(status).astype(str)
    # a step too large for the motion: its frames up to the stop are good, the run is not
    collided, failed = status == "collision", np.isin(status, ("failed", "step_too_large"))
    code[collided], code[failed] = _COLLISION, _FAILED
    out: dict[str, Any] = {name: nan.copy() for name in _FLOAT_FIELDS}
    out["t_final"] = np.where(collided | failed, stop_time, times[-1])
    out["collision_time"] = np.where(collided, stop_time, np.nan)
    out["closest_approach"] = np.asarray(closest, dtype=float).copy()
    out["min_distance"] = min_pair_distance(states)
    coll_agents = np.where(collided[:, None], agents, -1)
    manifold_k = np.full(B, -1, dtype=np.int8)
    equilibria: list[Equilibrium | None] = [None] * B

    w0 = window_start(times, opt.window, opt.min_frames)
    out["t_window"] = np.where(collided | failed, np.nan, times[w0])
    live = np.flatnonzero(~(collided | failed))
    if live.size and S - w0 >= 3:
        if frames is None:
            win = window_numbers(states[w0:], beacon, live)
        else:
            win = general_window(states[w0:], frames.window(w0), frames.off, frames.succ, live)
        for name in ("shape_spread", "rho_b_spread", "final_radius", "growth", "monotonicity",
                     "pure_shape_spread", "manifold_distance"):  # fmt: skip
            out[name][live] = win[name]
        manifold_k[live] = win["manifold_k"]
        sub = _decide(
            times, states, w0, live, win, params, beacon, opt, equilibria, out, nameable, frames
        )
        code[live] = sub
    return BatchOutcome(
        code=code,
        status=status,
        equilibria=tuple(equilibria),
        manifold_k=manifold_k,
        collision_agents=coll_agents,
        options=opt,
        **out,
    )


def _decide(
    times: FloatArray,
    states: FloatArray,
    w0: int,
    live: np.ndarray,
    win: dict[str, np.ndarray],
    params: Sequence[PursuitParams],
    beacon: FloatArray,
    opt: ClassifyOptions,
    equilibria: list[Equilibrium | None],
    out: dict[str, Any],
    nameable: np.ndarray,
    frames: _Frames | None,
) -> np.ndarray:
    """Labels of the live members (not collided, not failed); fills the numbers in ``out``.

    A settled member that may not be named (``nameable`` False: the closed forms do not hold
    for its setup) is circling without an equilibrium."""
    code = np.full(live.size, _NOT_SETTLED, dtype=np.int8)
    spread, growth = win["shape_spread"], win["growth"]
    settled = spread <= opt.tol  # NaN compares False
    radius = np.full(live.size, np.nan)
    eq_dist = np.full(live.size, np.nan)
    unnamed = settled & ~nameable[live]
    code[unnamed] = _CIRCLING
    idx = np.flatnonzero(settled & nameable[live])
    if idx.size:
        last = states[-1, live[idx]]
        shapes = final_shapes(last, beacon[live[idx]])
        plist = [params[live[j]] for j in idx]
        found = identify_settled(last, shapes, plist, opt.tol)
        for j, (eq, dist, circle) in zip(idx.tolist(), found, strict=True):
            eq_dist[j] = dist
            if eq is not None and dist <= opt.tol:
                equilibria[int(live[j])] = eq
                code[j], radius[j] = _CIRCLING, eq.rho_b
            elif circle:
                code[j], radius[j] = _CIRCLING, win["final_radius"][j]
    out["eq_distance"][live] = eq_dist
    circ = np.flatnonzero((code == _CIRCLING) & ~unnamed)
    if circ.size:
        first_in = settle_index(states, beacon, live[circ], radius[circ], opt.tol)
        out["settle_time"][live[circ]] = times[first_in]
    own = np.flatnonzero(unnamed)
    if own.size:
        ab = frames.ab if frames is not None else np.zeros((1, states.shape[2], 2))
        off = frames.off if frames is not None else beacon
        first_in = general_settle(states, ab, off, live[own], opt.tol)
        out["settle_time"][live[own]] = times[first_in]
    moving = code == _NOT_SETTLED
    steady = win["ordered"] & (win["monotonicity"] >= opt.monotonicity) & moving
    code[steady & (growth > opt.growth)] = _OUT
    code[steady & (growth < -opt.growth)] = _IN
    rest = np.flatnonzero(moving & (code == _NOT_SETTLED) & np.isfinite(spread))
    if rest.size:
        dt = float(np.median(np.diff(times[w0:])))
        if frames is None:
            period, corr = period_of(states[w0:], beacon, live[rest], dt)
        else:
            period, corr = general_period(
                states[w0:], frames.window(w0), frames.off, live[rest], dt
            )
        out["period"][live[rest]] = period
        out["periodicity"][live[rest]] = corr
        periodic = (corr >= opt.periodicity) & (np.abs(growth[rest]) <= opt.growth)
        code[rest[periodic]] = _PERIODIC
        out["period"][live[rest[~periodic]]] = np.nan
    return code


# -- periodic outcomes named by their orbit ----------------------------------------------------

#: A periodic run approaches a known orbit when the shape of its last frame is this close to
#: the orbit's shape curve (largest difference of a distance, or of a cosine or sine of an
#: angle: :func:`~beaconpursuit.theory.orbits.shape_features`); other runs are refined.
ORBIT_NEAR = 1e-2
#: Samples of one period of an orbit's shape curve for that test.
_CURVE_SAMPLES = 2000


@dataclasses.dataclass(frozen=True, eq=False)
class NamedOrbit:
    """A relative periodic orbit that periodic runs approach, named P1, P2, ...

    Attributes
    ----------
    name : str
        "P1", "P2", ... in order of the number of runs that approach it (most first).
    orbit : PeriodicOrbit
        The refined orbit (:func:`~beaconpursuit.theory.orbits.find_periodic_orbit`).
    largest : float
        The largest modulus of its non-trivial Floquet multipliers (NaN when the monodromy
        could not be integrated).
    stable : bool
        ``largest`` < 1.
    runs : int
        How many of the classified runs approach it.
    """

    name: str
    orbit: Any
    largest: float
    stable: bool
    runs: int

    @property
    def label(self) -> str:
        """The basin name: ``periodic orbit P1 (T = 18.25, phi = 0.80)``."""
        o = self.orbit
        shift = f", shift {o.index_shift}" if o.index_shift else ""
        return f"periodic orbit {self.name} (T = {o.period:.2f}, phi = {o.precession:.2f}{shift})"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: name, label, period, precession, index_shift, stable, largest,
        residual, runs, state0 (n x 3 list)."""
        o = self.orbit
        return {
            "name": self.name,
            "label": self.label,
            "period": float(o.period),
            "precession": float(o.precession),
            "index_shift": int(o.index_shift),
            "stable": bool(self.stable),
            "largest": float(self.largest),
            "residual": float(o.residual),
            "runs": int(self.runs),
            "state0": o.state0.tolist(),
        }


@dataclasses.dataclass(frozen=True, eq=False)
class OrbitNames:
    """The periodic orbits that the periodic runs of a batch approach (from :func:`name_orbits`).

    Attributes
    ----------
    orbits : tuple of NamedOrbit
        P1, P2, ... (most runs first).
    index : ndarray of int, shape (B,)
        Per run, the position in ``orbits`` of the orbit it approaches; -1 for a run that is
        not periodic, or whose orbit could not be refined (it stays ``periodic``).
    unrefined : int
        Periodic runs that gave no orbit (no return of the shape, or Newton did not converge).
    applies : bool
        False when the orbit theory does not hold for the runs' system (another law, pursuit
        graph, a moving beacon or several, lambda outside (0, 1)): no run is named.
    """

    orbits: tuple[NamedOrbit, ...]
    index: np.ndarray
    unrefined: int
    applies: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "index", readonly(self.index, np.int64))
        object.__setattr__(self, "orbits", tuple(self.orbits))

    def basins(self, outcome: BatchOutcome | Outcome) -> list[str]:
        """Per run: the orbit's label for a run named here, else ``outcome.basins()``
        (``[outcome.basin]`` for one run)."""
        out = [outcome.basin] if isinstance(outcome, Outcome) else outcome.basins()
        for b in np.flatnonzero(self.index >= 0).tolist():
            out[b] = self.orbits[int(self.index[b])].label
        return out

    def labels(self) -> list[str]:
        """Per run: the orbit's label, or "" for a run not named."""
        return ["" if k < 0 else self.orbits[k].label for k in self.index.tolist()]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the orbits, the unrefined count and whether the theory applies."""
        return {
            "orbits": [o.to_dict() for o in self.orbits],
            "unrefined": int(self.unrefined),
            "applies": bool(self.applies),
        }


def orbits_apply(params: PursuitParams, setup: LawSetup | None = None) -> bool:
    """Whether :func:`name_orbits` names the periodic runs of ``params`` under ``setup``.

    The orbit code (:mod:`beaconpursuit.theory.orbits`) integrates the paper's law with
    lambda in (0, 1) on the ring i -> i + 1 about one beacon at rest at ``params.beacon``:
    ``setup`` None or the paper's default system. Any other law, graph or beacons (even a
    single cycle that the closed forms hold for after a relabelling) keeps ``periodic``.
    """
    instance("params", params, PursuitParams)
    instance("setup", setup, LawSetup, or_none=True)
    if setup is not None and not (setup.is_default() and setup.beacon_of is None):
        return False
    return 0.0 < float(params.lam) < 1.0


def _shape_curve(params: PursuitParams, orbit: Any) -> FloatArray:
    from ..system.shape import shape_from_state
    from ..theory.orbits import sample_flow, shape_features

    _, states = sample_flow(params, orbit.state0, orbit.period, _CURVE_SAMPLES)
    return shape_features(shape_from_state(states, params.beacon))


def _near(params: PursuitParams, curve: FloatArray, state: FloatArray) -> float:
    """Distance of a state's shape to a sampled shape curve, over the allowed relabellings."""
    from ..system.shape import shape_from_state
    from ..theory.orbits import shape_features, shift_allowed

    target = shape_features(shape_from_state(state, params.beacon))
    best = math.inf
    for k in (k for k in range(params.n) if shift_allowed(params, k)):
        rolled = np.roll(target, k, axis=0)
        best = min(best, float(np.min(np.max(np.abs(curve - rolled), axis=(1, 2)))))
    return best


def name_orbits(
    batch: BatchResult | Trajectory,
    outcome: BatchOutcome | Outcome,
    *,
    setup: LawSetup | None = None,
    near: float = ORBIT_NEAR,
) -> OrbitNames:
    """Name every periodic run by the relative periodic orbit it approaches.

    For each run labelled ``periodic``: a seed from its frames
    (:func:`~beaconpursuit.theory.orbits.orbit_seed`), refined by Newton shooting
    (:func:`~beaconpursuit.theory.orbits.find_periodic_orbit`); orbits that are one
    (:func:`~beaconpursuit.theory.orbits.same_orbit`) are counted once, and a run whose last
    frame lies within ``near`` of a known orbit's shape curve counts for it without a
    refinement of its own. The orbits are named P1, P2, ... by the number of runs that
    approach them (ties: the shorter period first), with their Floquet multipliers' verdict.

    Parameters
    ----------
    batch : BatchResult or Trajectory
        The runs (their frames evenly spaced, long enough to hold a period twice); one
        Trajectory is a batch of one run.
    outcome : BatchOutcome or Outcome
        ``classify_batch(batch)`` (``classify(trajectory)`` for a Trajectory).
    setup : LawSetup or None
        As for :func:`classify_batch`. The orbit theory holds for the paper's law with lambda
        in (0, 1), one beacon at rest and the ring; elsewhere nothing is named
        (``applies`` False) and the runs stay ``periodic``.
    near : float
        Shape distance (:data:`ORBIT_NEAR`) within which a run counts for a known orbit.

    Returns
    -------
    OrbitNames
    """
    from ..errors import BeaconPursuitError
    from ..theory.orbits import find_periodic_orbit, floquet_multipliers, orbit_seed, same_orbit

    if isinstance(batch, Trajectory):
        instance("outcome", outcome, Outcome)
        states = np.asarray(batch.states)[:, None]
        params: Sequence[PursuitParams] = [batch.params]
        code = np.array([outcome.code])
    elif isinstance(batch, BatchResult):
        instance("outcome", outcome, BatchOutcome)
        states, params, code = batch.states, batch.params, outcome.code
    else:
        raise InvalidParameterError(
            f"`batch` must be a BatchResult or a Trajectory, got {show_value(batch)}"
        )
    near = positive("near", near)
    B = code.size
    if states.shape[1] != B:
        raise InvalidParameterError(
            f"`outcome` must hold the {states.shape[1]} runs of `batch`, got {B}"
        )
    resolved = _setup_of(batch, setup)
    index = np.full(B, -1, dtype=np.int64)
    if not all(orbits_apply(params[b], resolved) for b in range(B)):
        return OrbitNames((), index, 0, applies=False)
    periodic = np.flatnonzero(code == _PERIODIC)
    members = [params[int(b)] for b in periodic]
    times = np.asarray(batch.times)
    found: list[tuple[PursuitParams, Any, FloatArray]] = []  # (params, orbit, shape curve)
    unrefined = 0
    for b, p in zip(periodic.tolist(), members, strict=True):
        run = np.asarray(states[:, b])
        hit = next(
            (j for j, (q, _, curve) in enumerate(found)
             if q == p and _near(p, curve, run[-1]) <= near),
            None,
        )  # fmt: skip
        if hit is not None:
            index[b] = hit
            continue
        try:
            seed = orbit_seed(p, run, times)
            orbit = find_periodic_orbit(p, seed.state, seed.period, index_shift=seed.index_shift)
        except BeaconPursuitError:
            orbit = None
        if orbit is None or not orbit.converged:
            unrefined += 1
            continue
        same = next(
            (j for j, (q, o, _) in enumerate(found) if q == p and same_orbit(p, o, orbit)), None
        )
        if same is None:
            found.append((p, orbit, _shape_curve(p, orbit)))
            same = len(found) - 1
        index[b] = same
    counts = np.bincount(index[index >= 0], minlength=len(found))
    order = sorted(range(len(found)), key=lambda j: (-int(counts[j]), found[j][1].period))
    named = []
    for rank, j in enumerate(order, start=1):
        p, orbit, _ = found[j]
        try:
            fl = floquet_multipliers(p, orbit)
            largest, stable = fl.largest, fl.stable
        except BeaconPursuitError:  # the monodromy cannot be integrated: no verdict
            largest, stable = math.nan, False
        named.append(NamedOrbit(f"P{rank}", orbit, largest, stable, int(counts[j])))
    remap = np.full(max(len(found), 1), -1, dtype=np.int64)
    remap[np.asarray(order, dtype=np.int64)] = np.arange(len(order))
    index = np.where(index >= 0, remap[np.maximum(index, 0)], -1)
    return OrbitNames(tuple(named), index, unrefined)
