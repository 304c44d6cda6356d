"""The explorer's setting: what the page's inputs hold, alpha as text, moves on the map.

A :class:`Setting` holds every input of the page; its defaults are Figure 2
(``examples/circling.toml``). Its values are not checked here: the scenario
(:func:`~beaconpursuit.views.explore.session.scenario.scenario_of`) checks them the command
line's way. :func:`parse_alpha` and :func:`format_alpha` are the alpha text box both ways;
:func:`with_n`, :func:`move_to` and :func:`set_axes` give the setting after a change of n, a
click on the stability map and new map axes.
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ....errors import InvalidParameterError, ScenarioError, show_value
from ....files.toml import eval_angle, read_angle

_PI = math.pi
BEACONS = ("fixed", "circle", "drift")
"""Beacon motions the page offers: at rest at the origin, round a circle about the origin,
along x at constant speed."""
GRAPHS = ("ring", "step", "chain")
"""Pursuit graphs the page offers: i -> i + 1, i -> i + k, the open chain."""
INITIAL_KINDS = ("random", "ring")
"""Starts the page offers: a random one from the seed, or evenly spaced on a circle."""

MAP_AXES = ("alpha", "alpha0", "lam", "mu")
"""Parameters a map axis may span."""

MAP_RANGES: Mapping[str, tuple[float, float]] = types.MappingProxyType(
    {
        "alpha": (-_PI / 2, _PI / 2),
        "alpha0": (0.0, _PI / 2),
        "lam": (0.02, 0.98),
        "mu": (0.1, 3.0),
    }
)
"""Default range of each map axis."""


@dataclasses.dataclass(frozen=True)
class Setting:
    """Everything the explorer's inputs hold; the defaults are Figure 2 (``circling.toml``).

    Values are not checked here: :func:`scenario_of` checks them the command line's way.

    Attributes
    ----------
    n : int
    lam, mu, alpha0 : float
        lambda in [0, 1], the gain mu (= mu_b, A2), the beacon bearing offset (radians, A3).
    alpha : float or tuple of float, shape (n,)
        The neighbour bearing offset, common or per agent (radians).
    beacon : {"fixed", "circle", "drift"}
        At rest at the origin; round the circle of radius ``beacon_radius`` about the origin
        at linear speed ``beacon_speed`` (counter-clockwise, from (radius, 0)); or along x at
        ``beacon_speed`` from the origin.
    beacon_radius, beacon_speed : float
    graph : {"ring", "step", "chain"}
        i -> i + 1; i -> i + ``graph_step``; the open chain (agent n tracks the beacon alone).
    graph_step : int
    seed : int
        Of the random start.
    initial : {"random", "ring"}
        Positions uniform in the disc of ``radius`` about the beacon (headings uniform, at
        least ``min_separation`` apart), or evenly spaced on the circle of ``radius``, heading
        along it in ``direction`` (+1 counter-clockwise).
    radius, min_separation : float
    direction : int
    t_end, dt : float
        The run's end (from t = 0) and the RK4 step.
    save_every : int
        Keep every ``save_every``-th step as a frame.
    map_x, map_y : str
        Axes of the stability map, names of :data:`MAP_AXES`.
    map_x_range, map_y_range : (float, float)
    map_m : int or None
        The winding number the map shows (1..2n-1, not n; n+1.. are the clockwise
        equilibria); None: the one the run settles on, else 1.
    """

    n: int = 10
    lam: float = 0.5
    mu: float = 1.0
    alpha0: float = _PI / 4
    alpha: float | tuple[float, ...] = (_PI / 6,) * 3 + (_PI / 7,) * 3 + (_PI / 8,) * 4
    beacon: str = "fixed"
    beacon_radius: float = 1.0
    beacon_speed: float = 0.0
    graph: str = "ring"
    graph_step: int = 1
    seed: int = 19
    initial: str = "random"
    radius: float = 3.0
    min_separation: float = 0.1
    direction: int = 1
    t_end: float = 150.0
    dt: float = 0.01
    save_every: int = 10
    map_x: str = "alpha"
    map_x_range: tuple[float, float] = MAP_RANGES["alpha"]
    map_y: str = "alpha0"
    map_y_range: tuple[float, float] = MAP_RANGES["alpha0"]
    map_m: int | None = None

    def __post_init__(self) -> None:
        alpha = self.alpha
        if isinstance(alpha, np.ndarray):
            alpha = alpha.tolist()
        if isinstance(alpha, list | tuple):
            object.__setattr__(self, "alpha", tuple(float(a) for a in alpha))
        for name in ("map_x_range", "map_y_range"):
            value = getattr(self, name)
            if isinstance(value, list | np.ndarray):
                object.__setattr__(self, name, tuple(float(v) for v in value))

    @property
    def per_agent(self) -> bool:
        """True when alpha is given per agent."""
        return isinstance(self.alpha, tuple)

    @property
    def alpha_mean(self) -> float:
        """The common alpha, or the mean of the alpha_i."""
        return float(np.mean(self.alpha)) if self.per_agent else float(self.alpha)


def read_only(a: np.ndarray) -> np.ndarray:
    """A read-only float copy of ``a``: the arrays of the session's frozen results.

    Examples
    --------
    >>> read_only(np.arange(2)).flags.writeable
    False
    """
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


# -- alpha as text ---------------------------------------------------------------------------

_REPEAT = re.compile(r"^(?P<value>.*?)\s*[x\u00d7]\s*(?P<count>[0-9]+)$")


def parse_alpha(text: str, n: int) -> float | tuple[float, ...]:
    """Read alpha from the page's text: one angle, or n of them.

    Items are separated by commas; each is an angle as in a scenario file (a number or an
    expression in pi such as ``"7*pi/12"``), optionally followed by ``x K`` to repeat it K
    times: ``"pi/6 x3, pi/7 x3, pi/8 x4"`` is Figure 2's pattern.

    Parameters
    ----------
    text : str
    n : int
        The number of agents a list must cover.

    Returns
    -------
    float or tuple of float
        One value (common alpha) or n values (per agent).

    Raises
    ------
    ScenarioError
        ``params.alpha...: ...``, the command line's message for the key: an item that is no
        angle, a repeat count below 1, or a list whose length is not n.

    Examples
    --------
    >>> parse_alpha("pi/6 x2, 0.5", 3) == (math.pi / 6, math.pi / 6, 0.5)
    True
    >>> parse_alpha("pi/4", 3) == math.pi / 4
    True
    """
    if not isinstance(text, str):
        raise ScenarioError(
            f"must be an angle or a list of angles, got {show_value(text)}", key="params.alpha"
        )
    items = [item.strip() for item in text.split(",")]
    if items == [""]:
        raise ScenarioError(
            'required: one angle or n angles, e.g. "pi/6" or "pi/6 x3, pi/7 x3, pi/8 x4"',
            key="params.alpha",
        )
    single = len(items) == 1 and _REPEAT.match(items[0]) is None
    parts = []
    for item in items:
        match = _REPEAT.match(item)
        parts.append((match["value"], int(match["count"])) if match else (item, 1))
    total = sum(count for _, count in parts)
    if not single and total != n:  # counted first, as the scenario reader does
        raise ScenarioError(
            f"must be one value or a list of n = {n} values (one per agent), got a list of {total}",
            key="params.alpha",
        )
    values: list[float] = []
    for item, (expr, count) in zip(items, parts, strict=True):
        key = "params.alpha" if single else f"params.alpha[{len(values)}]"
        if count < 1:
            raise ScenarioError(f"repeat count must be >= 1, got {show_value(item)}", key=key)
        if not expr:
            raise ScenarioError(f"must be an angle, got {show_value(item)}", key=key)
        values.extend([read_angle(expr, key)] * count)
    return values[0] if single else tuple(values)


def angle_word(value: float) -> str | None:
    """``value`` as a multiple of pi that reads back to exactly it ("7*pi/12"), or None."""
    if value == 0.0:
        return None
    for q in range(1, 25):
        ratio = value * q / _PI
        p = round(ratio)
        if p == 0 or abs(ratio - p) > 1e-9 or math.gcd(p, q) != 1:
            continue
        head = {1: "", -1: "-"}.get(p, f"{p}*")
        text = f"{head}pi" + ("" if q == 1 else f"/{q}")
        if eval_angle(text) == value:
            return text
    return None


def angle_text(value: float) -> str:
    """``value`` as :func:`angle_word` writes it, else as its ``repr`` (every digit)."""
    word = angle_word(value)
    return word if word is not None else repr(float(value))


def format_alpha(alpha: float | Sequence[float]) -> str:
    """alpha as the text :func:`parse_alpha` reads back to the same values.

    Multiples of pi are written as such where that is exact (``"pi/6"``), other values with
    every digit; runs of equal values are written ``"value xK"``.

    Examples
    --------
    >>> format_alpha((math.pi / 6,) * 3 + (0.25,))
    'pi/6 x3, 0.25'
    """
    if not isinstance(alpha, Sequence | np.ndarray):
        return angle_text(float(alpha))
    values = [float(a) for a in alpha]
    parts = []
    i = 0
    while i < len(values):
        j = i
        while j + 1 < len(values) and values[j + 1] == values[i]:
            j += 1
        count = j - i + 1
        parts.append(angle_text(values[i]) + ("" if count == 1 else f" x{count}"))
        i = j + 1
    if len(parts) == 1 and len(values) == 1:
        parts[0] += " x1"  # a list of one is not the common value
    return ", ".join(parts)


# -- other n, other map axes -----------------------------------------------------------------


def with_n(setting: Setting, n: int) -> Setting:
    """The setting for n agents, keeping a per-agent alpha's pattern.

    Runs of equal alpha_i keep their share of the agents (largest remainders, each run at
    least one agent while n allows): Figure 2's 3 + 3 + 4 of ten agents become 6 + 6 + 8 of
    twenty. A common alpha stays as it is.

    Raises
    ------
    InvalidParameterError
        If n is not an integer >= 2.

    Examples
    --------
    >>> with_n(Setting(), 20).alpha == (math.pi / 6,) * 6 + (math.pi / 7,) * 6 + (math.pi / 8,) * 8
    True
    """
    from ....checks import integer

    n = integer("n", n, 2)
    if not setting.per_agent:
        return dataclasses.replace(setting, n=n)
    runs: list[tuple[float, int]] = []
    for a in setting.alpha:  # type: ignore[union-attr]
        if runs and runs[-1][0] == a:
            runs[-1] = (a, runs[-1][1] + 1)
        else:
            runs.append((a, 1))
    runs = runs[:n]
    total = sum(c for _, c in runs)
    share = [c * n / total for _, c in runs]
    counts = [max(1, math.floor(x)) for x in share]
    order = sorted(range(len(runs)), key=lambda i: counts[i] - share[i])
    k = 0
    while sum(counts) < n:
        counts[order[k % len(order)]] += 1
        k += 1
    while sum(counts) > n:
        i = max(range(len(runs)), key=lambda i: counts[i] - share[i])
        counts[i] -= 1
    alpha = tuple(a for (a, _), c in zip(runs, counts, strict=True) for _ in range(c))
    return dataclasses.replace(setting, n=n, alpha=alpha)


def move_to(setting: Setting, x: float, y: float) -> Setting:
    """The setting after a click on the map at (x, y): the two axis parameters set there.

    On the alpha axis with per-agent alpha_i every alpha_i moves by the same amount, so that
    their mean is x (or y).

    Raises
    ------
    InvalidParameterError
        For a value that is not a finite number, or an axis not in :data:`MAP_AXES`.
    """
    from ....checks import real

    changes: dict[str, Any] = {}
    for label, value in (("map_x", x), ("map_y", y)):
        name = getattr(setting, label)
        if name not in MAP_AXES:
            raise InvalidParameterError(
                f"`{label}` must be one of {', '.join(map(repr, MAP_AXES))}, got {show_value(name)}"
            )
        v = real(label[-1], value)
        if name == "alpha" and setting.per_agent:
            shift = v - setting.alpha_mean
            changes["alpha"] = tuple(a + shift for a in setting.alpha)  # type: ignore[union-attr]
        else:
            changes[name] = v
    return dataclasses.replace(setting, **changes)


def set_axes(setting: Setting, x: str, y: str) -> Setting:
    """The setting with new map axes, each at its default range (:data:`MAP_RANGES`).

    Raises
    ------
    InvalidParameterError
        For a name not in :data:`MAP_AXES`, or twice the same.
    """
    for label, name in (("x", x), ("y", y)):
        if name not in MAP_AXES:
            raise InvalidParameterError(
                f"`{label}` must be one of {', '.join(map(repr, MAP_AXES))}, got {show_value(name)}"
            )
    if x == y:
        raise InvalidParameterError(f"`x` and `y` must name different parameters, got {x!r} twice")
    return dataclasses.replace(
        setting, map_x=x, map_x_range=MAP_RANGES[x], map_y=y, map_y_range=MAP_RANGES[y]
    )
