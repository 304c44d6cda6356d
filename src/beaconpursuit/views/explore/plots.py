"""The explorer's four plots: Bokeh figures made once, whose data sources are replaced in place.

:class:`Plots` holds the figures ``motion`` (the agents, their trails, the beacon and the
circles about it), ``shape`` (the distances to the beacon over time), ``map`` (the stability
map of two parameters) and ``portrait`` (the phase portrait for n = 3), and draws into them
what :mod:`.session` computed: a motion, one of its frames, a map, a portrait. Bokeh is
imported inside the functions.
"""

from __future__ import annotations

import html
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from . import session

__all__ = ["MARKER_EVERY", "TRAIL_FRAMES", "Plots"]

TRAIL_FRAMES = 100
"""Playback: each agent's trail is its last this many frames."""
MARKER_EVERY = 10
"""Playback: the time marker of the distance plot moves every this many frames (each move
draws that plot again in the browser)."""

_TAU = 2.0 * math.pi
# Verdict codes of theory.stability VERDICTS: -2 none, -1 unstable, 0 marginal, 1 stable.
_VERDICT_PALETTE = ("#d1d1d1", "#d62728", "#ffd700", "#1f77b4")
_CIRCLE_COLORS = {"predicted": "black", "stable": "#b0b0b0"}
_AGENT_PALETTE = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf", "#aec7e8", "#ffbb78", "#98df8a", "#ff9896", "#c5b0d5", "#c49c94",
    "#f7b6d2", "#c7c7c7", "#dbdb8d", "#9edae5",
)  # fmt: skip


SHAPE_VARIABLES: dict[str, tuple[int, str]] = {
    "rho_ib": (3, "distance to the beacon, rho_ib"),
    "rho_i": (0, "distance to the agent pursued, rho_i"),
    "kappa_ib": (4, "bearing of the beacon from the heading, kappa_ib (rad)"),
    "kappa_i": (1, "bearing of the agent pursued from the heading, kappa_i (rad)"),
    "theta_i": (2, "bearing from the pursuer, theta_i (rad)"),
}
"""The shape variables (`Scalar_Shape_DEFN`) the time plot offers: column of
:attr:`~.session.Motion.shape` and the plot's title."""


class Plots:
    """The explorer's figures and their data sources, and what draws into them.

    Parameters
    ----------
    setting : Setting
        The page's first setting: the map's axis labels and the portrait's title.
    on_tap : callable
        Called with Bokeh's ``Tap`` event of a click on the stability map.

    Attributes
    ----------
    figures : dict of str to bokeh.plotting.figure
        ``"motion"``, ``"shape"``, ``"map"``, ``"portrait"``.
    sources : dict of str to bokeh.models.ColumnDataSource
        Their data, replaced in place by the ``draw_*`` methods.
    now : bokeh.models.Span
        The time marker of the distance plot.
    map_note : bokeh.models.Div
        The note under the stability map.
    """

    def __init__(self, setting: session.Setting, on_tap: Callable[[Any], None]) -> None:
        from bokeh.events import Tap
        from bokeh.models import ColorBar, ColumnDataSource, Div, LinearColorMapper, Span
        from bokeh.plotting import figure

        self._drawn: tuple[Any, int] | None = None
        self._beacon_drawn: Any = None
        tools = "pan,wheel_zoom,box_zoom,reset,save"
        self.sources = {
            name: ColumnDataSource(data=data)
            for name, data in {
                "agents": {"x": [], "y": [], "angle": [], "color": [], "agent": []},
                "trails": {"x0": [], "y0": [], "x1": [], "y1": [], "color": []},
                "beacon": {"x": [], "y": []},
                "circles": {"x": [], "y": [], "radius": [], "color": [], "kind": []},
                "shape": {"xs": [], "ys": [], "color": []},
                "levels": {"xs": [], "ys": []},
                "map": {"image": [], "x": [], "y": [], "dw": [], "dh": []},
                "point": {"x": [], "y": []},
                "portrait": {"xs": [], "ys": []},
                "nullclines": {"xs": [], "ys": []},
                "portrait-points": {"x": [], "y": []},
                "portrait-run": {"x": [], "y": []},
            }.items()
        }
        src = self.sources
        motion = figure(
            title="motion", width=460, height=460, match_aspect=True, tools=tools,
            x_axis_label="x", y_axis_label="y",
        )  # fmt: skip
        motion.segment(
            "x0", "y0", "x1", "y1", color="color", source=src["trails"], line_alpha=0.55,
            line_width=1.5,
        )  # fmt: skip
        motion.circle(
            "x", "y", radius="radius", source=src["circles"], fill_color=None,
            line_color="color", line_dash="dashed", line_width=1.4,
        )  # fmt: skip
        motion.scatter(
            "x", "y", angle="angle", color="color", source=src["agents"], marker="triangle",
            size=13,
        )  # fmt: skip
        motion.scatter("x", "y", source=src["beacon"], marker="star", size=16, color="black")
        self.figures = {"motion": motion}

        self.shape_variable = "rho_ib"
        shape = figure(
            title=SHAPE_VARIABLES["rho_ib"][1], width=460, height=260, tools=tools,
            x_axis_label="t", y_axis_label="rho_ib",
        )  # fmt: skip
        shape.multi_line("xs", "ys", color="color", source=src["shape"], line_width=1.2)
        shape.multi_line(
            "xs", "ys", source=src["levels"], color="black", line_dash="dashed", line_width=1.2
        )
        self.now = Span(location=0.0, dimension="height", line_color="grey", line_dash="dotted")
        shape.add_layout(self.now)
        self.figures["shape"] = shape

        mapper = LinearColorMapper(palette=list(_VERDICT_PALETTE), low=-2.5, high=1.5)
        stability = figure(
            title="stability map", width=420, height=360, tools="tap,reset,save",
            x_axis_label=setting.map_x, y_axis_label=setting.map_y,
        )  # fmt: skip
        stability.image(
            image="image", x="x", y="y", dw="dw", dh="dh", source=src["map"], color_mapper=mapper
        )
        stability.scatter(
            "x", "y", source=src["point"], marker="circle_cross", size=16, fill_color="white",
            line_color="black", line_width=2,
        )  # fmt: skip
        from bokeh.models import FixedTicker

        bar = ColorBar(
            color_mapper=mapper,
            ticker=FixedTicker(ticks=[-2, -1, 0, 1]),
            major_label_overrides={-2: "none", -1: "unstable", 0: "marginal", 1: "stable"},
            width=10,
        )
        stability.add_layout(bar, "right")
        stability.on_event(Tap, on_tap)
        self.figures["map"] = stability

        portrait = figure(
            title=f"phase portrait{'' if setting.n == 3 else ': n = 3 only'}",
            width=340, height=340, tools=tools,
            x_axis_label="kappa_1 (rad)", y_axis_label="rho_1",
        )  # fmt: skip
        portrait.multi_line("xs", "ys", source=src["nullclines"], color="grey", line_dash="dashed")
        portrait.multi_line("xs", "ys", source=src["portrait"], color="#1f77b4", line_alpha=0.7)
        portrait.line("x", "y", source=src["portrait-run"], color="#d62728", line_width=1.5)
        portrait.scatter("x", "y", source=src["portrait-points"], size=9, color="black")
        self.figures["portrait"] = portrait

        self.map_note = Div(text="", width=420, styles={"font-size": "90%", "color": "#555"})

    def draw_motion(self, motion: Any, theory: Any) -> None:
        """A new run: the chosen shape variable against time with Theorem 1's levels, the
        motion's extent, and its first frame (``theory``: the stable circles, None while not
        computed)."""
        self.draw_shape(motion)
        extent = np.abs(np.asarray(motion.positions)).max() if motion.positions.size else 1.0
        figure = self.figures["motion"]
        figure.x_range.start, figure.x_range.end = -1.05 * extent, 1.05 * extent
        figure.y_range.start, figure.y_range.end = -1.05 * extent, 1.05 * extent
        self.draw_frame(motion, 0, theory)

    def draw_shape(self, motion: Any, variable: str | None = None) -> None:
        """The shape variable ``variable`` (a key of :data:`SHAPE_VARIABLES`; default: the one
        shown) of every agent against time, and dashed the values of the equilibrium the run
        settled on (`eqn:equilibriumValuesFromTheorem`), one level per distinct value."""
        if variable is not None:
            self.shape_variable = variable
        column, title = SHAPE_VARIABLES[self.shape_variable]
        n = motion.positions.shape[1]
        times = np.asarray(motion.times)
        values = np.asarray(motion.shape[..., column])
        if column in (1, 2, 4):  # angles: wrapped to [-pi, pi), a gap where they wrap
            values = (values + np.pi) % (2 * np.pi) - np.pi
            jump = np.abs(np.diff(values, axis=0)) > np.pi
            values = values.copy()
            values[1:][jump] = np.nan
        self.sources["shape"].data = {
            "xs": [times] * n,
            "ys": [values[:, i] for i in range(n)],
            "color": _colors(n),
        }
        levels: list[float] = []
        if motion.predicted_shape is not None and times.size:
            level = np.asarray(motion.predicted_shape[:, column])
            if column in (1, 2, 4):
                level = (level + np.pi) % (2 * np.pi) - np.pi
            levels = sorted({round(float(v), 12) for v in level})
        self.sources["levels"].data = {
            "xs": [times[[0, -1]]] * len(levels),
            "ys": [np.array([v, v]) for v in levels],
        }
        figure = self.figures["shape"]
        _texts(figure, title=title, y=title.rsplit(", ", 1)[-1])

    def draw_frame(self, motion: Any, frame: int, theory: Any) -> None:
        """Frame ``frame``: the agents, their trails (the last :data:`TRAIL_FRAMES` steps,
        one segment per agent and frame), the beacon and the circles about it.

        The frame after the last one drawn only adds each agent's newest segment (a stream,
        the oldest dropped), so that a step of the playback sends a few numbers.
        """
        positions = motion.positions
        n = positions.shape[1]
        colors = _colors(n)
        here = positions[frame]
        self.sources["agents"].data = {
            "x": here[:, 0],
            "y": here[:, 1],
            "angle": np.asarray(motion.headings[frame]) - 0.5 * math.pi,
            "color": colors,
            "agent": np.arange(1, n + 1),
        }
        trails = self.sources["trails"]
        if frame > 0 and self._drawn == (motion, frame - 1):
            trails.stream(_segments(positions[frame - 1 : frame + 1], colors), n * TRAIL_FRAMES)
        else:
            trails.data = _segments(positions[max(0, frame - TRAIL_FRAMES) : frame + 1], colors)
        self._drawn = (motion, frame)
        self.draw_beacon(motion, frame, theory)
        if frame % MARKER_EVERY == 0 or frame == len(motion.times) - 1:
            self.now.location = float(motion.times[frame])

    def draw_beacon(self, motion: Any, frame: int, theory: Any) -> None:
        """The beacon at ``frame`` and the circles about it, sent only when they change."""
        beacon = motion.beacon[frame]
        radii, kinds = _circle_radii(motion, theory)
        key = (beacon.tobytes(), tuple(radii))
        if key == self._beacon_drawn:  # a beacon at rest is drawn once per run
            return
        self._beacon_drawn = key
        self.sources["beacon"].data = {"x": beacon[:, 0], "y": beacon[:, 1]}
        self.sources["circles"].data = {
            "x": [beacon[0, 0]] * len(radii),
            "y": [beacon[0, 1]] * len(radii),
            "radius": radii,
            "color": [_CIRCLE_COLORS[k] for k in kinds],
            "kind": kinds,
        }

    def draw_map(self, data: Any) -> None:
        """The stability map (a :class:`.session.MapData`), its point and its note."""
        figure = self.figures["map"]
        _texts(figure, x=data.x_name, y=data.y_name)
        x, y = np.asarray(data.x), np.asarray(data.y)
        if data.available is not None or x.size < 2 or y.size < 2:
            _texts(figure, title=f"stability map: {data.available or 'no grid'}")
            self.sources["map"].data = {"image": [], "x": [], "y": [], "dw": [], "dh": []}
        else:
            _texts(figure, title=f"stability map, m = {data.m} (Theorem 2)")
            dx, dy = (x[-1] - x[0]) / (x.size - 1), (y[-1] - y[0]) / (y.size - 1)
            self.sources["map"].data = {
                "image": [np.asarray(data.verdict, dtype=np.float64)],
                "x": [x[0] - 0.5 * dx],
                "y": [y[0] - 0.5 * dy],
                "dw": [x[-1] - x[0] + dx],
                "dh": [y[-1] - y[0] + dy],
            }
            figure.x_range.start, figure.x_range.end = x[0] - 0.5 * dx, x[-1] + 0.5 * dx
            figure.y_range.start, figure.y_range.end = y[0] - 0.5 * dy, y[-1] + 0.5 * dy
        px, py = data.point
        self.sources["point"].data = {"x": [px], "y": [py]}
        note = html.escape(data.note or "")
        if self.map_note.text != note:
            self.map_note.text = note

    def draw_portrait(self, portrait: Any) -> None:
        """The phase portrait (a :class:`.session.Portrait`, None where n is not 3)."""
        figure = self.figures["portrait"]
        src = self.sources
        empty = {"xs": [], "ys": []}
        data = None if portrait is None else portrait.data
        if data is None:
            reason = "n = 3 only" if portrait is None else portrait.reason
            _texts(figure, title=f"phase portrait: {reason}")
            src["portrait"].data = src["nullclines"].data = empty
            src["portrait-points"].data = src["portrait-run"].data = {"x": [], "y": []}
            return
        _texts(figure, title=f"phase portrait on M_{portrait.k} (Figure 5)")
        low = float(data.kappa1[0])
        curves = [_wrapped(t.kappa1, t.rho1, low) for t in data.trajectories]
        curves += _arrows(data.kappa1, data.rho1, data.d_kappa1, data.d_rho1)
        src["portrait"].data = {"xs": [c[0] for c in curves], "ys": [c[1] for c in curves]}
        rho = np.asarray(data.rho1, dtype=np.float64)
        vertical = [np.array([k, k]) for k in np.asarray(data.rho1_nullcline, dtype=np.float64)]
        src["nullclines"].data = {
            "xs": [np.asarray(data.kappa1, dtype=np.float64), *vertical],
            "ys": [
                np.asarray(data.kappa1_nullcline, dtype=np.float64),
                *([np.array([rho[0], rho[-1]])] * len(vertical)),
            ],
        }
        src["portrait-points"].data = {
            "x": [low + (e.kappa1 - low) % _TAU for e in data.equilibria],
            "y": [e.rho1 for e in data.equilibria],
        }
        run_x, run_y = _wrapped(portrait.run_kappa1, portrait.run_rho1, low)
        src["portrait-run"].data = {"x": run_x, "y": run_y}  # the run, agents 1 and 2
        figure.x_range.start, figure.x_range.end = low, float(data.kappa1[-1])
        figure.y_range.start, figure.y_range.end = float(rho[0]), float(rho[-1])


def _colors(n: int) -> list[str]:
    return [_AGENT_PALETTE[i % len(_AGENT_PALETTE)] for i in range(n)]


def _circle_radii(motion: Any, theory: Any) -> tuple[list[float], list[str]]:
    """The circles drawn about the beacon: Theorem 1's orbit of the equilibrium the run
    settled on ("predicted"), and those of the other stable equilibria ("stable")."""
    predicted = motion.predicted_radius
    stable = [] if theory is None else [float(r) for r in theory.expected]
    others = [r for r in stable if predicted is None or not math.isclose(r, predicted)]
    radii = others + ([] if predicted is None else [float(predicted)])
    return radii, ["stable"] * len(others) + ["predicted"] * (predicted is not None)


def _wrapped(angle: Any, value: Any, low: float) -> tuple[np.ndarray, np.ndarray]:
    """A curve (angle, value) with its angles shifted into [low, low + 2 pi), broken (a NaN
    point) where the shift jumps."""
    a = low + np.mod(np.asarray(angle, dtype=np.float64) - low, _TAU)
    v = np.asarray(value, dtype=np.float64)
    jumps = np.flatnonzero(np.abs(np.diff(a)) > math.pi) + 1
    if not jumps.size:
        return a, v
    return np.insert(a, jumps, np.nan), np.insert(v, jumps, np.nan)


def _segments(trail: np.ndarray, colors: list[str]) -> dict[str, Any]:
    """The trail (frames, n, 2) as segments, frame by frame (agent 1 to n in each)."""
    start, end = trail[:-1].reshape(-1, 2), trail[1:].reshape(-1, 2)
    return {
        "x0": start[:, 0],
        "y0": start[:, 1],
        "x1": end[:, 0],
        "y1": end[:, 1],
        "color": colors * (len(trail) - 1),
    }


def _arrows(
    x: Any, y: Any, dx: Any, dy: Any, every: int = 2
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The direction field on the grid (x, y) as short segments from each point (every
    ``every``-th along both axes), each 0.8 of a grid cell long."""
    x, y = np.asarray(x, dtype=np.float64)[::every], np.asarray(y, dtype=np.float64)[::every]
    u = np.asarray(dx, dtype=np.float64)[::every, ::every]
    v = np.asarray(dy, dtype=np.float64)[::every, ::every]
    cell_x = 0.8 * (x[-1] - x[0]) / max(x.size - 1, 1)
    cell_y = 0.8 * (y[-1] - y[0]) / max(y.size - 1, 1)
    # unit length in grid cells, so that both axes' scales count alike
    length = np.hypot(u / cell_x, v / cell_y)
    out = []
    for i, yi in enumerate(y):
        for j, xj in enumerate(x):
            if np.isfinite(length[i, j]) and length[i, j] > 0:
                step_x, step_y = u[i, j] / length[i, j], v[i, j] / length[i, j]
                out.append((np.array([xj, xj + step_x]), np.array([yi, yi + step_y])))
    return out


def _texts(figure: Any, **texts: str) -> None:
    """Set a figure's ``title``, ``x`` and ``y`` axis labels, each only if it changes.

    A title or label may hold a model (Bokeh's TextLike), so that a change makes the
    document walk all its models again (tens of milliseconds): left alone when equal.
    """
    where = {"title": (figure.title, "text")}
    where["x"] = (figure.xaxis[0], "axis_label")
    where["y"] = (figure.yaxis[0], "axis_label")
    for name, text in texts.items():
        model, attr = where[name]
        if getattr(model, attr) != text:
            setattr(model, attr, text)
