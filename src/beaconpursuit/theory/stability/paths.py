"""Stability along a path in parameter space: where the verdict of Theorem 2 changes.

One parameter (:data:`PATH_PARAMETERS`) moves; the closed forms (:mod:`.closed_forms`) give the
margin at every value, and each change of verdict is located by a root of the margin.
"""

from __future__ import annotations

import dataclasses
import itertools
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import optimize

from ..._types import FloatArray
from ...checks import choice, instance, integers, readonly
from ...errors import InvalidParameterError
from ...params import PursuitParams
from ..assumptions import open_lambda
from .closed_forms import Margin, broadcast_frame, stability_margin
from .report import DEFAULT_TOL, VERDICTS, verdict_codes

__all__ = ["PATH_PARAMETERS", "StabilityChange", "StabilityPath", "stability_along_path"]

#: Parameters a path may follow (:func:`stability_along_path`).
PATH_PARAMETERS = ("lam", "alpha", "alpha0", "mu")


@dataclasses.dataclass(frozen=True)
class StabilityChange:
    """Where the equilibrium's stability changes along a path.

    Attributes
    ----------
    parameter : str
    value : float
        Refined by root finding on the margin.
    mode : int
        The k <= n/2 whose eigenvalue crosses (with its conjugate from n - k).
    kind : str
        "hopf" (a complex pair crosses the imaginary axis) or "real" (a real eigenvalue
        crosses 0).
    frequency : float
        Absolute value of the imaginary part of the crossing eigenvalue (1/time).
    transition : str
        "stable->unstable" or "unstable->stable", in the order of the path.
    """

    parameter: str
    value: float
    mode: int
    kind: str
    frequency: float
    transition: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True, eq=False)
class StabilityPath:
    """The leftmost equilibrium followed along a path in one parameter.

    Attributes
    ----------
    parameter : str
        One of :data:`PATH_PARAMETERS`.
    values : ndarray, shape (N,)
    margin : ndarray, shape (N,)
        Largest shape-space real part (NaN where the equilibrium does not exist).
    exists : ndarray of bool, shape (N,)
    verdict : ndarray of int8, shape (N,)
        Codes of :data:`VERDICTS`.
    mode : ndarray of int, shape (N,)
        Leading mode k (-1 where none).
    frequency : ndarray, shape (N,)
    changes : tuple of StabilityChange
    existence_boundaries : tuple of float
        Parameter values where the equilibrium appears or disappears (rho_b -> infinity).
    m : int
    params : PursuitParams
        The base parameters (the path's parameter replaced by each value).
    """

    parameter: str
    values: FloatArray
    margin: FloatArray
    exists: npt.NDArray[np.bool_]
    verdict: npt.NDArray[np.int8]
    mode: npt.NDArray[np.int64]
    frequency: FloatArray
    changes: tuple[StabilityChange, ...]
    existence_boundaries: tuple[float, ...]
    m: int
    params: PursuitParams

    @property
    def spectral_abscissa(self) -> FloatArray:
        """:attr:`margin` by its name: the spectral abscissa at each value, shape (N,)."""
        return self.margin

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (NaN values as None); ``"margin"`` repeats ``"spectral_abscissa"``
        (a deprecated alias)."""

        def num(v: Any) -> list[Any]:
            return [None if not np.isfinite(x) else float(x) for x in v]

        return {
            "parameter": self.parameter,
            "m": self.m,
            "values": num(self.values),
            "spectral_abscissa": num(self.margin),
            "margin": num(self.margin),
            "exists": self.exists.tolist(),
            "verdict": [VERDICTS[int(c)] for c in self.verdict],
            "mode": self.mode.tolist(),
            "frequency": num(self.frequency),
            "changes": [c.to_dict() for c in self.changes],
            "existence_boundaries": list(self.existence_boundaries),
            "params": self.params.to_dict(),
        }

    def to_xarray(self) -> Any:
        """An :class:`xarray.Dataset` over the path's parameter (for plotting)."""
        import xarray as xr

        dim = self.parameter
        data = {
            "margin": (dim, self.margin),
            "exists": (dim, self.exists),
            "verdict": (dim, self.verdict),
            "mode": (dim, self.mode),
            "frequency": (dim, self.frequency),
        }
        attrs = {
            "m": self.m,
            "verdicts": str(dict(VERDICTS)),
            "changes": str([c.to_dict() for c in self.changes]),
        }
        return xr.Dataset(data, coords={dim: self.values}, attrs=attrs)


def _homogeneous(params: PursuitParams) -> dict[str, float]:
    instance("params", params, PursuitParams)
    open_lambda("Theorem 2", params.lam)
    if not params.is_homogeneous():
        raise InvalidParameterError(
            "`params` must satisfy A1-A4 (common speed, mu_i = mu_i^b, common alpha_0 and alpha) "
            "for the closed forms; use stability_report(..., method='minimal')"
        )
    return {
        "lam": params.lam,
        "mu": params.mu_common,
        "alpha": float(params.alpha[0]),
        "alpha0": params.alpha0,
    }


def stability_along_path(
    params: PursuitParams,
    parameter: str,
    values: npt.ArrayLike,
    *,
    m: int,
    tol: float = DEFAULT_TOL,
    xtol: float = 1e-12,
) -> StabilityPath:
    """Follow the leftmost equilibrium along one parameter and find where stability changes.

    The closed forms give the equilibrium and its margin exactly at every value; a sign change
    of the margin between neighbouring values is refined by Brent's method, and the crossing
    eigenvalue classified as a Hopf pair or a real eigenvalue.

    Parameters
    ----------
    params : PursuitParams
        Base parameters, A1-A4.
    parameter : {"lam", "alpha", "alpha0", "mu"}
    values : array_like, shape (N,)
        The path, N >= 2, in the order to follow.
    m : int
        Leftmost-branch label (kept fixed).
    tol : float
        Marginal band of the verdict codes.
    xtol : float
        Absolute tolerance of the refined parameter values.

    Returns
    -------
    StabilityPath

    Examples
    --------
    >>> p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.3, alpha=0.1)
    >>> path = stability_along_path(p, "alpha", np.linspace(-3, 3, 61), m=1)
    >>> [(c.kind, round(c.value, 6), c.transition) for c in path.changes]
    [('real', -0.785398, 'unstable->stable'), ('hopf', 1.778056, 'stable->unstable')]

    The real crossing is cos(alpha*) = 0, where the other branches of Fig. `fig:tree_1` meet
    this one.
    """
    base = _homogeneous(params)
    choice("parameter", parameter, PATH_PARAMETERS)
    v = np.asarray(values, dtype=float)
    if v.ndim != 1 or v.size < 2 or not np.isfinite(v).all():
        raise InvalidParameterError(
            f"`values` must be a finite 1-D array of at least 2 values, got shape {v.shape}"
        )
    m = int(integers("m", m))
    nu = params.speed_common
    n = params.n

    def at(x: Any) -> Margin:
        args = dict(base)
        args[parameter] = x
        r = stability_margin(args["lam"], args["mu"], args["alpha"], args["alpha0"], m, n)
        return r._replace(spectral_abscissa=nu * r.margin, frequency=nu * r.frequency)

    def a_of(x: float) -> float:
        args = dict(base)
        args[parameter] = x
        return float(broadcast_frame(args["lam"], args["alpha"], args["alpha0"], m, n).a)

    res = at(v)
    margin = res.margin
    changes: list[StabilityChange] = []
    bounds: list[float] = []
    for i in range(v.size - 1):
        if res.exists[i] != res.exists[i + 1]:
            x0, x1 = float(v[i]), float(v[i + 1])
            if parameter != "mu" and a_of(x0) * a_of(x1) < 0:
                bounds.append(float(optimize.brentq(a_of, x0, x1, xtol=xtol)))
    # Sign changes between neighbouring points of definite sign (|margin| > tol), across any
    # marginal points between them, inside one stretch where the equilibrium exists.
    definite = [i for i in range(v.size) if res.exists[i] and abs(margin[i]) > tol]
    for i, j in itertools.pairwise(definite):
        g0, g1 = float(margin[i]), float(margin[j])
        if not g0 * g1 < 0 or not res.exists[i : j + 1].all():
            continue
        x0, x1 = float(v[i]), float(v[j])
        try:
            root = float(optimize.brentq(lambda x: float(at(x).margin), x0, x1, xtol=xtol))
        except ValueError:  # pragma: no cover - the equilibrium vanished in between
            continue
        # The crossing eigenvalue is the leading one just on the unstable side.
        side = x1 if g1 > 0 else x0
        probe = root + 1e-6 * (side - root)
        r = at(probe)
        freq = float(at(root).frequency)
        kind = "hopf" if freq > 1e-6 * max(1.0, nu * base["mu"]) else "real"
        transition = "stable->unstable" if g0 < 0 else "unstable->stable"
        changes.append(StabilityChange(parameter, root, int(r.mode), kind, freq, transition))
    return StabilityPath(
        parameter, readonly(v, None), readonly(margin, None), readonly(res.exists, None),
        readonly(verdict_codes(margin, tol), None), readonly(res.mode, None),
        readonly(res.frequency, None),
        tuple(changes), tuple(bounds), m, params,
    )  # fmt: skip
