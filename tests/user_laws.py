"""Objects that scenario files of the tests name as "user_laws:ATTRIBUTE" (tests/ is on the path).

``SAME_AS_PAPER`` is a user law whose field and table are the paper's (a run with it must give
the paper's bits); ``figure_eight`` a compiled custom beacon path; the others are things a
``[law]`` table must refuse.
"""

from __future__ import annotations

import math

import numba

from beaconpursuit.system.laws import Law, folded_coefficients, paper_field

SAME_AS_PAPER = Law(name="same-as-paper", field=paper_field, n_coef=7, fold=folded_coefficients)
NOT_A_LAW = 3.0


@numba.njit
def figure_eight(t, a, w, p2, p3, p4, p5):  # pragma: no cover - compiled
    """A figure eight of half-width ``a`` at angular speed ``w``."""
    return a * math.sin(w * t), a * math.sin(w * t) * math.cos(w * t)


def not_compiled(t, p0, p1, p2, p3, p4, p5):
    """A path that is not compiled with numba.njit."""
    return 0.0, 0.0
