"""Circling equilibria (Theorem 1, Sec. `sec:Rel_EQ_exist`): the table of contents.

* :mod:`.existence` - the conditions of Theorem 1 for one (sigma, m), alpha*, the values, and
  the :class:`Equilibrium` record.
* :mod:`.enumeration` - every equilibrium of a parameter set, leftmost branch or all branches.
* :mod:`.families` - the continua of even n with 2M = n.
* :mod:`.identify` - which equilibrium a state is at.
* :mod:`.numeric` - relative equilibria and their stability for any law, pursuit graph and
  beacons at rest, by Newton on the shape dynamics (where the closed forms do not apply).
"""

from .enumeration import EquilibriumSet, find_equilibria, iter_equilibria, leftmost_equilibria
from .existence import (
    DEFAULT_ATOL,
    DEFAULT_MIN_DISTANCE,
    MAX_FULL_ENUMERATION_N,
    Equilibrium,
    ExistenceCheck,
    RejectedCandidate,
    alpha_star,
    equilibrium_values,
    evaluate_candidate,
    existence_conditions,
    m_period,
    named_equilibrium,
)
from .families import EquilibriumFamily, equilibrium_families
from .identify import EquilibriumMatch, identify_equilibrium
from .numeric import (
    NumericEquilibrium,
    NumericStability,
    numeric_stability,
    relative_equilibrium,
)

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_MIN_DISTANCE",
    "MAX_FULL_ENUMERATION_N",
    "Equilibrium",
    "EquilibriumFamily",
    "EquilibriumMatch",
    "EquilibriumSet",
    "ExistenceCheck",
    "NumericEquilibrium",
    "NumericStability",
    "RejectedCandidate",
    "alpha_star",
    "equilibrium_families",
    "equilibrium_values",
    "evaluate_candidate",
    "existence_conditions",
    "find_equilibria",
    "identify_equilibrium",
    "iter_equilibria",
    "leftmost_equilibria",
    "m_period",
    "named_equilibrium",
    "numeric_stability",
    "relative_equilibrium",
]
