"""Relative periodic orbits (beyond the paper's Sec. 7): the table of contents.

* :mod:`.rotating_frame` - the field in minimal coordinates (the rotating frame about the
  beacon), its variational equations and the Newton corrector of the shooting system.
* :mod:`.continuation` - branches of circling equilibria and of periodic orbits along one
  parameter, their bifurcations, and branch switching at Hopf points.
"""

from .continuation import (
    CONTINUATION_PARAMETERS,
    STATUSES,
    BifurcationPoint,
    Branch,
    continue_equilibria,
    continue_periodic,
    hopf_branch,
    parameter_value,
    with_parameter,
)

__all__ = [
    "CONTINUATION_PARAMETERS",
    "STATUSES",
    "BifurcationPoint",
    "Branch",
    "continue_equilibria",
    "continue_periodic",
    "hopf_branch",
    "parameter_value",
    "with_parameter",
]
