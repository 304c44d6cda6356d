"""The explorer's page: the inputs, the four plots, the tables and the buttons, and their callbacks.

:func:`explore` builds one page (a ``panel.Column``) for one browser tab or one notebook cell.
What the page shows is computed by :mod:`.session` (no Panel there); this module only turns
the inputs (:mod:`.inputs`) into a :class:`~.session.Setting`, has what the session's
functions return drawn (:mod:`.plots`, :mod:`.readouts`) and plays the motion. A change of an
input recomputes, in this order, the motion (it tells which winding number the map shows),
the stability map, and on the next tick of the server the equilibrium table, the phase
portrait and the command; every plot is a Bokeh figure made once, whose data sources are
replaced in place under one ``hold`` (one message to the browser).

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

import io
from dataclasses import replace
from typing import Any

from ...errors import BeaconPursuitError, MissingDependencyError
from . import inputs as page_inputs
from . import session
from .inputs import widget
from .plots import SHAPE_VARIABLES, Plots
from .readouts import Readouts

__all__ = ["INSTALL_HINT", "Explorer", "explore", "panel_module"]

INSTALL_HINT = 'pip install "beaconpursuit[explore]"'
"""How to install what the explorer needs."""

MOTION_FRAMES = 600
"""Playback: the motion is shown in this many frames, evenly spaced over the run."""
FRAME_PERIOD_MS = 33
"""Playback: one frame of the motion every this many milliseconds (about 30 frames a second)."""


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
    plots : Plots
        The figures (``figures``, ``sources``, ``now``, ``map_note``, also attributes here).
    readouts : Readouts
        The text outputs (``status``, ``error``, ``params``, ``equilibria``, also here).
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
        self._quiet = False
        self._pending = False
        self._theory_key: Any = None
        self._ranges = {self.setting.map_x: tuple(self.setting.map_x_range)}
        self._ranges[self.setting.map_y] = tuple(self.setting.map_y_range)
        self._build_inputs()
        self.plots = Plots(self.setting, self._tap_event)
        self.figures, self.sources = self.plots.figures, self.plots.sources
        self.now, self.map_note = self.plots.now, self.plots.map_note
        self.readouts = readouts = Readouts()
        self.status, self.error = readouts.status, readouts.error
        self.params, self.equilibria = readouts.params, readouts.equilibria
        self._build_outputs()
        self.shape_variable = widget(
            pn.widgets.Select,
            "plot against time",
            options={title: key for key, (_, title) in SHAPE_VARIABLES.items()},
            value=self.plots.shape_variable,
            css_classes=["bp-shape-var"],
            width=300,
        )
        self.shape_variable.param.watch(self._shape_variable_chosen, "value")
        self.view = self._layout()
        self.show_setting(self.setting)
        self.recompute()
        self._callback = None
        if play:
            pn.state.onload(self._start_playback)

    # -- inputs --------------------------------------------------------------------------------

    def _build_inputs(self) -> None:
        self.inputs: dict[str, Any] = page_inputs.build_inputs(self._pn.widgets)
        for name, item in self.inputs.items():
            if name == "preset":
                item.param.watch(self._preset_chosen, "value")
            else:
                item.param.watch(self._changed, "value")

    def show_setting(self, setting: session.Setting) -> None:
        """Set every input to ``setting`` (no recomputation: :meth:`recompute` follows)."""
        quiet, self._quiet = self._quiet, True
        try:
            self._ranges[setting.map_x] = tuple(setting.map_x_range)
            self._ranges[setting.map_y] = tuple(setting.map_y_range)
            page_inputs.show_setting(self.inputs, setting)
        finally:
            self._quiet = quiet

    def setting_of_inputs(self) -> session.Setting:
        """The setting the inputs hold now.

        Raises
        ------
        BeaconPursuitError
            A per-agent alpha list that cannot be read (:func:`.session.parse_alpha`), or a
            value the setting refuses; the message is the command line's.
        """
        return page_inputs.setting_of(self.inputs, self.setting, self._ranges)

    # -- callbacks -----------------------------------------------------------------------------

    def _changed(self, event: Any) -> None:
        if self._quiet:
            return
        if event.obj is self.inputs["alpha-mode"]:
            page_inputs.show_alpha_mode(self.inputs)
        if event.obj is self.inputs["n"]:
            self._keep_pattern(int(event.old), int(event.new))
            self.inputs["map-m"].options = page_inputs.m_options(int(event.new))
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
        if self.inputs["alpha-mode"].value != page_inputs.MODE_PER_AGENT:
            return
        try:
            alpha = session.parse_alpha(self.inputs["alpha-list"].value, old)
            if not isinstance(alpha, tuple):
                return
            moved = session.with_n(replace(self.setting, n=old, alpha=alpha), new)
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
            self.frame = 0
            self.plots.draw_motion(motion, self.theory)
            self.plots.draw_map(map_data)
            self.readouts.draw_status(motion)
            self.readouts.draw_params(setting)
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
            self.readouts.draw_theory(theory)
            self.plots.draw_portrait(portrait)
            # the circles of the stable equilibria
            self.plots.draw_beacon(self.motion, self.frame, theory)
            self.command.value = command
        self._push()

    def _show_error(self, err: BaseException) -> None:
        """The error's line in bp-error: the command line's message for bad input (a
        BeaconPursuitError), the type and the first line of anything else."""
        self.readouts.draw_error(err)
        self._push()

    def _shape_variable_chosen(self, event: Any) -> None:
        """Another shape variable against time: drawn from the run at hand (nothing
        recomputed)."""
        if self.motion is None:
            return
        with self._pn.io.hold():
            self.plots.draw_shape(self.motion, event.new)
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
            self.plots.draw_frame(motion, self.frame, self.theory)
        self._push()

    # -- text outputs and buttons --------------------------------------------------------------

    def _build_outputs(self) -> None:
        pn = self._pn
        self.texts = {
            name: _hooked(pn.pane.Bokeh, div, name, sizing_mode="stretch_width")
            for name, div in (
                ("error", self.error), ("status", self.status), ("params", self.params),
                ("equilibria", self.equilibria),
            )
        }  # fmt: skip
        self.command = widget(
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
        self.copy_command = widget(
            pn.widgets.Button,
            "Copy command",
            css_classes=["bp-copy-command"],
        )
        self.copy_command.js_on_click(args={"command": self.command}, code=_COPY_JS)

    def _scenario_file(self) -> io.StringIO:
        return io.StringIO(session.scenario_toml(self.setting))

    def _picture_file(self) -> io.BytesIO:
        return io.BytesIO(session.picture_png(self.setting, self.motion))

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
            pn.Row(pn.Column(self.shape_variable, panes["shape"]), panes["portrait"]),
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


def _hooked(pane: Any, model: Any, name: str, **options: Any) -> Any:
    """A Panel pane of a Bokeh model, the model carrying the hook ``bp-NAME``: Panel shows
    the model itself, so a class of the pane would not reach the page."""
    model.css_classes = [*model.css_classes, f"bp-{name}"]
    return pane(model, **options)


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
