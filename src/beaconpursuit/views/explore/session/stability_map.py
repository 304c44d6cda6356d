"""The stability map of the explorer's setting over two of its parameters (closed forms).

:func:`map_of` gives the :class:`MapData` of the leftmost-branch equilibrium m over the
setting's map axes, every other parameter at the setting's value.

Per-agent alpha_i and the map: the closed forms of Theorem 2 need one alpha (A4). With
per-agent alpha_i the map is that of the common alpha equal to the mean of the alpha_i, which
has the same leftmost-branch alpha* = m pi / n - mean(alpha_i) and so the same orbit radius
rho_b (`alpha_star_soln` depends on the alpha_i through their sum only); its verdicts are those
of the common-alpha system, which ``MapData.note`` says. A click on the alpha axis
(:func:`~beaconpursuit.views.explore.session.setting.move_to`) shifts every alpha_i by the same
amount, so the pattern is kept and its mean moves to the click.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from ....errors import InvalidParameterError, show_value
from .scenario import scenario_of
from .setting import MAP_AXES, Setting, read_only

if TYPE_CHECKING:  # pragma: no cover
    from .motion import Motion


@dataclasses.dataclass(frozen=True, eq=False)
class MapData:
    """The stability map of the leftmost-branch equilibrium m over two parameters.

    Attributes
    ----------
    x_name, y_name : str
    x : ndarray, shape (nx,)
    y : ndarray, shape (ny,)
    verdict : ndarray of int8, shape (ny, nx)
        Codes of ``VERDICTS``: 1 stable, 0 marginal, -1 unstable, -2 no equilibrium.
    spectral_abscissa : ndarray, shape (ny, nx)
        0.0 where there is no equilibrium (verdict -2).
    m : int
    point : (float, float)
        The setting's (x, y).
    point_verdict : str
        The verdict at the point (closed form), "none" where there is no equilibrium.
    available : str or None
        None when the map is drawn; else why not (the arrays are then empty).
    note : str or None
        A line to show with the map (per-agent alpha_i: what the map is of).
    """

    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    verdict: np.ndarray
    spectral_abscissa: np.ndarray
    m: int
    point: tuple[float, float]
    point_verdict: str
    available: str | None
    note: str | None = None


def _axis_value(setting: Setting, name: str) -> float:
    return setting.alpha_mean if name == "alpha" else float(getattr(setting, name))


def _check_axes(setting: Setting, size: Any) -> tuple[int, int]:
    from ....checks import integer, real

    for label in ("map_x", "map_y"):
        name = getattr(setting, label)
        if name not in MAP_AXES:
            raise InvalidParameterError(
                f"`{label}` must be one of {', '.join(map(repr, MAP_AXES))}, got {show_value(name)}"
            )
        rng = getattr(setting, f"{label}_range")
        if not isinstance(rng, tuple) or len(rng) != 2:
            raise InvalidParameterError(
                f"`{label}_range` must be a pair (low, high), got {show_value(rng)}"
            )
        lo, hi = (real(f"{label}_range", v) for v in rng)
        if not lo < hi:
            raise InvalidParameterError(f"`{label}_range` must be increasing, got ({lo:g}, {hi:g})")
        if name == "lam" and not (lo > 0.0 and hi < 1.0):
            raise InvalidParameterError(
                f"`{label}_range` of lam must lie in the open interval (0, 1) (Theorem 2), "
                f"got ({lo:g}, {hi:g})"
            )
        if name == "mu" and not lo > 0.0:
            raise InvalidParameterError(
                f"`{label}_range` of mu must lie above 0, got ({lo:g}, {hi:g})"
            )
    if setting.map_x == setting.map_y:
        raise InvalidParameterError(
            f"`map_x` and `map_y` must name different parameters, got {setting.map_x!r} twice"
        )
    try:
        nx, ny = size
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"`size` must be a pair (nx, ny), got {show_value(size)}"
        ) from None
    return integer("size[0]", nx, 2), integer("size[1]", ny, 2)


def _map_m(setting: Setting, motion: Motion | None) -> int:
    from ....checks import integer

    n = setting.n
    if setting.map_m is not None:
        m = integer("map_m", setting.map_m, 1)
        if not (m < 2 * n and m != n):
            raise InvalidParameterError(
                f"`map_m` must lie in 1..{2 * n - 1} and not be n = {n}, got {m}"
            )
        return m
    if motion is not None and motion.settled_m is not None:
        return motion.settled_m
    return 1


def _empty_map(setting: Setting, m: int, why: str) -> MapData:
    empty = np.empty(0)
    point = (_axis_value(setting, setting.map_x), _axis_value(setting, setting.map_y))
    return MapData(
        setting.map_x, setting.map_y, empty, empty, np.empty((0, 0), dtype=np.int8),
        np.empty((0, 0)), m, point, "none", why,
    )  # fmt: skip


def map_of(
    setting: Setting, *, size: tuple[int, int] = (81, 61), motion: Motion | None = None
) -> MapData:
    """The stability map over the setting's two axes (closed forms, one compiled pass).

    :func:`~beaconpursuit.theory.stability.stability_map` of the leftmost-branch equilibrium
    m, every other parameter at the setting's value. With per-agent alpha_i, the map of the
    common alpha equal to their mean (see the module's notes and ``MapData.note``).

    Parameters
    ----------
    setting : Setting
    size : (int, int)
        Grid points along x and y.
    motion : Motion, optional
        With ``setting.map_m`` None, the map shows the m this run settled on (else m = 1).

    Returns
    -------
    MapData
        ``available`` says why there is no map where the closed forms do not apply.

    Raises
    ------
    ScenarioError
        As :func:`scenario_of`.
    InvalidParameterError
        For a bad axis, range, size or ``map_m``.
    """
    from ....theory.stability import VERDICTS

    scenario = scenario_of(setting)
    nx, ny = _check_axes(setting, size)
    m = _map_m(setting, motion)
    fails = scenario.setup.closed_forms_apply(scenario.params)
    if fails is not None:
        return _empty_map(setting, m, f"no stability map: the closed forms do not apply ({fails})")
    note = None
    if setting.per_agent:
        note = (
            f"per-agent alpha_i: the map is that of the common alpha = mean(alpha_i) = "
            f"{setting.alpha_mean:.6g} (same orbit radius); the table gives the per-agent verdicts"
        )
    x = np.linspace(*setting.map_x_range, nx)
    y = np.linspace(*setting.map_y_range, ny)
    point = (_axis_value(setting, setting.map_x), _axis_value(setting, setting.map_y))
    verdict, sa = _closed_form_map(setting, m, x, y)
    at, _ = _closed_form_map(setting, m, np.array([point[0]]), np.array([point[1]]))
    return MapData(
        setting.map_x, setting.map_y, read_only(x), read_only(y), verdict, sa, m, point,
        VERDICTS[int(at[0, 0])], None, note,
    )  # fmt: skip


def _closed_form_map(
    setting: Setting, m: int, x: np.ndarray, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Verdict codes and spectral abscissa (0 where no equilibrium) over the grid (y, x).

    The computation of :func:`~beaconpursuit.theory.stability.stability_map` (its compiled
    kernel and verdict codes) without building its xarray Dataset.
    """
    from ....theory.stability import DEFAULT_TOL, spectral_abscissa
    from ....theory.stability.report import verdict_codes

    grid: dict[str, Any] = {name: _axis_value(setting, name) for name in MAP_AXES}
    grid[setting.map_x] = x[None, :]
    grid[setting.map_y] = y[:, None]
    r = spectral_abscissa(grid["lam"], grid["mu"], grid["alpha"], grid["alpha0"], m, setting.n)
    sa = np.broadcast_to(r.spectral_abscissa, (y.size, x.size))
    verdict = verdict_codes(np.asarray(sa), DEFAULT_TOL)
    verdict.setflags(write=False)
    return verdict, read_only(np.where(np.isnan(sa), 0.0, sa))
