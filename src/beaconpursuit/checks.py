"""Argument checks: the one place the generic rules live.

Each check takes the argument's name and its value, returns the value in canonical form (an
``int``, a ``float``, a float array) and otherwise raises a typed error whose message names the
argument, the rule and the value received (shown by :func:`~beaconpursuit.errors.show_value`)::

    `dt` must be finite and > 0, got -0.1
    `lam` must lie in the open interval (0, 1), got 1.0

A bool is never a number here (``True`` is refused where an integer or a real is wanted), nor is
a string that spells one. Checks specific to one concept (the coincident agents of a shape, the
keys of a scenario) stay in the module of that concept.
"""

from __future__ import annotations

import numbers
from collections.abc import Collection
from typing import Any

import numpy as np
import numpy.typing as npt

from ._types import FloatArray
from .errors import InvalidParameterError, show_value

__all__ = [
    "choice", "instance", "integer", "integers", "point", "positive", "readonly", "real", "reals",
]


def integer(name: str, value: Any, minimum: int | None = None, *, or_none: bool = False) -> Any:
    """``value`` as an ``int``, >= ``minimum`` when given; with ``or_none``, None passes.

    Any integral number is accepted (``numpy.int64`` included); a bool, a float (3.0 included)
    or a string is refused.

    Raises
    ------
    InvalidParameterError
        "`n` must be an integer >= 2, got 1".
    """
    if value is None and or_none:
        return None
    rule = "an integer" + (f" >= {minimum}" if minimum is not None else "")
    rule += " or None" if or_none else ""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InvalidParameterError(f"`{name}` must be {rule}, got {show_value(value)}")
    if minimum is not None and int(value) < minimum:
        raise InvalidParameterError(f"`{name}` must be {rule}, got {int(value)}")
    return int(value)


def _rule(above: float | None, at_least: float | None, below: float | None,
          at_most: float | None) -> str:
    """The range in words: "be finite and > 0", "lie in the open interval (0, 1)"."""
    lo = above if above is not None else at_least
    hi = below if below is not None else at_most
    if lo is not None and hi is not None:
        left, right = "(" if above is not None else "[", ")" if below is not None else "]"
        kind = {"()": "the open interval", "[]": "the closed interval"}.get(left + right)
        return f"lie in {kind or 'the interval'} {left}{lo:.3g}, {hi:.3g}{right}"
    parts = [f"{sign} {bound:.3g}" for sign, bound in
             ((">", above), (">=", at_least), ("<", below), ("<=", at_most)) if bound is not None]
    return " and ".join(["be finite", *parts])


def _inside(v: Any, above: float | None, at_least: float | None, below: float | None,
            at_most: float | None) -> Any:
    """Where ``v`` (a float or an array) is finite and within the bounds."""
    ok = np.isfinite(v)
    for bound, holds in ((above, np.greater), (at_least, np.greater_equal),
                         (below, np.less), (at_most, np.less_equal)):
        if bound is not None:
            ok = ok & holds(v, bound)
    return ok


def real(name: str, value: Any, *, above: float | None = None, at_least: float | None = None,
         below: float | None = None, at_most: float | None = None, or_none: bool = False,
         note: str = "") -> Any:
    """``value`` as a finite ``float`` within the bounds given; with ``or_none``, None passes.

    ``above``/``below`` are strict bounds, ``at_least``/``at_most`` inclusive ones. Any real
    number is accepted (numpy scalars and 0-d arrays included); a bool or a string is refused.
    ``note`` follows the rule in the message (" (radians)").

    Raises
    ------
    InvalidParameterError
        "`dt` must be a real number, got '0.1'", "`dt` must be finite and > 0, got 0.0".
    """
    if value is None and or_none:
        return None
    v = value[()] if isinstance(value, np.ndarray) and value.ndim == 0 else value
    if isinstance(v, bool | np.bool_) or not isinstance(v, numbers.Real):
        kind = "a real number or None" if or_none else "a real number"
        raise InvalidParameterError(f"`{name}` must be {kind}, got {show_value(value)}")
    out = float(v)
    if not _inside(out, above, at_least, below, at_most):
        rule = _rule(above, at_least, below, at_most)
        shown = show_value(value if type(value) in (int, float) else out)  # not np.float64(1.0)
        raise InvalidParameterError(f"`{name}` must {rule}{note}, got {shown}")
    return out


def positive(name: str, value: Any, *, or_none: bool = False) -> Any:
    """``real(name, value, above=0)``: a finite ``float`` > 0 (or None, with ``or_none``)."""
    return real(name, value, above=0.0, or_none=or_none)


def reals(name: str, value: npt.ArrayLike, *, above: float | None = None,
          at_least: float | None = None, below: float | None = None,
          at_most: float | None = None, note: str = "") -> FloatArray:
    """``value`` as a float array (any shape, not copied when it is one), every element
    finite and within the bounds of :func:`real`; the message shows the first element that is
    not, and its index.

    Raises
    ------
    InvalidParameterError
        "`mu` must be finite and > 0, got -1.0 at index (2,)", or for values that are not
        real numbers (strings, None, bools).
    """
    arr = np.asarray(value)
    if arr.dtype.kind not in "iuf":
        raise InvalidParameterError(
            f"`{name}` must be an array of real numbers, got {show_value(value)}"
        )
    arr = arr.astype(float, copy=False)
    bad = ~_inside(arr, above, at_least, below, at_most)
    if bad.any():
        where = np.unravel_index(int(np.argmax(bad)), arr.shape)
        at = f" at index {tuple(int(i) for i in where)}" if arr.ndim else ""
        rule = _rule(above, at_least, below, at_most)
        raise InvalidParameterError(
            f"`{name}` must {rule}{note}, got {show_value(float(arr[where]))}{at}"
        )
    return arr


def integers(name: str, value: npt.ArrayLike, minimum: int | None = None) -> npt.NDArray[np.int64]:
    """``value`` as an int64 array (any shape), every element >= ``minimum`` when given.

    Integer arrays and float arrays of whole numbers are accepted; bools and strings are not.

    Raises
    ------
    InvalidParameterError
        "`n` must be an integer >= 2, got 1".
    """
    arr = np.asarray(value)
    whole = arr.dtype.kind in "iu" or (
        arr.dtype.kind == "f" and bool(np.all(np.isfinite(arr) & (arr == np.round(arr))))
    )
    if not whole:
        raise InvalidParameterError(f"`{name}` must be an integer, got {show_value(value)}")
    out = arr.astype(np.int64)
    if minimum is not None and (out < minimum).any():
        raise InvalidParameterError(
            f"`{name}` must be an integer >= {minimum}, got {out[out < minimum].flat[0]}"
        )
    return out


def point(name: str, value: Any) -> FloatArray:
    """``value`` as a read-only float array of shape (2,), both coordinates finite real
    numbers (a string or a bool is not one).

    Raises
    ------
    InvalidParameterError
        "`beacon` must be a finite point (x, y), got (0.0, nan)".
    """
    try:
        out = np.asarray(value)
    except (TypeError, ValueError):  # ragged
        out = None
    if out is None or out.dtype.kind not in "iuf" or out.shape != (2,) or not (
        np.isfinite(out).all()
    ):
        raise InvalidParameterError(
            f"`{name}` must be a finite point (x, y), got {show_value(value)}"
        )
    out = out.astype(float)  # a copy
    out.setflags(write=False)
    return out


def choice(name: str, value: Any, names: Collection[str], *, context: str = "") -> str:
    """``value``, a string among ``names``; ``context`` follows the list in the message.

    Raises
    ------
    InvalidParameterError
        "`method` must be one of ['rk4', 'dopri5'], got 'euler'".
    """
    if not isinstance(value, str) or value not in names:
        raise InvalidParameterError(
            f"`{name}` must be one of {list(names)}{context}, got {show_value(value)}"
        )
    return value


def instance(name: str, value: Any, cls: type, *, or_none: bool = False) -> Any:
    """``value``, an instance of ``cls`` (or None, with ``or_none``).

    Raises
    ------
    InvalidParameterError
        "`params` must be a PursuitParams, got dict".
    """
    if isinstance(value, cls) or (or_none and value is None):
        return value
    article = "an" if cls.__name__[:1].lower() in "aeiou" else "a"
    raise InvalidParameterError(
        f"`{name}` must be {article} {cls.__name__}{' or None' if or_none else ''}, got "
        f"{type(value).__name__}"
    )


def readonly(a: npt.ArrayLike, dtype: npt.DTypeLike = float) -> np.ndarray:
    """A read-only copy of ``a`` as an array of ``dtype`` (None keeps the dtype of ``a``)."""
    out = np.array(a, dtype=dtype)
    out.setflags(write=False)
    return out
