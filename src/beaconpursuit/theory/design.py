r"""Design: a wanted circling orbit -> parameters whose equilibrium is it, stable, best margin.

Given n agents, an orbit radius R about the beacon and the robots' limits, :func:`design_orbit`
returns parameters of the beacon-referenced CB law whose leftmost-branch circling equilibrium
(Theorem `prop:existenceProp`, A1-A4) has radius R, is locally exponentially stable (the
corrected Theorem `THM:MAIN_Stability`) with the largest margin found, and respects the limits.

The two facts it rests on (`eqn:equilibriumValuesFromTheorem` and the remark after the
corollaries):

* rho_b = 1 / (mu a) with a = cos alpha_0 + (1/lambda - 1) sin alpha* of `abcd_DEFN`, which does
  not involve mu, so once (lambda, alpha, alpha_0, m) are chosen, mu = 1 / (a R) puts the orbit at
  radius R;
* the eigenvalues scale with mu and with the speed nu, and stability does not depend on either.
  The margin at radius R is therefore nu s(lambda, alpha, alpha_0, m, n) / (a R), where s is the
  margin at mu = nu = 1; that is what the search maximises (most negative largest real part).

On the orbit every agent turns at nu / R (its angular speed about the beacon), which must not
exceed the robots' maximum turn rate. An optional gain limit mu <= mu_max becomes a >= 1 / (R
mu_max).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import optimize

from ..checks import integer, positive, real
from ..errors import InfeasibleDesignError, InvalidParameterError, show_value
from ..params import PursuitParams
from .assumptions import open_lambda
from .equilibria import Equilibrium, evaluate_candidate
from .stability import DEFAULT_TOL, StabilityReport, stability_margin, stability_report
from .stability import kernels as _kern

__all__ = ["SAVED_POINTS_PER_ORBIT", "Design", "InfeasibleDesignError", "design_orbit"]

SAVED_POINTS_PER_ORBIT = 64
"""Fewest saved frames per revolution of a designed scenario's orbit (its ``save_every``)."""

# Width of the grid over each free angle, and of lambda, before the local refinement.
_GRID_ANGLES = 72
_GRID_LAM = 9
# Refinement: Nelder-Mead from this many best grid points (over every m together).
_STARTS = 4


@dataclasses.dataclass(frozen=True, eq=False)
class Design:
    """Parameters whose circling equilibrium is the requested orbit, with its prediction.

    Attributes
    ----------
    params : PursuitParams
        A1-A4 (common lam, mu, alpha, alpha0, speed).
    m : int
        Leftmost-branch label (kappa_i = m pi / n); agent i+1 sits 2 m pi / n counter-clockwise
        of agent i about the beacon.
    equilibrium : Equilibrium
        The predicted circling equilibrium (radius ``equilibrium.rho_b`` = ``radius``).
    margin : float
        The spectral abscissa: the largest real part of its 3n - 1 shape-space eigenvalues
        (1/time), < 0; also :attr:`spectral_abscissa`.
    report : StabilityReport
    radius : float
    turn_rate : float
        nu / R, the turn rate on the orbit.
    free : tuple of str
        The parameters that were searched.
    status : str
        "optimal" (refined optimum of the search).
    """

    params: PursuitParams
    m: int
    equilibrium: Equilibrium
    margin: float
    report: StabilityReport
    radius: float
    turn_rate: float
    free: tuple[str, ...]
    status: str = "optimal"

    @property
    def direction(self) -> int:
        """+1 counter-clockwise, -1 clockwise."""
        return self.equilibrium.direction

    @property
    def spectral_abscissa(self) -> float:
        """:attr:`margin` by its name: the largest real part of the shape-space eigenvalues."""
        return self.margin

    @property
    def decay_per_orbit(self) -> float:
        """exp(2 pi margin R / nu): the factor a perturbation shrinks by in one orbit."""
        return math.exp(2.0 * math.pi * self.margin / self.turn_rate)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form; ``"margin"`` repeats ``"spectral_abscissa"`` (a deprecated alias)."""
        return {
            "params": self.params.to_dict(),
            "m": self.m,
            "direction": self.direction,
            "radius": self.radius,
            "turn_rate": self.turn_rate,
            "spectral_abscissa": self.margin,
            "margin": self.margin,
            "decay_per_orbit": self.decay_per_orbit,
            "free": list(self.free),
            "status": self.status,
            "equilibrium": self.equilibrium.to_dict(),
        }

    def initial_state(self, *, perturbation: float = 0.01, seed: int = 0) -> npt.NDArray[Any]:
        """The predicted equilibrium placed about the beacon, perturbed, shape (n, 3).

        Positions move by ``perturbation * radius`` and headings by ``perturbation`` radians
        (Gaussian, seeded).
        """
        rng = np.random.default_rng(seed)
        state = self.equilibrium.place(self.params.beacon)
        noise = rng.normal(size=state.shape)
        noise[:, :2] *= self.radius
        return state + float(perturbation) * noise

    def to_scenario_toml(
        self,
        *,
        name: str = "designed-orbit",
        t_end: float | None = None,
        dt: float | None = None,
        method: str = "rk4",
        save_every: int | None = None,
        perturbation: float = 0.01,
        seed: int = 0,
    ) -> str:
        """A TOML scenario (``docs/scenario.md``) that starts near the orbit and converges to it.

        Parameters
        ----------
        name : str
        t_end : float or None
            Default: long enough for the perturbation to decay to ~1e-10 at the predicted
            margin (ln(perturbation / 1e-10) / abs(margin), and at least 20 orbits), rounded up to
            a whole number of steps.
        dt : float or None
            Default: the smaller of 0.01 R / nu (1/100 rad of orbit per step) and 0.05 over the
            fastest eigenvalue.
        method : str
            Integrator name (``simulate``'s registry).
        save_every : int or None
            Keep every this many steps. Default: as many as keep at least
            :data:`SAVED_POINTS_PER_ORBIT` frames per revolution of the orbit, so that the
            drawn polyline of the orbit stays within 0.2 % of its radius (the sagitta
            R (1 - cos(pi / 64)) of each chord).
        perturbation : float
            Relative size of the initial perturbation (see :meth:`initial_state`).
        seed : int
            Seed of the perturbation (written out as an explicit state).

        Returns
        -------
        str
        """
        fastest = float(np.max(np.abs(self.report.spectrum)))
        if dt is None:
            dt = min(0.01 / self.turn_rate, 0.05 / max(fastest, 1e-300))
            dt = float(f"{dt:.1g}")
        if t_end is None:
            t_decay = math.log(max(perturbation, 1e-12) / 1e-10) / abs(self.margin)
            t_end = max(t_decay, 20 * 2 * math.pi / self.turn_rate)
        steps = math.ceil(float(t_end) / dt - 1e-9)
        t_end = steps * dt
        if save_every is None:
            steps_per_orbit = 2.0 * math.pi / (self.turn_rate * dt)
            save_every = max(1, math.floor(steps_per_orbit / SAVED_POINTS_PER_ORBIT))
        p = self.params
        state = self.initial_state(perturbation=perturbation, seed=seed)
        rows = ",\n".join(f"  [{x!r}, {y!r}, {h!r}]" for x, y, h in state.tolist())
        return (
            f"# Designed by beaconpursuit.theory.design.design_orbit: n = {p.n}, radius R = "
            f"{self.radius!r},\n# m = {self.m}, predicted margin {self.margin:.6g} 1/time, "
            f"turn rate on the orbit {self.turn_rate:.6g}.\n"
            f'name = "{name}"\n'
            f'description = "circling orbit of radius {self.radius:g} about the beacon, '
            f'm = {self.m}"\n\n'
            "[params]\n"
            f"n = {p.n}\n"
            f"lam = {p.lam!r}\n"
            f"mu = {p.mu_common!r}\n"
            f"alpha = {float(p.alpha[0])!r}\n"
            f"alpha0 = {p.alpha0!r}\n"
            f"speed = {p.speed_common!r}\n"
            f"beacon = [{float(p.beacon[0])!r}, {float(p.beacon[1])!r}]\n\n"
            "[initial]\n"
            'kind = "explicit"\n'
            f"state = [\n{rows},\n]\n\n"
            "[time]\n"
            f"t_end = {t_end!r}\n\n"
            "[integrator]\n"
            f'method = "{method}"\n'
            f"dt = {dt!r}\n"
            f"save_every = {int(save_every)}\n"
        )


def _candidate_ms(n: int, m: int | None, direction: int | None) -> list[int]:
    if m is not None:
        integer("m", m)
        mm = int(m) % (2 * n)
        if mm in (0, n):
            raise InvalidParameterError(
                f"`m` = {m} gives sin(m pi / n) = 0: no circling equilibrium (condition (22) of "
                "the paper fails: each agent would sit on the agent it pursues)"
            )
        s = 1 if mm < n else -1
        if direction is not None and direction != s:
            raise InvalidParameterError(
                f"`m` = {m} is a {'counter-' if s > 0 else ''}clockwise equilibrium "
                f"(m mod 2n {'<' if s > 0 else '>'} n), but `direction` = {direction}"
            )
        if math.gcd(mm, n) != 1:
            raise InvalidParameterError(
                f"`m` = {m} puts agents i and i + {n // math.gcd(mm, n)} at one point of the "
                f"orbit (gcd(m, n) = {math.gcd(mm, n)} > 1): a collision"
            )
        return [mm]
    if direction is None:
        direction = 1
    if direction not in (1, -1):
        raise InvalidParameterError(f"`direction` must be +1 or -1, got {show_value(direction)}")
    base = [k for k in range(1, n) if math.gcd(k, n) == 1]
    return base if direction > 0 else [2 * n - k for k in base]


def design_orbit(
    n: int,
    radius: float,
    *,
    m: int | None = None,
    direction: int | None = None,
    lam: float | None = None,
    alpha0: float | None = None,
    alpha: float | None = None,
    speed: float = 1.0,
    max_turn_rate: float | None = None,
    max_gain: float | None = None,
    beacon: npt.ArrayLike = (0.0, 0.0),
    lam_bounds: tuple[float, float] = (0.05, 0.95),
) -> Design:
    """Parameters whose circling equilibrium has radius ``radius``, stable with the best margin.

    The free parameters among (alpha, alpha0, lam) are searched on a grid of the closed-form
    margin (vectorised, compiled) for every admissible m, then refined by Nelder-Mead; mu is
    solved for from rho_b = 1 / (mu a).

    Parameters
    ----------
    n : int
        Number of agents, >= 2.
    radius : float
        Orbit radius R about the beacon, > 0.
    m : int, optional
        Formation spacing (leftmost-branch label, kappa_i = m pi / n; agent i+1 sits
        2 m pi / n counter-clockwise of agent i). None: every m with gcd(m, n) = 1 of the
        direction.
    direction : {+1, -1}, optional
        Counter-clockwise (default) or clockwise; implied by ``m`` when given.
    lam, alpha0, alpha : float, optional
        Fix these; the others are searched. A fixed ``lam`` must lie in the open interval
        (0, 1), the setting of Theorem 2; a searched one stays inside ``lam_bounds``.
    speed : float
        The robots' (common, constant) speed nu.
    max_turn_rate : float, optional
        Largest turn rate the robots can hold; on the orbit it is nu / R.
    max_gain : float, optional
        Largest gain mu allowed.
    beacon : array_like, shape (2,)
    lam_bounds : (float, float)
        Search interval of lambda when it is free, inside (0, 1).

    Returns
    -------
    Design

    Raises
    ------
    InvalidParameterError
        For a malformed argument.
    InfeasibleDesignError
        If the limits exclude the orbit (nu / R > max_turn_rate), or no searched parameters give
        a stable equilibrium; the message says why.

    Examples
    --------
    >>> d = design_orbit(5, 2.0, lam=0.5)
    >>> round(d.equilibrium.rho_b, 12), d.report.verdict, d.margin < 0
    (2.0, 'stable', True)
    """
    n = integer("n", n, 2)
    n = int(n)
    R = positive("radius", radius)
    nu = positive("speed", speed)
    w_max = positive("max_turn_rate", max_turn_rate, or_none=True)
    mu_max = positive("max_gain", max_gain, or_none=True)
    turn = nu / R
    if w_max is not None and turn > w_max:
        raise InfeasibleDesignError(
            f"the orbit needs turn rate speed / radius = {turn:.6g}, more than "
            f"`max_turn_rate` = {w_max:.6g}: choose radius >= speed / max_turn_rate = "
            f"{nu / w_max:.6g} or a lower speed"
        )
    lo, hi = (float(v) for v in lam_bounds)
    if not 0.0 < lo < hi < 1.0:
        raise InvalidParameterError(
            f"`lam_bounds` must satisfy 0 < lo < hi < 1, got {show_value(tuple(lam_bounds))}"
        )
    fixed = {
        "lam": None if lam is None else open_lambda("The orbit design (Theorem 2)", lam),
        "alpha0": real("alpha0", alpha0, or_none=True),
        "alpha": real("alpha", alpha, or_none=True),
    }
    free = tuple(k for k in ("alpha", "alpha0", "lam") if fixed[k] is None)
    a_min = 0.0 if mu_max is None else 1.0 / (R * mu_max)
    ms = _candidate_ms(n, m, direction)

    def objective(lam_: Any, al: Any, a0: Any, mm: int) -> Any:
        """nu * margin(mu=1) / (a R): the margin at the designed mu; inf where infeasible."""
        r = stability_margin(lam_, 1.0, al, a0, mm, n)
        L = np.asarray(lam_, dtype=float)
        a = np.cos(a0) + (1.0 / L - 1.0) * np.sin(_alpha_star_ccw(al, mm, n))
        val = nu * r.margin / (np.where(a > 0, a, 1.0) * R)
        return np.where(r.exists & (a > a_min), val, np.inf)

    def point(lam_: float, al: float, a0: float, mm: int) -> float:
        g = _kern.margin_scalar(lam_, al, a0, mm, n)[0]
        a = math.cos(a0) + (1.0 / lam_ - 1.0) * math.sin(float(_alpha_star_ccw(al, mm, n)))
        return nu * g / (a * R) if math.isfinite(g) and a > a_min else math.inf

    grids = {
        "alpha": np.linspace(-math.pi, math.pi, _GRID_ANGLES, endpoint=False),
        "alpha0": np.linspace(-math.pi, math.pi, _GRID_ANGLES, endpoint=False),
        "lam": np.linspace(lo, hi, _GRID_LAM),
    }
    axes = [grids[k] if fixed[k] is None else np.array([float(fixed[k])]) for k in
            ("lam", "alpha", "alpha0")]  # fmt: skip
    L, A, A0 = (g.ravel() for g in np.meshgrid(*axes, indexing="ij"))
    starts = []
    for mm in ms:
        vals = objective(L, A, A0, mm)
        for idx in np.argsort(vals)[:_STARTS]:
            if np.isfinite(vals[idx]):
                starts.append(
                    (float(vals[idx]), mm, {"lam": L[idx], "alpha": A[idx], "alpha0": A0[idx]})
                )
    starts.sort(key=lambda t: t[0])
    best: tuple[float, float, float, float, int] | None = None
    for _, mm, x0 in starts[:_STARTS]:
        cand = _refine(point, x0, free, fixed, mm, lo, hi)
        if best is None or cand[0] < best[0]:
            best = (*cand, mm)
    if best is None or not best[0] < -DEFAULT_TOL:
        why = (
            "no admissible point"
            if best is None
            else f"the best margin found, {best[0]:.3g}, is not below -{DEFAULT_TOL:g}"
        )
        hint = ""
        if alpha0 is not None and abs(math.sin(float(alpha0))) < 1e-9:
            hint = (
                "; with sin(alpha0) = 0 the beacon term is stationary to first order, so a "
                "translation of the formation is neutral (eigenvalues +-j speed/radius)"
            )
        if mu_max is not None:
            hint += f"; the gain limit needs a >= {a_min:.3g}"
        raise InfeasibleDesignError(
            f"no stable circling equilibrium of radius {R:g} for n = {n}, m in {ms}, "
            f"fixed { ({k: v for k, v in fixed.items() if v is not None}) } "
            f"(free: {list(free)}): {why}{hint}"
        )
    _, lam_b, al_b, a0_b, m_b = best
    a = math.cos(a0_b) + (1.0 / lam_b - 1.0) * math.sin(float(_alpha_star_ccw(al_b, m_b, n)))
    mu = 1.0 / (a * R)
    params = PursuitParams.from_common(
        n, lam=lam_b, mu=mu, alpha0=_wrap(a0_b), alpha=_wrap(al_b), speed=nu, beacon=beacon
    )
    eq = evaluate_candidate(params, (1,) * n, m_b)
    if not isinstance(eq, Equilibrium):  # pragma: no cover - the search only keeps existing ones
        raise InfeasibleDesignError(f"the designed equilibrium does not exist: {eq.reason}")
    report = stability_report(params, eq)
    if report.verdict != "stable":  # pragma: no cover - the objective is this margin
        raise InfeasibleDesignError(f"the design is not stable: {report.message}")
    return Design(params, eq.m, eq, report.margin, report, R, turn, free)


def _wrap(a: float) -> float:
    return float((a + math.pi) % (2 * math.pi) - math.pi)


def _alpha_star_ccw(alpha: Any, m: int, n: int) -> Any:
    """alpha* of the counter-clockwise frame (the mirror image for a clockwise m)."""
    mm = m % (2 * n)
    if mm < n:
        return mm * np.pi / n - np.asarray(alpha)
    return (2 * n - mm) * np.pi / n + np.asarray(alpha)


def _refine(objective, x0, free, fixed, mm, lo, hi):
    """Nelder-Mead on the free parameters; lambda through a logistic map into (lo, hi)."""

    def unpack(z: Any) -> tuple[float, float, float]:
        vals = dict(x0)
        for key, zi in zip(free, z, strict=True):
            vals[key] = lo + (hi - lo) / (1.0 + math.exp(-zi)) if key == "lam" else zi
        for key, v in fixed.items():
            if v is not None:
                vals[key] = float(v)
        return vals["lam"], vals["alpha"], vals["alpha0"]

    def f(z: Any) -> float:
        lam_, al, a0 = unpack(z)
        return objective(lam_, al, a0, mm)

    start = []
    for key in free:
        if key == "lam":
            t = (x0["lam"] - lo) / (hi - lo)
            t = min(max(t, 1e-6), 1 - 1e-6)
            start.append(math.log(t / (1 - t)))
        else:
            start.append(x0[key])
    if not free:
        lam_, al, a0 = unpack([])
        return f([]), lam_, al, a0
    res = optimize.minimize(
        f, np.array(start), method="Nelder-Mead",
        options={"xatol": 1e-7, "fatol": 1e-12, "maxiter": 4000},
    )  # fmt: skip
    z = res.x if res.fun <= f(np.array(start)) else np.array(start)
    lam_, al, a0 = unpack(z)
    return f(z), lam_, al, a0
