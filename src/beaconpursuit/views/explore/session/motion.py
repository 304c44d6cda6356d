"""One run of the explorer's setting, what it settled on, and its picture.

:func:`motion_of` simulates the setting and matches the end state against Theorem 1's
equilibria; the :class:`Motion` carries the frames the page plays and a line saying what the
run did. :func:`picture_png` draws the run as ``beaconpursuit run`` does.
"""

from __future__ import annotations

import dataclasses
import io
from typing import TYPE_CHECKING, Any

import numpy as np

from ....errors import BeaconPursuitError, InvalidParameterError, ScenarioError
from .equilibria import paper_params, row_label
from .scenario import scenario_of
from .setting import Setting, angle_text, format_alpha, read_only

if TYPE_CHECKING:  # pragma: no cover
    from ....files.scenario import Scenario
    from ....simulation.trajectory import Trajectory


@dataclasses.dataclass(frozen=True, eq=False)
class Motion:
    """One run from the setting's start, and what it settled on.

    Attributes
    ----------
    times : ndarray, shape (F,)
    positions : ndarray, shape (F, n, 2)
    headings : ndarray, shape (F, n)
    beacon : ndarray, shape (F, K, 2)
        Every beacon's position (K = 1).
    rho_b : ndarray, shape (F, n)
        Each agent's distance to its beacon.
    shape : ndarray, shape (F, n, 5)
        The scalar shape variables `Scalar_Shape_DEFN` of every frame, (rho_i, kappa_i,
        theta_i, rho_ib, kappa_ib) for each agent i
        (:meth:`~beaconpursuit.simulation.trajectory.Trajectory.shape_variables`: towards the
        agent's target and its own beacon; NaN for what an agent of an open chain lacks).
    status : str
        "success", "collision" or "failed" (the run's status).
    message : str
        One line for the page: what the run settled on beside Theorem 1, the collision of
        agents i and j (numbered from 1) and when, or why the run did not settle.
    settled_radius : float or None
        The mean distance to the beacon at the end, when the run settled (on a circling
        equilibrium of Theorem 1, or, where the closed forms do not apply, with distances
        constant to 1e-6 over the last tenth of the run).
    predicted_radius : float or None
        Theorem 1's rho_b of the equilibrium it settled on.
    predicted_shape : ndarray, shape (n, 5), or None
        That equilibrium's shape variables (`eqn:equilibriumValuesFromTheorem`), agent i in
        row i.
    settled_label : str or None
        E.g. ``ccw m = 2``.
    settled_m, settled_direction : int or None
        The equilibrium's canonical m and direction.
    trajectory : Trajectory
        The run itself.
    """

    times: np.ndarray
    positions: np.ndarray
    headings: np.ndarray
    beacon: np.ndarray
    rho_b: np.ndarray
    shape: np.ndarray
    status: str
    message: str
    settled_radius: float | None
    predicted_radius: float | None
    predicted_shape: np.ndarray | None
    settled_label: str | None
    settled_m: int | None
    settled_direction: int | None
    trajectory: Trajectory


_STEADY = 1e-6
"""Largest change of the beacon distances over the last tenth of a run counted as settled,
where the closed forms do not apply."""
_ALL_BRANCHES_UP_TO = 12
"""Up to this n a run that reaches no equilibrium is told whether any exists on any branch
(as ``beaconpursuit run`` does)."""


def motion_of(setting: Setting, *, frames: int | None = None) -> Motion:
    """Simulate the setting (its law setup, RK4) and say what the run settled on.

    Where the closed forms apply the end state is matched against Theorem 1's equilibria
    (:func:`~beaconpursuit.theory.equilibria.identify_equilibrium`, as ``beaconpursuit run``
    does), with the agents in pursuit order.

    Parameters
    ----------
    setting : Setting
    frames : int, optional
        At most this many frames, evenly spaced, the first and last kept (default: every
        saved frame, one every ``save_every`` steps).

    Returns
    -------
    Motion
        A collision or a solver failure is a status, not an exception.

    Raises
    ------
    ScenarioError
        As :func:`scenario_of`; or ``integrator.dt: ...`` when the step is too large for the
        motion (the command line's message).
    """
    from ....checks import integer
    from ....files.scenario import simulate_error
    from ....simulation.simulate import simulate

    scenario = scenario_of(setting)
    if frames is not None:
        frames = integer("frames", frames, 2)
    try:
        traj = simulate(**scenario.simulate_arguments())
    except BeaconPursuitError as err:
        raise ScenarioError(simulate_error(err)) from None
    if traj.status == "step_too_large":
        raise ScenarioError(f"{traj.message}; lower integrator.dt", key="integrator.dt")
    times = traj.times
    pick = slice(None)
    if frames is not None and times.size > frames:
        pick = np.unique(np.linspace(0, times.size - 1, frames).round().astype(int))
    states = traj.states[pick]
    outcome = _outcome(scenario, traj)
    return Motion(
        times=read_only(times[pick]),
        positions=read_only(states[..., :2]),
        headings=read_only(states[..., 2]),
        beacon=read_only(traj.beacon_path[pick]),
        rho_b=read_only(traj.beacon_distances()[pick]),
        shape=read_only(traj.shape_variables(pick)),
        status=traj.status,
        trajectory=traj,
        **outcome,
    )


def _outcome(scenario: Scenario, traj: Trajectory) -> dict[str, Any]:
    none: dict[str, Any] = {
        "settled_radius": None, "predicted_radius": None, "predicted_shape": None,
        "settled_label": None,
        "settled_m": None, "settled_direction": None,
    }  # fmt: skip
    if traj.status == "collision" and traj.collision is not None:
        c = traj.collision
        a, b = (int(v) for v in c.agents)
        who = f"agent {a + 1} and the beacon" if b < 0 else f"agents {a + 1} and {b + 1}"
        return {
            **none,
            "message": f"collision of {who} at t = {c.time:.6g} (distance {c.distance:.3g})",
        }
    if not traj.success:
        return {**none, "message": f"the run stopped at t = {traj.t_final:.6g}: {traj.message}"}
    distances = traj.beacon_distances()
    end = distances[-1]
    fails = scenario.setup.closed_forms_apply(scenario.params)
    if fails is not None:
        tail = distances[int(0.9 * (len(distances) - 1)) :]
        spread = float(np.max(tail) - np.min(tail))
        if spread <= _STEADY * max(1.0, float(np.max(tail))):
            return {
                **none,
                "settled_radius": float(end.mean()),
                "message": f"settled at distance {end.mean():.6f} to the beacon "
                f"(closed forms do not apply: {fails})",
            }
        return {
            **none,
            "message": f"at t = {traj.t_final:g} the distances to the beacon are "
            f"{end.min():.6g} .. {end.max():.6g}, not settled (closed forms do not apply: "
            f"{fails})",
        }
    return {**none, **_theorem1(scenario, traj, end)}


def _theorem1(scenario: Scenario, traj: Trajectory, end: np.ndarray) -> dict[str, Any]:
    from ....system.model import as_graph
    from ....theory.equilibria import find_equilibria, identify_equilibrium

    p = paper_params(scenario)
    state = traj.final_state
    order = as_graph(scenario.setup.graph, p.n).ring_order()
    if order is not None:
        state = state[list(order)]
    match = identify_equilibrium(state, p)
    eq = match.equilibrium
    if match.matched and eq is not None:
        label = row_label(eq.direction, eq.m) if all(s == 1 for s in eq.sigma) else eq.label
        settled = float(end.mean())
        predicted = np.empty_like(eq.shape)
        predicted[list(order) if order is not None else slice(None)] = eq.shape  # agent order
        return {
            "settled_radius": settled,
            "predicted_radius": float(eq.rho_b),
            "predicted_shape": read_only(predicted),
            "settled_label": label,
            "settled_m": int(eq.m) if all(s == 1 for s in eq.sigma) else None,
            "settled_direction": int(eq.direction),
            "message": f"settled on {label}, distance to the beacon {settled:.6f} "
            f"(Theorem 1: {eq.rho_b:.6f})",
        }
    reason = match.reason
    if eq is None:
        every = p.n <= _ALL_BRANCHES_UP_TO
        found = find_equilibria(p, branch="all" if every else "leftmost", limit=1)
        if not len(found):
            where = "" if every else " on the leftmost branch"
            # the table gives the reason in full; the status line says what the run did
            return {
                "message": f"no circling equilibrium exists{where} for these parameters; at "
                f"t = {traj.t_final:g} the distances to the beacon are "
                f"{end.min():.6g} .. {end.max():.6g}"
            }
    return {"message": f"no circling equilibrium reached by t = {traj.t_final:g}: {reason}"}


def picture_png(setting: Setting, motion: Motion) -> bytes:
    """The run as a PNG: the paths and the shape variables against time
    (:func:`~beaconpursuit.views.plots.plot_run`), titled with the setting's parameters and
    the run's outcome (:attr:`Motion.message`).

    Raises
    ------
    InvalidParameterError
        If ``setting`` is not a :class:`Setting` or ``motion`` not a :class:`Motion`.
    """
    from ...plots.run import plot_run

    if not isinstance(setting, Setting):
        raise InvalidParameterError(f"`setting` must be a Setting, got {type(setting).__name__}")
    if not isinstance(motion, Motion):
        raise InvalidParameterError(f"`motion` must be a Motion, got {type(motion).__name__}")
    fig = plot_run(motion.trajectory)
    fig.suptitle(f"{_title(setting)}\n{motion.message}", fontsize=10)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    return buffer.getvalue()


def _title(s: Setting) -> str:
    alpha = format_alpha(s.alpha)
    if len(alpha) > 60:
        alpha = f"per agent, mean {s.alpha_mean:.6g}"
    return (
        f"n = {s.n}, lambda = {s.lam:g}, mu = {s.mu:g}, alpha0 = {angle_text(s.alpha0)}, "
        f"alpha = {alpha}"
    )
