r"""Floquet multipliers of a relative periodic orbit and its stability verdict.

The return map of an orbit with period T, precession phi and index shift k is
P(x) = g(phi, k)^{-1} Phi_T(x); the orbit's start is a fixed point of P, and the monodromy is
its derivative there,

.. math:: M = Dg(\varphi, k)^{-1}\,\Phi(T), \qquad \dot\Phi = J(x(t))\Phi,\ \Phi(0) = I,

(:func:`monodromy`), or the same matrix by central differences of P (:func:`monodromy_fd`).
Two multipliers are 1 for every relative periodic orbit: the flow direction f(x_0) (sliding
the start along the orbit) and the rotation about the beacon (a rotated orbit is an orbit),
with the relabelling by k included in g. They span an invariant plane V; the other 3n - 2
multipliers are the eigenvalues of M on the quotient by V. The orbit is (linearly) stable
when all of those lie inside the unit circle. In physical coordinates there are no
constraint directions: they belong to the 5n shape variables, whose constraints
`FINAL_Constraint_1`, `FINAL_Constraint_2` cut them down to the 3n - 1 of the state modulo
the rotation.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..._types import FloatArray
from ...checks import instance, positive, readonly
from ...errors import InvalidParameterError
from ...params import PursuitParams
from .shooting import PeriodicOrbit
from .symmetry import (
    act_inverse,
    check_index_shift,
    rotation_generator,
    tangent_act_inverse,
    wrapped_difference,
)
from .variational import field_jacobian, flow, flow_with_monodromy

__all__ = ["Floquet", "floquet_multipliers", "monodromy", "monodromy_fd", "multipliers_of"]


@dataclasses.dataclass(frozen=True)
class Floquet:
    """Floquet multipliers of a relative periodic orbit (from :func:`floquet_multipliers`).

    Attributes
    ----------
    multipliers : ndarray of complex, shape (3n - 2,)
        The non-trivial multipliers, largest modulus first.
    trivial : ndarray of complex, shape (2,)
        The multipliers of the flow direction and the rotation about the beacon (1 in exact
        arithmetic; their distance from 1 measures the integration's accuracy).
    largest : float
        The largest modulus among ``multipliers``.
    stable : bool
        ``largest`` < 1: nearby trajectories approach the orbit (up to a shift along it and a
        rotation about the beacon).
    margin : float
        1 - ``largest``: > 0 for a stable orbit, the further from 0 the more robust.
    leakage : float
        How far the plane of the trivial directions is from invariant under the monodromy
        (the norm of its image outside the plane, relative): small for an accurate monodromy.
    monodromy : ndarray, shape (3n, 3n)
        The return map's derivative (agent-major, (x, y, heading) per agent).
    """

    multipliers: np.ndarray
    trivial: np.ndarray
    largest: float
    stable: bool
    margin: float
    leakage: float
    monodromy: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "multipliers", readonly(self.multipliers, complex))
        object.__setattr__(self, "trivial", readonly(self.trivial, complex))
        object.__setattr__(self, "monodromy", readonly(self.monodromy))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: multipliers and trivial multipliers as [re, im] lists, largest, stable,
        margin."""
        return {
            "multipliers": [[float(z.real), float(z.imag)] for z in self.multipliers],
            "trivial_multipliers": [[float(z.real), float(z.imag)] for z in self.trivial],
            "largest": self.largest,
            "stable": self.stable,
            "margin": self.margin,
        }

    def __repr__(self) -> str:
        return (
            f"Floquet(largest={self.largest:.6g}, stable={self.stable}, "
            f"margin={self.margin:.3g}, {self.multipliers.size} non-trivial multipliers)"
        )


def _check(params: PursuitParams, orbit: PeriodicOrbit) -> int:
    instance("params", params, PursuitParams)
    instance("orbit", orbit, PeriodicOrbit)
    if orbit.n != params.n:
        raise InvalidParameterError(
            f"`orbit` must have n={params.n} agents like `params`, got n={orbit.n}"
        )
    return check_index_shift(params, orbit.index_shift)


def monodromy(params: PursuitParams, orbit: PeriodicOrbit, *, rtol: float = 1e-12) -> FloatArray:
    """The derivative of the return map at the orbit's start, from the variational equations.

    Parameters
    ----------
    params : PursuitParams
    orbit : PeriodicOrbit
    rtol : float
        DOP853's relative tolerance (absolute 1e-12).

    Returns
    -------
    ndarray, shape (3n, 3n)
        Agent-major, (x, y, heading) per agent.
    """
    k = _check(params, orbit)
    n, d = params.n, 3 * params.n
    _, phi_t = flow_with_monodromy(params, orbit.state0, orbit.period, rtol=rtol)
    return tangent_act_inverse(phi_t.reshape(n, 3, d), orbit.precession, k).reshape(d, d)


def monodromy_fd(
    params: PursuitParams,
    orbit: PeriodicOrbit,
    *,
    step: float = 1e-5,
    rtol: float = 1e-12,
) -> FloatArray:
    """The same matrix as :func:`monodromy` by central differences of the return map.

    Every column perturbs one coordinate of ``state0`` by +-``step``; the 6n perturbed starts
    are integrated as one system with DOP853 at ``rtol`` (no variational equations).

    Returns
    -------
    ndarray, shape (3n, 3n)
    """
    k = _check(params, orbit)
    h = positive("step", step)
    n, d = params.n, 3 * params.n
    x0 = orbit.state0
    eye = np.eye(d).reshape(d, n, 3)
    starts = np.concatenate([x0 + h * eye, x0 - h * eye])
    ends = flow(params, starts, orbit.period, rtol=rtol)
    back = act_inverse(ends, orbit.precession, k, params.beacon)
    diff = wrapped_difference(back[:d], back[d:])
    return (diff.reshape(d, d) / (2 * h)).T


def floquet_multipliers(
    params: PursuitParams, orbit: PeriodicOrbit, *, rtol: float = 1e-12
) -> Floquet:
    """Floquet multipliers, the trivial ones set apart, and the stability verdict.

    Parameters
    ----------
    params : PursuitParams
    orbit : PeriodicOrbit
        A converged orbit of ``params`` (:func:`find_periodic_orbit`).
    rtol : float
        DOP853's relative tolerance for the variational equations.

    Returns
    -------
    Floquet

    Raises
    ------
    InvalidParameterError
        An orbit of another n, or an index shift that is not a symmetry of ``params``.
    IntegrationError
        If the orbit cannot be integrated.
    """
    mono = monodromy(params, orbit, rtol=rtol)
    return multipliers_of(params, orbit, mono)


def multipliers_of(params: PursuitParams, orbit: PeriodicOrbit, mono: FloatArray) -> Floquet:
    """The :class:`Floquet` verdict of a given monodromy (e.g. :func:`monodromy_fd`'s)."""
    d = 3 * params.n
    f0, _ = field_jacobian(params, orbit.state0)
    plane = np.stack([f0.reshape(-1), rotation_generator(orbit.state0, params.beacon).reshape(-1)],
                     axis=1)  # fmt: skip
    q, _ = np.linalg.qr(np.concatenate([plane, np.eye(d)], axis=1))  # first two span V
    v, rest = q[:, :2], q[:, 2:]
    image = mono @ v
    leakage = float(np.linalg.norm(rest.T @ image) / max(np.linalg.norm(image), 1e-300))
    trivial = np.linalg.eigvals(v.T @ image)
    nontrivial = np.linalg.eigvals(rest.T @ mono @ rest)
    nontrivial = nontrivial[np.argsort(-np.abs(nontrivial), kind="stable")]
    largest = float(np.abs(nontrivial[0])) if nontrivial.size else 0.0
    return Floquet(
        multipliers=nontrivial,
        trivial=trivial,
        largest=largest,
        stable=bool(largest < 1.0),
        margin=1.0 - largest,
        leakage=leakage,
        monodromy=mono,
    )
