"""Shared test setup: a headless matplotlib backend and no figure left open between tests."""

from __future__ import annotations

import os
import sys

import pytest

# Before anything imports matplotlib: never open a window, never need a display.
os.environ["MPLBACKEND"] = "Agg"


@pytest.fixture(autouse=True)
def _close_figures():
    """Close every pyplot figure a test opened (the views build figures outside pyplot, but
    a test may use pyplot to make axes)."""
    yield
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close("all")
