"""What a reader sees of a figure: its artists' boxes in display coordinates, after a draw.

The views build figures without pyplot, so a figure has no renderer until one is attached:
:func:`draw` gives it an Agg canvas and draws it (constrained layout runs then), after which
every ``get_window_extent()`` is where the artist lands in the PNG, in pixels.
"""

from __future__ import annotations

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.text import Text
from matplotlib.transforms import Bbox


def draw(fig: Figure) -> Figure:
    """Attach an Agg canvas (when the figure has none) and draw the figure."""
    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    fig.canvas.draw()
    return fig


def box(artist) -> Bbox:
    """The artist's box on the drawn figure, in pixels."""
    return artist.get_window_extent(artist.figure.canvas.get_renderer())


def _hidden_tick_labels(fig: Figure) -> set[int]:
    """Axis texts matplotlib keeps but does not draw: tick labels of ticks outside the view,
    everything of an axis switched off."""
    hidden: set[int] = set()
    for ax in fig.get_axes():
        for axis in (ax.xaxis, ax.yaxis):
            if not (ax.get_visible() and ax.axison and axis.get_visible()):
                hidden.add(id(axis.label))  # ax.axis("off"): nothing of the axis is drawn
                hidden.update(id(t) for t in axis.get_ticklabels(which="both"))
                continue
            lo, hi = sorted(axis.get_view_interval())
            span = 1e-9 * max(abs(lo), abs(hi), 1.0)
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                loc = tick.get_loc()
                if loc is None or not lo - span <= loc <= hi + span:
                    hidden.update((id(tick.label1), id(tick.label2)))
    return hidden


def shown_texts(fig: Figure) -> list[Text]:
    """Every text of the drawn figure that lands in the PNG: titles, labels, tick labels of
    ticks in view, legend entries, annotations, colour bar labels."""
    hidden = _hidden_tick_labels(fig)
    return [
        t
        for t in fig.findobj(Text)
        if t.get_visible() and t.get_text().strip() and id(t) not in hidden
    ]


def outside(fig: Figure, tol: float = 1.0) -> list[str]:
    """The texts that reach past the figure's edges (cut off in the PNG), with their boxes."""
    edge = fig.bbox
    out = []
    for t in shown_texts(fig):
        b = box(t)
        inside = edge.x0 - tol <= b.x0 and b.x1 <= edge.x1 + tol
        if not (inside and edge.y0 - tol <= b.y0 and b.y1 <= edge.y1 + tol):
            out.append(f"{t.get_text()!r} at {b.bounds}")
    return out


def overlap(a: Bbox, b: Bbox, tol: float = 0.5) -> bool:
    """Whether two boxes share more than a sliver (``tol`` pixels) of area."""
    return min(a.x1, b.x1) - max(a.x0, b.x0) > tol and min(a.y1, b.y1) - max(a.y0, b.y0) > tol


def labels_and_titles(fig: Figure) -> list[Text]:
    """The figure's titles (suptitles, every axes' three titles) and axis labels (colour bars
    included): the texts that must never sit on one another."""
    texts: list[Text] = list(fig.texts)  # the suptitle is one of them
    for sub in fig.subfigs:
        texts += sub.texts
    for ax in fig.get_axes():
        # An axes' own Text children are its titles (left, centre, right); its annotations
        # are in ax.texts.
        texts += [c for c in ax.get_children() if isinstance(c, Text) and c not in ax.texts]
        texts += [ax.xaxis.label, ax.yaxis.label]
    return [t for t in texts if t.get_visible() and t.get_text().strip()]


def colliding_labels(fig: Figure) -> list[tuple[str, str]]:
    """Pairs of titles and axis labels of the drawn figure whose boxes overlap."""
    texts = labels_and_titles(fig)
    boxes = [box(t) for t in texts]
    return [
        (texts[i].get_text(), texts[j].get_text())
        for i in range(len(texts))
        for j in range(i + 1, len(texts))
        if overlap(boxes[i], boxes[j])
    ]
