"""The explorer in a real headless browser (Chromium through Playwright): issue 23's "done when".

The tests share one page, served by ``beaconpursuit explore`` (the ``explorer`` fixture of
conftest.py) and opened once: each acts as a user would (a key on a slider, a click on the map,
typing into a field, the buttons) from the state the one before left, and reads the outputs
through the page's hooks: the ``data-*`` attributes of ``bp-params``, ``bp-status`` and the
``bp-equilibria`` table, the text of ``bp-error`` and ``bp-command``. What the page shows is
checked against beaconpursuit's own routes, computed here: :func:`find_equilibria` and
:func:`stability_report` for the parameters the page reports, and ``beaconpursuit run`` (a
child process) on the scenario the page saves and on the command it offers to copy.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from beaconpursuit import PursuitParams, find_equilibria, stability_report
from beaconpursuit.files.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[3]
FIGURE2 = ROOT / "examples" / "circling.toml"
UPDATE_S = 30.0
"""Longest wait for the page to show the result of one input (a loaded 2-core machine)."""
RADIUS_TOL = 1e-5
"""The settled radius against the predicted one (the issue's check of Figure 2)."""
THEOREM1 = re.compile(r"predicted rho_b = ([-+.e0-9]+), simulated ([-+.e0-9]+)")

# The Bokeh figure under the element with `cls`: its plot area in page pixels, its axis ranges
# and the points of its one-point glyphs (the map's marker), to turn a click position into the
# parameters it stands for and to see where the marker is drawn.
FIGURE_JS = """(cls) => {
  const seen = new Set();
  let found = null;
  const walk = (v, inside) => {
    if (!v || seen.has(v) || found) return;
    seen.add(v);
    const mine = inside || (v.model?.css_classes ?? []).includes(cls);
    if (mine && v.frame && v.model.x_range) { found = v; return; }
    for (const c of v.child_views ?? []) walk(c, mine);
  };
  for (const r of Bokeh.index.roots) walk(r, false);
  if (found === null) return null;
  const box = found.frame.bbox;
  const at = (found.canvas_view?.el ?? found.el).getBoundingClientRect();
  const m = found.model;
  const points = m.renderers
    .filter((r) => r.glyph?.type === "Scatter" && r.data_source.get_length() === 1)
    .map((r) => [r.data_source.data[r.glyph.x.field][0], r.data_source.data[r.glyph.y.field][0]]);
  return {left: at.left + box.left, top: at.top + box.top, width: box.width, height: box.height,
          x: [m.x_range.start, m.x_range.end], y: [m.y_range.start, m.y_range.end], points};
}"""


class PageHooks:
    """One page of the explorer and the hooks the tests read."""

    def __init__(self, page):
        self.page = page
        self.console: list[str] = []
        page.on("console", lambda m: m.type == "error" and self.console.append(m.text))
        page.on("pageerror", lambda e: self.console.append(f"pageerror: {e}"))

    def data(self, selector: str, timeout: float = UPDATE_S) -> dict[str, str]:
        """The ``data-*`` attributes of the first element matching ``selector``."""
        return self.page.locator(selector).first.evaluate(
            "el => Object.fromEntries([...el.attributes].filter(a => a.name.startsWith('data-'))"
            ".map(a => [a.name.slice(5), a.value]))",
            timeout=1000 * timeout,
        )

    def params(self, timeout: float = UPDATE_S) -> dict[str, str]:
        return self.data(".bp-params [data-alpha0]", timeout)

    def status(self, timeout: float = UPDATE_S) -> dict[str, str]:
        return self.data(".bp-status [data-status]", timeout)

    def radii(self) -> list[float]:
        """The rho_b of every row of the equilibrium table, in the page's order."""
        cells = self.page.locator(".bp-equilibria tr[data-rho-b]")
        return [float(v) for v in cells.evaluate_all("els => els.map(e => e.dataset.rhoB)")]

    def error(self) -> str:
        """The text bp-error shows (its shadow root's, without the style sheets)."""
        return self.page.locator(".bp-error").first.evaluate(
            "el => [...(el.shadowRoot ?? el).children].filter(c => !['STYLE', 'LINK']"
            ".includes(c.tagName)).map(c => c.innerText).join('').trim()"
        )

    def command(self) -> str:
        box = self.page.locator(".bp-command textarea, .bp-command input")
        if box.count():
            return box.first.input_value()
        return self.page.locator(".bp-command").first.inner_text()

    def snapshot(self, timeout: float = UPDATE_S) -> tuple:
        """(bp-params, bp-status, the table's rho_b): what one setting shows."""
        return (self.params(timeout), self.status(timeout), self.radii())

    def settled(self, before: tuple | None = None, timeout: float = UPDATE_S) -> tuple:
        """Wait until params, status and table all differ from ``before`` (or exist) and hold."""
        from playwright.sync_api import Error as PlaywrightError

        deadline = time.monotonic() + timeout
        last = None
        while time.monotonic() < deadline:
            try:
                now = self.snapshot(timeout=1.0)
            except PlaywrightError:  # an output not drawn yet: the page is still loading
                now = None
            if now is not None and now[1] and now[2]:
                changed = before is None or all(a != b for a, b in zip(now, before, strict=True))
                if changed and now == last:
                    return now
            last = now
            self.page.wait_for_timeout(100)
        raise AssertionError(f"the page did not update within {timeout} s: {last} (was {before})")


@pytest.fixture(scope="module")
def explorer_page(chromium, explorer):
    """The one page of this module, loaded; ``first`` is what it showed on loading."""
    context = chromium.new_context(accept_downloads=True, viewport={"width": 1400, "height": 1000})
    context.grant_permissions(["clipboard-read", "clipboard-write"])  # the Copy command button
    page = context.new_page()
    page.set_default_timeout(UPDATE_S * 1000)
    ex = PageHooks(page)
    page.goto(explorer.url)
    ex.first = ex.settled()
    try:
        yield ex
    finally:
        context.close()


@pytest.fixture(scope="module")
def figure2_command(explorer_page, tmp_path_factory, cli_env):
    """What Copy command copies on loading, started in bash in an empty folder (it runs while
    the other tests go on)."""
    page = explorer_page.page
    page.evaluate("() => navigator.clipboard.writeText('')")
    page.locator(".bp-copy-command button").first.click()
    text = ""
    for _ in range(100):
        text = page.evaluate("() => navigator.clipboard.readText()")
        if text:
            break
        page.wait_for_timeout(100)
    assert text == explorer_page.command()  # the text shown below the buttons
    folder = tmp_path_factory.mktemp("command")
    child = subprocess.Popen(["bash", "-c", text], cwd=folder, env=cli_env, text=True,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    try:
        yield text, child
    finally:
        if child.poll() is None:
            child.kill()
        child.communicate()


def params_of(data: dict[str, str]) -> PursuitParams:
    """The PursuitParams the page reports in bp-params (data-alpha: one value or a list)."""
    text = data["alpha"].strip()
    values = json.loads(text) if text.startswith("[") else [float(v) for v in text.split(",")]
    n = int(data["n"])
    alpha = np.broadcast_to(np.asarray(values, dtype=float), (n,))
    return PursuitParams.from_common(n, lam=float(data["lam"]), mu=float(data["mu"]),
                                     alpha0=float(data["alpha0"]), alpha=alpha)  # fmt: skip


def axis_value(data: dict[str, str], name: str) -> float:
    """The value of a map axis in bp-params: alpha with alpha_i per agent is their mean."""
    if name == "alpha":
        return float(np.mean(params_of(data).alpha))
    return float(data[name])


def theory_radii(params: PursuitParams) -> tuple[list[float], list[float]]:
    """rho_b of every leftmost-branch equilibrium (Theorem 1), and of the stable ones."""
    found = find_equilibria(params).equilibria
    stable = [e.rho_b for e in found if stability_report(params, e).stable]
    return sorted(e.rho_b for e in found), sorted(stable)


def check_against_theory(ex: PageHooks, snap: tuple) -> dict[str, str]:
    """The table is Theorem 1's; the run settles on the stable circle the status predicts."""
    params, status, radii = snap
    every, stable = theory_radii(params_of(params))
    np.testing.assert_allclose(sorted(radii), every, rtol=0, atol=1e-9)
    assert status["status"] == "success", status
    predicted, settled = float(status["predicted-radius"]), float(status["settled-radius"])
    assert stable, "Theorem 2 finds no stable equilibrium here"
    assert min(abs(predicted - r) for r in stable) < 1e-9, (predicted, stable)
    assert abs(settled - predicted) < RADIUS_TOL, status
    assert ex.console == []
    return status


def press_slider(ex: PageHooks, name: str, key: str = "ArrowRight") -> None:
    handle = ex.page.locator(f".bp-{name} .noUi-handle").first
    handle.focus()
    handle.press(key)


def cli_run(scenario: Path, out: Path, cli_env: dict[str, str]) -> tuple[float, float]:
    """``beaconpursuit run SCENARIO --out OUT``: Theorem 1's predicted and simulated rho_b."""
    done = subprocess.run(
        [sys.executable, "-m", "beaconpursuit", "run", str(scenario), "--out", str(out)],
        capture_output=True, text=True, env=cli_env, timeout=300, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    found = THEOREM1.search(done.stdout)
    assert found, done.stdout
    return float(found.group(1)), float(found.group(2))


def test_figure2_settles_on_the_circle_theorem1_predicts(explorer_page, figure2_command):
    ex = explorer_page
    snap = ex.first
    figure2 = load_scenario(FIGURE2).params
    shown = params_of(snap[0])
    assert shown.n == figure2.n and shown.lam == pytest.approx(figure2.lam, abs=1e-12)
    np.testing.assert_allclose(shown.alpha, figure2.alpha, rtol=0, atol=1e-12)
    np.testing.assert_allclose(shown.alpha_b, figure2.alpha_b, rtol=0, atol=1e-12)
    np.testing.assert_allclose(shown.mu, figure2.mu, rtol=0, atol=1e-12)
    status = check_against_theory(ex, snap)
    ccw2 = next(e for e in find_equilibria(figure2).equilibria if (e.direction, e.m) == (1, 2))
    assert abs(float(status["settled-radius"]) - ccw2.rho_b) < RADIUS_TOL  # 1.129097, Figure 2
    assert ex.error() == ""


def test_a_slider_moves_the_theory_and_the_motion(explorer_page, tmp_path, cli_env):
    ex = explorer_page
    before = ex.snapshot()
    press_slider(ex, "alpha0")
    after = ex.settled(before)
    assert float(after[0]["alpha0"]) > float(before[0]["alpha0"])
    status = check_against_theory(ex, after)
    # the scenario the page saves now runs with the CLI to the radius the page shows
    with ex.page.expect_download() as info:
        ex.page.locator(".bp-save-scenario button, .bp-save-scenario a").first.click()
    download = info.value
    assert download.suggested_filename == "explore.toml"
    saved = tmp_path / "explore.toml"
    download.save_as(saved)
    assert load_scenario(saved).params.alpha_b[0] == pytest.approx(float(after[0]["alpha0"]))
    predicted, simulated = cli_run(saved, tmp_path / "out", cli_env)
    assert predicted == pytest.approx(float(status["predicted-radius"]), abs=1e-7)
    assert simulated == pytest.approx(float(status["settled-radius"]), abs=1e-7)
    assert ex.console == []


def test_the_copied_command_reproduces_the_page_in_bash(explorer_page, figure2_command):
    status = explorer_page.first[1]
    text, child = figure2_command
    assert "beaconpursuit run" in text
    out, err = child.communicate(timeout=300)
    assert child.returncode == 0, err
    found = THEOREM1.search(out)
    assert found, out
    assert float(found.group(1)) == pytest.approx(float(status["predicted-radius"]), abs=1e-7)
    assert float(found.group(2)) == pytest.approx(float(status["settled-radius"]), abs=1e-7)


def test_save_picture_downloads_the_run_drawn(explorer_page, tmp_path):
    from PIL import Image

    ex = explorer_page
    with ex.page.expect_download() as info:
        ex.page.locator(".bp-save-picture button, .bp-save-picture a").first.click()
    download = info.value
    assert download.suggested_filename == "explore.png"
    saved = tmp_path / "explore.png"
    download.save_as(saved)
    with Image.open(saved) as picture:
        assert picture.format == "PNG" and min(picture.size) > 200
    assert ex.console == []


def test_a_click_on_the_map_moves_the_parameters_there(explorer_page):
    ex = explorer_page
    before = ex.snapshot()
    ex.page.locator(".bp-map").first.scroll_into_view_if_needed()
    shown = ex.page.evaluate(FIGURE_JS, "bp-map")
    assert shown is not None, "no Bokeh figure under .bp-map"
    (x0, x1), (y0, y1) = shown["x"], shown["y"]
    at = (axis_value(before[0], before[0][f"map-{k}"]) for k in "xy")
    assert shown["points"] == [pytest.approx(list(at))]  # the marker at the parameters
    fx, fy = 0.56, 0.68  # a point of the plot area (fractions from its left, top): stable there
    ex.page.mouse.click(shown["left"] + fx * shown["width"], shown["top"] + fy * shown["height"])
    after = ex.settled(before)
    want = (x0 + fx * (x1 - x0), y1 - fy * (y1 - y0))
    got = [axis_value(after[0], after[0][f"map-{k}"]) for k in "xy"]
    pixel = ((x1 - x0) / shown["width"], (y1 - y0) / shown["height"])
    assert abs(got[0] - want[0]) < 1.5 * pixel[0] and abs(got[1] - want[1]) < 1.5 * pixel[1]
    moved = ex.page.evaluate(FIGURE_JS, "bp-map")
    assert moved["points"] == [pytest.approx(got)]  # the marker went along
    check_against_theory(ex, after)


def test_a_bad_alpha_list_shows_the_cli_error(explorer_page, tmp_path, cli_env):
    ex = explorer_page
    before = ex.snapshot()
    words = ["pi/6"] * 3 + ["pi/7"] * 3 + ["pi/8"]  # 7 values for n = 10
    ex.page.locator(".bp-alpha-mode button", has_text="per agent").first.click()
    field = ex.page.locator(".bp-alpha-list input").first
    good = field.input_value()
    field.fill(", ".join(words))
    field.press("Enter")
    deadline = time.monotonic() + UPDATE_S
    while not ex.error() and time.monotonic() < deadline:
        ex.page.wait_for_timeout(100)
    shown = ex.error()
    # the CLI on a scenario with the same list
    text = FIGURE2.read_text(encoding="utf-8")
    text = re.sub(r"alpha = \[[^\]]*\]", "alpha = " + json.dumps(words), text, count=1)
    bad = tmp_path / "bad.toml"
    bad.write_text(text, encoding="utf-8")
    done = subprocess.run([sys.executable, "-m", "beaconpursuit", "validate", str(bad)],
                          capture_output=True, text=True, env=cli_env, check=False)  # fmt: skip
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert "\n" not in shown and shown.removeprefix("error: ") == lines[0].removeprefix("error: ")
    assert ex.snapshot() == before  # the last good run stays on show, no NaN
    assert not any(math.isnan(float(v)) for v in ex.status().values() if _is_number(v))
    # the good value again clears the error
    field.fill(good)
    field.press("Enter")
    deadline = time.monotonic() + UPDATE_S
    while ex.error() and time.monotonic() < deadline:
        ex.page.wait_for_timeout(100)
    assert ex.error() == ""
    assert ex.snapshot() == before
    assert ex.console == []


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
