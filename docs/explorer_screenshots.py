"""Rebuild the explorer's pictures in the docs (docs/_static/explore*.png); run by hand.

Starts ``beaconpursuit explore --no-browser --port 0`` (or uses the one at ``--url``), opens the
page in headless Chromium through Playwright at 1400 x 1000 px, and saves

* ``explore.png``: the top of the page (one window, 1400 x 1000 px) at its start, Figure 2,
  once the run has played a while;
* ``explore-error.png``: the top of the page after a per-agent alpha list of seven values for
  ten agents, with the command line's one-line error;
* ``explore-portrait.png``: the phase portrait (``bp-portrait``) for the preset "Figure 4":
  three agents spiralling out on M_2, their run drawn on the reduced flow.

Run from a source checkout, with the ``explore`` extra and Playwright installed::

    python docs/explorer_screenshots.py [--out docs/_static] [--url http://127.0.0.1:PORT]

Not run by CI: the pictures change with the browser's fonts. The PNG files are written through
Pillow with ``optimize=True`` to keep the docs small.
"""

from __future__ import annotations

import argparse
import io
import os
import queue
import re
import shutil
import signal
import subprocess
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
WIDTH, HEIGHT = 1400, 1000
PLAYED_MS = 6000
"""How long the run plays before the first picture (the agents near their circle)."""


@contextmanager
def served(url: str | None) -> Iterator[str]:
    """The explorer's address: ``url``, or a ``beaconpursuit explore`` started for the block."""
    if url is not None:
        yield url
        return
    path = str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", "")
    proc = subprocess.Popen(
        [sys.executable, "-m", "beaconpursuit", "explore", "--no-browser", "--port", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
        env={**os.environ, "PYTHONPATH": path},
    )  # fmt: skip
    lines: queue.Queue = queue.Queue()

    def read() -> None:
        for line in proc.stdout:
            lines.put(line)
        lines.put("")

    threading.Thread(target=read, daemon=True).start()
    try:
        while True:
            line = lines.get(timeout=180)
            found = re.match(r"Explorer at (\S+)", line)
            if found:
                break
            if not line:
                raise SystemExit("error: `beaconpursuit explore` stopped before it served")
        yield found.group(1)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)


def save(png: bytes, path: Path) -> None:
    from PIL import Image

    Image.open(io.BytesIO(png)).save(path, optimize=True)
    print(f"wrote {path} ({path.stat().st_size // 1024} kB)")


def wait_for_status(page, before: str | None = None) -> str:
    """The status line's HTML once it is there (and differs from ``before``)."""
    status = page.locator(".bp-status [data-status]").first
    for _ in range(600):
        html = status.evaluate("el => el.outerHTML")
        if html != before:
            return html
        page.wait_for_timeout(100)
    raise SystemExit("error: the page did not update within a minute")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=HERE / "_static")
    parser.add_argument("--url", help="an explorer already serving (else one is started)")
    args = parser.parse_args(argv)
    from playwright.sync_api import sync_playwright

    browser = next((b for b in map(shutil.which, BROWSERS) if b), None)
    if browser is None:
        raise SystemExit("error: no Chromium found (Debian: apt-get install -y chromium)")
    args.out.mkdir(parents=True, exist_ok=True)
    with served(args.url) as url, sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=browser, args=["--no-sandbox"])
        page = chromium.new_page(viewport={"width": WIDTH, "height": HEIGHT})
        page.goto(url)
        page.wait_for_selector(".bp-equilibria [data-rho-b]", state="attached", timeout=120_000)
        status = wait_for_status(page)
        page.wait_for_timeout(PLAYED_MS)
        save(page.screenshot(), args.out / "explore.png")

        field = page.locator(".bp-alpha-list input").first
        good = field.input_value()
        field.fill("pi/6 x3, pi/7 x3, pi/8")
        field.press("Enter")
        page.locator(".bp-error .bp-error-line").first.wait_for(timeout=60_000)
        page.wait_for_timeout(500)
        save(page.screenshot(clip={"x": 0, "y": 0, "width": WIDTH, "height": 480}),
             args.out / "explore-error.png")  # fmt: skip
        field.fill(good)
        field.press("Enter")

        page.locator(".bp-preset select").first.select_option("Figure 4")
        wait_for_status(page, status)
        page.wait_for_timeout(1000)
        save(page.locator(".bp-portrait").first.screenshot(), args.out / "explore-portrait.png")
        chromium.close()


if __name__ == "__main__":
    main()
