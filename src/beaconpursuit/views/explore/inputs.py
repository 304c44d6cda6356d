"""The explorer's inputs: the Panel widgets, set from a setting and read back into one.

:func:`build_inputs` makes the widgets, each carrying the CSS class ``bp-NAME``;
:func:`show_setting` sets them to a :class:`.session.Setting` and :func:`setting_of` reads the
setting they hold. The widgets' callbacks are the page's (:class:`.page.Explorer`). Panel's
widget classes come in as arguments, so that this module imports no Panel.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from . import session

__all__ = [
    "MAP_M_SETTLED",
    "MODE_COMMON",
    "MODE_PER_AGENT",
    "N_RANGE",
    "build_inputs",
    "m_options",
    "setting_of",
    "show_alpha_mode",
    "show_setting",
    "widget",
]

N_RANGE = (2, 20)
"""The numbers of agents the page offers."""
MODE_COMMON, MODE_PER_AGENT = "common", "per agent"
MAP_M_SETTLED = "settled"
"""The bp-map-m choice for the winding number the run settles on."""


def widget(cls: Any, title: str, **options: Any) -> Any:
    """A widget titled ``title`` (its ``label`` where Panel has one, else its ``name``)."""
    return cls(**{"label" if "label" in cls.param else "name": title}, **options)


def build_inputs(widgets: Any) -> dict[str, Any]:
    """The inputs by their CSS name without ``bp-``, from Panel's ``panel.widgets``."""
    w = widgets
    axes = list(session.MAP_AXES)
    angle = {"start": -math.pi, "end": math.pi, "step": 0.005}
    inputs: dict[str, Any] = {
        "preset": widget(w.Select, "Preset", options=list(session.PRESETS)),
        "n": widget(w.IntSlider, "n (agents)", start=N_RANGE[0], end=N_RANGE[1], step=1),
        "lam": widget(w.FloatSlider, "lam (lambda)", start=0.0, end=1.0, step=0.005),
        "mu": widget(w.FloatSlider, "mu", start=0.05, end=5.0, step=0.01),
        "alpha0": widget(w.FloatSlider, "alpha0 (rad)", **angle),
        "alpha-mode": widget(
            w.RadioButtonGroup,
            "alpha",
            options=[MODE_COMMON, MODE_PER_AGENT],
        ),
        "alpha": widget(w.FloatSlider, "alpha, common (rad)", **angle),
        "alpha-list": widget(
            w.TextInput, "alpha per agent (rad)", placeholder="pi/6 x3, pi/7 x3, pi/8 x4"
        ),
        "beacon": widget(w.Select, "beacon", options=list(session.BEACONS)),
        "beacon-radius": widget(w.FloatInput, "beacon circle radius", start=0.0, step=0.1),
        "beacon-speed": widget(w.FloatInput, "beacon speed", step=0.05),
        "graph": widget(w.Select, "pursuit graph", options=list(session.GRAPHS)),
        "graph-step": widget(w.IntInput, "graph step k (target i + k)", start=1, step=1),
        "seed": widget(w.IntInput, "seed", start=0, step=1),
        "t-end": widget(w.FloatInput, "t_end", step=10.0),
        "map-x": widget(w.Select, "map x", options=axes),
        "map-y": widget(w.Select, "map y", options=axes),
        "map-m": widget(w.Select, "map m", options=[MAP_M_SETTLED]),
    }
    for name, item in inputs.items():
        item.css_classes = [f"bp-{name}"]
        item.sizing_mode = "stretch_width"
    return inputs


def m_options(n: int) -> list[str]:
    """The bp-map-m choices for ``n`` agents: the settled one, then m = 1 .. n - 1."""
    return [MAP_M_SETTLED, *(str(m) for m in range(1, max(n, 2)))]


def show_setting(inputs: dict[str, Any], setting: session.Setting) -> None:
    """Set every input to ``setting`` (the widgets' callbacks run: the page quiets them)."""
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
    options = m_options(setting.n)
    inputs["map-m"].options = options
    m = MAP_M_SETTLED if setting.map_m is None else str(setting.map_m)
    if m not in options:
        inputs["map-m"].options = [*options, m]
    inputs["map-m"].value = m
    show_alpha_mode(inputs)


def show_alpha_mode(inputs: dict[str, Any]) -> None:
    """Enable the common alpha or the per-agent list, as bp-alpha-mode says."""
    per_agent = inputs["alpha-mode"].value == MODE_PER_AGENT
    inputs["alpha"].disabled = per_agent
    inputs["alpha-list"].disabled = not per_agent


def setting_of(
    inputs: dict[str, Any], base: session.Setting, ranges: dict[str, tuple[float, float]]
) -> session.Setting:
    """The setting the inputs hold: ``base`` with the inputs' values, the map's axes over
    their ``ranges`` (by the axis's name; else :data:`.session.MAP_RANGES`).

    Raises
    ------
    BeaconPursuitError
        A per-agent alpha list that cannot be read (:func:`.session.parse_alpha`), or a
        value the setting refuses; the message is the command line's.
    """
    n = int(inputs["n"].value)
    if inputs["alpha-mode"].value == MODE_PER_AGENT:
        alpha: Any = session.parse_alpha(inputs["alpha-list"].value, n)
    else:
        alpha = float(inputs["alpha"].value)
    map_x, map_y = inputs["map-x"].value, inputs["map-y"].value
    m = inputs["map-m"].value
    return dataclasses.replace(
        base,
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
        map_x_range=ranges.get(map_x, session.MAP_RANGES.get(map_x, (0.0, 1.0))),
        map_y=map_y,
        map_y_range=ranges.get(map_y, session.MAP_RANGES.get(map_y, (0.0, 1.0))),
        map_m=None if m == MAP_M_SETTLED else int(m),
    )


def _slide(item: Any, value: float) -> None:
    """Set a slider to ``value``, widening its range first when the value lies outside it."""
    if value < item.start:
        item.start = value
    if value > item.end:
        item.end = value
    item.value = value
