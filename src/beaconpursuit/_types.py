"""The shape vocabulary shared by every module.

Arrays, with any number of leading batch axes ``...``:

``State``, shape (..., n, 3)
    Physical state of the n agents: ``(x, y, heading)`` per agent, heading in radians, the unit
    velocity being ``x_i = (cos heading, sin heading)`` of `Explicit_MODEL`.
``Shape``, shape (..., n, 5)
    Scalar shape variables of `Scalar_Shape_DEFN`, agent-major, in the paper's xi ordering
    ``(rho_i, kappa_i, theta_i, rho_ib, kappa_ib)``; flattened to (..., 5n) index ``5*i + j``.

``Trajectory`` arrays put time first: (T, n, 3) and (T, n, 5).

Agents are numbered 0..n-1 in code (1..n in the paper); index arithmetic is modulo n: agent i
pursues agent i+1 (its successor) and is pursued by i-1.
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

__all__ = [
    "KAPPA",
    "KAPPA_B",
    "RHO",
    "RHO_B",
    "SHAPE_NAMES",
    "STATE_NAMES",
    "THETA",
    "FloatArray",
    "html_summary",
    "text_summary",
    "wrap_angle",
]

FloatArray: TypeAlias = npt.NDArray[np.float64]

STATE_NAMES: tuple[str, str, str] = ("x", "y", "heading")
SHAPE_NAMES: tuple[str, ...] = ("rho", "kappa", "theta", "rho_b", "kappa_b")
RHO, KAPPA, THETA, RHO_B, KAPPA_B = range(5)


def wrap_angle(angle: npt.ArrayLike) -> FloatArray:
    """Wrap angles (radians) to [-pi, pi).

    Examples
    --------
    >>> float(wrap_angle(3 * np.pi / 2))
    -1.5707963267948966
    >>> float(wrap_angle(np.pi))
    -3.141592653589793
    """
    a = np.asarray(angle, dtype=float)
    return np.mod(a + np.pi, 2.0 * np.pi) - np.pi


def text_summary(title: str, rows: Sequence[tuple[str, str]]) -> str:
    """How a result reads in a terminal: ``Title(key=value, ...)`` on one line.

    Examples
    --------
    >>> text_summary("Trajectory", [("n", "3"), ("status", "'success'")])
    "Trajectory(n=3, status='success')"
    """
    return f"{title}(" + ", ".join(f"{k}={v}" for k, v in rows) + ")"


def html_summary(title: str, rows: Sequence[tuple[str, str]]) -> str:
    """How a result shows itself in Jupyter (``_repr_html_``): a small two-column table, the
    title as its caption, every text escaped.

    Examples
    --------
    >>> html_summary("Trajectory", [("n", "3")])
    '<table><caption>Trajectory</caption><tr><th>n</th><td>3</td></tr></table>'
    """
    body = "".join(
        f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in rows
    )
    return f"<table><caption>{html.escape(title)}</caption>{body}</table>"
