"""What reaches the screen speaks English: no LaTeX label of the paper, options as typed.

The paper's labels (``THM:MAIN_Stability``, ``prop:existenceProp``, ``positive_2``) are
reference for developers and stay in docstrings; help pages, error lines, printed results,
figure texts and reports say "Theorem 2", "equation (22)" or plain words. The label list is
``tests/data/paper_labels.txt`` (every ``\\label{...}`` of the paper's source, in order); with
``BEACONPURSUIT_PAPER`` pointing at the source, it is checked against it.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import click
import matplotlib.text
import pytest
from click.testing import CliRunner

from beaconpursuit.cli import cli

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
LABEL_FILE = Path(__file__).parent / "data" / "paper_labels.txt"
PREFIXES = ("THM", "prop", "fig", "eqn", "sec", "lem", "cor", "def", "remark")


def paper_labels() -> list[str]:
    """The paper's labels: from its source when ``BEACONPURSUIT_PAPER`` names it, else the list."""
    source = os.environ.get("BEACONPURSUIT_PAPER")
    if source:
        return re.findall(r"\\label\{([^}]*)\}", Path(source).read_text(encoding="utf-8"))
    lines = LABEL_FILE.read_text(encoding="utf-8").splitlines()
    return [line for line in lines if line and not line.startswith("#")]


LABELS = paper_labels()
RAW = re.compile(
    r"(?<![\w:])(?:(?:"
    + "|".join(PREFIXES)
    + r"):\w+|"
    + "|".join(re.escape(label) for label in sorted(LABELS, key=len, reverse=True))
    + r")(?!\w)"
)


def raw_labels(text: str) -> list[str]:
    """The paper labels that ``text`` shows."""
    return RAW.findall(text)


def test_the_label_list_is_the_papers():
    assert len(LABELS) == len(set(LABELS)) > 90
    assert {"THM:MAIN_Stability", "prop:existenceProp", "positive_2", "CoNd__2"} <= set(LABELS)
    if os.environ.get("BEACONPURSUIT_PAPER"):
        listed = [x for x in LABEL_FILE.read_text().splitlines() if x and not x.startswith("#")]
        assert listed == LABELS


def test_every_label_has_the_name_the_paper_prints():
    from beaconpursuit.views.paper_labels import PAPER_NAMES, in_words

    assert list(PAPER_NAMES) == LABELS
    named = {
        "prop:existenceProp": "Theorem 1", "THM:MAIN_Stability": "Theorem 2",
        "prop:invariantManifold": "Theorem 3", "prop:invariantRegionReducedDynamics": "Theorem 4",
        "Lemma_A_hat_SPECTRUM": "Proposition 1", "remark:leftbranch": "Remark 3",
        "Scalar_Shapes": "Figure 1", "fig:circling": "Figure 2", "fig:tree_1": "Figure 3",
        "fig:pureShapeTrajectories": "Figure 4", "fig:phasePortrait": "Figure 5",
        "sec:Local_Stability": "Section 5", "Explicit_MODEL": "equation (1)",
        "positive_2": "equation (22)", "Proposition_4": "equation (24)",
        "Solution_abnormal": "equation (28b)", "CoNd__2": "equation (31)",
        "eqn:invarianceCondition": "equation (83)", "eqn:gammaAlphaDefns": "equation (87)",
    }  # fmt: skip
    assert {k: PAPER_NAMES[k] for k in named} == named
    assert raw_labels(in_words(" ".join(f"`{x}`" for x in LABELS))) == []


@pytest.mark.parametrize(
    ("text", "found"),
    [
        ("Theorem THM:MAIN_Stability fails", ["THM:MAIN_Stability"]),
        ("see fig:circling: ten agents", ["fig:circling"]),
        ("positive_2: s sin(alpha*) = 0", ["positive_2"]),
        ("(Proposition_4 (ccw) / CoNd__2 (cw))", ["Proposition_4", "CoNd__2"]),
        ("Theorem 2, equation (22), Figure 4, rho_1 = 2, positive_20", []),
    ],
)
def test_the_grep_finds_labels_and_only_labels(text, found):
    assert raw_labels(text) == found


def _commands(cmd: click.Command, path: tuple[str, ...] = ()):
    yield path, cmd
    if isinstance(cmd, click.Group):
        for name, sub in cmd.commands.items():
            yield from _commands(sub, (*path, name))


COMMAND_PATHS = [path for path, _ in _commands(cli)]


def _invoke(args: list[str]) -> tuple[int, str]:
    result = CliRunner().invoke(cli, args, catch_exceptions=False)
    return result.exit_code, result.output + (result.stderr or "")


@pytest.mark.parametrize("path", COMMAND_PATHS, ids=lambda p: " ".join(p) or "beaconpursuit")
def test_help_pages_show_no_label(path):
    code, text = _invoke([*path, "--help"])
    assert code == 0 and "Usage:" in text
    assert raw_labels(text) == []


PORTRAIT = ["portrait", "--n", "3", "--k", "2", "--alpha0", "11*pi/12", "--alpha", "7*pi/12",
            "--start", "0.5,1"]  # fmt: skip
STABILITY_MAP = ["stability-map", "--x", "alpha=0:1:3", "--y", "alpha0=0:1:3", "--n", "3",
                 "--lam", "0.5", "--mu", "1"]  # fmt: skip
STABILITY_PATH = ["stability-path", str(EXAMPLES / "spiral.toml"), "--vary", "lam=0.2:0.8:3"]
DESIGN = ["design", "--n", "3", "--radius", "1"]
EXPORT = ["export", "robotarium", str(EXAMPLES / "robotarium.toml")]

NUMERIC = {
    # command path -> (arguments, {option: a value the library refuses})
    ("portrait",): (PORTRAIT, {"--lam": "1.5", "--mu": "-1", "--k": "9", "--n": "1"}),
    ("stability-map",): (STABILITY_MAP, {"--lam": "1.5", "--mu": "0"}),
    ("stability-path",): (STABILITY_PATH, {"--m": "3"}),
    ("design",): (DESIGN, {"--m": "3", "--lam": "1.5", "--radius": "0"}),
    ("export", "robotarium"): (EXPORT, {"--m": "5", "--radius": "0"}),
}
"""Every command with a numeric option the library checks, and one bad value per option."""
ANY_VALUE = {("stability-map",): {"--m"}}
"""Numeric options that take every value (a map for an m with no equilibrium is all white)."""


def _numeric_options(cmd: click.Command) -> set[str]:
    kinds = (click.types.IntParamType, click.types.FloatParamType)
    return {
        p.opts[-1] if p.opts[-1].startswith("--") else p.opts[0]
        for p in cmd.params
        if isinstance(p, click.Option)
        and isinstance(p.type, kinds)
        and not isinstance(p.type, click.types._NumberRangeBase)
    }


def test_every_library_checked_numeric_option_has_a_bad_value():
    for path, cmd in _commands(cli):
        plain = _numeric_options(cmd)
        if plain:
            assert path in NUMERIC, f"add {' '.join(path)} to NUMERIC"
            assert plain <= set(NUMERIC[path][1]) | ANY_VALUE.get(path, set()), path


@pytest.mark.parametrize(
    ("path", "option"),
    [(path, option) for path, (_, bad) in NUMERIC.items() for option in bad],
    ids=lambda x: x if isinstance(x, str) else " ".join(x),
)
def test_an_error_names_the_option_typed(tmp_path, path, option):
    args, bad = NUMERIC[path]
    out = ["--out", str(tmp_path / {"export": "out", "design": "out.toml"}.get(path[0], "out.png"))]
    code, text = _invoke([*args, *out, option, bad[option]])
    line = text.strip().splitlines()[-1]
    assert code == 2 and line.startswith("error: "), text
    assert option in line and "`" not in line, line
    assert raw_labels(line) == [], line


def test_options_are_found_from_the_click_parameters():
    from beaconpursuit.cli.common import option_names, options_named

    names = option_names(cli.commands["export"])  # a group: its subcommands' options
    assert names["m"] == "--m" and names["los_filter"] == "--los-filter"
    text = options_named("`mu[0]` must be > 0; `lam` and `lamb`", {"mu": "--mu", "lam": "--lam"})
    assert text == "--mu must be > 0; --lam and `lamb`"


BAD_INPUTS = [
    ["run", str(ROOT / "nothing.toml")],
    ["equilibria", str(EXAMPLES / "spiral.toml"), "--branch", "all"],
    ["stability", str(EXAMPLES / "spiral.toml")],
    ["manifold", str(EXAMPLES / "circling.toml")],
    ["stability-path", str(EXAMPLES / "circling.toml"), "--vary", "lam=0.2:0.8:3"],
    ["stability-path", str(EXAMPLES / "spiral.toml"), "--vary", "lam=0:2:3"],
    ["figure", "no-such-figure"],
    ["robustness", str(EXAMPLES / "robotarium.toml"), "--noise", "-1"],
    [*PORTRAIT, "--k", "0", "--out", "{tmp}/p.png"],
    [*DESIGN, "--m", "0", "--out", "{tmp}/d.toml"],
    [*EXPORT, "--m", "0", "--out", "{tmp}/ex"],
]


@pytest.mark.parametrize("args", BAD_INPUTS, ids=lambda a: " ".join(Path(x).name for x in a[:3]))
def test_errors_and_results_of_the_cli_show_no_label(tmp_path, args):
    _, text = _invoke([a.replace("{tmp}", str(tmp_path)) for a in args])
    assert text.strip()
    assert raw_labels(text) == [], text


@pytest.mark.parametrize("name", ["spiral", "circling"])
def test_run_prints_no_label(tmp_path, name):
    short = (EXAMPLES / f"{name}.toml").read_text().replace("t_end = 150.0", "t_end = 15.0")
    scenario = tmp_path / f"{name}.toml"
    scenario.write_text(short)
    code, text = _invoke(["run", str(scenario), "--out", str(tmp_path / "out")])
    assert code == 0, text
    assert "Theorem 1" in text and raw_labels(text) == [], text


def test_spiral_run_says_that_no_equilibrium_exists_and_why(tmp_path):
    code, text = _invoke(["run", str(EXAMPLES / "spiral.toml"), "--out", str(tmp_path)])
    (line,) = [x for x in text.splitlines() if x.startswith("Theorem 1")]
    assert code == 0 and "no circling equilibrium exists for these parameters" in line
    # which conditions of Theorem 1 fail, and what that would mean: not a collision
    assert "the first condition of Theorem 1" in line and "rho_b would be infinite" in line
    assert "the second condition of Theorem 1" in line
    assert "agents 1 and 2, 2 and 3, 3 and 1" in line
    assert "coincide" not in line and "0-1" not in line


def test_agents_are_numbered_from_one_on_screen_and_from_zero_in_json(tmp_path):
    scenario = tmp_path / "spiral.toml"
    short = (EXAMPLES / "spiral.toml").read_text().replace("t_end = 30.0", "t_end = 1.0")
    scenario.write_text(short)
    _, text = _invoke(["run", str(scenario), "--out", str(tmp_path / "a")])
    rows = [line.split("│")[1].strip() for line in text.splitlines() if line.startswith("│")]
    assert rows == ["1", "2", "3"]
    _, text = _invoke(["run", str(scenario), "--json", "--out", str(tmp_path / "b")])
    document = json.loads(text[text.index("{") :])
    assert [row["agent"] for row in document["agents"]] == [0, 1, 2]


def test_figures_show_no_label():
    from beaconpursuit.views.figures import FIGURES, build_figure
    from beaconpursuit.views.figures.scenarios import run_scenario, shipped_scenario

    runs = {}
    for name, spec in FIGURES.items():
        trajectory = None
        if spec.uses_run:
            if spec.scenario not in runs:
                runs[spec.scenario] = run_scenario(shipped_scenario(spec.scenario))
            trajectory = runs[spec.scenario]
        options = {"resolution": 8} if name == "stability-map" else {}
        result = build_figure(name, trajectory=trajectory, **options)
        texts = [t.get_text() for t in result.figure.findobj(matplotlib.text.Text)]
        texts += [result.title, result.caption, *result.meanings.values()]
        found = [(text, raw_labels(text)) for text in texts if raw_labels(text)]
        assert found == [], name


def test_reports_show_no_label(tmp_path):
    from beaconpursuit.views.report import scenario_report

    for name in ("spiral", "circling"):
        for path in scenario_report(EXAMPLES / f"{name}.toml", tmp_path / name):
            if path.suffix in (".md", ".html"):
                text = path.read_text(encoding="utf-8")
                assert raw_labels(text) == [], (path.name, raw_labels(text))


def test_paper_report_shows_no_label(tmp_path):
    from beaconpursuit.views.report import reproduce

    for path in reproduce(tmp_path):
        if path.suffix in (".md", ".html"):
            text = path.read_text(encoding="utf-8")
            assert raw_labels(text) == [], (path.name, sorted(set(raw_labels(text))))
