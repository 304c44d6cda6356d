"""The result of rebuilding one paper figure: the figure and every number it shows.

Private: :class:`FigureResult` and :class:`FigureSpec` are re-exported by
:mod:`beaconpursuit.views.figures`, which holds the registry.
"""

from __future__ import annotations

import dataclasses
import math
import types
from collections.abc import Callable, Mapping
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ...errors import InvalidParameterError, show_value

__all__ = [
    "FIGURE_FORMATS",
    "FigureResult",
    "FigureSpec",
    "NumberTable",
    "extend_legend",
    "format_value",
]

#: File formats a figure can be written in (the suffix of the path, or ``format=``).
FIGURE_FORMATS: tuple[str, ...] = ("png", "svg", "pdf")


def format_value(value: Any) -> str:
    """A number as the figures and reports print it: 10 significant digits, lists joined.

    Examples
    --------
    >>> format_value(1.1290967746731078), format_value((0.5, 2)), format_value(True)
    ('1.129096775', '0.5, 2', 'yes')
    """
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        v = float(value)
        return f"{v:.10g}" if math.isfinite(v) else str(v)
    if isinstance(value, tuple | list):
        return ", ".join(format_value(v) for v in value)
    return str(value)


def extend_legend(ax: Any, extra: list[Any], **kwargs: Any) -> Any:
    """Redraw the legend of ``ax`` with its current entries and the ``extra`` handles.

    ``ax.legend()`` alone would collect every labelled artist again, contour sets included,
    which matplotlib cannot put in a legend (it warns); this keeps the entries already chosen.
    """
    old = ax.get_legend()
    handles = list(old.legend_handles) if old is not None else []
    labels = [t.get_text() for t in old.get_texts()] if old is not None else []
    handles += extra
    labels += [h.get_label() for h in extra]
    return ax.legend(handles, labels, **kwargs)


def _plain(value: Any) -> Any:
    """A JSON-ready copy: numpy scalars to Python, tuples to lists, NaN/inf to None."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, tuple | list | np.ndarray):
        return [_plain(v) for v in value]
    return value


def _frozen_value(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return tuple(_frozen_value(v) for v in value.tolist())
    if isinstance(value, list | tuple):
        return tuple(_frozen_value(v) for v in value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


class NumberTable:
    """Collects (key, value, meaning) in order while a figure is drawn; frozen by ``freeze``."""

    def __init__(self) -> None:
        self._values: dict[str, Any] = {}
        self._meanings: dict[str, str] = {}

    def add(self, key: str, value: Any, meaning: str) -> Any:
        """Record one number (returned unchanged, so it can be drawn in the same line)."""
        if key in self._values:
            raise KeyError(f"number {show_value(key)} recorded twice")
        self._values[key] = _frozen_value(value)
        self._meanings[key] = meaning
        return value

    def freeze(self) -> tuple[Mapping[str, Any], Mapping[str, str]]:
        return types.MappingProxyType(dict(self._values)), types.MappingProxyType(
            dict(self._meanings)
        )


@dataclasses.dataclass(frozen=True, eq=False)
class FigureResult:
    """One rebuilt paper figure and the numbers it shows.

    Attributes
    ----------
    name : str
        The registry name (``"circling"``, ``"phase-portrait"``, ...).
    label : str
        The paper's LaTeX label (``"fig:circling"``), or "" for a figure the paper describes
        but does not print (``"shape-variables"``, ``"stability-map"``).
    title : str
        One line saying what the figure shows.
    figure : matplotlib.figure.Figure
        Built without pyplot (no GUI, nothing global); write it with :meth:`save`.
    numbers : Mapping[str, Any]
        Every number the figure shows or is drawn from, by key, in drawing order (floats, ints,
        bools, strings and tuples of them). Read-only.
    meanings : Mapping[str, str]
        What each number is, by the same keys.
    scenario : str
        The scenario the figure was rebuilt from (its source file, or its name).
    caption : str
        A caption in the paper's terms.
    """

    name: str
    label: str
    title: str
    figure: Figure
    numbers: Mapping[str, Any]
    meanings: Mapping[str, str]
    scenario: str
    caption: str

    def __repr__(self) -> str:
        return (
            f"FigureResult(name={self.name!r}, label={self.label!r}, numbers={len(self.numbers)})"
        )

    def save(self, path: str | PathLike[str], *, format: str | None = None, dpi: int = 120) -> Path:
        """Write the figure; the format comes from ``format`` or else from the suffix.

        Parameters
        ----------
        path : path-like
            Where to write. With ``format`` given and a path without that suffix, the suffix is
            added. Missing folders are created.
        format : {"png", "svg", "pdf"}, optional
        dpi : int
            Resolution of PNG output.

        Returns
        -------
        pathlib.Path
            The file written.

        Raises
        ------
        InvalidParameterError
            For a format other than png, svg or pdf.
        """
        from ..plots import save_figure

        out = Path(path)
        if format is not None:
            fmt = str(format).lower().lstrip(".")
            if fmt not in FIGURE_FORMATS:
                raise InvalidParameterError(
                    f"`format` must be one of {', '.join(FIGURE_FORMATS)}, got {show_value(format)}"
                )
            if out.suffix.lower() != f".{fmt}":
                out = out.with_name(out.name + f".{fmt}")
        return save_figure(self.figure, out, dpi=dpi)

    def number_lines(self) -> list[str]:
        """``key = value  (meaning)``, one line per number, in drawing order."""
        width = max((len(k) for k in self.numbers), default=0)
        return [
            f"{key:<{width}} = {format_value(value)}  ({self.meanings[key]})"
            for key, value in self.numbers.items()
        ]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: name, label, title, scenario, caption, numbers, meanings."""
        return {
            "name": self.name,
            "label": self.label,
            "title": self.title,
            "scenario": self.scenario,
            "caption": self.caption,
            "numbers": {k: _plain(v) for k, v in self.numbers.items()},
            "meanings": dict(self.meanings),
        }


@dataclasses.dataclass(frozen=True)
class FigureSpec:
    """One entry of :data:`~beaconpursuit.views.figures.FIGURES`.

    Attributes
    ----------
    name : str
        Registry name, as typed on the command line.
    label : str
        The paper's LaTeX label, "" if the paper has no such figure.
    title : str
    scenario : str
        Name of the shipped scenario it is rebuilt from ("circling" or "spiral").
    uses_run : bool
        True when it draws a simulation of that scenario (so one run can serve several
        figures: pass it as ``trajectory=``).
    build : callable
        ``build(*, scenario=None, trajectory=None, **options) -> FigureResult`` (``trajectory``
        only when ``uses_run``).
    """

    name: str
    label: str
    title: str
    scenario: str
    uses_run: bool
    build: Callable[..., FigureResult]
