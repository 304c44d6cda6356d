"""The range of lambda that the paper's analysis assumes: one check for every theory function.

The law `u_i_top_level` is defined for lambda in [0, 1] (:class:`~beaconpursuit.params.
PursuitParams` accepts the closed interval), but the analysis of the paper keeps to the open
interval (0, 1), and its formulas break at the endpoints:

* Theorem 1 (`eqn:equilibriumValuesFromTheorem`): the orbit radius rho_b = lambda / (mu lambda
  cos alpha_0 + mu (1 - lambda) sin kappa_ib sin alpha*) is 0 at lambda = 0 (without the beacon
  term no orbit about the beacon exists), and at lambda = 1 the pursuit term that fixes alpha*
  and the spacing vanishes, so every arrangement on the circle is an equilibrium (a continuum
  that the theorem's enumeration does not describe).
* Theorem 2 (`abcd_DEFN`): a = cos alpha_0 + (1/lambda - 1) sin alpha* divides by lambda, and the
  block circulant at lambda = 1 has the continuum's zero eigenvalues.
* The pure-shape reduction (`eqn:dynamics_on_manifold`) and its equilibrium radius
  rho_1 = 2 lambda sin(k pi / n) / (mu margin) collapse to rho_1 = 0 at lambda = 0.
* The orbit design inverts rho_b = 1 / (mu a), with a from Theorem 2.

The numeric routes (:mod:`beaconpursuit.theory.equilibria.numeric`, the finite-difference
Jacobians of :mod:`beaconpursuit.theory.stability`) take any lambda in [0, 1].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..checks import reals
from ..errors import InvalidParameterError, show_value

__all__ = ["open_lambda"]


def open_lambda(what: str, lam: Any) -> Any:
    """``lam`` (a float, or a float array of any shape) once every value lies in (0, 1).

    Parameters
    ----------
    what : str
        The analysis that needs the open interval ("Theorem 1"), the head of the message.
    lam : float or array_like
        lambda, one value or many.

    Returns
    -------
    float or ndarray
        A float for a scalar ``lam``, else the float array of :func:`~beaconpursuit.checks.reals`.

    Raises
    ------
    InvalidParameterError
        "Theorem 1 needs lambda (`lam`) in the open interval (0, 1), got 0.0" (with the index of the
        first value outside for an array), or for values that are not finite real numbers.

    Examples
    --------
    >>> open_lambda("Theorem 1", 0.5)
    0.5
    >>> open_lambda("Theorem 1", 1.0)
    Traceback (most recent call last):
    ...
    beaconpursuit.errors.InvalidParameterError: Theorem 1 needs lambda (`lam`) in the open interval (0, 1), got 1.0
    """  # noqa: E501
    arr = reals("lam", lam)
    bad = ~((arr > 0.0) & (arr < 1.0))
    if bad.any():
        where = np.unravel_index(int(np.argmax(bad)), arr.shape)
        at = f" at index {tuple(int(i) for i in where)}" if arr.ndim else ""
        raise InvalidParameterError(
            f"{what} needs lambda (`lam`) in the open interval (0, 1), got "
            f"{show_value(float(arr[where]))}{at}"
        )
    return float(arr) if arr.ndim == 0 else arr
