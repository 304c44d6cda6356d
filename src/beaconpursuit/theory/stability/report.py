r"""Local stability of the circling equilibria: Sec. `sec:Local_Stability`, executable.

Two routes, which the tests hold against each other:

* **Closed forms** for the leftmost-branch equilibrium under A1-A4 (`remark:leftbranch`):
  kappa_i = m pi / n, theta_i = pi - m pi / n, kappa_ib = pi/2, alpha* = m pi / n - alpha.
  The blocks A0, A1, A_{-1} with q1..q5, the block-circulant Jacobian, `D_i_defn`,
  `P_k_Char_Poly`, `abcd_DEFN`, `Char_Poly_k_Factor` / `poly_CoEff_Defn`, the conditions
  `NeCeSSaRy_CONDn_MAIN` of Theorem `THM:MAIN_Stability` and both corollaries. Every function is
  vectorised: ``lam, mu, alpha, alpha0, m, n`` (and ``k``) broadcast as numpy arrays.
* **Numerics** for any circling equilibrium (heterogeneous alpha_i, any branch sigma, either
  direction): a finite-difference Jacobian of the shape dynamics restricted to the tangent space
  of the constraint manifold, and a finite-difference Jacobian of :func:`full_rhs` in minimal
  coordinates (3n - 1 of them: polar coordinates about the beacon with agent 0's angle removed).

Naming: ``m`` is the integer of Theorem `prop:existenceProp` on the leftmost branch,
kappa_i = m pi / n (mod 2 pi), as :mod:`beaconpursuit.theory.equilibria` names it: m mod 2n in
1..n-1 is the counter-clockwise equilibrium, in n+1..2n-1 the clockwise one. Agent i+1 sits
2 m pi / n counter-clockwise of agent i about the beacon. A clockwise equilibrium is the mirror
image of the counter-clockwise one with (-alpha, -alpha0, 2n - m) (the paper's footnote: "an
analogous approach"); its blocks are S A S with S = diag(1, -1, -1, 1, -1).

The 5n shape variables over-parametrise the (3n-1)-dimensional shape space, so the Jacobian has
2n + 1 eigenvalues that belong to the constraints g_0, g_1^i, g_2^i, not to the motion on the
shape space: the pair +-j mu a of every mode k (the consistency conditions `FINAL_Constraint_2`,
seen from the agents' frames, which turn at the orbit's rate mu a = 1/rho_b), and the root x = 0
of the k = 0 cubic (the cycle closure `FINAL_Constraint_1`, exactly conserved). The remaining
3n - 1 are the spectrum in minimal coordinates; the conditions, corrected at k = 0, are
necessary and sufficient for it to lie in the open left half plane (``docs/errata.md``,
``docs/stability.md``).

Eigenvalues are in units of 1/time with speed nu = 1 (A1); a common speed nu multiplies them by
nu, and they scale with mu (the remark after the corollaries).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from ..._types import FloatArray, html_summary, text_summary
from ...checks import choice, instance, integers, positive, readonly
from ...errors import InvalidParameterError
from ...params import PursuitParams
from ..assumptions import open_lambda
from ..equilibria import Equilibrium, RejectedCandidate, evaluate_candidate
from .closed_forms import (
    block_spectrum,
    mode_conditions_hold,
    theorem_conditions,
)
from .numeric import (
    DEFAULT_STEP,
    equilibrium_shape,
    minimal_jacobian,
    sorted_eigenvalues,
    tangent_spectrum,
)

__all__ = [
    "DEFAULT_TOL",
    "SMALLEST_RADIUS",
    "VERDICTS",
    "StabilityReport",
    "stability_report",
    "verdict_codes",
]

#: Default half-width of the "marginal" band for the stability margin (1/time): the
#: finite-difference routes agree with the closed forms to ~1e-9.
DEFAULT_TOL = 1e-7

#: Verdict codes of :func:`verdict_codes`, for maps and paths.
VERDICTS: Mapping[int, str] = {1: "stable", 0: "marginal", -1: "unstable", -2: "none"}


# -- the report ------------------------------------------------------------------------------------


def _verdict(margin: float, tol: float) -> str:
    if not np.isfinite(margin):
        return "none"
    if margin < -tol:
        return "stable"
    if margin > tol:
        return "unstable"
    return "marginal"


def _pairs(values: Any) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in np.asarray(values, dtype=complex).ravel()]


@dataclasses.dataclass(frozen=True, eq=False)
class StabilityReport:
    """Local stability of one circling equilibrium.

    Attributes
    ----------
    verdict : str
        "stable" (every shape-space eigenvalue has real part < -tol: locally exponentially
        stable as a relative equilibrium), "unstable" (one > tol) or "marginal" (the largest
        within tol of 0: the linearisation is inconclusive).
    spectral_abscissa : float
        The spectral abscissa: the largest real part of :attr:`spectrum` (1/time, with the
        params' speed; < 0 stable). ``margin`` is an alias (the name it had; not a gain or
        phase margin).
    spectrum : ndarray of complex, shape (3n - 1,)
        Shape-space eigenvalues, constraint eigenvalues left out, by decreasing real part.
    modes : ndarray of int, shape (3n - 1,), or None
        The mode k of each (closed form only).
    constraint_eigenvalues : ndarray of complex, shape (2n + 1,)
        +-j nu mu a for each mode (nu / rho_b: the orbit's angular speed) and 0.
    conditions : ndarray, shape (n, 3), or None
        The printed values of `NeCeSSaRy_CONDn_MAIN` per mode k (closed form only; the third is
        0 at k = 0, see :func:`theorem_conditions`).
    conditions_hold : ndarray of bool, shape (n,), or None
        The corrected condition per mode (:func:`mode_conditions_hold`).
    leading_mode : int or None
        Mode of the eigenvalue with the largest real part (closed form only).
    frequency : float
        Absolute value of the imaginary part of that eigenvalue.
    method : str
        "closed_form", "minimal" (full dynamics in minimal coordinates) or "tangent".
    tol : float
    equilibrium : Equilibrium or None
    params : PursuitParams
    message : str
    """

    verdict: str
    spectral_abscissa: float
    spectrum: npt.NDArray[np.complex128]
    modes: npt.NDArray[np.int64] | None
    constraint_eigenvalues: npt.NDArray[np.complex128]
    conditions: FloatArray | None
    conditions_hold: npt.NDArray[np.bool_] | None
    leading_mode: int | None
    frequency: float
    method: str
    tol: float
    equilibrium: Equilibrium | None
    params: PursuitParams
    message: str

    @property
    def stable(self) -> bool:
        """True for the verdict "stable"."""
        return self.verdict == "stable"

    @property
    def margin(self) -> float:
        """Alias of :attr:`spectral_abscissa`."""
        return self.spectral_abscissa

    def _summary(self) -> list[tuple[str, str]]:
        rows = [
            ("verdict", repr(self.verdict)),
            ("spectral_abscissa", f"{self.spectral_abscissa:.6g}"),
            ("frequency", f"{self.frequency:.6g}"),
            ("leading_mode", str(self.leading_mode)),
            ("method", repr(self.method)),
            ("n", str(self.params.n)),
        ]
        if self.equilibrium is not None:
            rows.append(("equilibrium", self.equilibrium.label))
        return rows

    def __repr__(self) -> str:
        return text_summary("StabilityReport", self._summary())

    def _repr_html_(self) -> str:
        """A small table for Jupyter: verdict, spectral abscissa, frequency, leading mode,
        method, n, the equilibrium and the message."""
        return html_summary("StabilityReport", [*self._summary(), ("message", self.message)])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (complex numbers as [re, im] pairs).

        ``"spectral_abscissa"`` holds :attr:`spectral_abscissa`; ``"margin"`` the same number,
        a deprecated alias kept for readers of older output.
        """

        def opt(v: Any) -> Any:
            return None if v is None else np.asarray(v).tolist()

        return {
            "verdict": self.verdict,
            "spectral_abscissa": float(self.spectral_abscissa),
            "margin": float(self.spectral_abscissa),
            "spectrum": _pairs(self.spectrum),
            "modes": opt(self.modes),
            "constraint_eigenvalues": _pairs(self.constraint_eigenvalues),
            "conditions": opt(self.conditions),
            "conditions_hold": opt(self.conditions_hold),
            "leading_mode": self.leading_mode,
            "frequency": float(self.frequency),
            "method": self.method,
            "tol": float(self.tol),
            "equilibrium": None if self.equilibrium is None else self.equilibrium.to_dict(),
            "params": self.params.to_dict(),
            "message": self.message,
        }


_METHODS = ("auto", "closed_form", "minimal", "tangent")


def _resolve_equilibrium(params: PursuitParams, equilibrium: Any, m: Any) -> Any:
    if equilibrium is not None and m is not None:
        raise InvalidParameterError("give `equilibrium` or `m`, not both")
    if equilibrium is None:
        if m is None:
            raise InvalidParameterError(
                "give `equilibrium` (from find_equilibria) or `m` (the leftmost branch)"
            )
        got = evaluate_candidate(params, (1,) * params.n, int(integers("m", m)))
        if isinstance(got, RejectedCandidate):
            raise InvalidParameterError(
                f"no leftmost-branch circling equilibrium with `m` = {m}: {got.reason}"
            )
        return got
    return equilibrium


def stability_report(
    params: PursuitParams,
    equilibrium: Any = None,
    *,
    m: int | None = None,
    method: str = "auto",
    tol: float = DEFAULT_TOL,
    step: float = DEFAULT_STEP,
) -> StabilityReport:
    """Local stability of a circling equilibrium: verdict, spectrum, margin, conditions.

    Parameters
    ----------
    params : PursuitParams
    equilibrium : Equilibrium or array_like, optional
        An :class:`~beaconpursuit.theory.equilibria.Equilibrium` (any branch, either direction)
        or a state (n, 3) / shape (n, 5) of one. Give this or ``m``.
    m : int, optional
        The leftmost-branch equilibrium with this m (kappa_i = m pi / n).
    method : {"auto", "closed_form", "minimal", "tangent"}
        "closed_form": the factorisation of P_k (A1-A4, leftmost branch). "minimal": finite
        differences of the full dynamics in minimal coordinates. "tangent": finite differences of
        the shape dynamics restricted to the constraint manifold. "auto": the closed form where it
        applies, else "minimal".
    tol : float
        Half-width of the "marginal" band for the margin.
    step : float
        Relative finite-difference step of the numeric methods.

    Returns
    -------
    StabilityReport

    Raises
    ------
    InvalidParameterError
        If lambda is 0 or 1 (the setting of Theorem 2 is lambda in (0, 1); the numeric route for
        any lambda is :func:`~beaconpursuit.theory.equilibria.numeric.numeric_stability`), the
        equilibrium does not exist, or the closed form is asked for where it does not
        apply, or its spectrum is beyond floating point (rho_b below
        :data:`SMALLEST_RADIUS`: the eigenvalues grow like 1 / rho_b).

    Examples
    --------
    >>> p = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.1)
    >>> r = stability_report(p, m=1)
    >>> r.verdict, r.spectrum.shape, r.constraint_eigenvalues.shape
    ('stable', (14,), (11,))
    """
    choice("method", method, _METHODS)
    tol = positive("tol", tol)
    instance("params", params, PursuitParams)
    open_lambda("The stability report (Theorem 2; numeric_stability takes any lambda)", params.lam)
    eq = _resolve_equilibrium(params, equilibrium, m)
    eq_obj = eq if isinstance(eq, Equilibrium) else None
    if eq_obj is not None and not eq_obj.rho_b >= SMALLEST_RADIUS:
        raise InvalidParameterError(_unrepresentable(eq_obj))
    try:
        with np.errstate(over="raise"):
            report = _report(params, eq, eq_obj, method, tol, step)
    except (OverflowError, FloatingPointError):
        raise InvalidParameterError(_unrepresentable(eq_obj)) from None
    if not (np.isfinite(report.spectrum).all() and math.isfinite(report.margin)):
        raise InvalidParameterError(_unrepresentable(eq_obj))
    return report


#: Smallest orbit radius whose spectrum :func:`stability_report` computes: the Jacobian's
#: entries grow like 1 / rho_b^2 (mu^3 a^2 in the closed form, a = 1 / rho_b), which overflows
#: floating point below about 1e-154.
SMALLEST_RADIUS = 1e-150


def _unrepresentable(eq: Equilibrium | None) -> str:
    what = "the equilibrium" if eq is None else f"{eq.label} (rho_b = {eq.rho_b:.3g})"
    return (
        f"the spectrum of {what} overflows floating point: its eigenvalues grow like "
        f"1 / rho_b, and rho_b must be >= {SMALLEST_RADIUS:g}"
    )


def _report(
    params: PursuitParams,
    eq: Any,
    eq_obj: Equilibrium | None,
    method: str,
    tol: float,
    step: float,
) -> StabilityReport:
    closed_ok = (
        eq_obj is not None
        and params.is_homogeneous()
        and all(s == 1 for s in eq_obj.sigma)
        and not eq_obj.in_family
    )
    if method == "auto":
        method = "closed_form" if closed_ok else "minimal"
    if method == "closed_form":
        if not closed_ok:
            raise InvalidParameterError(
                "`method`='closed_form' needs A1-A4 and a leftmost-branch Equilibrium "
                "(sigma = (1, ..., 1)); use 'minimal' or 'tangent'"
            )
        return _closed_form_report(params, eq_obj, tol)
    shape = equilibrium_shape(params, eq)
    ts = tangent_spectrum(params, shape, step=step)
    if method == "minimal":
        spectrum = sorted_eigenvalues(np.linalg.eigvals(minimal_jacobian(params, eq, step=step)))
    else:
        spectrum = ts.shape_space
    margin = float(np.max(spectrum.real))
    verdict = _verdict(margin, tol)
    lead = spectrum[0]
    message = _message(verdict, margin, lead, None, params.n, tol)
    return StabilityReport(
        verdict, margin, readonly(spectrum, None), None, ts.constraint, None, None, None,
        float(abs(lead.imag)), method, tol, eq_obj, params, message,
    )  # fmt: skip


def _message(verdict: str, margin: float, lead: complex, mode: int | None, n: int, tol: float):
    where = "" if mode is None else f" (mode k = {mode})"
    if verdict == "stable":
        return (
            f"stable: all {3 * n - 1} shape-space eigenvalues have real part <= {margin:.6g}"
            " (constraint eigenvalues removed)"
        )
    if verdict == "unstable":
        return f"unstable: eigenvalue {lead:.6g}{where} has real part {margin:.6g} > 0"
    return (
        f"marginal: the largest real part {margin:.3g}{where} is within tol={tol:g} of 0; "
        "the linearisation does not decide stability"
    )


def _closed_form_report(params: PursuitParams, eq: Equilibrium, tol: float) -> StabilityReport:
    n = params.n
    lam, mu = params.lam, params.mu_common
    al, a0, nu = float(params.alpha[0]), params.alpha0, params.speed_common
    sp = block_spectrum(lam, mu, al, a0, eq.m, n, method="factor")
    values = nu * sp.shape_space
    modes = sp.modes
    order = np.lexsort((-values.imag, -values.real))
    values, modes = values[order], modes[order]
    k = np.arange(n)
    conditions = theorem_conditions(lam, al, a0, eq.m, n, k)
    hold = mode_conditions_hold(lam, al, a0, eq.m, n, k)
    margin = float(values[0].real)
    verdict = _verdict(margin, tol)
    lead_k = int(min(modes[0], n - modes[0])) if modes[0] else 0
    message = _message(verdict, margin, values[0], lead_k, n, tol)
    return StabilityReport(
        verdict, margin, readonly(values, None), readonly(modes, None),
        readonly(sorted_eigenvalues(nu * sp.constraint_values), None), readonly(conditions, None),
        readonly(hold, None),
        lead_k, float(abs(values[0].imag)), "closed_form", tol, eq, params, message,
    )  # fmt: skip


def verdict_codes(margin: FloatArray, tol: float) -> npt.NDArray[np.int8]:
    """Codes of :data:`VERDICTS`: 1 below -tol, -1 above tol, 0 between, -2 for NaN."""
    code = np.zeros(margin.shape, dtype=np.int8)
    code[margin < -tol] = 1
    code[margin > tol] = -1
    code[np.isnan(margin)] = -2
    return code
