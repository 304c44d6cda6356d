"""Responsiveness of the explorer (``beaconpursuit explore``) against issue 23's budget.

The budget: a parameter change redraws the map and restarts the motion within 200 ms for
n <= 20. Every figure is printed as a ratio to it (1.00 = the whole budget), beside the time.

1. Server side, in this process, for n = 10 (Figure 2: ``Setting()``) and n = 20 (Figure 2's
   pattern of alpha_i for twenty agents, ``with_n(Setting(), 20)``): one change of alpha0 (a
   new value each call, so nothing is reused), split into the session's parts in the order the
   page runs them: ``motion_of`` (the run from the seed; the page asks for 600 frames),
   ``map_of`` (the stability map of the winding number the run settled on), then on the
   server's next tick ``theory_of`` (the equilibrium table), ``portrait_of`` and
   ``command_text``; and the page's own update, ``Explorer`` built without playback and its
   alpha0 input set (the callback and every redraw into the Bokeh models, without a browser).
   Fastest and median of ``--repeat`` warm calls.
2. The browser round trip: ``beaconpursuit explore`` serving the same settings, the page
   opened in headless Chromium (Playwright), a key pressed on the alpha0 slider, and the time
   until ``bp-params`` (the new setting), ``bp-status`` (the new run, drawn with the map) and
   ``bp-equilibria`` (the table, the tick after) show it, polled each animation frame (about
   16 ms resolution). Fastest and median of ``--repeat`` presses, alternately right and left.

Run from a source checkout: ``python benchmarks/bench_explore.py [--repeat 7] [--no-browser]``
(about a minute; it needs the ``explore`` extra, and Playwright with Chromium for part 2).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import queue
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT / "src") not in sys.path:  # a source checkout without an installed package
    sys.path.insert(0, str(ROOT / "src"))

from beaconpursuit.views.explore import session  # noqa: E402

BUDGET = 0.200
"""Seconds from a parameter change to the map redrawn and the motion restarted (issue 23)."""
FRAMES = 600
"""Frames of the run the page asks ``motion_of`` for (page.py)."""
STEP = 0.005
"""The change of alpha0 between calls (the slider's step)."""
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def settings() -> dict[int, session.Setting]:
    figure2 = session.Setting()
    return {10: figure2, 20: session.with_n(figure2, 20)}


def timed(fn: Callable[[int], object], repeat: int) -> tuple[float, float]:
    """(fastest, median) seconds of ``fn(k)`` for k = 1..repeat, after one call not timed."""
    fn(0)
    times = []
    for k in range(1, repeat + 1):
        t = time.perf_counter()
        fn(k)
        times.append(time.perf_counter() - t)
    return min(times), statistics.median(times)


LABEL = 38


def row(label: str, cells: list[tuple[float, float] | None]) -> str:
    """One line: per n, the fastest and median time (ms), then both over the budget."""
    out = f"  {label:<{LABEL}}"
    for cell in cells:
        if cell is None:
            out += f"   {'-':>13}   {'-':>11}"
        else:
            best, median = cell
            times = f"{best * 1e3:6.1f} {median * 1e3:6.1f}"
            out += f"   {times}   {best / BUDGET:5.2f} {median / BUDGET:5.2f}"
    return out


def header(title: str, ns: list[int]) -> None:
    print(title)
    print(f"  {'':<{LABEL}}" + "".join(f"   {f'n = {n}, ms':>13}   {'/ budget':>11}" for n in ns))
    print(f"  {'':<{LABEL}}" + f"   {'best median':>13}   {'best median':>11}" * len(ns))


# -- 1. server side ------------------------------------------------------------------------------


def server_parts(base: session.Setting, repeat: int) -> dict[str, tuple[float, float]]:
    def at(k: int) -> session.Setting:
        return dataclasses.replace(base, alpha0=base.alpha0 + STEP * (k % 2 * 2 - 1) * (k + 1))

    motions = {k: session.motion_of(at(k), frames=FRAMES) for k in range(repeat + 1)}
    full = sum(m.status == "success" for m in motions.values())
    parts = {
        "motion_of": lambda k: session.motion_of(at(k), frames=FRAMES),
        "map_of": lambda k: session.map_of(at(k), motion=motions[k]),
        "theory_of": lambda k: session.theory_of(at(k)),
        "portrait_of + command_text": lambda k: (
            session.portrait_of(at(k)),
            session.command_text(at(k)),
        ),
    }
    out = {name: timed(fn, repeat) for name, fn in parts.items()}
    settled = sum(m.settled_radius is not None for m in motions.values())
    early = len(motions) - full
    print(f"  n = {base.n}: of the {len(motions)} runs timed, {full} reached t_end "
          f"({settled} settled on a circle), {early} stopped early (a collision)")  # fmt: skip
    return out


def page_update(base: session.Setting, repeat: int) -> tuple[float, float] | None:
    try:
        from beaconpursuit.views.explore.page import Explorer
    except ImportError:
        return None
    page = Explorer(base, play=False)
    slider = page.inputs["alpha0"]

    def change(k: int) -> None:
        slider.value = base.alpha0 + STEP * (k % 2 * 2 - 1) * (k + 1)

    return timed(change, repeat)


# -- 2. the browser ------------------------------------------------------------------------------

# The outputs, found through the nested shadow roots Bokeh renders into: a selector is a list of
# steps, each looked for (through shadow roots) inside what the step before found.
DEEP_JS = """
const deep = (root, sel) => {
  const hit = root.querySelector(sel);
  if (hit) return hit;
  for (const el of root.querySelectorAll("*")) {
    if (el.shadowRoot) { const h = deep(el.shadowRoot, sel); if (h) return h; }
  }
  return null;
};
const find = (steps) => steps.reduce((el, s) => el && deep(el.shadowRoot ?? el, s), document);
const shown = (selectors) => selectors.map((s) => find(s)?.outerHTML ?? "");
"""
SHOWN_JS = "(selectors) => {" + DEEP_JS + "return shown(selectors); }"
# Each animation frame: note the time at which each output first differs from `before`.
CHANGED_JS = (
    "([before, selectors]) => {"
    + DEEP_JS
    + """
  const t = performance.now();
  shown(selectors).forEach((h, i) => {
    if (h !== before[i] && !(i in window.bpSeen)) window.bpSeen[i] = t;
  });
  return Object.keys(window.bpSeen).length === selectors.length;
}"""
)
SELECTORS = [
    [".bp-params", "[data-alpha0]"],
    [".bp-status", "[data-status]"],
    [".bp-equilibria", "table"],
]


def serve(scenario: Path | None) -> tuple[subprocess.Popen, str]:
    args = [sys.executable, "-m", "beaconpursuit", "explore", "--no-browser", "--port", "0"]
    if scenario is not None:
        args.insert(4, str(scenario))
    path = str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", "")
    env = {**os.environ, "PYTHONPATH": path}
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                            env=env)  # fmt: skip
    lines: queue.Queue = queue.Queue()

    def read() -> None:
        for line in proc.stdout:
            lines.put(line)
        lines.put("")

    threading.Thread(target=read, daemon=True).start()
    while True:
        line = lines.get(timeout=180)
        found = re.match(r"Explorer at (\S+)", line)
        if found:
            return proc, found.group(1)
        if not line:
            raise SystemExit("error: `beaconpursuit explore` stopped before it served")


def round_trips(url: str, repeat: int) -> list[tuple[float, float]] | None:
    from playwright.sync_api import sync_playwright

    browser = next((b for b in map(shutil.which, BROWSERS) if b), None)
    if browser is None:
        return None
    times: list[list[float]] = [[] for _ in SELECTORS]
    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=browser, args=["--no-sandbox"])
        page = chromium.new_page(viewport={"width": 1400, "height": 1000})
        page.goto(url)
        page.wait_for_selector(".bp-equilibria [data-rho-b]", state="attached", timeout=120_000)
        handle = page.locator(".bp-alpha0 .noUi-handle").first
        handle.focus()
        for k in range(repeat + 1):
            before = page.evaluate(SHOWN_JS, SELECTORS)
            start = page.evaluate("() => { window.bpSeen = {}; return performance.now(); }")
            handle.press("ArrowRight" if k % 2 == 0 else "ArrowLeft")
            page.wait_for_function(CHANGED_JS, arg=[before, SELECTORS], polling="raf",
                                   timeout=60_000)  # fmt: skip
            seen = page.evaluate("() => window.bpSeen")
            if k > 0:  # the first press is the warm-up
                for i in range(len(SELECTORS)):
                    times[i].append((seen[str(i)] - start) / 1e3)
        chromium.close()
    return [(min(t), statistics.median(t)) for t in times]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--no-browser", action="store_true", help="only the server-side part")
    args = parser.parse_args(argv)
    chosen = settings()
    ns = sorted(chosen)
    print(f"budget {BUDGET * 1e3:.0f} ms; {os.cpu_count()} CPUs; alpha0 changed by {STEP} a call; "
          f"load average {os.getloadavg()[0]:.2f} (other processes move every figure)")  # fmt: skip
    parts = {n: server_parts(chosen[n], args.repeat) for n in ns}
    header("server side, one change of alpha0", ns)
    for name in ("motion_of", "map_of", "theory_of", "portrait_of + command_text"):
        print(row(name, [parts[n][name] for n in ns]))
    first = [(parts[n]["motion_of"][0] + parts[n]["map_of"][0],
              parts[n]["motion_of"][1] + parts[n]["map_of"][1]) for n in ns]  # fmt: skip
    print(row("sum: motion and map (drawn at once)", first))
    print(row("page: the whole update, no browser", [page_update(chosen[n], args.repeat)
                                                      for n in ns]))  # fmt: skip

    if args.no_browser:
        return
    try:
        import playwright  # noqa: F401
    except ImportError:
        print("browser round trip: skipped (Playwright is not installed)")
        return
    header("browser round trip: a key on the alpha0 slider until the page shows", ns)
    results = {}
    with tempfile.TemporaryDirectory() as folder:
        for n in ns:
            scenario = None
            if n != 10:
                scenario = Path(folder) / f"n{n}.toml"
                scenario.write_text(session.scenario_toml(chosen[n]), encoding="utf-8")
            proc, url = serve(scenario)
            try:
                results[n] = round_trips(url, args.repeat)
            finally:
                proc.send_signal(signal.SIGINT)
                proc.wait(timeout=30)
    if any(r is None for r in results.values()):
        print("  skipped: no Chromium")
        return
    for i, what in enumerate(("bp-params (the setting)", "bp-status (the run and the map)",
                              "bp-equilibria (the table)")):  # fmt: skip
        print(row(what, [results[n][i] for n in ns]))
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
