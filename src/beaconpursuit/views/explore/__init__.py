"""The explorer: a browser page to drag the parameters and see the theory and the motion at once.

:func:`explore` builds the page (it shows itself in a Jupyter notebook), :func:`serve` serves
it on the loopback address; ``beaconpursuit explore`` does the latter from the command line.
What the page computes lives in :mod:`.session` (no Panel there); the page is :mod:`.page`
(the Explorer: its callbacks and playback), :mod:`.inputs` (its widgets), :mod:`.plots` (its
Bokeh figures) and :mod:`.readouts` (its text outputs); the serving is :mod:`.server`. Panel
and Bokeh (the ``explore`` extra) are imported on first use.
"""

from .page import explore as explore
from .server import serve as serve

__all__ = ["explore", "serve"]
