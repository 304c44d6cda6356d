"""docs/check_nav.py, the screenshot check of the built docs, tells one row from two.

The check itself runs on the real build in .ci/run (after sphinx-build, which takes a minute
and needs the [docs] extra); here it runs on two small pages shaped like the theme's header,
one whose links fit on one row at 1280 px and one whose links wrap.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from optional import missing

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def check_nav():
    spec = importlib.util.spec_from_file_location("check_nav", ROOT / "docs" / "check_nav.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def item(text, top, height=60.0):
    return {"text": text, "top": top, "bottom": top + height, "height": height}


def test_one_row_passes_and_a_second_row_is_named(check_nav):
    links = [item("Model", 0), item("Scenarios", 0), item("More", 12, 36)]
    tools = [item("Search", 6, 48)]
    one = {"header": item("", 0), "links": links, "tools": tools, "wide_code": []}
    assert check_nav.problems(one) == []
    assert check_nav.rows(links + tools, 30) == 1
    wrapped = [*links, item("Local stability of the circling equilibria", 60)]
    two = {"header": item("", 0, 168), "links": wrapped, "tools": tools, "wide_code": []}
    found = check_nav.problems(two)
    assert any("Local stability" in line and "another row" in line for line in found)
    assert any("2 rows" in line for line in found)
    assert check_nav.rows(wrapped + tools, 30) == 2


PAGE = """<!DOCTYPE html>
<html><head><style>
  body {{ margin: 0; font: 16px sans-serif; }}
  header.bd-header {{ display: flex; align-items: center; width: 100%; }}
  .navbar-header-items {{ display: flex; flex-wrap: wrap; align-items: center; flex: 1; }}
  .bd-navbar-elements {{ display: flex; flex-wrap: wrap; list-style: none; margin: 0;
                         padding: 0; }}
  .nav-item {{ padding: 18px 8px; white-space: nowrap; }}
</style></head><body>
<header class="bd-header"><div class="navbar-header-items">
  <ul class="bd-navbar-elements">{links}</ul>
  <div class="navbar-header-items__end"><div class="navbar-item">Search</div></div>
</div></header>
<article><pre>{code}</pre></article>
</body></html>
"""


def page(titles, code="x = 1"):
    links = "".join(f'<li class="nav-item"><a href="#">{t}</a></li>' for t in titles)
    return PAGE.format(links=links, code=code)


def test_the_browser_check_passes_one_row_and_fails_two(check_nav, tmp_path):
    if check_nav.browser() is None:
        missing("no headless browser (Debian: apt-get install -y chromium)")
    (tmp_path / "one.html").write_text(page(["Model", "Scenarios", "Command line"]))
    (tmp_path / "two.html").write_text(page(["The model, the law and the shape variables"] * 6))
    (tmp_path / "index.html").write_text(page(["Model"], code="y = 2 " * 400))
    shots = tmp_path / "shots"

    def check(name):
        return check_nav.main([name, "--build", str(tmp_path), "--shots", str(shots)])

    assert check("one.html") == 0
    assert (shots / "one-1280.png").stat().st_size > 1000  # the screenshot
    assert check("two.html") == 1
    assert check("index.html") == 1  # a page of CODE_FITS with a code line wider than its box
    assert sorted(p.name for p in tmp_path.iterdir()) == ["index.html", "one.html", "shots",
                                                           "two.html"]  # copies removed
