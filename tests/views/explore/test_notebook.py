"""The explorer in a real Jupyter kernel: ``bp.explore()`` as the last line of a cell.

The notebook runs in a fresh IPython kernel (nbclient), as a researcher's notebook does: the
page must display as Panel's notebook output (HoloViews/Bokeh mimetypes, no error), and an
input changed in the kernel must recompute the run as the session's own functions do.
"""

from __future__ import annotations

import os
from pathlib import Path

from optional import require_module

require_module("panel", "the explorer needs Panel (the [explore] extra)")
nbformat = require_module("nbformat", "the notebook test builds a notebook (the [test] extra)")
nbclient = require_module("nbclient", "the notebook test runs a kernel (the [test] extra)")
require_module("ipykernel", "the notebook test runs an IPython kernel (the [test] extra)")

import beaconpursuit  # noqa: E402
from beaconpursuit.views.explore import session  # noqa: E402

# where this process imports beaconpursuit from (a checkout's src/, or site-packages)
HOME = Path(beaconpursuit.__file__).resolve().parents[1]
PANEL_EXEC = "application/vnd.holoviews_exec.v0+json"


def run_notebook(*cells: str) -> list:
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(c) for c in cells]
    # the kernel imports the package this process imports (a checkout's, or the installed one)
    path = os.pathsep.join(filter(None, (str(HOME), os.environ.get("PYTHONPATH"))))
    env = {**os.environ, "PYTHONPATH": path}
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(HOME)}}
    )
    client.execute(env=env)
    return nb.cells


def test_explore_displays_in_a_notebook_and_follows_an_input():
    cells = run_notebook(
        "import beaconpursuit\nprint(beaconpursuit.__file__)",
        "import beaconpursuit as bp\npage = bp.explore(play=False)\npage",
        "print(page.explorer.motion.message)",
        "page.explorer.inputs['alpha0'].value = 0.7\nprint(page.explorer.motion.message)",
    )
    errors = [o for c in cells for o in c.outputs if o.output_type == "error"]
    assert not errors, [f"{e.ename}: {e.evalue}" for e in errors]
    imported = Path(cells[0].outputs[0].text.strip()).resolve()
    assert imported == Path(beaconpursuit.__file__).resolve()  # the same package
    # the page is the cell's result, in Panel's notebook form (its Bokeh document + comms)
    results = [o for o in cells[1].outputs if o.output_type == "execute_result"]
    assert len(results) == 1 and PANEL_EXEC in results[0].data
    assert "text/html" in results[0].data
    figure2 = session.motion_of(session.Setting(), frames=600)
    assert cells[2].outputs[0].text.strip() == figure2.message
    assert "1.129097 (Theorem 1: 1.129097)" in figure2.message
    moved = session.motion_of(session.Setting(alpha0=0.7), frames=600)
    assert cells[3].outputs[0].text.strip() == moved.message != figure2.message
