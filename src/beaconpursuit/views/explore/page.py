"""The explorer's page: the inputs, the four plots, the tables and the buttons, and their callbacks.

:func:`explore` builds one page (a ``panel.Column``) for one browser tab or one notebook cell.
What the page shows is computed by :mod:`.session` (no Panel there); this module only turns
the inputs into a :class:`~.session.Setting`, draws what the session's functions return and
plays the motion. A change of an input recomputes, in this order, the motion (it tells which
winding number the map shows), the stability map, and on the next tick of the server the
equilibrium table, the phase portrait and the command; every plot is a Bokeh figure made once,
whose data sources are replaced in place under one ``hold`` (one message to the browser).

Every element carries the CSS class ``bp-NAME`` that the browser test and the docs refer to
(docs/explore.md): the inputs ``bp-n``, ``bp-lam``, ``bp-mu``, ``bp-alpha0``, ``bp-alpha-mode``,
``bp-alpha``, ``bp-alpha-list``, ``bp-beacon``, ``bp-beacon-radius``, ``bp-beacon-speed``,
``bp-graph``, ``bp-graph-step``, ``bp-seed``, ``bp-t-end``, ``bp-map-x``, ``bp-map-y``,
``bp-map-m``, ``bp-preset``; the outputs ``bp-map``, ``bp-motion``, ``bp-shape``,
``bp-portrait``, ``bp-equilibria``, ``bp-status``, ``bp-error``, ``bp-params``; the buttons
``bp-save-scenario``, ``bp-save-picture``, ``bp-copy-command`` and the text ``bp-command``.

A bad value of an input (a per-agent list of the wrong length, a ``lam`` outside [0, 1]) shows
the command line's one-line message in ``bp-error``; the plots keep the last good setting.
Panel and Bokeh are imported inside the functions, so that importing this module is light and
a missing Panel is a :class:`~beaconpursuit.errors.MissingDependencyError`.
"""

from __future__ import annotations

import dataclasses
import html
import io
import math
from typing import Any

import numpy as np

from ...errors import BeaconPursuitError, MissingDependencyError
from . import session

__all__ = ["INSTALL_HINT", "Explorer", "explore", "panel_module"]

INSTALL_HINT = 'pip install "beaconpursuit[explore]"'
"""How to install what the explorer needs."""

MOTION_FRAMES = 600
"""Playback: the motion is shown in this many frames, evenly spaced over the run."""
FRAME_PERIOD_MS = 33
"""Playback: one frame of the motion every this many milliseconds (about 30 frames a second)."""
TRAIL_FRAMES = 100
"""Playback: each agent's trail is its last this many frames."""
MARKER_EVERY = 10
"""Playback: the time marker of the distance plot moves every this many frames (each move
draws that plot again in the browser)."""
N_RANGE = (2, 20)
"""The numbers of agents the page offers."""
MODE_COMMON, MODE_PER_AGENT = "common", "per agent"
MAP_M_SETTLED = "settled"
"""The bp-map-m choice for the winding number the run settles on."""

_TAU = 2.0 * math.pi
# Verdict codes of theory.stability VERDICTS: -2 none, -1 unstable, 0 marginal, 1 stable.
_VERDICT_PALETTE = ("#d1d1d1", "#d62728", "#ffd700", "#1f77b4")
_CIRCLE_COLORS = {"predicted": "black", "stable": "#b0b0b0"}
_AGENT_PALETTE = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf", "#aec7e8", "#ffbb78", "#98df8a", "#ff9896", "#c5b0d5", "#c49c94",
    "#f7b6d2", "#c7c7c7", "#dbdb8d", "#9edae5",
)  # fmt: skip


def panel_module() -> Any:
    """The ``panel`` module, with its notebook extension set up.

    Raises
    ------
    MissingDependencyError
        Panel or Bokeh is not installed (the ``explore`` extra).
    """
    try:
        import bokeh  # noqa: F401
        import panel
    except ImportError:
        raise MissingDependencyError(
            f"the explorer needs Panel and Bokeh, which are not installed: {INSTALL_HINT}"
        ) from None
    return panel


def _colors(n: int) -> list[str]:
    return [_AGENT_PALETTE[i % len(_AGENT_PALETTE)] for i in range(n)]


def _number(value: float) -> str:
    """A number for a data-* attribute: every digit (``repr``), '' for None or NaN."""
    if value is None or not math.isfinite(float(value)):
        return ""
    return repr(float(value))


def _attributes(values: dict[str, Any]) -> str:
    return " ".join(f'data-{k}="{html.escape(str(v), quote=True)}"' for k, v in values.items())


class Explorer:
    """One page of the explorer: its inputs, plots and callbacks, for one browser tab.

    Parameters
    ----------
    setting : Setting, optional
        What the page starts from [default: ``Setting()``, Figure 2].
    play : bool
        Play the motion with a periodic callback (off for tests, which call :meth:`tick`).

    Attributes
    ----------
    view : panel.Column
        The page.
    setting : Setting
        The last good setting: what the plots show.
    motion, theory, map_data
        What :mod:`.session` computed for it.
    inputs : dict of str to panel widget
        The inputs by their CSS name without ``bp-`` (``"lam"``, ``"alpha-list"``).
    """

    def __init__(self, setting: session.Setting | None = None, *, play: bool = True) -> None:
        self._pn = pn = panel_module()
        if not pn.extension._loaded:  # the notebook's JavaScript, once
            pn.extension()
        self.setting = setting if setting is not None else session.Setting()
        self.motion: Any = None
        self.theory: Any = None
        self.map_data: Any = None
        self.frame = 0
        self._drawn: tuple[Any, int] | None = None
        self._beacon_drawn: Any = None
        self._quiet = False
        self._pending = False
        self._theory_key: Any = None
        self._ranges = {self.setting.map_x: tuple(self.setting.map_x_range)}
        self._ranges[self.setting.map_y] = tuple(self.setting.map_y_range)
        self._build_inputs()
        self._build_plots()
        self._build_outputs()
        self.view = self._layout()
        self.show_setting(self.setting)
        self.recompute()
        self._callback = None
        if play:
            pn.state.onload(self._start_playback)

    # -- inputs --------------------------------------------------------------------------------

    def _build_inputs(self) -> None:
        pn = self._pn
        w = pn.widgets
        axes = list(session.MAP_AXES)
        angle = {"start": -math.pi, "end": math.pi, "step": 0.005}
        self.inputs: dict[str, Any] = {
            "preset": _widget(w.Select, "Preset", options=list(session.PRESETS)),
            "n": _widget(w.IntSlider, "n (agents)", start=N_RANGE[0], end=N_RANGE[1], step=1),
            "lam": _widget(w.FloatSlider, "lam (lambda)", start=0.0, end=1.0, step=0.005),
            "mu": _widget(w.FloatSlider, "mu", start=0.05, end=5.0, step=0.01),
            "alpha0": _widget(w.FloatSlider, "alpha0 (rad)", **angle),
            "alpha-mode": _widget(
                w.RadioButtonGroup,
                "alpha",
                options=[MODE_COMMON, MODE_PER_AGENT],
            ),
            "alpha": _widget(w.FloatSlider, "alpha, common (rad)", **angle),
            "alpha-list": _widget(
                w.TextInput, "alpha per agent (rad)", placeholder="pi/6 x3, pi/7 x3, pi/8 x4"
            ),
            "beacon": _widget(w.Select, "beacon", options=list(session.BEACONS)),
            "beacon-radius": _widget(w.FloatInput, "beacon circle radius", start=0.0, step=0.1),
            "beacon-speed": _widget(w.FloatInput, "beacon speed", step=0.05),
            "graph": _widget(w.Select, "pursuit graph", options=list(session.GRAPHS)),
            "graph-step": _widget(w.IntInput, "graph step k (target i + k)", start=1, step=1),
            "seed": _widget(w.IntInput, "seed", start=0, step=1),
            "t-end": _widget(w.FloatInput, "t_end", step=10.0),
            "map-x": _widget(w.Select, "map x", options=axes),
            "map-y": _widget(w.Select, "map y", options=axes),
            "map-m": _widget(w.Select, "map m", options=[MAP_M_SETTLED]),
        }
        for name, widget in self.inputs.items():
            widget.css_classes = [f"bp-{name}"]
            widget.sizing_mode = "stretch_width"
            if name == "preset":
                widget.param.watch(self._preset_chosen, "value")
            else:
                widget.param.watch(self._changed, "value")

    def show_setting(self, setting: session.Setting) -> None:
        """Set every input to ``setting`` (no recomputation: :meth:`recompute` follows)."""
        quiet, self._quiet = self._quiet, True
        try:
            inputs = self.inputs
            _slide(inputs["n"], setting.n)
            for name in ("lam", "mu", "alpha0"):
                _slide(inputs[name], getattr(setting, name))
            if isinstance(setting.alpha, tuple):
                inputs["alpha-mode"].value = MODE_PER_AGENT
                inputs["alpha-list"].value = session.format_alpha(setting.alpha)
                _slide(inputs["alpha"], float(np.mean(setting.alpha)))
            else:
                inputs["alpha-mode"].value = MODE_COMMON
                _slide(inputs["alpha"], float(setting.alpha))
                inputs["alpha-list"].value = session.format_alpha(setting.alpha)
            inputs["beacon"].value = setting.beacon
            inputs["beacon-radius"].value = float(setting.beacon_radius)
            inputs["beacon-speed"].value = float(setting.beacon_speed)
            inputs["graph"].value = setting.graph
            inputs["graph-step"].value = int(setting.graph_step)
            inputs["seed"].value = int(setting.seed)
            inputs["t-end"].value = float(setting.t_end)
            inputs["map-x"].value = setting.map_x
            inputs["map-y"].value = setting.map_y
            self._ranges[setting.map_x] = tuple(setting.map_x_range)
            self._ranges[setting.map_y] = tuple(setting.map_y_range)
            m_options = [MAP_M_SETTLED, *(str(m) for m in range(1, max(setting.n, 2)))]
            inputs["map-m"].options = m_options
            m = MAP_M_SETTLED if setting.map_m is None else str(setting.map_m)
            if m not in m_options:
                inputs["map-m"].options = [*m_options, m]
            inputs["map-m"].value = m
            self._show_alpha_mode()
        finally:
            self._quiet = quiet

    def _show_alpha_mode(self) -> None:
        per_agent = self.inputs["alpha-mode"].value == MODE_PER_AGENT
        self.inputs["alpha"].disabled = per_agent
        self.inputs["alpha-list"].disabled = not per_agent

    def setting_of_inputs(self) -> session.Setting:
        """The setting the inputs hold now.

        Raises
        ------
        BeaconPursuitError
            A per-agent alpha list that cannot be read (:func:`.session.parse_alpha`), or a
            value the setting refuses; the message is the command line's.
        """
        inputs = self.inputs
        n = int(inputs["n"].value)
        if inputs["alpha-mode"].value == MODE_PER_AGENT:
            alpha: Any = session.parse_alpha(inputs["alpha-list"].value, n)
        else:
            alpha = float(inputs["alpha"].value)
        map_x, map_y = inputs["map-x"].value, inputs["map-y"].value
        m = inputs["map-m"].value
        return dataclasses.replace(
            self.setting,
            n=n,
            lam=float(inputs["lam"].value),
            mu=float(inputs["mu"].value),
            alpha0=float(inputs["alpha0"].value),
            alpha=alpha,
            beacon=inputs["beacon"].value,
            beacon_radius=float(inputs["beacon-radius"].value),
            beacon_speed=float(inputs["beacon-speed"].value),
            graph=inputs["graph"].value,
            graph_step=int(inputs["graph-step"].value),
            seed=int(inputs["seed"].value),
            t_end=float(inputs["t-end"].value),
            map_x=map_x,
            map_x_range=self._ranges.get(map_x, session.MAP_RANGES.get(map_x, (0.0, 1.0))),
            map_y=map_y,
            map_y_range=self._ranges.get(map_y, session.MAP_RANGES.get(map_y, (0.0, 1.0))),
            map_m=None if m == MAP_M_SETTLED else int(m),
        )

    # -- callbacks -----------------------------------------------------------------------------

    def _changed(self, event: Any) -> None:
        if self._quiet:
            return
        if event.obj is self.inputs["alpha-mode"]:
            self._show_alpha_mode()
        if event.obj is self.inputs["n"]:
            self._keep_pattern(int(event.old), int(event.new))
            self.inputs["map-m"].options = [
                MAP_M_SETTLED,
                *(str(m) for m in range(1, max(int(event.new), 2))),
            ]
        axes = (self.inputs["map-x"], self.inputs["map-y"])
        if event.obj in axes:
            self._ranges.setdefault(event.new, tuple(session.MAP_RANGES[event.new]))
            other = axes[1] if event.obj is axes[0] else axes[0]
            if other.value == event.new:  # the axes swap rather than coincide
                quiet, self._quiet = self._quiet, True
                try:
                    other.value = event.old
                finally:
                    self._quiet = quiet
        if not self._pending:  # changes that arrive before the next tick are computed once
            self._pending = True
            self._pn.state.execute(self.recompute, schedule=True)

    def _keep_pattern(self, old: int, new: int) -> None:
        """A new n with per-agent alpha_i: the pattern's runs keep their share of the agents
        (:func:`.session.with_n`), where the list read for the old n."""
        if self.inputs["alpha-mode"].value != MODE_PER_AGENT:
            return
        try:
            alpha = session.parse_alpha(self.inputs["alpha-list"].value, old)
            if not isinstance(alpha, tuple):
                return
            moved = session.with_n(dataclasses.replace(self.setting, n=old, alpha=alpha), new)
        except BeaconPursuitError:
            return  # the list stays as typed; recompute shows why it is refused
        quiet, self._quiet = self._quiet, True
        try:
            self.inputs["alpha-list"].value = session.format_alpha(moved.alpha)
        finally:
            self._quiet = quiet

    def _preset_chosen(self, event: Any) -> None:
        if self._quiet:
            return
        try:
            setting = session.preset(event.new)
        except BeaconPursuitError as err:
            self._show_error(err)
            return
        self._ranges = {setting.map_x: setting.map_x_range, setting.map_y: setting.map_y_range}
        self.setting = setting  # the fields without an input (start, step) come with it
        self.show_setting(setting)
        self.recompute()

    def tapped(self, x: float, y: float) -> None:
        """A click on the map at (x, y): move the two mapped parameters there."""
        try:
            moved = session.move_to(self.setting, float(x), float(y))
        except BeaconPursuitError as err:
            self._show_error(err)
            return
        self.show_setting(moved)
        self.recompute()

    def _tap_event(self, event: Any) -> None:
        if event.x is not None and event.y is not None:
            self.tapped(event.x, event.y)

    def recompute(self) -> bool:
        """Recompute and redraw from the inputs; False (the error shown) if they are refused.

        The motion and the map are drawn at once, under one ``hold``; the equilibrium table,
        the portrait, the parameters and the command follow (on the server's next tick).
        """
        self._pending = False
        try:
            setting = self.setting_of_inputs()
            motion = session.motion_of(setting, frames=MOTION_FRAMES)
            map_data = session.map_of(setting, motion=motion)
        except Exception as err:  # shown on the page in one line, never as a traceback
            self._show_error(err)
            return False
        self.setting, self.motion, self.map_data = setting, motion, map_data
        with self._pn.io.hold():
            self.error.text = ""
            self._draw_motion(motion)
            self._draw_map(map_data)
            self._draw_status(motion)
            self._draw_params(setting)
        self._push()
        self._pn.state.execute(self._recompute_theory, schedule=True)
        return True

    def _recompute_theory(self) -> None:
        setting = self.setting
        try:
            key = session.theory_key(setting)
            theory = self.theory if key == self._theory_key else session.theory_of(setting)
            portrait = session.portrait_of(setting, motion=self.motion)
            command = session.command_text(setting)
        except Exception as err:  # shown on the page in one line, never as a traceback
            self._show_error(err)
            return
        self.theory, self._theory_key = theory, key
        with self._pn.io.hold():
            self._draw_theory(theory)
            self._draw_portrait(portrait)
            self._draw_beacon(self.motion, self.frame)  # the circles of the stable equilibria
            self.command.value = command
        self._push()

    def _show_error(self, err: BaseException) -> None:
        """The error's line in bp-error: the command line's message for bad input (a
        BeaconPursuitError), the type and the first line of anything else."""
        line = str(err) if isinstance(err, BeaconPursuitError) else (
            f"unexpected error ({type(err).__name__}): {(str(err).splitlines() or [''])[0]}"
        )  # fmt: skip
        self.error.text = f'<span class="bp-error-line">{html.escape(line)}</span>'
        self._push()

    def _push(self) -> None:
        """In a notebook, send what changed to the cell (a server sends it by itself)."""
        if self._pn.state.curdoc is None or self._pn.state.curdoc.session_context is None:
            self._pn.io.push_notebook(self.view)

    # -- playback ------------------------------------------------------------------------------

    def _start_playback(self) -> None:
        if self._callback is None:
            self._callback = self._pn.state.add_periodic_callback(self.tick, FRAME_PERIOD_MS)
            if self._pn.state.curdoc is not None:
                self._pn.state.on_session_destroyed(self._session_ended)

    def _session_ended(self, session_context: Any) -> None:  # the name Bokeh asks for
        self.stop()

    def stop(self) -> None:
        """Stop the playback (the page's tab was closed, or the notebook is done with it)."""
        if self._callback is not None:
            self._callback.stop()
            self._callback = None

    def tick(self) -> None:
        """Show the next frame of the motion (from the first after the last)."""
        motion = self.motion
        if motion is None or len(motion.times) == 0 or self._pending:
            return  # a change waits: the server computes it first
        self.frame = (self.frame + 1) % len(motion.times)
        with self._pn.io.hold():
            self._draw_frame(motion, self.frame)
        self._push()

    # -- plots ---------------------------------------------------------------------------------

    def _build_plots(self) -> None:
        from bokeh.events import Tap
        from bokeh.models import ColorBar, ColumnDataSource, LinearColorMapper, Span
        from bokeh.plotting import figure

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

        shape = figure(
            title="distances to the beacon, rho_b", width=460, height=260, tools=tools,
            x_axis_label="t", y_axis_label="rho_b",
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
            x_axis_label=self.setting.map_x, y_axis_label=self.setting.map_y,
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
        stability.on_event(Tap, self._tap_event)
        self.figures["map"] = stability

        portrait = figure(
            title=f"phase portrait{'' if self.setting.n == 3 else ': n = 3 only'}",
            width=340, height=340, tools=tools,
            x_axis_label="kappa_1 (rad)", y_axis_label="rho_1",
        )  # fmt: skip
        portrait.multi_line("xs", "ys", source=src["nullclines"], color="grey", line_dash="dashed")
        portrait.multi_line("xs", "ys", source=src["portrait"], color="#1f77b4", line_alpha=0.7)
        portrait.line("x", "y", source=src["portrait-run"], color="#d62728", line_width=1.5)
        portrait.scatter("x", "y", source=src["portrait-points"], size=9, color="black")
        self.figures["portrait"] = portrait

    def _draw_motion(self, motion: Any) -> None:
        n = motion.positions.shape[1]
        times = np.asarray(motion.times)
        colors = _colors(n)
        self.frame = 0
        self.sources["shape"].data = {
            "xs": [times] * n,
            "ys": [np.asarray(motion.rho_b[:, i]) for i in range(n)],
            "color": colors,
        }
        radius = motion.predicted_radius
        self.sources["levels"].data = (
            {"xs": [times[[0, -1]]], "ys": [np.array([radius, radius])]}
            if radius is not None and times.size
            else {"xs": [], "ys": []}
        )
        extent = np.abs(np.asarray(motion.positions)).max() if motion.positions.size else 1.0
        figure = self.figures["motion"]
        figure.x_range.start, figure.x_range.end = -1.05 * extent, 1.05 * extent
        figure.y_range.start, figure.y_range.end = -1.05 * extent, 1.05 * extent
        self._draw_frame(motion, 0)

    def _draw_frame(self, motion: Any, frame: int) -> None:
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
        self._draw_beacon(motion, frame)
        if frame % MARKER_EVERY == 0 or frame == len(motion.times) - 1:
            self.now.location = float(motion.times[frame])

    def _draw_beacon(self, motion: Any, frame: int) -> None:
        """The beacon at ``frame`` and the circles about it, sent only when they change."""
        beacon = motion.beacon[frame]
        radii, kinds = self._circle_radii(motion)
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

    def _circle_radii(self, motion: Any) -> tuple[list[float], list[str]]:
        """The circles drawn about the beacon: Theorem 1's orbit of the equilibrium the run
        settled on ("predicted"), and those of the other stable equilibria ("stable")."""
        predicted = motion.predicted_radius
        stable = [] if self.theory is None else [float(r) for r in self.theory.expected]
        others = [r for r in stable if predicted is None or not math.isclose(r, predicted)]
        radii = others + ([] if predicted is None else [float(predicted)])
        return radii, ["stable"] * len(others) + ["predicted"] * (predicted is not None)

    def _draw_map(self, data: Any) -> None:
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

    def _draw_portrait(self, portrait: Any) -> None:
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

    # -- text outputs --------------------------------------------------------------------------

    def _build_outputs(self) -> None:
        from bokeh.models import Div

        pn = self._pn
        # Bokeh Divs, not Panel HTML panes: a pane's update sends its style sheets again,
        # which makes the document walk all its models (tens of milliseconds a change).
        self.status = Div(text="", sizing_mode="stretch_width")
        self.error = Div(
            text="", sizing_mode="stretch_width",
            styles={"color": "#b00020", "font-weight": "bold"},
        )  # fmt: skip
        self.params = Div(text="", sizing_mode="stretch_width")
        self.map_note = Div(text="", width=420, styles={"font-size": "90%", "color": "#555"})
        self.equilibria = Div(text="", sizing_mode="stretch_width")
        self.texts = {
            name: _hooked(pn.pane.Bokeh, div, name, sizing_mode="stretch_width")
            for name, div in (
                ("error", self.error), ("status", self.status), ("params", self.params),
                ("equilibria", self.equilibria),
            )
        }  # fmt: skip
        self.command = _widget(
            pn.widgets.TextAreaInput, "command that reproduces this run", disabled=True,
            height=170, css_classes=["bp-command"], sizing_mode="stretch_width",
        )  # fmt: skip
        self.save_scenario = pn.widgets.FileDownload(
            callback=self._scenario_file, filename="explore.toml", label="Save scenario",
            css_classes=["bp-save-scenario"],
        )  # fmt: skip
        self.save_picture = pn.widgets.FileDownload(
            callback=self._picture_file, filename="explore.png", label="Save picture",
            css_classes=["bp-save-picture"],
        )  # fmt: skip
        self.copy_command = _widget(
            pn.widgets.Button,
            "Copy command",
            css_classes=["bp-copy-command"],
        )
        self.copy_command.js_on_click(args={"command": self.command}, code=_COPY_JS)

    def _scenario_file(self) -> io.StringIO:
        return io.StringIO(session.scenario_toml(self.setting))

    def _picture_file(self) -> io.BytesIO:
        return io.BytesIO(session.picture_png(self.setting, self.motion))

    def _draw_status(self, motion: Any) -> None:
        values = {
            "status": motion.status,
            "settled-radius": _number(motion.settled_radius),
            "predicted-radius": _number(motion.predicted_radius),
        }
        self.status.text = (
            f'<div class="bp-status-line" {_attributes(values)}>{html.escape(motion.message)}</div>'
        )

    def _draw_params(self, setting: session.Setting) -> None:
        alpha = setting.alpha if isinstance(setting.alpha, tuple) else (setting.alpha,)
        values = {
            "n": setting.n,
            "lam": _number(setting.lam),
            "mu": _number(setting.mu),
            "alpha0": _number(setting.alpha0),
            "alpha": ",".join(_number(a) for a in alpha),
            "seed": setting.seed,
            "map-x": setting.map_x,
            "map-y": setting.map_y,
        }
        shown = (
            f"n = {setting.n}, lam = {setting.lam:.4g}, mu = {setting.mu:.4g}, "
            f"alpha0 = {setting.alpha0:.4g}, alpha = {session.format_alpha(setting.alpha)}, "
            f"seed = {setting.seed}"
        )
        self.params.text = (
            f'<div class="bp-params-data" {_attributes(values)}>{html.escape(shown)}</div>'
        )

    def _draw_theory(self, theory: Any) -> None:
        if theory.applies is not None:
            self.equilibria.text = (
                f'<p class="bp-equilibria-none">{html.escape(theory.applies)}</p>'
            )
            return
        how = "Theorem 2" if theory.method != "numeric" else "the Jacobian, per-agent alpha_i"
        head = (
            f"<caption>circling equilibria (Theorem 1), stability by {how}</caption>"
            "<tr><th>direction</th><th>m</th><th>rho_b</th><th>angular speed</th>"
            "<th>verdict</th><th>spectral abscissa</th></tr>"
        )
        rows = []
        for row in theory.rows:
            direction = "ccw" if row.direction > 0 else "cw"
            data = _attributes(
                {
                    "direction": direction,
                    "m": row.m,
                    "rho-b": _number(row.rho_b),
                    "verdict": row.verdict,
                }
            )
            rows.append(
                f'<tr class="bp-equilibrium" {data}>'
                f"<td>{direction}</td><td>{row.m}</td>"
                f'<td class="bp-rho-b" {data}>{row.rho_b:.6f}</td>'
                f"<td>{row.angular_speed:.6g}</td><td>{html.escape(str(row.verdict))}</td>"
                f"<td>{row.spectral_abscissa:.6g}</td></tr>"
            )
        self.equilibria.text = (
            f'{_TABLE_STYLE}<table class="bp-equilibria-table">{head}{"".join(rows)}</table>'
            if rows
            else '<p class="bp-equilibria-none">'
            f"{html.escape(theory.reason or 'no circling equilibrium (Theorem 1)')}</p>"
        )

    # -- layout --------------------------------------------------------------------------------

    def _layout(self) -> Any:
        pn = self._pn
        i = self.inputs
        bokeh = pn.pane.Bokeh
        panes = {
            name: _hooked(bokeh, fig, name, sizing_mode="fixed")
            for name, fig in self.figures.items()
        }
        controls = pn.Column(
            i["preset"], i["n"], i["lam"], i["mu"], i["alpha0"], i["alpha-mode"], i["alpha"],
            i["alpha-list"], i["beacon"], i["beacon-radius"], i["beacon-speed"], i["graph"],
            i["graph-step"], i["seed"], i["t-end"], i["map-x"], i["map-y"], i["map-m"],
            width=300,
        )  # fmt: skip
        buttons = pn.Row(self.save_scenario, self.save_picture, self.copy_command)
        outputs = pn.Column(
            self.texts["error"],
            self.texts["status"],
            pn.Row(panes["motion"], pn.Column(panes["map"], pn.pane.Bokeh(self.map_note))),
            pn.Row(panes["shape"], panes["portrait"]),
            self.texts["equilibria"],
            self.texts["params"],
            buttons,
            self.command,
        )
        header = pn.pane.Markdown(
            "## beaconpursuit explorer\nBeacon-referenced cyclic pursuit: drag the parameters, "
            "see the theory and the motion.",
            sizing_mode="stretch_width",
        )
        return pn.Column(header, pn.Row(controls, outputs), css_classes=["bp-explorer"])


_TABLE_STYLE = (
    "<style>table.bp-equilibria-table {border-collapse: collapse; font-size: 90%}"
    " .bp-equilibria-table td, .bp-equilibria-table th {padding: 1px 10px; text-align: right}"
    " .bp-equilibria-table caption {text-align: left; font-weight: bold}</style>"
)

_COPY_JS = """
const text = command.value;
if (navigator.clipboard && window.isSecureContext) {
  navigator.clipboard.writeText(text);
} else {
  const area = document.createElement("textarea");
  area.value = text;
  document.body.appendChild(area);
  area.select();
  document.execCommand("copy");
  document.body.removeChild(area);
}
"""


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


def _hooked(pane: Any, model: Any, name: str, **options: Any) -> Any:
    """A Panel pane of a Bokeh model, the model carrying the hook ``bp-NAME``: Panel shows
    the model itself, so a class of the pane would not reach the page."""
    model.css_classes = [*model.css_classes, f"bp-{name}"]
    return pane(model, **options)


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


def _widget(cls: Any, title: str, **options: Any) -> Any:
    """A widget titled ``title`` (its ``label`` where Panel has one, else its ``name``)."""
    return cls(**{"label" if "label" in cls.param else "name": title}, **options)


def _slide(widget: Any, value: float) -> None:
    """Set a slider to ``value``, widening its range first when the value lies outside it."""
    if value < widget.start:
        widget.start = value
    if value > widget.end:
        widget.end = value
    widget.value = value


def explore(
    setting: session.Setting | None = None,
    *,
    scenario: Any = None,
    play: bool = True,
) -> Any:
    """The explorer's page, to serve or to show in a Jupyter notebook.

    Parameters
    ----------
    setting : Setting, optional
        What the page starts from [default: Figure 2's parameters, ``Setting()``].
    scenario : Scenario or str or path, optional
        Start from a scenario instead (:func:`.session.setting_from_scenario`): a
        :class:`~beaconpursuit.files.scenario.Scenario`, a path to a TOML file, or the name of
        a shipped one ("circling", "spiral"); not together with ``setting``.
    play : bool
        Play the motion (a periodic callback of about 30 frames a second).

    Returns
    -------
    panel.Column
        The page; in a notebook it shows itself (``bp.explore()`` as the cell's last line).
        Its :class:`Explorer` is its attribute ``explorer``.

    Raises
    ------
    MissingDependencyError
        Panel or Bokeh is not installed: ``pip install "beaconpursuit[explore]"``.
    ScenarioError
        ``scenario`` holds what the page cannot show.
    InvalidParameterError
        Both ``setting`` and ``scenario`` given.

    Examples
    --------
    >>> page = explore(play=False)
    >>> page.explorer.motion.message
    'settled on ccw m = 2, distance to the beacon 1.129097 (Theorem 1: 1.129097)'
    """
    from ...errors import InvalidParameterError

    panel_module()
    if scenario is not None:
        if setting is not None:
            raise InvalidParameterError("give `setting` or `scenario`, not both")
        from ..figures.scenarios import resolve_scenario

        # a Scenario, a path to a TOML file, or a shipped name ("circling", "spiral")
        setting = session.setting_from_scenario(resolve_scenario(scenario, "circling"))
    explorer = Explorer(setting, play=play)
    view = explorer.view
    view.explorer = explorer
    return view
