"""The numbers that docs/*.md print as results, each re-derived here (grouped by doc).

For docs/cli.md every example output is checked by running the same command in a scratch
folder and comparing the numbers of each printed line with the line the command prints now
(lines matched by their text with the numbers taken out). Values at round-off level (below
1e-8 in magnitude, e.g. a spread of 6.5e-10) only have to be round-off level in both.
The tables in tests/doc_claims/ point at these tests.
"""

from __future__ import annotations

import inspect
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from beaconpursuit.cli import EXIT_BAD_INPUT, EXIT_OK, cli

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
NUM = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")
ROUNDOFF = 1e-8


def doc_output(doc: str, command: str) -> list[str]:
    """The lines a doc shows after ``$ <command>``, up to the next prompt or the fence."""
    lines = (DOCS / doc).read_text(encoding="utf-8").splitlines()
    start = [i for i, line in enumerate(lines) if line.split("  #")[0].strip() == f"$ {command}"]
    assert len(start) >= 1, f"docs/{doc} shows no `$ {command}`"
    out = []
    for line in lines[start[0] + 1 :]:
        if line.startswith("$ ") or line.startswith("```"):
            break
        out.append(line)
    assert out, f"docs/{doc} shows no output for `$ {command}`"
    return out


def _skeleton(line: str) -> str:
    return " ".join(NUM.sub("#", line).replace("│", " ").split())


def _same(doc_tok: str, got_tok: str) -> bool:
    if doc_tok == got_tok:
        return True
    a, b = float(doc_tok), float(got_tok)
    return abs(a) < ROUNDOFF and abs(b) < ROUNDOFF


def assert_doc_lines(doc_lines: list[str], output: str) -> int:
    """Every doc line with numbers has an output line of the same text and the same numbers."""
    got = output.splitlines()
    by_skeleton: dict[str, list[list[str]]] = {}
    for line in got:
        by_skeleton.setdefault(_skeleton(line), []).append(NUM.findall(line))
    checked, problems = 0, []
    for line in doc_lines:
        want = NUM.findall(line)
        if not want or "..." in line:
            continue
        candidates = by_skeleton.get(_skeleton(line), [])
        if not any(len(c) == len(want) and all(map(_same, want, c)) for c in candidates):
            near = candidates[:3] or ["(no line of that text)"]
            problems.append(f"doc: {line.strip()}\n  now: {near}")
        checked += 1
    assert not problems, "the doc's example output differs:\n" + "\n".join(problems)
    return checked


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    os.symlink(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def invoke(args: list[str], code: int = EXIT_OK) -> str:
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == code, (result.output, result.exception)
    return result.output


def check_cli_block(command: str, code: int = EXIT_OK, min_lines: int = 1) -> str:
    out = invoke(command.split()[1:], code)
    assert assert_doc_lines(doc_output("cli.md", command), out) >= min_lines
    return out


# ---------------------------------------------------------------- docs/cli.md


def test_cli_stability_table(scratch):
    check_cli_block("beaconpursuit stability examples/circling.toml", min_lines=3)


def test_cli_stability_map(scratch):
    check_cli_block(
        "beaconpursuit stability-map --x alpha=-pi:pi:400 --y alpha0=-pi:pi:400 --n 10 --m 1 "
        "--lam 0.5 --out map.png --nc map.nc",
        min_lines=4,
    )


def test_cli_stability_path(scratch):
    # the file the doc describes under the example
    (scratch / "ring10.toml").write_text(
        'name = "homog"\n[params]\nn = 10\nlam = 0.5\nmu = 1.0\nalpha = "pi/6"\n'
        'alpha0 = "pi/4"\n[initial]\nkind = "ring"\nradius = 1.0\n[time]\nt_end = 1.0\n'
    )
    check_cli_block(
        "beaconpursuit stability-path ring10.toml --vary alpha=-pi:pi:300 --m 3", min_lines=5
    )


def test_cli_design_and_run(scratch):
    check_cli_block("beaconpursuit design --n 8 --radius 1.5 --out orbit.toml", min_lines=3)
    out = invoke(["run", "orbit.toml"])
    lines = doc_output("cli.md", "beaconpursuit run orbit.toml | tail -2")
    assert assert_doc_lines(lines, "\n".join(out.splitlines()[-4:])) == 2
    check_cli_block(
        "beaconpursuit design --n 8 --radius 1.5 --max-turn-rate 0.5 --out x.toml",
        code=EXIT_BAD_INPUT,
    )


def test_cli_export_robotarium(scratch):
    check_cli_block("beaconpursuit export robotarium examples/robotarium.toml --out upload")
    check_cli_block(
        "beaconpursuit export robotarium examples/spiral.toml --out upload", code=EXIT_BAD_INPUT
    )


def test_cli_figure_pure_shape(scratch):
    check_cli_block("beaconpursuit figure pure-shape-trajectories --out fig4.svg", min_lines=10)


def test_cli_run_json_summary(scratch):
    """The JSON summary block: the doc rounds the radii to 3 decimals."""
    text = (DOCS / "cli.md").read_text(encoding="utf-8")
    block = text.split("The JSON summary:\n\n```json\n", 1)[1].split("```", 1)[0]
    doc = json.loads(block.replace(', "..."', ""))
    got = json.loads(invoke(["run", "examples/circling.toml", "--json"]))
    for key in ("t_final", "t_span", "n", "seed", "frames", "status", "message"):
        assert got[key] == doc[key], key
    for key in ("beacon_distance", "rho", "orbit_radius"):
        assert round(got["agents"][0][key], 3) == doc["agents"][0][key], key
    for key in ("min", "max"):
        assert round(got["beacon_distance"][key], 3) == doc["beacon_distance"][key]
    assert (
        got["beacon_distance"]["spread"] < ROUNDOFF and doc["beacon_distance"]["spread"] < ROUNDOFF
    )


def test_cli_error_examples_match_the_code(scratch):
    lam = doc_output("cli.md", "beaconpursuit run bad.toml")[0]
    src = (ROOT / "examples" / "circling.toml").read_text()
    (scratch / "bad.toml").write_text(re.sub(r"(?m)^lam = .*$", "lam = 1.2", src))
    result = CliRunner().invoke(cli, ["run", "bad.toml"])
    assert result.exit_code == EXIT_BAD_INPUT
    assert lam.strip() in result.output


def test_cli_animate_orbit_radius_is_theorem_1s():
    """The orbit `animate` draws for examples/circling.toml: the m = 2 equilibrium the run reaches
    (tests/theory/test_circling.py), whose radius Theorem 1 gives in closed form."""
    line = doc_output(
        "cli.md",
        "beaconpursuit animate out/circling/circling.nc --out circling.gif --fps 20 --trail 20 "
        "--max-frames 200",
    )[-1]
    alpha = np.pi * np.array([1 / 6] * 3 + [1 / 7] * 3 + [1 / 8] * 4)
    a_star = (2 * np.pi - alpha.sum()) / 10
    rho_b = 0.5 / (0.5 * np.cos(np.pi / 4) + 0.5 * np.sin(a_star))
    assert line.endswith(f"rho_b = {rho_b:.9g}")


@pytest.mark.slow
def test_cli_robustness_noise_table(scratch):
    check_cli_block("beaconpursuit robustness examples/robotarium.toml", min_lines=8)


@pytest.mark.slow
def test_cli_robustness_delay_tail(scratch):
    out = invoke(
        ["robustness", "examples/robotarium.toml", "--delay", "0,1,2,4", "--duration", "120"]
    )
    lines = doc_output(
        "cli.md",
        "beaconpursuit robustness examples/robotarium.toml --delay 0,1,2,4 --duration 120"
        " | tail -3",
    )
    assert assert_doc_lines(lines, out) == 2


@pytest.mark.slow
def test_cli_sweep_table(scratch):
    check_cli_block(
        "beaconpursuit sweep examples/sweep.toml --out fig2.zarr --nc fig2.nc", min_lines=8
    )


@pytest.mark.slow
def test_cli_basins_table(scratch):
    check_cli_block("beaconpursuit basins examples/circling.toml --replicates 200", min_lines=7)


def test_cli_memory_error_size():
    """8 bytes x 3 coordinates x 3 agents a frame, and 16 for its time and step."""
    line = doc_output("cli.md", "beaconpursuit run long.toml")[0]
    frames = 1e11
    need = frames * (8 * 3 * 3 + 16)
    assert f"need {need / 1e12:.2g} TB ({frames:.4g} frames of 3 agents)" in line


# ---------------------------------------------------------------- docs/scenario.md

MINIMAL = """
[params]
n = 3
lam = 0.5
mu = 1.0
alpha = 0.5
alpha0 = 0.7
[initial]
kind = "ring"
radius = 1.0
[time]
t_end = 1.0
[robustness]
[robustness.limits]
"""


def doc_default(doc: str, marker: str, key: str):
    """The default cell of ``key``'s row in the first table after the line starting with
    ``marker``, read as a TOML value."""
    import tomllib

    lines = (DOCS / doc).read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(marker))
    for line in lines[start:]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if f"`{key}`" in cells:
            cell = cells[cells.index(f"`{key}`") + 2]
            return tomllib.loads(f"v = {cell.strip('`')}")["v"]
    raise AssertionError(f"docs/{doc}: no row `{key}` after {marker!r}")


def test_scenario_defaults_are_the_codes():
    from beaconpursuit.files.scenario import INTEGRATOR_DEFAULTS, parse_scenario
    from beaconpursuit.simulation.initial import random_state, ring_state

    for key in ("dt", "save_every", "rtol", "atol", "collision_distance"):
        assert doc_default("scenario.md", "## `[integrator]`", key) == INTEGRATOR_DEFAULTS[key]
    for func, keys in (
        (random_state, ("radius", "min_separation", "max_tries")),
        (ring_state, ("phase", "heading_offset", "jitter", "direction")),
    ):
        kind = f'`"{func.__name__.split("_")[0]}"`'
        sig = inspect.signature(func).parameters
        lines = (DOCS / "scenario.md").read_text(encoding="utf-8")
        section = lines[lines.index(f"| {kind} |") :]
        for key in keys:
            row = next(r for r in section.splitlines() if f"| `{key}` |" in r)
            cell = row.strip().strip("|").split("|")[3].strip().strip("`")
            assert float(cell) == sig[key].default, (func.__name__, key)
    s = parse_scenario(MINIMAL)
    assert s.t_span[0] == doc_default("scenario.md", "## `[time]`", "t0")
    assert list(s.params.speed) == [doc_default("scenario.md", "## `[params]`", "speed")] * 3
    assert list(s.params.beacon) == doc_default("scenario.md", "## `[params]`", "beacon")
    rob = s.robustness
    for key in ("noise", "delay", "speed_spread", "los_filter", "tolerance"):
        assert rob[key] == doc_default("scenario.md", "## `[robustness]`", key), key
    for key in ("velocity", "jump"):
        got = list(rob["beacon"][key])
        assert got == doc_default("scenario.md", "`[robustness.beacon]`", key), key


def test_scenario_angle_grammar_is_the_parsers():
    """The implied products the Conventions list, and the forms it refuses, as eval_angle
    reads them: the strings are taken from the doc's own sentence."""
    from beaconpursuit.files.toml import eval_angle

    text = " ".join((DOCS / "scenario.md").read_text(encoding="utf-8").split())
    text = text[text.index("A product with `pi`") :]
    said = re.search(r", so (.*?) are (.*?)\. Nothing else is implied: (.*?) are errors", text)
    assert said, "docs/scenario.md no longer states the implied products"
    implied, meant, refused = (re.findall(r'`"([^"`]+)"`', part) for part in said.groups())
    assert len(implied) == len(meant) >= 3 and len(refused) >= 3
    for short, long in zip(implied, meant, strict=True):
        assert "*" not in short and eval_angle(short) == eval_angle(long), short
    for bad in refused:
        with pytest.raises(ValueError, match=r"not an arithmetic|only numbers"):
            eval_angle(bad)


def test_scenario_robotarium_preset_is_the_codes():
    from beaconpursuit.robots.robotarium import ROBOTARIUM

    row = next(
        line
        for line in (DOCS / "scenario.md").read_text(encoding="utf-8").splitlines()
        if line.startswith("| `preset` |")
    )
    want = (
        ROBOTARIUM.max_speed,
        ROBOTARIUM.max_wheel_speed,
        ROBOTARIUM.wheel_radius,
        ROBOTARIUM.axle_length,
    )
    assert f"{want[0]:g} m/s, wheels {want[1]:g} rad/s, r = {want[2]:g} m, L = {want[3]:g} m" in row


# ---------------------------------------------------------------- docs/equilibria.md


def test_equilibria_figure_2_radii_are_theorem_1s():
    """Theorem 1 on the leftmost branch of the Figure 2 law (lam = 1/2, mu = 1, alpha_0 = pi/4):
    alpha* = (m pi - sum alpha_i) / n and rho_b = 1 / (cos alpha_0 + sin alpha*)."""
    alpha = np.pi * np.array([1 / 6] * 3 + [1 / 7] * 3 + [1 / 8] * 4)
    ms = (1, 2, 3, 4, 6, 7, 8, 9)
    radii = {m: 1 / (np.cos(np.pi / 4) + np.sin((m * np.pi - alpha.sum()) / 10)) for m in ms}
    assert all(r > 0 for r in radii.values())
    text = (DOCS / "equilibria.md").read_text(encoding="utf-8")
    largest, smallest = max(radii, key=radii.get), min(radii, key=radii.get)
    assert (largest, smallest) == (1, 6)
    assert f"from {radii[1]:.4f} (`m = 1`) down to {radii[6]:.4f} (`m = 6`)" in text.replace(
        "\n", " "
    )


def test_equilibria_defaults_are_the_codes():
    from beaconpursuit.theory import equilibria as equilibria
    from beaconpursuit.theory import stability as stability

    text = " ".join((DOCS / "equilibria.md").read_text(encoding="utf-8").split())

    def quoted(pattern: str) -> float:
        return float(re.search(pattern, text).group(1))

    tol = inspect.signature(equilibria.identify_equilibrium).parameters["tol"].default
    assert quoted(r"identify_equilibrium\(state, params, \*, tol=([\d.e-]+)\)") == tol
    atol = inspect.signature(equilibria.find_equilibria).parameters["atol"].default
    assert quoted(r"takes `atol` \(default `([\d.e-]+)`\)") == atol
    assert quoted(r"`DEFAULT_MIN_DISTANCE = ([\d.e-]+)`") == equilibria.DEFAULT_MIN_DISTANCE
    assert quoted(r"SMALLEST_RADIUS = ([\d.e-]+)`") == stability.SMALLEST_RADIUS
