"""The reproduction report: every file it lists exists, the numbers are the theory's, and the
HTML page opens in a headless browser without console errors."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from beaconpursuit.views.figures import FIGURES
from beaconpursuit.views.paper_labels import in_words
from beaconpursuit.views.report import (
    REPORT_FILES,
    errata_sections,
    read_errata,
    reproduce,
    scenario_report,
)
from optional import missing

ROOT = Path(__file__).resolve().parents[2]
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    messages: list[str] = []
    paths = reproduce(out, progress=messages.append)
    return out, paths, messages


def test_reproduce_writes_every_file_it_lists(reproduced):
    out, paths, messages = reproduced
    assert all(isinstance(p, Path) for p in paths)
    assert len(paths) == len(set(paths)) == len(FIGURES) + len(REPORT_FILES)
    for p in paths:
        assert p.is_file() and p.stat().st_size > 0, p
    on_disk = {p.resolve() for p in out.rglob("*") if p.is_file()}
    assert on_disk == {p.resolve() for p in paths}  # nothing written that is not listed
    assert [p.name for p in paths[: len(FIGURES)]] == [f"{n}.png" for n in FIGURES]
    assert [p.name for p in paths[len(FIGURES) :]] == list(REPORT_FILES)
    assert any(m.startswith("figure circling") for m in messages)


def test_markdown_links_the_figures_and_sets_theory_beside_simulation(reproduced):
    out, _, _ = reproduced
    md = (out / "report.md").read_text(encoding="utf-8")
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert sorted(links) == sorted(f"figures/{n}.png" for n in FIGURES)
    for link in links:
        assert (out / link).is_file()
    for heading in ("Theorem 1", "Theorem 2", "Theorems 3 and 4", "asymptote", "Errata found"):
        assert heading in md
    assert "4 of 4 claims agree" in md


def test_numbers_json_holds_the_theory(reproduced):
    from beaconpursuit.theory.equilibria import find_equilibria
    from beaconpursuit.theory.pure_shape import asymptote
    from beaconpursuit.views.figures import shipped_scenario

    out, _, _ = reproduced
    data = json.loads((out / "numbers.json").read_text(encoding="utf-8"))
    assert set(data["figures"]) == set(FIGURES)
    circling = data["figures"]["circling"]["numbers"]
    listed = {e.label: e for e in find_equilibria(shipped_scenario("circling").params)}
    assert circling["predicted_radius"] == listed[circling["equilibrium"]].rho_b
    portrait = data["figures"]["phase-portrait"]["numbers"]
    assert portrait["asymptote_kappa1"] == asymptote(shipped_scenario("spiral").params, 2).kappa1
    claims = {c["key"]: c for c in data["claims"]}
    assert set(claims) == {"theorem1-radius", "stability", "manifold", "asymptote"}
    assert all(c["agrees"] for c in claims.values())
    verdicts = [row[2] for row in claims["stability"]["rows"]]
    assert verdicts.count("stable") == 4 and verdicts.count("unstable") == 4


def test_the_report_lists_figure2_periodic_orbits(reproduced):
    from beaconpursuit.theory.orbits import PeriodicOrbit, floquet_multipliers, shooting_residual
    from beaconpursuit.views.figures import shipped_scenario
    from beaconpursuit.views.report import ORBIT_STARTS

    out, _, messages = reproduced
    assert "periodic orbits" in messages
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "## Periodic orbits" in md
    data = json.loads((out / "numbers.json").read_text(encoding="utf-8"))["periodic_orbits"]
    assert data["starts"] == ORBIT_STARTS
    orbits = data["orbits"]
    assert [o["name"] for o in orbits] == [f"P{i}" for i in range(1, len(orbits) + 1)]
    assert orbits, "Figure 2's first starts reach a periodic orbit"
    params = shipped_scenario("circling").params
    for o in orbits:
        # each listed orbit is one: its start returns after one period, rotated, and its
        # multipliers computed again from the listed numbers give the listed verdict
        res = shooting_residual(params, o["state0"], o["period"], o["precession"])
        assert np.max(np.abs(res)) < 1e-8
        orbit = PeriodicOrbit(
            np.asarray(o["state0"]), o["period"], o["precession"], o["index_shift"],
            o["residual"], np.zeros((params.n, 5)), 0, True,
        )  # fmt: skip
        fl = floquet_multipliers(params, orbit)
        assert fl.largest == pytest.approx(o["largest"], rel=1e-6)
        assert fl.stable == o["stable"]
        row = f"| {o['name']} | {o['period']:.6g} | {o['precession']:.6g} |"
        assert row in md


def test_html_is_self_contained(reproduced):
    out, _, _ = reproduced
    page = (out / "report.html").read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>")
    images = re.findall(r'<img src="([^"]+)"', page)
    assert len(images) == len(FIGURES)
    assert all(src.startswith("data:image/png;base64,") for src in images)
    assert "<link" not in page and 'src="http' not in page  # nothing fetched from elsewhere


def _browser() -> str | None:
    return next((b for b in map(shutil.which, BROWSERS) if b), None)


def test_html_opens_in_a_headless_browser_without_console_errors(reproduced):
    browser = _browser()
    if browser is None:
        missing("no headless browser (Debian: apt-get install -y chromium)")
    out, _, _ = reproduced
    page = (out / "report.html").resolve()
    run = subprocess.run(
        [
            browser, "--headless", "--no-sandbox", "--disable-gpu",
            "--disable-background-networking", "--enable-logging=stderr", "--v=0",
            "--dump-dom", page.as_uri(),
        ],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    console = [line for line in run.stderr.splitlines() if ":CONSOLE" in line]
    assert console == []  # no script error, no figure that failed to decode
    loaded = re.search(r'data-figures-loaded="(\d+)"', run.stdout)
    assert loaded is not None and int(loaded.group(1)) == len(FIGURES)


def test_the_errata_come_from_the_source_tree(reproduced):
    text, where = read_errata()
    assert text is not None and where.endswith("errata.md")
    sections = errata_sections(text)
    names = [s for s, _ in sections]
    assert names[:2] == ["Circling equilibria (Theorem 1)", "Local stability (Theorem 2)"]
    out, _, _ = reproduced
    md = (out / "report.md").read_text(encoding="utf-8")
    for section, items in sections:  # cited by the paper's numbers, not its labels
        assert f"### {in_words(section)}" in md
        for item in items:
            assert in_words(item) in md


def test_missing_errata_give_a_note(tmp_path):
    text, where = read_errata(tmp_path / "nothing.md")
    assert text is None and "could not be read" in where
    assert errata_sections("# t\n## A\n### x\n1. **y** z\n## B\n") == [("A", ["x", "y"]), ("B", [])]


@pytest.mark.parametrize("name", ["spiral", "circling"])
def test_scenario_report(tmp_path, name):
    paths = scenario_report(ROOT / "examples" / f"{name}.toml", tmp_path)
    assert [p.name for p in paths] == [f"{name}.png", f"{name}-report.md", f"{name}-report.html"]
    for p in paths:
        assert p.is_file() and p.stat().st_size > 0
    md = paths[1].read_text(encoding="utf-8")
    assert "Theorem 1" in md and "Pure-shape manifolds" in md
    if name == "spiral":
        assert "M_2" in md and "spiral-out" in md
    else:
        assert "ccw sigma=(+,+,+,+,+,+,+,+,+,+) m=2 (reached)" in md
        assert "A1-A4 do not hold" in md
    html = paths[2].read_text(encoding="utf-8")
    assert html.count("data:image/png;base64,") == 1
