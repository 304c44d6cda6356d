"""sphinx-gallery image scraper for figures made without pyplot.

beaconpursuit draws on :class:`matplotlib.figure.Figure` objects it makes itself, never through
pyplot, so sphinx-gallery's matplotlib scraper (which asks pyplot for its figures) finds
nothing. This one collects, after each code block, the figures the example holds in its
variables that it has not shown yet: Figures, and the ``.figure`` of anything that has one
(axes, beaconpursuit's ``FigureResult``), in the order they were bound. sphinx-gallery loads it
by module name (``_get_sg_image_scraper``), which keeps the Sphinx configuration picklable.
"""

from __future__ import annotations

from typing import Any

_SHOWN: dict[str, set[int]] = {}


def _held_figures(example_globals: dict[str, Any]) -> list[Any]:
    from matplotlib.figure import Figure, SubFigure

    found: list[Any] = []
    for value in list(example_globals.values()):
        fig = value if isinstance(value, Figure) else getattr(value, "figure", None)
        if isinstance(fig, SubFigure):
            fig = fig.figure
        if isinstance(fig, Figure) and all(fig is not f for f in found):
            found.append(fig)
    return found


def figure_scraper(block: Any, block_vars: dict[str, Any], gallery_conf: dict[str, Any],
                   **kwargs: Any) -> str:  # fmt: skip
    """Save the example's new figures and return the reST that shows them."""
    from sphinx_gallery.scrapers import figure_rst

    shown = _SHOWN.setdefault(str(block_vars["src_file"]), set())
    paths = []
    iterator = block_vars["image_path_iterator"]
    for fig in _held_figures(block_vars["example_globals"]):
        if id(fig) in shown:
            continue
        shown.add(id(fig))
        path = next(iterator)
        fig.savefig(path, dpi=90)
        paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])


def _get_sg_image_scraper() -> Any:
    return figure_scraper
