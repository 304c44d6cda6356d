"""Stability over a grid of two parameters: the closed forms of Theorem 2, vectorised.

One compiled, parallel pass (:mod:`.kernels`) gives the verdict, the spectral abscissa and the
existence of the leftmost-branch equilibrium at every point of the grid.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from ...checks import integers, positive, reals
from ...errors import InvalidParameterError, show_value
from . import kernels as _kern
from .closed_forms import kernel_inputs, stability_margin
from .report import DEFAULT_TOL, VERDICTS, verdict_codes

__all__ = ["MAP_PARAMETERS", "stability_map"]

#: Parameters a map may span (:func:`stability_map`).
MAP_PARAMETERS = ("alpha", "alpha0", "lam", "mu", "m", "n")


def stability_map(
    x: tuple[str, npt.ArrayLike],
    y: tuple[str, npt.ArrayLike],
    *,
    n: int | None = None,
    m: int | None = None,
    lam: float | None = None,
    alpha: float | None = None,
    alpha0: float | None = None,
    mu: float = 1.0,
    speed: float = 1.0,
    tol: float = DEFAULT_TOL,
    spectral_abscissa: bool | None = None,
    margin: bool | None = None,
) -> Any:
    """Verdict, spectral abscissa, existence of the leftmost equilibrium over two parameters.

    Closed form and vectorised (one compiled, parallel pass). The two axes are any two of
    :data:`MAP_PARAMETERS`; every other parameter is fixed by its keyword.

    Parameters
    ----------
    x, y : (str, array_like)
        (name, values) of the two axes; ``x`` runs along the last dimension.
    n, m, lam, alpha, alpha0, mu : scalars
        The fixed parameters (each required unless it is an axis; mu defaults to 1).
    speed : float
        Common speed nu (scales the spectral abscissa and the frequency).
    tol : float
        Marginal band of the verdict.
    spectral_abscissa : bool, default True
        False skips the roots and evaluates only the corrected Theorem `THM:MAIN_Stability`
        (faster); the verdict is then "stable" / "unstable" / "none", without "marginal".
    margin : bool, optional
        Deprecated alias of ``spectral_abscissa`` (the name it had; not a gain or phase margin).

    Returns
    -------
    xarray.Dataset
        Dimensions (y name, x name). Variables: ``exists`` (the equilibrium exists,
        `Proposition_4`/`CoNd__2`), ``collision_free`` (gcd(m, n) = 1: no two agents share a
        point of the orbit), ``verdict`` (int8 codes of :data:`VERDICTS`), ``theorem_holds``, and
        with ``spectral_abscissa``: ``spectral_abscissa`` (the largest real part of the 3n - 1
        shape-space eigenvalues, 1/time; NaN where there is no equilibrium), ``mode``,
        ``frequency``. The Dataset has no ``margin`` variable: ``spectral_abscissa`` is it
        under its name (``plot_stability_map`` still reads ``margin`` from older files).

    Raises
    ------
    InvalidParameterError
        For a bad axis or parameter, or ``spectral_abscissa`` and ``margin`` both given with
        different values.

    Examples
    --------
    >>> ds = stability_map(("alpha", np.linspace(-1, 1, 5)), ("alpha0", np.linspace(0, 1, 3)),
    ...                    n=6, m=1, lam=0.5)
    >>> ds.spectral_abscissa.shape, sorted(ds.data_vars)[:3]
    ((3, 5), ['collision_free', 'exists', 'frequency'])
    """
    import xarray as xr

    if (
        margin is not None
        and spectral_abscissa is not None
        and bool(margin) != bool(spectral_abscissa)
    ):
        raise InvalidParameterError(
            f"`margin` is an alias of `spectral_abscissa`; got margin={margin!r} and "
            f"spectral_abscissa={spectral_abscissa!r}"
        )
    spectral_abscissa = bool(
        spectral_abscissa if spectral_abscissa is not None else True if margin is None else margin
    )
    fixed: dict[str, Any] = {"n": n, "m": m, "lam": lam, "alpha": alpha, "alpha0": alpha0}
    fixed["mu"] = mu
    axes = []
    for label, axis in (("x", x), ("y", y)):
        try:
            name, vals = axis
        except (TypeError, ValueError):
            raise InvalidParameterError(
                f"`{label}` must be a pair (name, values), got {show_value(axis)}"
            ) from None
        if name not in MAP_PARAMETERS:
            raise InvalidParameterError(
                f"`{label}` must name one of {MAP_PARAMETERS}, got {show_value(name)}"
            )
        vals = np.asarray(vals)
        if vals.ndim != 1 or vals.size < 1:
            raise InvalidParameterError(f"`{label}` values must be a 1-D array, got {vals.shape}")
        axes.append((name, vals))
    (xn, xv), (yn, yv) = axes
    if xn == yn:
        raise InvalidParameterError(
            f"`x` and `y` must name different parameters, got {show_value(xn)}"
        )
    grid = dict(fixed)
    grid[xn] = xv[None, :]
    grid[yn] = yv[:, None]
    missing = [k for k, v in grid.items() if v is None]
    if missing:
        raise InvalidParameterError(f"fixed parameter(s) {missing} must be given (not axes)")
    speed = positive("speed", speed)
    tol = positive("tol", tol)
    args = (grid["lam"], grid["alpha"], grid["alpha0"], grid["m"], grid["n"])
    shape = (yv.size, xv.size)
    mm = np.broadcast_to(integers("m", grid["m"]), shape)
    nn = np.broadcast_to(integers("n", grid["n"], 2), shape)
    data: dict[str, Any] = {"collision_free": (np.gcd(mm, nn) == 1)}
    if spectral_abscissa:
        r = stability_margin(grid["lam"], grid["mu"], *args[1:])
        g, w = (r.margin, r.frequency) if speed == 1.0 else (speed * r.margin, speed * r.frequency)
        data.update(
            exists=np.broadcast_to(r.exists, shape),
            verdict=verdict_codes(np.broadcast_to(g, shape), tol),
            theorem_holds=np.broadcast_to(r.holds, shape),
            spectral_abscissa=np.broadcast_to(g, shape),
            mode=np.broadcast_to(r.mode, shape),
            frequency=np.broadcast_to(w, shape),
        )
    else:
        reals("mu", grid["mu"], above=0.0)
        shape_, flat = kernel_inputs(*args)
        ex = np.empty(flat[0].size, dtype=np.bool_)
        ho = np.empty(flat[0].size, dtype=np.bool_)
        big = flat[0].size >= _kern.PARALLEL_MIN
        (_kern.conditions_kernel if big else _kern.conditions_serial)(*flat, ex, ho)
        ex = np.broadcast_to(ex.reshape(shape_), shape)
        ho = np.broadcast_to(ho.reshape(shape_), shape)
        code = np.where(ex, np.where(ho, 1, -1), -2).astype(np.int8)
        data.update(exists=ex, verdict=code, theorem_holds=ho)
    dims = (yn, xn)
    attrs = {k: v for k, v in fixed.items() if k not in (xn, yn)}
    attrs.update(
        speed=speed,
        tol=tol,
        verdicts=str(dict(VERDICTS)),
        branch="leftmost",
        method="closed form (numba kernel)",
    )
    return xr.Dataset(
        {k: (dims, np.asarray(v)) for k, v in data.items()},
        coords={xn: xv, yn: yv},
        attrs=attrs,
    )
