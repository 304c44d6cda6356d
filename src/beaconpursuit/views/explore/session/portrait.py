"""The n = 3 pure-shape phase portrait of the explorer's setting (Figure 5).

:func:`portrait_of` gives the :class:`Portrait` of the reduced flow on M_k, with the run's
(kappa_1, rho_1) to draw on it.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ....errors import BeaconPursuitError, InvalidParameterError
from .scenario import scenario_of
from .setting import Setting, read_only

if TYPE_CHECKING:  # pragma: no cover
    from ....theory.pure_shape import PhasePortrait
    from .motion import Motion


@dataclasses.dataclass(frozen=True, eq=False)
class Portrait:
    """The n = 3 pure-shape phase portrait (Figure 5), or why there is none.

    Attributes
    ----------
    k : int
        The manifold M_k.
    data : PhasePortrait or None
        :func:`~beaconpursuit.theory.pure_shape.phase_portrait`'s data over one period of
        kappa_1, (0, 2 pi), and rho_1 in (0, 6): the grid kappa1 (K,), rho1 (R,), the field
        d_kappa1, d_rho1 (R, K), the nullclines, Delta, the asymptote.
    reason : str
        Why there is no portrait ("" when there is one).
    run_kappa1, run_rho1 : ndarray, shape (F,)
        The run's (kappa_1, rho_1) (agent 1's bearing to agent 2, wrapped into [0, 2 pi), and
        their distance), to draw on the portrait; empty without a run.
    """

    k: int
    data: PhasePortrait | None
    reason: str = ""
    run_kappa1: np.ndarray = dataclasses.field(default_factory=lambda: read_only(np.empty(0)))
    run_rho1: np.ndarray = dataclasses.field(default_factory=lambda: read_only(np.empty(0)))


def portrait_of(
    setting: Setting, *, k: int | None = None, motion: Motion | None = None
) -> Portrait | None:
    """The phase portrait of the reduced flow on M_k for n = 3 (Figure 5).

    Parameters
    ----------
    setting : Setting
    k : int, optional
        The manifold, 1 or 2; default that of a ring start in the setting's direction
        (k = 1 counter-clockwise, k = 2 clockwise, as for ``spiral.toml``).
    motion : Motion, optional
        The run whose (kappa_1, rho_1) the portrait carries.

    Returns
    -------
    Portrait or None
        None for n != 3; ``data`` None with the reason where the parameters give no
        portrait (per-agent alpha_i, the law family).

    Raises
    ------
    ScenarioError
        As :func:`scenario_of`.
    InvalidParameterError
        For k other than 1 or 2.
    """
    from ....checks import integer
    from ....theory.pure_shape import phase_portrait

    scenario = scenario_of(setting)
    if setting.n != 3:
        return None
    if k is None:
        k = 2 if setting.direction < 0 else 1
    k = integer("k", k, 1)
    if k > 2:
        raise InvalidParameterError(f"`k` must be 1 or 2 (n = 3), got {k}")
    run: dict[str, Any] = {}
    if motion is not None and motion.trajectory.setup is None:
        shape = motion.trajectory.shape_variables()[:, 0]
        run = {
            "run_kappa1": read_only(np.mod(shape[:, 1], 2 * math.pi)),
            "run_rho1": read_only(shape[:, 0]),
        }
    fails = scenario.setup.closed_forms_apply(scenario.params)
    if fails is not None:
        why = f"no phase portrait: the closed forms do not apply ({fails})"
        return Portrait(k, None, why, **run)
    if not scenario.params.is_homogeneous():
        why = "no phase portrait: it needs one alpha for every agent (A4)"
        return Portrait(k, None, why, **run)
    try:
        data = phase_portrait(
            scenario.params, k, kappa1_range=(0.0, 2 * math.pi), rho1_range=(0.0, 6.0),
            grid=(41, 31),
        )  # fmt: skip
    except BeaconPursuitError as err:
        return Portrait(k, None, f"no phase portrait: {err}", **run)
    return Portrait(k, data, "", **run)
