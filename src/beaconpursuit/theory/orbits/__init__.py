"""Relative periodic orbits: the precessing trajectories that leave M_k (Sec. `sec:Pure_Shape`),
and branches of solutions along one parameter.

* :mod:`.symmetry` - the rotation about the beacon and the cyclic relabelling, acting on states.
* :mod:`.variational` - the compiled field, its Jacobian, and DOP853 flows with monodromy.
* :mod:`.shooting` - :class:`PeriodicOrbit` and :func:`find_periodic_orbit` (Newton shooting
  with phase conditions), the shooting residual, comparing orbits.
* :mod:`.floquet` - :class:`Floquet`: monodromy (variational and finite differences),
  multipliers with the trivial ones set apart, the stability verdict.
* :mod:`.seeds` - :func:`orbit_seed`: a state and a period guess from a run that does not settle.
* :mod:`.rotating_frame` - the field in minimal coordinates (the rotating frame about the
  beacon), its variational equations and the Newton corrector of the continuation.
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
from .floquet import Floquet, floquet_multipliers, monodromy, monodromy_fd, multipliers_of
from .seeds import OrbitSeed, orbit_seed, shape_features
from .shooting import (
    PeriodicOrbit,
    dense_orbit,
    find_periodic_orbit,
    orbit_amplitude,
    orbit_distance,
    precession_of,
    same_orbit,
    shooting_residual,
)
from .symmetry import (
    act,
    act_inverse,
    check_index_shift,
    rotation_generator,
    shift_allowed,
    tangent_act_inverse,
    wrapped_difference,
)
from .variational import field_jacobian, flow, flow_with_monodromy, sample_flow, solve_flow

__all__ = [
    "CONTINUATION_PARAMETERS",
    "STATUSES",
    "BifurcationPoint",
    "Branch",
    "Floquet",
    "OrbitSeed",
    "PeriodicOrbit",
    "act",
    "act_inverse",
    "check_index_shift",
    "continue_equilibria",
    "continue_periodic",
    "dense_orbit",
    "field_jacobian",
    "find_periodic_orbit",
    "floquet_multipliers",
    "flow",
    "flow_with_monodromy",
    "hopf_branch",
    "monodromy",
    "monodromy_fd",
    "multipliers_of",
    "orbit_amplitude",
    "orbit_distance",
    "orbit_seed",
    "parameter_value",
    "precession_of",
    "rotation_generator",
    "same_orbit",
    "sample_flow",
    "shape_features",
    "shift_allowed",
    "shooting_residual",
    "solve_flow",
    "tangent_act_inverse",
    "with_parameter",
    "wrapped_difference",
]
