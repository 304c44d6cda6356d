"""Check the built documentation as a reader's browser shows it, and save screenshots.

Opens pages of the HTML build in headless Chromium at a desktop width (1280 px) and checks

* the top navigation bar is one row: every link, the "More" menu, the search button and the
  colour-mode switch share one line (their vertical centres lie within half a link's height
  of each other), and the header is no taller than one such row plus its padding;
* on the pages of :data:`CODE_FITS`, no code block is wider than its box (a line a reader
  would have to scroll to, or would see cut off in print); elsewhere such blocks are listed as
  notes (docs/cli.md shows terminal output as the commands print it, tables included).

It prints one line per page and exits with status 1 if any page fails. Screenshots of each page
at that width go to ``docs/_build/screenshots/`` (``--shots`` elsewhere). Run it after the
build::

    sphinx-build -W --keep-going -q -b html docs docs/_build/html
    python docs/check_nav.py

The measurement runs in the page: the script copies each page beside itself with a small
script added that writes the boxes it measures into the DOM, which ``chromium --dump-dom``
prints; the copy is removed afterwards. It needs only Chromium and the standard library.
"""

from __future__ import annotations

import argparse
import html
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
BUILD = HERE / "_build" / "html"
SHOTS = HERE / "_build" / "screenshots"
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
#: Pages checked by default: the home page, a user-guide page, the API and gallery indexes.
PAGES = ("index.html", "scenario.html", "cli.html", "api/index.html", "gallery/index.html")
#: Pages whose code blocks must fit their box.
CODE_FITS = ("index.html", "scenario.html")
WIDTH, HEIGHT = 1280, 900

# Runs in the page after it has laid out (fonts included): the boxes of the header's items and
# of every code block, as JSON in an attribute of <body>.
_MEASURE = """
<script>
window.addEventListener("load", async () => {
  if (document.fonts) { await document.fonts.ready; }
  const shown = (el) => {
    const r = el.getBoundingClientRect();
    const s = getComputedStyle(el);
    return r.width > 0 && r.height > 0 && s.visibility !== "hidden" && s.display !== "none";
  };
  const box = (el) => {
    const r = el.getBoundingClientRect();
    return {text: (el.innerText || el.getAttribute("aria-label") || "").trim().slice(0, 60),
            top: r.top, bottom: r.bottom, left: r.left, right: r.right, height: r.height};
  };
  const header = document.querySelector("header.bd-header");
  const inHeader = (sel) => header ? [...header.querySelectorAll(sel)].filter(shown) : [];
  const links = inHeader(".navbar-header-items .bd-navbar-elements > .nav-item");
  const tools = inHeader(".navbar-header-items__end .navbar-item");
  const pres = [...document.querySelectorAll("article pre")].filter(shown);
  const result = {
    width: window.innerWidth,
    header: header ? box(header) : null,
    links: links.map(box),
    tools: tools.map(box),
    wide_code: pres.filter((p) => p.scrollWidth > p.clientWidth + 1).map((p) => ({
      first_line: p.innerText.split("\\n")[0].slice(0, 80),
      overflow: p.scrollWidth - p.clientWidth})),
  };
  document.body.setAttribute("data-navcheck", JSON.stringify(result));
});
</script>
"""


def browser() -> str | None:
    """The first Chromium-like browser on PATH."""
    return next((b for b in map(shutil.which, BROWSERS) if b), None)


def _chromium(exe: str, *args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
             "--disable-background-networking", f"--window-size={WIDTH},{HEIGHT}"]  # fmt: skip
    return subprocess.run(
        [exe, *flags, *args], capture_output=True, text=True, timeout=timeout, check=False
    )


def measure(exe: str, page: Path) -> dict:
    """The boxes the page's script reports, from a copy of ``page`` beside it."""
    text = page.read_text(encoding="utf-8")
    at = text.rfind("</body>")
    if at < 0:
        raise ValueError(f"{page}: no </body>")
    with tempfile.NamedTemporaryFile(
        "w", suffix=".html", prefix=".navcheck-", dir=page.parent, delete=False, encoding="utf-8"
    ) as fh:
        fh.write(text[:at] + _MEASURE + text[at:])
        copy = Path(fh.name)
    try:
        run = _chromium(exe, "--virtual-time-budget=10000", "--dump-dom", copy.as_uri())
    finally:
        copy.unlink()
    found = re.search(r'data-navcheck="([^"]*)"', run.stdout)
    if run.returncode != 0 or found is None:
        raise RuntimeError(f"{page}: the browser measured nothing ({run.stderr.strip()[-300:]})")
    return json.loads(html.unescape(found.group(1)))


def wide_code(boxes: dict) -> list[str]:
    """The code blocks of a page's measured boxes that are wider than their box."""
    return [
        f"code wider than its box by {code['overflow']} px: {code['first_line']!r}"
        for code in boxes["wide_code"]
    ]


def rows(items: list[dict], tol: float) -> int:
    """How many rows the boxes make: vertical centres more than ``tol`` apart start a new one."""
    centres = sorted(0.5 * (b["top"] + b["bottom"]) for b in items)
    return sum(1 for a, b in zip([-1e9, *centres], centres, strict=False) if b - a > tol)


def problems(boxes: dict) -> list[str]:
    """What is wrong with a page's navigation bar, from its measured boxes (empty: nothing)."""
    out: list[str] = []
    links, tools = boxes["links"], boxes["tools"]
    if not links:
        return ["no navigation links found in the header"]
    row = links + tools
    tallest = max(b["height"] for b in row)
    centres = [0.5 * (b["top"] + b["bottom"]) for b in row]
    middle = sorted(centres)[len(centres) // 2]
    for b, c in zip(row, centres, strict=True):
        if abs(c - middle) > 0.5 * min(b["height"] for b in links):
            out.append(f"{b['text'] or 'an item'!r} sits on another row ({c - middle:+.0f} px)")
    header = boxes["header"]
    if header is not None and header["height"] > 2 * tallest:
        out.append(f"header {header['height']:.0f} px tall for {tallest:.0f} px items: 2 rows")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pages", nargs="*", default=PAGES, help="pages under the build folder")
    parser.add_argument("--build", type=Path, default=BUILD, help="the HTML build folder")
    parser.add_argument("--shots", type=Path, default=SHOTS, help="where screenshots go")
    args = parser.parse_args(argv)
    exe = browser()
    if exe is None:
        print("error: no Chromium on PATH (Debian: apt-get install -y chromium)", file=sys.stderr)
        return 2
    args.shots.mkdir(parents=True, exist_ok=True)
    failed = 0
    for name in args.pages:
        page = args.build / name
        if not page.is_file():
            print(f"error: {page} does not exist: build the docs first", file=sys.stderr)
            return 2
        boxes = measure(exe, page)
        found, wide = problems(boxes), wide_code(boxes)
        if name in CODE_FITS:
            found, wide = found + wide, []
        shot = args.shots / (name.replace("/", "-").removesuffix(".html") + f"-{WIDTH}.png")
        _chromium(exe, f"--screenshot={shot}", page.as_uri())
        status = "ok" if not found else "FAIL"
        row = boxes["links"] + boxes["tools"]
        count = rows(row, 0.5 * min((b["height"] for b in boxes["links"]), default=0.0))
        print(f"{status:4}  {name} at {WIDTH} px: {len(row)} header items in {count} row(s), "
              f"screenshot {shot}")  # fmt: skip
        for line in found:
            print(f"      {line}")
        for line in wide:
            print(f"      note: {line}")
        failed += bool(found)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
