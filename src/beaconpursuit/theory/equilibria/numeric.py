r"""Numeric relative equilibria and their stability, for any system of the law family with
beacons at rest (private; import the names from :mod:`beaconpursuit.theory.equilibria`).

Theorem 1 and Theorem 2 hold for the paper's law, lambda in (0, 1), one beacon at rest and one
cycle through all agents. For any other member of the family (a user law, lambda = 0 or 1, a
chain or several cycles, several beacons at rest) the field of
:func:`~beaconpursuit.system.field.closed_loop_rhs` is all there is, and this module works
from it alone.

A *relative equilibrium* is a state at which every shape variable is stationary: for each
agent i with a target s(i), the distance rho_i, the bearing kappa_i of s(i) and the relative
heading h_{s(i)} - h_i (which with rho_i and kappa_i fixes the paper's theta_{s(i)}); for every
agent, the distance rho_ib and the bearing kappa_ib of its own beacon. With a constant positive
speed, rho_ib and kappa_ib stationary make agent i circle its beacon at the rate
omega_i = dh_i/dt, and the relative heading makes the rates of i and s(i) equal: each group of
agents linked by pursuit turns rigidly at one rate about its beacon. A group whose agents
reference beacons at different places has no such state (the link's bearing turns with the
headings), and Newton says so by not converging.

:func:`relative_equilibrium` solves for it by Gauss-Newton (Levenberg-Marquardt,
:func:`scipy.optimize.least_squares`) on the rates of the shape variables, in polar
coordinates about each agent's beacon with one angle per group held (the rotation about the
beacon is a symmetry). :func:`numeric_stability` linearises the full field in the frame that
turns with each group and removes the symmetry's zero eigenvalues.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import optimize

from ..._types import FloatArray
from ...checks import instance, integer, positive, readonly
from ...errors import CoincidentAgentsError, InvalidParameterError, ShapeError
from ...params import PursuitParams
from ...system.beacons import Fixed
from ...system.field import closed_loop_rhs
from ...system.laws import LawSetup, Resolved

__all__ = [
    "DEFAULT_STABILITY_TOL",
    "DEFAULT_STEP",
    "NumericEquilibrium",
    "NumericStability",
    "numeric_stability",
    "relative_equilibrium",
]

#: Relative step of the central differences (the Jacobians of Newton and of the stability):
#: about the cube root of machine epsilon, where truncation (h^2) and rounding (eps / h) errors
#: balance for a field evaluated to full precision.
DEFAULT_STEP = 1e-6

#: Default half-width of the "marginal" band of the spectral abscissa (1/time), as
#: :data:`beaconpursuit.theory.stability.DEFAULT_TOL`.
DEFAULT_STABILITY_TOL = 1e-7

# Residual returned where a trial point leaves the domain (agents on each other or on their
# beacon): large and finite, so that Levenberg-Marquardt steps back. The compiled field raises
# ZeroDivisionError for two agents at one point, closed_loop_rhs ShapeError for a state that
# overflowed.
_OUTSIDE = 1e6
_OUTSIDE_ERRORS = (ShapeError, ZeroDivisionError, FloatingPointError)


@dataclasses.dataclass(frozen=True, eq=False)
class NumericEquilibrium:
    """A relative equilibrium found by Newton, or the point where Newton stopped.

    Attributes
    ----------
    state : ndarray, shape (n, 3)
        (x, y, heading) of each agent, headings wrapped to [-pi, pi).
    rates : ndarray, shape (n,)
        Turning rate dh_i/dt of each agent (1/time, counter-clockwise positive): the angular
        speed of its circle about its beacon.
    radius : ndarray, shape (n,)
        Distance rho_ib of each agent from its beacon.
    groups : tuple of tuple of int
        The agents linked by pursuit (the weakly connected parts of the graph, 0-based): each
        turns at one rate.
    residual : float
        Largest rate of a shape variable, relative to the time scale of the orbit (the rates of
        rho_i and rho_ib divided by them, times the mean radius over the mean speed).
    converged : bool
        True when ``residual`` <= ``tol``.
    iterations : int
        Steps of the solver (evaluations of the residual; each takes one Jacobian at most).
    tol : float
        The tolerance on ``residual``.
    message : str
        One line: what was found, or why Newton stopped.
    """

    state: FloatArray
    rates: FloatArray
    radius: FloatArray
    groups: tuple[tuple[int, ...], ...]
    residual: float
    converged: bool
    iterations: int
    tol: float
    message: str

    @property
    def n(self) -> int:
        """Number of agents."""
        return int(self.state.shape[0])

    @property
    def omega(self) -> float:
        """The common turning rate of every agent (1/time, counter-clockwise positive).

        Raises
        ------
        InvalidParameterError
            If the groups turn at different rates (see :attr:`rates`).
        """
        spread = float(np.ptp(self.rates))
        if spread > 1e-9 * max(1.0, float(np.max(np.abs(self.rates)))):
            raise InvalidParameterError(
                f"the agents turn at different rates (spread {spread:.3g}); see `rates`"
            )
        return float(np.mean(self.rates))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "state": self.state.tolist(),
            "rates": self.rates.tolist(),
            "radius": self.radius.tolist(),
            "groups": [list(g) for g in self.groups],
            "residual": self.residual,
            "converged": self.converged,
            "iterations": self.iterations,
            "tol": self.tol,
            "message": self.message,
        }


@dataclasses.dataclass(frozen=True, eq=False)
class NumericStability:
    """The linearisation of the full field at a relative equilibrium, in the turning frame.

    Attributes
    ----------
    eigenvalues : ndarray of complex, shape (3n - S,)
        The spectrum without the symmetry's eigenvalues, sorted by decreasing real part.
    symmetry_eigenvalues : ndarray of complex, shape (S,)
        The eigenvalues on the rotations of the groups about their beacons (one per group whose
        agents share a beacon position): zero up to the differences' error.
    spectral_abscissa : float
        Largest real part of ``eigenvalues`` (1/time).
    verdict : {"stable", "marginal", "unstable"}
        ``spectral_abscissa`` below -tol, within +-tol, above tol.
    tol : float
        Half-width of the marginal band.
    step : float
        Relative step of the central differences.
    symmetry_residual : float
        norm(J V) / norm(J) for the orthonormal rotation generators V: ~0 when the field is
        invariant under those rotations and the point is an equilibrium.
    jacobian : ndarray, shape (3n, 3n)
        The Jacobian J in the turning frame, in the order of the state's flat (n, 3) layout.
    """

    eigenvalues: npt.NDArray[np.complex128]
    symmetry_eigenvalues: npt.NDArray[np.complex128]
    spectral_abscissa: float
    verdict: str
    tol: float
    step: float
    symmetry_residual: float
    jacobian: FloatArray

    @property
    def stable(self) -> bool:
        """True when every eigenvalue but the symmetry's has real part below -tol."""
        return self.verdict == "stable"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (eigenvalues as [re, im] pairs; the Jacobian left out)."""

        def pairs(v: Any) -> list[list[float]]:
            return [[float(z.real), float(z.imag)] for z in v]

        return {
            "eigenvalues": pairs(self.eigenvalues),
            "symmetry_eigenvalues": pairs(self.symmetry_eigenvalues),
            "spectral_abscissa": self.spectral_abscissa,
            "verdict": self.verdict,
            "tol": self.tol,
            "step": self.step,
            "symmetry_residual": self.symmetry_residual,
        }


# -- the system at rest ------------------------------------------------------------------------


class _System:
    """The resolved setup with its beacons' positions and the pursuit groups."""

    def __init__(self, params: PursuitParams, setup: LawSetup | None) -> None:
        instance("params", params, PursuitParams)
        instance("setup", setup, LawSetup, or_none=True)
        self.params = params
        self.setup = setup or LawSetup()
        self.resolved: Resolved = self.setup.resolve(params)
        r = self.resolved
        for k, b in enumerate(r.beacons):
            if not (isinstance(b, Fixed) or b.velocity_bound() == 0.0):
                which = "the beacon" if len(r.beacons) == 1 else f"beacon {k + 1}"
                raise InvalidParameterError(
                    f"a relative equilibrium needs beacons at rest; {which} moves ({b.kind})"
                )
        self.n = params.n
        self.succ = np.asarray(r.successor, dtype=np.int64)
        self.linked = np.flatnonzero(self.succ >= 0)
        self.anchor = r.beacon_path([0.0])[0][r.beacon_of]  # (n, 2): each agent's beacon
        self.groups = _groups(self.succ)
        self.first = np.array([g[0] for g in self.groups])
        self.free_phase = np.setdiff1d(np.arange(self.n), self.first)

    def check_apart(self, state: FloatArray) -> None:
        """Raise where an agent sits on its target or its beacon (a shape variable is
        undefined there)."""
        i, j = self.linked, self.succ[self.linked]
        rho = np.hypot(*(state[j, :2] - state[i, :2]).T)
        rho_b = np.hypot(*(self.anchor - state[:, :2]).T)
        if (rho <= 0).any():
            a = int(i[np.argmin(rho)])
            raise CoincidentAgentsError(
                f"agent {a + 1} sits on its target, agent {int(self.succ[a]) + 1}: its bearing "
                "is undefined"
            )
        if (rho_b <= 0).any():
            a = int(np.argmin(rho_b))
            raise CoincidentAgentsError(
                f"agent {a + 1} sits on its beacon: the bearing of the beacon is undefined"
            )

    def field(self, states: FloatArray) -> FloatArray:
        return closed_loop_rhs(0.0, states, self.params, self.setup)

    # polar coordinates about each agent's beacon: (log r, phi, h - phi) per agent
    def polar(self, state: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        rel = state[:, :2] - self.anchor
        r = np.hypot(rel[:, 0], rel[:, 1])
        if (r <= 0).any():
            i = int(np.argmin(r))
            raise ShapeError(f"agent {i + 1} sits on its beacon: its bearing is undefined")
        phi = np.arctan2(rel[:, 1], rel[:, 0])
        return np.log(r), phi, state[:, 2] - phi

    def pack(self, state: FloatArray) -> tuple[FloatArray, FloatArray]:
        q, phi, psi = self.polar(state)
        return np.concatenate([q, phi[self.free_phase], psi]), phi[self.first]

    def unpack(self, u: FloatArray, held: FloatArray) -> FloatArray:
        """States (..., n, 3) from unknowns (..., 3n - G)."""
        n, nf = self.n, self.free_phase.size
        q = u[..., :n]
        phi = np.empty((*u.shape[:-1], n))
        phi[..., self.first] = held
        phi[..., self.free_phase] = u[..., n : n + nf]
        psi = u[..., n + nf :]
        r = np.exp(q)
        x = self.anchor[:, 0] + r * np.cos(phi)
        y = self.anchor[:, 1] + r * np.sin(phi)
        return np.stack([x, y, phi + psi], axis=-1)

    def shape_rates(self, states: FloatArray) -> FloatArray:
        """The rates of the shape variables (..., 3L + 2n), each in 1/time (the rates of the
        distances divided by them)."""
        v = self.field(states)
        p, w = states[..., :2], v[..., :2]
        hdot = v[..., 2]
        i, j = self.linked, self.succ[self.linked]
        d = p[..., j, :] - p[..., i, :]
        dv = w[..., j, :] - w[..., i, :]
        d2 = np.sum(d * d, axis=-1)
        log_rho = np.sum(d * dv, axis=-1) / d2
        bearing = (d[..., 0] * dv[..., 1] - d[..., 1] * dv[..., 0]) / d2 - hdot[..., i]
        heading = hdot[..., j] - hdot[..., i]
        e = self.anchor - p  # to the beacon, which rests
        e2 = np.sum(e * e, axis=-1)
        log_rho_b = -np.sum(e * w, axis=-1) / e2
        bearing_b = -(e[..., 0] * w[..., 1] - e[..., 1] * w[..., 0]) / e2 - hdot
        return np.concatenate([log_rho, bearing, heading, log_rho_b, bearing_b], axis=-1)

    def time_scale(self, state: FloatArray) -> float:
        """Mean radius over mean speed: the residual's unit of time."""
        rel = state[:, :2] - self.anchor
        return float(np.mean(np.hypot(rel[:, 0], rel[:, 1])) / np.mean(self.params.speed))


def _groups(succ: npt.NDArray[np.int64]) -> tuple[tuple[int, ...], ...]:
    """The weakly connected parts of the pursuit graph, each sorted, ordered by first agent."""
    parent = list(range(succ.size))

    def root(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for i, j in enumerate(succ.tolist()):
        if j >= 0:
            parent[root(i)] = root(j)
    parts: dict[int, list[int]] = {}
    for i in range(succ.size):
        parts.setdefault(root(i), []).append(i)
    return tuple(sorted(tuple(g) for g in parts.values()))


def _wrap(a: Any) -> Any:
    return np.mod(np.asarray(a) + np.pi, 2 * np.pi) - np.pi


def _central_jacobian(f: Any, x: FloatArray, step: float) -> FloatArray:
    """Central differences of f (batched: f takes (2N, N) and gives (2N, M)), shape (M, N)."""
    N = x.size
    h = step * np.maximum(1.0, np.abs(x))
    X = np.concatenate([x + np.diag(h), x - np.diag(h)])
    F = f(X)
    return ((F[:N] - F[N:]) / (2.0 * h[:, None])).T


# -- relative equilibria -------------------------------------------------------------------------


def relative_equilibrium(
    params: PursuitParams,
    state: npt.ArrayLike,
    *,
    setup: LawSetup | None = None,
    tol: float = 1e-10,
    max_iter: int = 50,
) -> NumericEquilibrium:
    r"""The relative equilibrium near ``state``: Newton on the rates of the shape variables.

    Solves, for the state z (with each pursuit group's first agent held at its bearing from
    its beacon: the rotation about the beacon is a symmetry),

    .. math::
        \frac{d}{dt}\big(\log\rho_i,\ \kappa_i,\ h_{s(i)} - h_i\big) = 0 \ \text{(each agent
        with a target)}, \qquad \frac{d}{dt}\big(\log\rho_{ib},\ \kappa_{ib}\big) = 0
        \ \text{(every agent)},

    the rates taken from the field f of :func:`~beaconpursuit.system.field.closed_loop_rhs`
    (``setup``: any law, pursuit graph and beacons at rest). At a solution each group of agents
    linked by pursuit turns rigidly about its beacon, f(z) = omega R (z - b) with R the rotation
    generator (J on each position, 1 on each heading); for one beacon and one cycle through all
    agents these are the circling equilibria of Theorem 1. The unknowns are the polar
    coordinates (log rho_ib, phi_i, h_i - phi_i) about each agent's beacon; the Jacobian is by
    central differences (relative step :data:`DEFAULT_STEP`), Levenberg-Marquardt
    (:func:`scipy.optimize.least_squares`) the iteration.

    Parameters
    ----------
    params : PursuitParams
        Any lambda in [0, 1].
    state : array_like, shape (n, 3)
        The start, e.g. a run's last state (``traj.states[-1]``).
    setup : LawSetup or None
        The law, graph and beacons (None: the paper's system). Every beacon must be at rest.
    tol : float
        Largest residual (the shape rates times the orbit's time scale, dimensionless) that
        counts as converged.
    max_iter : int
        Most steps of the solver (evaluations of the residual).

    Returns
    -------
    NumericEquilibrium
        With ``converged`` False (and the residual where Newton stopped) when no relative
        equilibrium was found; never NaN.

    Raises
    ------
    InvalidParameterError
        If a beacon moves ("a relative equilibrium needs beacons at rest; the beacon moves
        (circle)"), or for a malformed argument.
    ShapeError, CoincidentAgentsError
        If ``state`` is not (n, 3) finite, or an agent sits on its beacon or its target.

    Examples
    --------
    >>> from beaconpursuit.theory.equilibria import leftmost_equilibria
    >>> p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.1)
    >>> eq = leftmost_equilibria(p)[0]
    >>> found = relative_equilibrium(p, eq.place() + 0.01)
    >>> found.converged, bool(abs(found.radius[0] - eq.rho_b) < 1e-9)
    (True, True)
    """
    system = _System(params, setup)
    tol = positive("tol", tol)
    max_iter = integer("max_iter", max_iter, 1)
    start = np.asarray(state, dtype=float)
    if start.shape != (system.n, 3) or not np.isfinite(start).all():
        raise ShapeError(
            f"`state` must be a finite array of shape ({system.n}, 3), got {start.shape}"
        )
    system.check_apart(start)
    u0, held = system.pack(start)

    def residual(U: FloatArray) -> FloatArray:
        with np.errstate(all="ignore"):
            try:
                states = system.unpack(U, held)
                out = system.shape_rates(states)
            except _OUTSIDE_ERRORS:
                return np.full((U.shape[0], 3 * system.linked.size + 2 * system.n), _OUTSIDE)
        out = out * scale
        out[~np.isfinite(out).all(axis=-1)] = _OUTSIDE
        return out

    scale = system.time_scale(start)
    result = optimize.least_squares(
        lambda u: residual(u[None])[0],
        u0,
        jac=lambda u: _central_jacobian(residual, u, DEFAULT_STEP),
        method="lm",
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
        max_nfev=max_iter,
    )
    best = system.unpack(result.x, held)
    with np.errstate(all="ignore"):
        try:
            rates_shape = system.shape_rates(best[None])[0]
            v = system.field(best)
        except _OUTSIDE_ERRORS:
            rates_shape, v = np.full(1, np.inf), np.zeros_like(best)
    res = float(np.max(np.abs(rates_shape))) * system.time_scale(best)
    finite = bool(np.isfinite(res))
    res_shown = res if finite else float(_OUTSIDE)
    iterations = int(result.nfev)
    converged = finite and res <= tol
    if converged:
        message = f"converged in {iterations} iterations (residual {res:.2g})"
    elif result.status == 0:
        message = f"did not converge in {max_iter} iterations (residual {res_shown:.3g})"
    else:
        message = f"did not converge: Newton stalled at residual {res_shown:.3g}"
    out_state = best.copy()
    out_state[:, 2] = _wrap(out_state[:, 2])
    rel = best[:, :2] - system.anchor
    return NumericEquilibrium(
        state=readonly(out_state),
        rates=readonly(v[:, 2]),
        radius=readonly(np.hypot(rel[:, 0], rel[:, 1])),
        groups=system.groups,
        residual=res_shown,
        converged=converged,
        iterations=iterations,
        tol=tol,
        message=message,
    )


# -- stability ------------------------------------------------------------------------------------


def numeric_stability(
    params: PursuitParams,
    equilibrium: NumericEquilibrium,
    *,
    setup: LawSetup | None = None,
    tol: float = DEFAULT_STABILITY_TOL,
    step: float = DEFAULT_STEP,
) -> NumericStability:
    r"""Eigenvalues of the full closed-loop field at a relative equilibrium, turning frame.

    With f the field of :func:`~beaconpursuit.system.field.closed_loop_rhs` and X_g the
    rotation of group g about its beacon (X_g(z) = (J (r_i - b_i), 1) on the agents of g, 0
    elsewhere), the state is a fixed point of f - sum_g omega_g X_g; its Jacobian J (central
    differences, relative ``step``, one batched call of the field) has a zero eigenvalue on
    each X_g, which is a symmetry where the agents of g share a beacon. With V an orthonormal
    basis of those generators and Q of their complement, J V = 0 makes J block triangular: the
    symmetry's eigenvalues are those of V^T J V and the rest those of Q^T J Q. For the paper's
    system the rest is the spectrum of Theorem 2 on the constraint manifold (3n - 1 values).

    Parameters
    ----------
    params : PursuitParams
    equilibrium : NumericEquilibrium
        A converged result of :func:`relative_equilibrium` for the same params and setup.
    setup : LawSetup or None
    tol : float
        Half-width of the marginal band of the spectral abscissa (1/time).
    step : float
        Relative finite-difference step.

    Returns
    -------
    NumericStability

    Raises
    ------
    InvalidParameterError
        If ``equilibrium`` did not converge or is for other agents, or a beacon moves.

    Examples
    --------
    >>> from beaconpursuit.theory.equilibria import leftmost_equilibria
    >>> p = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.1)
    >>> found = relative_equilibrium(p, leftmost_equilibria(p)[0].place())
    >>> s = numeric_stability(p, found)
    >>> s.verdict, s.eigenvalues.shape, s.symmetry_eigenvalues.shape
    ('stable', (14,), (1,))
    """
    system = _System(params, setup)
    instance("equilibrium", equilibrium, NumericEquilibrium)
    tol = positive("tol", tol)
    step = positive("step", step)
    if equilibrium.n != system.n:
        raise InvalidParameterError(
            f"`equilibrium` has {equilibrium.n} agents, `params` {system.n}"
        )
    if not equilibrium.converged:
        raise InvalidParameterError(
            f"`equilibrium` did not converge (residual {equilibrium.residual:.3g}): there is "
            "no relative equilibrium to linearise"
        )
    z = np.array(equilibrium.state, dtype=float)
    n = system.n
    generators = np.zeros((len(system.groups), n, 3))
    omega = np.zeros(len(system.groups))
    for g, members in enumerate(system.groups):
        idx = np.array(members)
        rel = z[idx, :2] - system.anchor[idx]
        generators[g, idx, 0] = -rel[:, 1]
        generators[g, idx, 1] = rel[:, 0]
        generators[g, idx, 2] = 1.0
        omega[g] = float(np.mean(equilibrium.rates[idx]))
    ref = system.anchor  # rotations about each agent's own beacon

    def turning_field(X: FloatArray) -> FloatArray:
        S = X.reshape(-1, n, 3)
        F = system.field(S)
        rel = S[..., :2] - ref
        for g, members in enumerate(system.groups):
            idx = np.array(members)
            F[:, idx, 0] += omega[g] * rel[:, idx, 1]
            F[:, idx, 1] -= omega[g] * rel[:, idx, 0]
            F[:, idx, 2] -= omega[g]
        return F.reshape(X.shape[0], -1)

    J = _central_jacobian(turning_field, z.ravel(), step)
    # The symmetry: groups whose agents share one beacon position turn rigidly about it.
    shared = [
        g
        for g, members in enumerate(system.groups)
        if np.ptp(system.anchor[list(members)], axis=0).max() == 0.0
    ]
    V = generators[shared].reshape(len(shared), -1).T  # (3n, S)
    if V.shape[1]:
        V = np.linalg.qr(V)[0]
    full = np.linalg.svd(V, full_matrices=True)[0] if V.shape[1] else np.eye(3 * n)
    Q = full[:, V.shape[1] :]
    rest = _sorted(np.linalg.eigvals(Q.T @ J @ Q))
    sym = _sorted(np.linalg.eigvals(V.T @ J @ V)) if V.shape[1] else np.zeros(0, complex)
    norm = max(float(np.linalg.norm(J)), 1e-300)
    sym_res = float(np.linalg.norm(J @ V) / norm) if V.shape[1] else 0.0
    abscissa = float(rest.real.max()) if rest.size else -np.inf
    verdict = "stable" if abscissa < -tol else "unstable" if abscissa > tol else "marginal"
    return NumericStability(
        eigenvalues=readonly(rest, None),
        symmetry_eigenvalues=readonly(sym, None),
        spectral_abscissa=abscissa,
        verdict=verdict,
        tol=tol,
        step=step,
        symmetry_residual=sym_res,
        jacobian=readonly(J),
    )


def _sorted(ev: Any) -> npt.NDArray[np.complex128]:
    ev = np.asarray(ev, dtype=complex)
    return ev[np.lexsort((-ev.imag, -ev.real))]
