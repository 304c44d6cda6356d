"""Local stability of the circling equilibria (Theorem 2): the table of contents.

* :mod:`.closed_forms` - A0, A1, A-1, D_k, P_k and the corrected conditions of Theorem 2,
  vectorised over parameter arrays.
* :mod:`.numeric` - finite-difference Jacobians on the tangent space and in minimal coordinates.
* :mod:`.report` - the verdict for one equilibrium (:func:`stability_report`).
* :mod:`.paths` - stability along a path in parameter space.
* :mod:`.maps` - stability over a grid of two parameters.
* :mod:`.kernels` - the compiled cubic roots and margins behind the closed forms.
"""

from .closed_forms import (
    ABD,
    Blocks,
    BlockSpectrum,
    CubicCoefficients,
    Factorisation,
    Margin,
    QCoefficients,
    abd_coefficients,
    block_circulant,
    block_spectrum,
    characteristic_polynomials,
    corollary_one,
    corollary_two,
    cubic_coefficients,
    d_blocks,
    equilibrium_exists,
    factor_polynomials,
    linearization_blocks,
    mode_conditions_hold,
    mode_eigenvalues,
    q_coefficients,
    spectral_abscissa,
    stability_margin,
    theorem_conditions,
    theorem_holds,
)
from .maps import MAP_PARAMETERS, stability_map
from .numeric import (
    TangentSpectrum,
    constraint_jacobian,
    minimal_coordinates,
    minimal_jacobian,
    minimal_jacobians,
    shape_jacobian,
    state_from_minimal,
    tangent_spectrum,
)
from .paths import PATH_PARAMETERS, StabilityChange, StabilityPath, stability_along_path
from .report import DEFAULT_TOL, SMALLEST_RADIUS, VERDICTS, StabilityReport, stability_report

__all__ = [
    "ABD",
    "DEFAULT_TOL",
    "MAP_PARAMETERS",
    "PATH_PARAMETERS",
    "SMALLEST_RADIUS",
    "VERDICTS",
    "BlockSpectrum",
    "Blocks",
    "CubicCoefficients",
    "Factorisation",
    "Margin",
    "QCoefficients",
    "StabilityChange",
    "StabilityPath",
    "StabilityReport",
    "TangentSpectrum",
    "abd_coefficients",
    "block_circulant",
    "block_spectrum",
    "characteristic_polynomials",
    "constraint_jacobian",
    "corollary_one",
    "corollary_two",
    "cubic_coefficients",
    "d_blocks",
    "equilibrium_exists",
    "factor_polynomials",
    "linearization_blocks",
    "minimal_coordinates",
    "minimal_jacobian",
    "minimal_jacobians",
    "mode_conditions_hold",
    "mode_eigenvalues",
    "q_coefficients",
    "shape_jacobian",
    "spectral_abscissa",
    "stability_along_path",
    "stability_map",
    "stability_margin",
    "stability_report",
    "state_from_minimal",
    "tangent_spectrum",
    "theorem_conditions",
    "theorem_holds",
]
