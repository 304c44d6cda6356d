"""What the theory says about the explorer's setting: its circling equilibria and verdicts.

:func:`theory_of` lists the leftmost-branch circling equilibria (Theorem 1) with their
verdicts (Theorem 2, corrected): the rows (:class:`EquilibriumRow`) of a :class:`Theory`.
:func:`theory_key` tells a page when the last Theory still holds.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from .scenario import scenario_of
from .setting import Setting

if TYPE_CHECKING:  # pragma: no cover
    from ....files.scenario import Scenario
    from ....params import PursuitParams


@dataclasses.dataclass(frozen=True)
class EquilibriumRow:
    """One circling equilibrium of the leftmost branch and its local stability.

    Attributes
    ----------
    direction : int
        +1 counter-clockwise, -1 clockwise.
    m : int
        kappa_i - alpha_i = m pi / n - mean(alpha_i) for every i (canonical, 1..2n-1).
    rho_b : float
        The orbit radius (every agent's distance to the beacon).
    angular_speed : float
        direction / rho_b (speed 1), counter-clockwise positive.
    verdict : str
        "stable", "marginal" or "unstable" (Theorem 2 corrected, or the numeric route);
        "none" where the spectrum is beyond floating point.
    spectral_abscissa : float
        The largest real part of the 3n - 1 shape-space eigenvalues (0.0 with "none").
    frequency : float
        The absolute imaginary part of that eigenvalue.
    label : str
        E.g. ``ccw m = 2``.
    """

    direction: int
    m: int
    rho_b: float
    angular_speed: float
    verdict: str
    spectral_abscissa: float
    frequency: float
    label: str


@dataclasses.dataclass(frozen=True)
class Theory:
    """What the theory says about a setting.

    Attributes
    ----------
    applies : str or None
        None where the closed forms apply (the paper's law, lambda in (0, 1), one beacon at
        rest, one cycle through all agents); else why not, in one line.
    rows : tuple of EquilibriumRow
        The leftmost-branch equilibria (Theorem 1) by m, counter-clockwise first.
    expected : tuple of float
        The radii of the stable ones: the circles a run may settle on.
    method : str
        "closed form" (common alpha: Theorem 2) or "numeric" (per-agent alpha_i: the full
        dynamics' Jacobian in minimal coordinates, as ``stability_report`` computes it).
    reason : str
        Why ``rows`` is empty, when it is ("" otherwise).
    """

    applies: str | None
    rows: tuple[EquilibriumRow, ...]
    expected: tuple[float, ...]
    method: str = ""
    reason: str = ""


def paper_params(scenario: Scenario) -> PursuitParams:
    """The parameters in pursuit order (a single cycle is the ring relabelled)."""
    from ....system.model import as_graph

    p = scenario.params
    order = as_graph(scenario.setup.graph, p.n).ring_order()
    if order is None or list(order) == list(range(p.n)):
        return p
    idx = list(order)
    return p.replace(alpha=np.asarray(p.alpha)[idx])


def row_label(direction: int, m: int) -> str:
    """The label of a leftmost-branch equilibrium, e.g. ``ccw m = 2`` (``EquilibriumRow.label``)."""
    return f"{'ccw' if direction > 0 else 'cw'} m = {m}"


def theory_of(setting: Setting) -> Theory:
    """The circling equilibria of the leftmost branch and their stability.

    :func:`~beaconpursuit.theory.equilibria.find_equilibria` gives the equilibria (Theorem
    1, `remark:leftbranch`). With a common alpha their spectral abscissae come from the closed
    forms of Theorem 2 (corrected), one vectorised call over m; with per-agent alpha_i from
    the Jacobian of the full dynamics in minimal coordinates
    (:func:`~beaconpursuit.theory.stability.minimal_jacobians`, every equilibrium's differences
    in one evaluation of the closed loop), the route ``stability_report`` takes there, without
    its constraint eigenvalues. Both give ``stability_report``'s verdicts and spectral
    abscissae. Only the leftmost branch is listed: every branch would be 2^(n-1) sign
    patterns (1566 equilibria for Figure 2), and Theorem 2 is about this one.

    Raises
    ------
    ScenarioError
        As :func:`scenario_of`.
    """
    from ....theory.equilibria import find_equilibria
    from ....theory.stability import DEFAULT_TOL, VERDICTS, spectral_abscissa
    from ....theory.stability.report import verdict_codes

    scenario = scenario_of(setting)
    fails = scenario.setup.closed_forms_apply(scenario.params)
    if fails is not None:
        return Theory(fails, (), ())
    p = paper_params(scenario)
    found = find_equilibria(p)
    eqs = list(found)
    if not eqs:
        return Theory(None, (), (), "", found.reason or found.left_out)
    if p.is_homogeneous():
        m = np.array([e.m for e in eqs])
        r = spectral_abscissa(p.lam, p.mu_common, float(p.alpha[0]), p.alpha0, m, p.n)
        sa, freq = np.array(r.spectral_abscissa, dtype=float), np.array(r.frequency)
        method = "closed form"
        lost = np.flatnonzero(np.isnan(sa))  # on the kernel's existence boundary
        if lost.size:
            sa[lost], freq[lost] = _numeric_abscissae(p, [eqs[i] for i in lost])
    else:
        sa, freq = _numeric_abscissae(p, eqs)
        method = "numeric"
    codes = verdict_codes(sa, DEFAULT_TOL)  # a value beyond floating point: "none"
    sa, freq = np.nan_to_num(sa, nan=0.0), np.nan_to_num(freq, nan=0.0)
    rows = []
    for e, a, w, c in zip(eqs, sa, freq, codes, strict=True):
        d, k = int(e.direction), int(e.m)
        row = EquilibriumRow(
            d, k, float(e.rho_b), float(e.angular_speed), VERDICTS[int(c)], float(a), float(w),
            row_label(d, k),
        )  # fmt: skip
        rows.append(row)
    rows = tuple(sorted(rows, key=lambda r: (-r.direction, r.m)))
    expected = tuple(r.rho_b for r in rows if r.verdict == "stable")
    return Theory(None, rows, expected, method)


THEORY_FIELDS = (
    "n", "lam", "mu", "alpha0", "alpha", "beacon", "beacon_radius", "beacon_speed", "graph",
    "graph_step",
)  # fmt: skip
"""The fields of a :class:`Setting` that :func:`theory_of` reads (the rest only validates)."""


def theory_key(setting: Setting) -> tuple[Any, ...]:
    """The values of :data:`THEORY_FIELDS`: two valid settings with equal keys have equal
    :func:`theory_of`, so a page may keep the last Theory while only the seed, the start,
    the time span or the map change."""
    return tuple(getattr(setting, name) for name in THEORY_FIELDS)


def _numeric_abscissae(p: PursuitParams, eqs: list[Any]) -> tuple[np.ndarray, np.ndarray]:
    """Spectral abscissa and frequency of each equilibrium from its minimal Jacobian."""
    from ....theory.stability import minimal_jacobians

    # One eigvals call per matrix: faster here than numpy's stacked call on (E, N, N).
    top = np.array([_leading(np.linalg.eigvals(J)) for J in minimal_jacobians(p, eqs)])
    return top.real.copy(), np.abs(top.imag)


def _leading(ev: np.ndarray) -> complex:
    return complex(ev[np.argmax(ev.real)])
