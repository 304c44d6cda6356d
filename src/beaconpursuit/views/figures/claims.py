r"""The paper's claims, theory beside simulation, as frozen :class:`Claim` records.

Private: used by :mod:`beaconpursuit.views.report`, which renders them. Each claim states what
the paper says, computes the theory's number with :mod:`beaconpursuit.theory` and the
simulation's with :mod:`beaconpursuit.simulation`, and says whether they agree:

* :func:`theorem1_claim`: Theorem `prop:existenceProp` sets the orbit radius rho_b; the
  Figure 2 run and runs from other seeds settle on listed equilibria, at their radius.
* :func:`stability_claim`: Theorem `THM:MAIN_Stability` (corrected, ``docs/errata.md``) against
  simulations from perturbed equilibria: returns or leaves, with the fitted rate beside the
  spectral abscissa.
* :func:`manifold_claim`: Theorem `prop:invariantManifold`: a run started on M_k stays on it
  (its residual along the run) and follows the reduced flow `eqn:dynamics_on_manifold`; and
  `prop:invariantRegionReducedDynamics`: it stays in Delta.
* :func:`asymptote_claim`: Sec. `sec:reducedDynamics`: kappa_1 approaches the asymptote, checked
  on a long run, with the first-order law kappa_1 - kappa_inf ~ c / rho_1.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..._types import KAPPA, RHO, FloatArray, wrap_angle
from .circling import SETTLE_TOL, circling_prediction
from .pure_shape import manifold_run
from .result import format_value
from .scenarios import run_scenario

if TYPE_CHECKING:  # pragma: no cover
    from ...files.scenario import Scenario
    from ...params import PursuitParams
    from ...simulation.trajectory import Trajectory
    from ...theory.equilibria import Equilibrium

__all__ = [
    "PERTURBATION",
    "SEEDS",
    "SPIRAL_HORIZON",
    "STABILITY_HORIZON",
    "Claim",
    "PerturbedRun",
    "asymptote_claim",
    "claim_table",
    "manifold_claim",
    "number_rows",
    "perturbed_run",
    "shape_deviation",
    "stability_claim",
    "theorem1_claim",
    "with_changes",
]

#: Size of the random perturbation of each coordinate (x, y, heading) of a placed equilibrium.
PERTURBATION = 1e-6
#: Horizon of the perturbed runs.
STABILITY_HORIZON = 150.0
#: Seeds of the extra Figure 2 runs (the scenario's own seed is 19).
SEEDS: tuple[int, ...] = (1, 2, 3, 4, 5, 6)
#: Horizon of the long spiral run that checks the asymptote.
SPIRAL_HORIZON = 300.0
# The fitted rate uses the part of the run where the deviation lies in this band (below it, the
# integrator's rounding; above it, the nonlinearity), after its first fifth (fast modes).
_FIT_BAND = (3e-9, 1e-3)
_FIT_SKIP = 0.2


@dataclasses.dataclass(frozen=True)
class Claim:
    """One claim of the paper with the theory's number beside the simulation's.

    Attributes
    ----------
    key : str
        Short identifier ("theorem1-radius", "stability", "manifold", "asymptote").
    title : str
    paper : str
        Where the paper makes it (labels).
    statement : str
        What the paper says.
    theory, simulation : str
        The two sides, one line each.
    agrees : bool
    header : tuple of str
    rows : tuple of tuple of str
        The evidence, one row per run or time.
    note : str
        How it was checked.
    """

    key: str
    title: str
    paper: str
    statement: str
    theory: str
    simulation: str
    agrees: bool
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    note: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        out = dataclasses.asdict(self)
        out["header"] = list(self.header)
        out["rows"] = [list(r) for r in self.rows]
        return out


def _g(value: float, digits: int = 6) -> str:
    return f"{value:.{digits}g}" if math.isfinite(value) else "n/a"


def _e(value: float) -> str:
    return f"{value:.2e}" if math.isfinite(value) else "n/a"


def with_changes(scenario: Scenario, **sections: dict[str, Any]) -> Scenario:
    """A copy of a scenario with some keys of some tables replaced (validated again)."""
    from ...files.scenario import scenario_from_dict

    data = scenario.to_dict()
    for table, changes in sections.items():
        data[table] = {**data.get(table, {}), **changes}
    return scenario_from_dict(data, source=scenario.source, default_name=scenario.name)


# -- Theorem 1 ----------------------------------------------------------------------------------


def theorem1_claim(
    trajectory: Trajectory, scenario: Scenario, *, seeds: Sequence[int] = SEEDS
) -> Claim:
    """Theorem 1's radius beside the Figure 2 run and runs of the same law from other seeds."""
    from ...theory.equilibria import find_equilibria
    from ...theory.stability import stability_report

    params = trajectory.params
    listed = find_equilibria(params)
    runs = [(scenario.seed, trajectory)]
    for seed in seeds:
        runs.append((seed, run_scenario(with_changes(scenario, initial={"seed": int(seed)}))))
    rows = []
    verdicts: dict[Any, str] = {}
    agrees = True
    main = circling_prediction(trajectory)
    for seed, traj in runs:
        pred = circling_prediction(traj)
        eq = pred.equilibrium
        final = traj.beacon_distances()[-1]
        if eq is not None and eq.key not in verdicts:
            verdicts[eq.key] = stability_report(params, eq).verdict
        if traj.status != "success":
            outcome = f"stopped: {traj.status} at t = {traj.t_final:.4g}"
        elif pred.reached and eq is not None:
            outcome = "settled" + (
                f" from t = {pred.settle_time:.4g}" if math.isfinite(pred.settle_time) else ""
            )
            agrees &= verdicts[eq.key] == "stable" and float(pred.radius_error[-1]) < SETTLE_TOL
        else:
            outcome = "not settled by t_end"
        rows.append((
            str(seed), outcome, eq.label if eq is not None else "none",
            _g(eq.rho_b, 10) if eq is not None else "n/a", _g(float(final.mean()), 10),
            _e(float(pred.radius_error[-1])), verdicts.get(eq.key, "n/a") if eq else "n/a",
        ))  # fmt: skip
    eq = main.equilibrium
    agrees &= main.reached and eq is not None
    theory = "no equilibrium reached"
    simulation = main.match.reason
    if eq is not None:
        theory = (
            f"rho_b = {eq.rho_b:.10g} for {eq.label}, one of {len(listed)} circling equilibria "
            "on the leftmost branch"
        )
        simulation = (
            f"mean rho_ib(t = {trajectory.t_final:g}) = "
            f"{trajectory.beacon_distances()[-1].mean():.10g}, max |rho_ib - rho_b| = "
            f"{main.radius_error[-1]:.2e}, settled from t = {main.settle_time:.4g}"
        )
    return Claim(
        key="theorem1-radius",
        title="Theorem 1: the circling radius is set by the control parameters",
        paper="Theorem 1, equation (26), Figure 2",
        statement=(
            "Every relative equilibrium is a circling equilibrium about the beacon, with radius "
            "rho_b = lambda / (mu lambda cos alpha_0 + mu (1 - lambda) sin kappa_ib sin alpha*) "
            "determined by the parameters, not by the initial condition."
        ),
        theory=theory,
        simulation=simulation,
        agrees=bool(agrees),
        header=(
            "seed",
            "run",
            "equilibrium (nearest)",
            "Theorem 1 rho_b",
            "simulated rho_ib",
            "max |rho_ib - rho_b|",
            "Theorem 2",
        ),
        rows=tuple(rows),
        note=(
            "Runs of the Figure 2 law (examples/circling.toml) from the scenario's seed and "
            f"from seeds {', '.join(str(s) for s in seeds)}. The equilibrium is read off the "
            "final state (identify_equilibrium) and looked up in find_equilibria; a run has "
            f"settled once every |rho_ib - rho_b| stays below {SETTLE_TOL:g}. The settled runs "
            "agree with Theorem 1 when they sit on their equilibrium's radius and that "
            "equilibrium is stable by Theorem 2 (only stable ones can be reached)."
        ),
    )


# -- Theorem 2 ----------------------------------------------------------------------------------


def shape_deviation(shape: FloatArray, eq: Equilibrium) -> FloatArray:
    """Euclidean distance of shapes (..., n, 5) from an equilibrium's shape, lengths / rho_b."""
    d = np.array(shape, dtype=float) - eq.shape
    d[..., [1, 2, 4]] = wrap_angle(d[..., [1, 2, 4]])
    d[..., [0, 3]] /= eq.rho_b
    return np.sqrt(np.sum(d**2, axis=(-2, -1)))


@dataclasses.dataclass(frozen=True, eq=False)
class PerturbedRun:
    """A simulation from a perturbed equilibrium.

    Attributes
    ----------
    equilibrium : Equilibrium
    trajectory : Trajectory
    deviation : ndarray, shape (T,)
        :func:`shape_deviation` along the run.
    rate : float
        Fitted d log(deviation) / dt in the linear regime (NaN if too short).
    outcome : {"returns", "leaves", "undecided"}
    """

    equilibrium: Equilibrium
    trajectory: Trajectory
    deviation: FloatArray
    rate: float
    outcome: str


def perturbed_run(
    params: PursuitParams,
    eq: Equilibrium,
    *,
    amplitude: float = PERTURBATION,
    horizon: float = STABILITY_HORIZON,
    seed: int = 0,
) -> PerturbedRun:
    """Simulate from ``eq`` placed about the beacon plus a seeded random perturbation."""
    from ...simulation.simulate import simulate

    rng = np.random.default_rng(seed)
    start = eq.place(params.beacon) + amplitude * rng.standard_normal((params.n, 3))
    traj = simulate(params, start, horizon, dt=0.01, save_every=5)
    dev = shape_deviation(traj.shape_variables(), eq)
    t = traj.times
    inside = (dev > _FIT_BAND[0]) & (dev < _FIT_BAND[1])
    inside[0] = True
    end = int(np.argmin(inside)) if not inside.all() else t.size
    begin = int(_FIT_SKIP * end)
    rate = math.nan
    if end - begin >= 5:
        rate = float(np.polyfit(t[begin:end], np.log(dev[begin:end]), 1)[0])
    if traj.status != "success" or float(np.max(dev)) > 100.0 * dev[0]:
        outcome = "leaves"
    elif dev[-1] < 0.1 * dev[0]:
        outcome = "returns"
    else:
        outcome = "undecided"
    return PerturbedRun(eq, traj, dev, rate, outcome)


def stability_claim(
    params: PursuitParams,
    *,
    amplitude: float = PERTURBATION,
    horizon: float = STABILITY_HORIZON,
    seed: int = 0,
) -> Claim:
    """Theorem 2's verdict for every counter-clockwise leftmost equilibrium, beside simulations."""
    from ...theory.equilibria import find_equilibria, identify_equilibrium
    from ...theory.stability import stability_report

    eqs = [eq for eq in find_equilibria(params) if eq.direction == 1]
    rows = []
    agrees = True
    tally = {"stable": 0, "unstable": 0}
    for eq in eqs:
        report = stability_report(params, eq)
        run = perturbed_run(params, eq, amplitude=amplitude, horizon=horizon, seed=seed + eq.m)
        expected = {"stable": "returns", "unstable": "leaves"}.get(report.verdict)
        ok = expected is not None and run.outcome == expected
        agrees &= ok
        if report.verdict in tally:
            tally[report.verdict] += 1
        end = identify_equilibrium(run.trajectory.final_state, params, tol=1e-4)
        where = end.equilibrium.label if end.matched and end.equilibrium else "no equilibrium"
        rows.append((
            eq.label, _g(eq.rho_b), report.verdict, _g(report.margin, 4),
            _g(run.rate, 4), run.outcome,
            f"{_e(float(run.deviation[0]))} -> {_e(float(run.deviation[-1]))}", where,
            "agrees" if ok else "disagrees",
        ))  # fmt: skip
    return Claim(
        key="stability",
        title="Theorem 2: the stability verdict against perturbed simulations",
        paper="Theorem 2, Corollaries 1 and 2, Section 5",
        statement=(
            "The conditions (40) on the characteristic polynomials P_k decide "
            "the local stability of the circling equilibria (necessary conditions in the paper; "
            "corrected at k = 0 and also sufficient, docs/errata.md)."
        ),
        theory=f"{tally['stable']} stable, {tally['unstable']} unstable of {len(eqs)} "
        "counter-clockwise equilibria of the Figure 2 law",
        simulation=(
            f"from perturbations of {amplitude:g}, every predicted-stable equilibrium is "
            "returned to and every predicted-unstable one is left"
            if agrees
            else "some perturbed runs do not do what the verdict says (see the table)"
        ),
        agrees=bool(agrees),
        header=(
            "equilibrium",
            "rho_b",
            "verdict",
            "spectral abscissa",
            "fitted rate",
            "simulation",
            "deviation t=0 -> end",
            f"at t = {horizon:g}",
            "theory vs simulation",
        ),
        rows=tuple(rows),
        note=(
            "Each equilibrium of the Figure 2 law (heterogeneous alpha_i, so the verdict and "
            "spectral abscissa come from the full dynamics in minimal coordinates, "
            "stability_report) is "
            f"placed about the beacon, every coordinate perturbed by N(0, {amplitude:g}), and "
            f"simulated to t = {horizon:g} (RK4, dt = 0.01). The deviation is the distance of "
            "the shape from the equilibrium's (angles wrapped, lengths / rho_b); the fitted rate "
            "is the slope of its logarithm in the linear regime, beside the spectral abscissa "
            "(the largest real part of the 3n - 1 shape-space eigenvalues)."
        ),
    )


# -- pure-shape manifolds --------------------------------------------------------------------------


def manifold_claim(trajectory: Trajectory, *, samples: int = 7) -> Claim:
    """The spiral run stays on M_k, in Delta, and follows the reduced flow."""
    run = manifold_run(trajectory)
    t = trajectory.times
    idx = np.unique(np.linspace(0, t.size - 1, samples).round().astype(int))
    delta = run.delta
    in_delta = bool(np.all(delta.contains(run.kappa1[1:], run.rho1[1:])))
    rows = []
    for i in idx:
        rows.append((
            _g(float(t[i]), 4), _e(float(run.distance[i])), _g(float(wrap_angle(run.kappa1[i])), 9),
            _g(float(wrap_angle(run.reduced_kappa1[i])), 9), _g(float(run.rho1[i]), 9),
            _g(float(run.reduced_rho1[i]), 9),
            "yes" if bool(delta.contains(run.kappa1[i], run.rho1[i])) else "no",
        ))  # fmt: skip
    residual = float(np.max(run.distance))
    agrees = residual < 1e-8 and run.kappa1_error < 1e-6 and run.rho1_error < 1e-6 and in_delta
    return Claim(
        key="manifold",
        title="Theorems 3 and 4: the run stays on M_k, follows the reduced flow, stays in Delta",
        paper="Theorem 3, equation (80), Theorem 4, Figure 4",
        statement=(
            "M_k is invariant, with the 2-dimensional reduced dynamics (80);"
            " when D_k <= 0 the region Delta = (k pi/n, k pi/n + pi) x (0, inf) is positively "
            "invariant."
        ),
        theory=(
            f"on M_{run.k} the shape stays on the manifold (residual 0) and (kappa_1, rho_1) follow"
            f" the reduced flow (80); D_{run.k} = {delta.margin:.6g} <= 0, so Delta is "
            "invariant"
        ),
        simulation=(
            f"max manifold residual {residual:.2e}; max |kappa_1 full - reduced| = "
            f"{run.kappa1_error:.2e} rad, max |rho_1 full / reduced - 1| = {run.rho1_error:.2e}; "
            f"kappa_1 in Delta for all t > 0: {'yes' if in_delta else 'no'}"
        ),
        agrees=bool(agrees),
        header=(
            "t",
            "M_k residual",
            "kappa_1 (run)",
            "kappa_1 (reduced)",
            "rho_1 (run)",
            "rho_1 (reduced)",
            "in Delta",
        ),
        rows=tuple(rows),
        note=(
            "The Figure 4 scenario (examples/spiral.toml) starts on M_2; the residual is "
            "manifold_distance of the simulated shape; the reduced flow is integrated from the "
            "same (kappa_1, rho_1) with DOP853 (rtol 1e-12). The start sits on Delta's edge "
            "kappa_1 = k pi/n + pi, where the flow points inwards."
        ),
    )


def asymptote_claim(scenario: Scenario, *, horizon: float = SPIRAL_HORIZON) -> Claim:
    """kappa_1 -> kappa_inf on a long spiral run, with the first-order law c / rho_1."""
    from ...system.shape import shape_from_state
    from ...theory.pure_shape import a6_angles, asymptote, manifold_membership

    params = scenario.params
    k = manifold_membership(shape_from_state(scenario.initial.state, params.beacon)).k
    dt = float(scenario.integrator["dt"])
    every = max(1, round(horizon / dt / 3000))
    long = with_changes(scenario, time={"t_end": float(horizon)},
                        integrator={"save_every": every})  # fmt: skip
    traj = run_scenario(long)
    shape = traj.shape_variables()
    asym = asymptote(params, k)
    nu, lam = params.speed_common, params.lam
    c = 2 * lam * nu * math.cos(asym.pitch) * math.sin(k * math.pi / params.n) / asym.rate
    kappa1 = shape[:, 0, KAPPA]
    rho1 = shape[:, 0, RHO]
    gap = wrap_angle(kappa1 - asym.kappa1)
    times = [t for t in (1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0) if t <= horizon]
    rows = []
    for t in times:
        i = int(np.searchsorted(traj.times, t))
        rows.append((_g(t, 4), _g(float(kappa1[i]), 9), _e(float(gap[i])), _g(float(rho1[i]), 6),
                     _g(float(gap[i] * rho1[i]), 5)))  # fmt: skip
    gaps = np.abs([gap[int(np.searchsorted(traj.times, t))] for t in times])
    shrinking = bool(np.all(np.diff(gaps) < 0))
    product = float(gap[-1] * rho1[-1])
    start = int(0.8 * traj.times.size)
    speed = float(
        np.polyfit(traj.times[start:], traj.beacon_distances()[start:].mean(axis=1), 1)[0]
    )
    agrees = (
        traj.success and shrinking and abs(product / c - 1) < 0.02
        and abs(speed / asym.radial_speed - 1) < 0.02
    )  # fmt: skip
    gamma, a_plus, _ = a6_angles(params, k)
    return Claim(
        key="asymptote",
        title="Sec. 7: kappa_1 approaches the asymptote gamma_{k,n} pi + alpha_0^+",
        paper="Section 7, equation (87), Figure 5",
        statement=(
            "When cos(gamma_{k,n} pi - alpha_0^+) cos(gamma_{k,n} pi + alpha_0^-) <= 0, "
            "trajectories in Delta spiral out with kappa_1 approaching gamma_{k,n} pi + alpha_0^+ "
            "(+ pi when cos(gamma_{k,n} pi + alpha_0^-) < 0); for Figure 5, 5 pi/6."
        ),
        theory=(
            f"kappa_inf = {asym.kappa1:.10g} (gamma pi + alpha_0^+ = "
            f"{gamma * math.pi + a_plus:.10g}); first order: kappa_1 - kappa_inf ~ c / rho_1, "
            f"c = {c:.5g}; d rho_ib/dt -> {asym.radial_speed:.5g}"
        ),
        simulation=(
            f"kappa_1(t = {horizon:g}) = {kappa1[-1]:.10g} ({gap[-1]:.2e} from kappa_inf), "
            f"(kappa_1 - kappa_inf) rho_1 = {product:.5g}; d rho_ib/dt = {speed:.5g} over the "
            "last fifth"
        ),
        agrees=bool(agrees),
        header=("t", "kappa_1", "kappa_1 - kappa_inf", "rho_1", "(kappa_1 - kappa_inf) rho_1"),
        rows=tuple(rows),
        note=(
            f"The Figure 4 scenario run to t = {horizon:g}. The approach is algebraic, not "
            "exponential: for large rho_1 the kappa_1 equation is -nu mu |Z| sin(kappa_1 - "
            "kappa_inf) + (2 lambda nu / rho_1) cos(kappa_1 - k pi/n) sin(k pi/n), whose balance "
            "gives c = 2 lambda nu cos(kappa_inf - k pi/n) sin(k pi/n) / (nu mu |Z|) (a first-"
            "order estimate, not in the paper). Agreement: the gap shrinks at every listed time, "
            "(kappa_1 - kappa_inf) rho_1 is within 2 % of c and the radial speed within 2 % of "
            f"sin(kappa_inf - k pi/n) = {asym.radial_speed:.5g}."
        ),
    )


def claim_table(claims: Sequence[Claim]) -> list[list[str]]:
    """One summary row per claim: title, paper, theory, simulation, verdict."""
    return [
        [c.title, c.paper, c.theory, c.simulation, "agrees" if c.agrees else "disagrees"]
        for c in claims
    ]


def number_rows(numbers: Any, meanings: Any) -> list[list[str]]:
    """Rows (key, value, meaning) of a figure's numbers."""
    return [[k, format_value(v), meanings[k]] for k, v in numbers.items()]
