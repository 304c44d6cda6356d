"""The command line: help, version, `run`, JSON output, exit codes, one-line errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from beaconpursuit import __version__
from beaconpursuit.cli import COMMANDS, EXIT_BAD_INPUT, EXIT_OK, EXIT_STOPPED, cli, main
from beaconpursuit.files.store import decode_attrs, read_netcdf
from law_family import needs_lambda_zero, needs_setup
from scenarios import small_scenario

ROOT = Path(__file__).resolve().parents[2]
CIRCLING = ROOT / "examples" / "circling.toml"

SMALL = small_scenario()

CRASH = """
name = "crash"
[params]
n = 3
lam = 0.5
mu = 1.0
alpha = "pi/3"
alpha0 = "pi/4"
[initial]
kind = "explicit"
state = [[1.0, 0.0, "pi"], [0.9, 0.0, 0.0], [-1.0, 0.5, 0.0]]
[time]
t_end = 2.0
[output]
png = false
"""

BAD_INPUT = [
    # (file text, key named in the error line)
    (SMALL.replace("lam = 0.5", "lam = 1.2"), "params.lam: must lie in the closed interval"),
    (SMALL.replace("mu = 1.0", "mu = -2.0"), "params.mu: must be > 0, got -2.0"),
    (SMALL.replace("n = 3", "n = 1"), "params.n: must be an integer >= 2, got 1"),
    (SMALL.replace('alpha = "pi/6"', 'alpha = "pi/"'), "params.alpha: angle expression"),
    (SMALL.replace("[params]", "[params"), "malformed TOML: "),
    (SMALL.replace("save_every = 10", "stepsize = 10"), "integrator.stepsize: unknown key"),
    (SMALL.replace("dt = 0.01", 'method = "euler"'), "integrator.method: must be one of"),
    (SMALL.replace("t_end = 1.0", "t_end = -1.0"), "time.t_end: must be greater than t0"),
    # frames beyond any machine's memory (10^11 x 3 agents), an absurd step count, angles
    # of absurd magnitude: refused before any allocation, loop or file
    (SMALL.replace("t_end = 1.0", "t_end = 1e10"), "integrator.save_every: the saved frames"),
    (
        SMALL.replace("t_end = 1.0", "t_end = 100.0").replace("dt = 0.01", "dt = 1e-9"),
        "integrator.save_every: the saved frames need",
    ),
    (SMALL.replace("dt = 0.01", "dt = 1e-300"), "time.t_end: (t_end - t0) / integrator.dt"),
    (SMALL.replace('alpha = "pi/6"', "alpha = 1e308"), "params.alpha: must be an angle within"),
    (SMALL.replace('alpha0 = "pi/4"', "alpha0 = -1e308"), "params.alpha0: must be an angle"),
    (
        CRASH.replace("[0.9, 0.0, 0.0]", "[1.0, 0.0, 0.0]"),
        "initial.state: agents 1 and 2 coincide",
    ),
    # the [law] table
    (SMALL + '[law]\nname = "no_such_laws:LAW"\n', "law.name: cannot import module"),
    (SMALL + "[law]\ngraph = {step = 3}\n", "law.graph.step: must not be a multiple of n = 3"),
    (SMALL + "[law]\nbeacon_of = [0, 0]\n", "law.beacon_of: must list n = 3 beacons"),
    (SMALL + '[law]\n[[law.beacons]]\nmotion = "spiral"\n', "law.beacons[0].motion: must be"),
    (SMALL + "[law]\nsped = 1\n", "law.sped: unknown key"),
    (
        SMALL.replace("[params]", "[params]\nbeacon = [1.0, 0.0]")
        + '[law]\n[[law.beacons]]\nmotion = "fixed"\n',
        "params.beacon: give the beacon either in [params] beacon or in [[law.beacons]]",
    ),
]


@pytest.fixture
def runner():
    return CliRunner()


@pytest.fixture
def scenario_file(tmp_path):
    def write(text, name="scenario.toml"):
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


def test_registry_builds_the_group():
    assert "run" in COMMANDS
    assert dict(cli.commands) == COMMANDS


def test_help_and_version(runner):
    result = runner.invoke(cli, ["--help"])
    assert result.exit_code == 0
    assert "run" in result.stdout and "exit status 2" in result.stdout
    result = runner.invoke(cli, ["--version"])
    assert result.exit_code == 0 and __version__ in result.stdout
    result = runner.invoke(cli, ["run", "--help"])
    assert result.exit_code == 0
    for words in ("--out", "--json", "collision", "Exit status"):
        assert words in result.stdout


def test_run_writes_netcdf_and_png_and_prints_a_table(runner, scenario_file, tmp_path):
    path = scenario_file(SMALL)
    out = tmp_path / "results"
    result = runner.invoke(cli, ["run", str(path), "--out", str(out)])
    assert result.exit_code == EXIT_OK, result.output
    assert result.stderr == ""
    assert "beacon distance" in result.stdout and "status: success" in result.stdout
    assert (out / "small.nc").is_file() and (out / "small.png").is_file()
    assert f"wrote netcdf: {out / 'small.nc'}" in result.stdout
    attrs = decode_attrs(read_netcdf(out / "small.nc"))
    assert attrs["scenario"]["name"] == "small" and attrs["scenario_source"] == str(path)


def test_default_out_dir_and_output_switches(runner, scenario_file, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = SMALL + '[output]\nnetcdf = false\npng = false\ncsv = true\nname = "table"\n'
    result = runner.invoke(cli, ["run", str(scenario_file(text)), "--json"])
    assert result.exit_code == EXIT_OK, result.output
    summary = json.loads(result.stdout)
    assert summary["files"] == {"csv": str(Path("out") / "small" / "table.csv")}
    assert (tmp_path / "out" / "small" / "table.csv").is_file()
    assert not (tmp_path / "out" / "small" / "table.nc").exists()


def test_output_dir_from_the_scenario(runner, scenario_file, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = SMALL + '[output]\ndir = "elsewhere"\npng = false\n'
    result = runner.invoke(cli, ["run", str(scenario_file(text)), "--json"])
    assert result.exit_code == EXIT_OK, result.output
    assert (tmp_path / "elsewhere" / "small.nc").is_file()


def test_circling_example_converges(runner, tmp_path):
    """Figure 2 from the command line: all beacon distances equal and constant to 1e-6."""
    result = runner.invoke(cli, ["run", str(CIRCLING), "--out", str(tmp_path), "--json"])
    assert result.exit_code == EXIT_OK, result.output
    summary = json.loads(result.stdout)  # nothing else on stdout
    assert summary["status"] == "success" and summary["t_final"] == 150.0
    assert summary["seed"] == 19 and summary["n"] == 10
    assert summary["beacon_distance"]["spread"] < 1e-6
    radius = summary["agents"][0]["beacon_distance"]
    for row in summary["agents"]:
        assert row["orbit_radius"] == pytest.approx(radius, rel=1e-6)
    ds = read_netcdf(summary["files"]["netcdf"])
    last = ds["rho_b"].sel(time=slice(130.0, None)).to_numpy()
    assert np.ptp(last) < 1e-6
    assert Path(summary["files"]["png"]).stat().st_size > 10_000


def test_collision_is_reported_with_exit_code_1(runner, scenario_file, tmp_path):
    path = scenario_file(CRASH)
    result = runner.invoke(cli, ["run", str(path), "--out", str(tmp_path), "--json"])
    assert result.exit_code == EXIT_STOPPED
    summary = json.loads(result.stdout)
    assert summary["status"] == "collision"
    assert summary["collision"]["agents"] == [0, 1]
    assert (tmp_path / "crash.nc").is_file()  # the partial run is still written
    table = runner.invoke(cli, ["run", str(path), "--out", str(tmp_path), "--force"])
    assert table.exit_code == EXIT_STOPPED and "status: collision" in table.stdout


@pytest.mark.parametrize(("text", "words"), BAD_INPUT, ids=[w for _, w in BAD_INPUT])
def test_bad_input_is_one_line_and_exit_code_2(runner, scenario_file, tmp_path, text, words):
    result = runner.invoke(cli, ["run", str(scenario_file(text)), "--out", str(tmp_path)])
    assert result.exit_code == EXIT_BAD_INPUT
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert words in lines[0]
    assert not list(tmp_path.glob("*.nc"))


def test_run_checks_everything_before_it_writes_a_file(
    runner, scenario_file, tmp_path, monkeypatch
):
    from beaconpursuit.errors import InvalidParameterError
    from beaconpursuit.theory import equilibria as equilibria

    def fails(*args, **kwargs):
        raise InvalidParameterError("`state` cannot be matched")

    monkeypatch.setattr(equilibria, "identify_equilibrium", fails)
    result = runner.invoke(cli, ["run", str(scenario_file(SMALL)), "--out", str(tmp_path / "o")])
    assert result.exit_code == EXIT_BAD_INPUT
    assert result.stderr.splitlines() == ["error: `state` cannot be matched"]
    assert not (tmp_path / "o").exists()


def test_the_size_error_names_the_memory_and_how_to_reduce_it(runner, scenario_file, monkeypatch):
    from beaconpursuit.simulation import integrate

    monkeypatch.setattr(integrate, "available_memory", lambda: 10**5)
    text = SMALL.replace("t_end = 1.0", "t_end = 100.0").replace("save_every = 10", "")
    result = runner.invoke(cli, ["run", str(scenario_file(text))])
    assert result.exit_code == EXIT_BAD_INPUT
    # 10,001 frames of 3 agents: 8 bytes x 3 x 3 a frame, and 16 for its time and step
    assert result.stderr.splitlines() == [
        "error: integrator.save_every: the saved frames need 880 kB (1e+04 frames of 3 agents), "
        "more than the 100 kB of memory available; raise integrator.save_every (now 1), shorten "
        "time.t_end or take a larger integrator.dt"
    ]


def test_missing_file_and_usage_errors(runner, tmp_path):
    for args, words in [
        (["run", str(tmp_path / "nope.toml")], "scenario file not found"),
        (["run"], "Missing argument 'SCENARIO'"),
        (["frobnicate"], "No such command 'frobnicate'"),
        (["run", str(CIRCLING), "--bogus"], "No such option '--bogus'"),
    ]:
        result = runner.invoke(cli, args)
        assert result.exit_code == EXIT_BAD_INPUT, args
        lines = result.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0]


def test_unwritable_out_dir(runner, scenario_file, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    result = runner.invoke(cli, ["run", str(scenario_file(SMALL)), "--out", str(blocker)])
    assert result.exit_code == EXIT_BAD_INPUT
    assert result.stderr.startswith("error: cannot write results to")


def test_main_exits_with_the_code(scenario_file):
    with pytest.raises(SystemExit) as info:
        main(["run", str(scenario_file(SMALL.replace("lam = 0.5", "lam = 2")))])
    assert info.value.code == EXIT_BAD_INPUT


# -- real processes ------------------------------------------------------------------------------


def _run(args, cwd):
    env = {**os.environ, "PYTHONWARNINGS": "error"}
    return subprocess.run(args, capture_output=True, text=True, cwd=cwd, env=env, timeout=120)


def test_python_m_bad_input_is_one_line_no_traceback(scenario_file, tmp_path):
    path = scenario_file(SMALL.replace("lam = 0.5", "lam = 1.2"))
    proc = _run([sys.executable, "-m", "beaconpursuit", "run", str(path)], tmp_path)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.splitlines() == [
        "error: params.lam: must lie in the closed interval [0, 1], got 1.2"
    ]


def test_python_m_run_and_json(scenario_file, tmp_path):
    path = scenario_file(SMALL + "[output]\npng = false\n")
    proc = _run([sys.executable, "-m", "beaconpursuit", "run", str(path), "--json"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["status"] == "success"
    assert (tmp_path / "out" / "small" / "small.nc").is_file()


def test_console_script(tmp_path):
    script = Path(sys.executable).with_name("beaconpursuit")
    if not script.exists():
        pytest.skip("the console script is not installed next to this interpreter")
    proc = _run([str(script), "--help"], tmp_path)
    assert proc.returncode == 0 and "Commands:" in proc.stdout
    proc = _run([str(script), "run", str(tmp_path / "missing.toml")], tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [
        f"error: scenario file not found: '{tmp_path}/missing.toml'"
    ]


def test_help_imports_nothing_heavy(tmp_path):
    code = (
        "import sys; from beaconpursuit.cli import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        "heavy = ('numpy', 'numba', 'scipy', 'matplotlib', 'xarray', 'rich')\n"
        "print(sorted(m for m in heavy if m in sys.modules), file=sys.stderr)"
    )
    proc = _run([sys.executable, "-c", code], tmp_path)
    assert proc.returncode == 0
    assert proc.stderr.strip() == "[]"


# -- Theorem 1 on the command line -------------------------------------------------------------


def test_equilibria_table_and_json(runner):
    result = runner.invoke(cli, ["equilibria", str(CIRCLING)])
    assert result.exit_code == EXIT_OK, result.output
    assert "1.12909677" in result.output and "ccw" in result.output and "cw" in result.output
    result = runner.invoke(cli, ["equilibria", str(CIRCLING), "--json"])
    rows = json.loads(result.stdout)
    # leftmost branch of Figure 2: m = 1..9 without 5 (coincident agents), each in both directions
    assert sorted((r["direction"], r["m"]) for r in rows) == sorted(
        [(1, m) for m in (1, 2, 3, 4, 6, 7, 8, 9)]
        + [(-1, m) for m in (11, 12, 13, 14, 16, 17, 18, 19)]
    )
    limited = json.loads(
        runner.invoke(
            cli, ["equilibria", str(CIRCLING), "--branch", "all", "--limit", "5", "--json"]
        ).stdout
    )
    assert len(limited) == 5


def test_equilibria_none_for_figure_4(runner):
    result = runner.invoke(cli, ["equilibria", str(ROOT / "examples" / "spiral.toml")])
    assert result.exit_code == EXIT_OK
    assert "no circling equilibrium" in result.output
    assert (
        json.loads(
            runner.invoke(
                cli, ["equilibria", str(ROOT / "examples" / "spiral.toml"), "--json"]
            ).output
        )
        == []
    )


def test_equilibria_bad_input(runner, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL.replace("lam = 0.5", "lam = 1.2"))
    result = runner.invoke(cli, ["equilibria", str(bad)])
    assert result.exit_code == EXIT_BAD_INPUT
    assert result.output.strip().startswith("error: params.lam")
    het = tmp_path / "het.toml"
    het.write_text(SMALL.replace('alpha0 = "pi/4"', "alpha_b = [0.1, 0.2, 0.3]"))
    result = runner.invoke(cli, ["equilibria", str(het)])
    assert result.exit_code == EXIT_BAD_INPUT
    assert "A1-A3" in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_run_names_the_equilibrium_reached(runner, tmp_path):
    result = runner.invoke(cli, ["run", str(CIRCLING), "--out", str(tmp_path), "--json"])
    summary = json.loads(result.output)
    eq = summary["equilibrium"]
    assert eq["reached"] is True
    assert eq["predicted"]["m"] == 2 and eq["predicted"]["direction"] == 1
    assert abs(eq["predicted"]["rho_b"] - eq["simulated_rho_b"]) < 1e-6
    text = runner.invoke(cli, ["run", str(CIRCLING), "--out", str(tmp_path), "--force"]).output
    assert "Theorem 1: reached the circling equilibrium ccw" in text


def test_bench_finds_the_suite_of_the_checkout(monkeypatch):
    from beaconpursuit.cli.bench import _find_suite

    monkeypatch.chdir(ROOT)
    assert _find_suite(None) == str(ROOT / "benchmarks" / "suite.py")
    assert _find_suite(str(ROOT)) == str(ROOT / "benchmarks" / "suite.py")


def test_bench_refuses_a_folder_without_the_suite(monkeypatch, tmp_path):
    from beaconpursuit.cli import bench

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(bench, "_find_suite", lambda start: None)
    result = CliRunner().invoke(cli, ["bench", "--quick"])
    assert result.exit_code == EXIT_BAD_INPUT
    assert result.output.strip() == (
        "error: no benchmarks/suite.py here: run from a source checkout or pass --repo DIR"
    )


@pytest.mark.parametrize(
    "args",
    [
        ["design", "--n", "3", "--radius", "1", "--alpha", "1e308", "--out", "d.toml"],
        ["design", "--n", "3", "--radius", "1", "--alpha0", "-1e7", "--out", "d.toml"],
        ["stability-map", "--x", "lam=0.1:0.9:5", "--y", "mu=1:2:4", "--n", "3", "--m", "1",
         "--alpha", "1e308", "--alpha0", "1"],
        ["stability-map", "--x", "alpha=0:1e308:5", "--y", "alpha0=-pi:pi:4", "--n", "3",
         "--m", "1", "--lam", "0.5"],
    ],
    ids=["design-alpha", "design-alpha0", "map-alpha", "map-axis"],
)  # fmt: skip
def test_angle_options_beyond_the_bound_are_one_line(runner, tmp_path, monkeypatch, args):
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(cli, args)
    assert result.exit_code == EXIT_BAD_INPUT
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and "must be an angle within +-1e+06 rad" in lines[0]
    assert list(tmp_path.iterdir()) == []


# -- the law family ------------------------------------------------------------------------------

LAW_EXAMPLES = {
    # example -> the line that says which assumption of the closed forms fails
    "moving_beacon": "closed forms do not apply: the beacon moves (circle)",
    "two_beacons": "closed forms do not apply: there are 2 beacons",
    "lambda_zero": "closed forms do not apply: lambda = 0 lies outside the open interval (0, 1)",
}


@needs_setup
@pytest.mark.parametrize(
    "name",
    [pytest.param(n, marks=needs_lambda_zero) if n == "lambda_zero" else n for n in LAW_EXAMPLES],
)
def test_the_law_examples_run_and_say_why_no_closed_form(runner, tmp_path, name):
    from beaconpursuit.files.scenario import load_scenario

    path = ROOT / "examples" / f"{name}.toml"
    result = runner.invoke(cli, ["run", str(path), "--out", str(tmp_path)])
    assert result.exit_code == EXIT_OK, result.output
    assert LAW_EXAMPLES[name] in result.stdout.splitlines()
    assert "predicted rho_b" not in result.stdout and "Theorem 1" not in result.stdout
    summary = json.loads(
        runner.invoke(cli, ["run", str(path), "--out", str(tmp_path), "--force", "--json"]).stdout
    )
    assert summary["equilibrium"] is None
    assert LAW_EXAMPLES[name].endswith(summary["closed_forms"])
    # each group's mean distance to its beacon, from the file's last frame and the motions
    s = load_scenario(path)
    ds = read_netcdf(summary["files"]["netcdf"])
    end = np.c_[ds["x"].to_numpy()[-1], ds["y"].to_numpy()[-1]]
    beacons = s.setup.beacons or (None,)
    of = np.array(s.setup.beacon_of or [0] * s.params.n)
    for group in summary["beacon_groups"]:
        k = group["beacon"]
        at = s.params.beacon if beacons[k] is None else beacons[k].position(summary["t_final"])
        members = np.flatnonzero(of == k)
        assert group["agents"] == members.tolist()
        d = np.hypot(*(end[members] - at).T)
        assert group["mean_distance"] == pytest.approx(d.mean(), rel=1e-12)
        line = f"beacon {k + 1} ({group['motion']}, at "
        assert any(
            x.startswith(line) and f"{d.mean():.9g}" in x for x in result.stdout.splitlines()
        )
    assert len(summary["beacon_groups"]) == len(beacons)


@needs_setup
def test_a_relabelled_ring_about_a_placed_beacon_is_compared_with_theorem_1(
    runner, scenario_file, tmp_path
):
    # agents 1 -> 3 -> 2 -> 1: one cycle through all, so the closed forms hold
    text = SMALL + '[law]\ngraph = {step = 2}\n[[law.beacons]]\nmotion = "fixed"\nat = [1.0, 0.5]\n'
    out = str(tmp_path / "out")
    result = runner.invoke(cli, ["run", str(scenario_file(text)), "--json", "--out", out])
    assert result.exit_code == EXIT_OK, result.output
    summary = json.loads(result.stdout)
    assert "closed_forms" not in summary and summary["equilibrium"] is not None


@needs_setup
def test_two_beacons_first_group_settles_on_theorem_1s_circle_for_three(runner, tmp_path):
    """docs/law_family.md: agents 1-3 pursue only within their group about beacon 1, so they
    are the paper's system for n = 3 and end on Theorem 1's circle, radius 0.828427."""
    import math

    from beaconpursuit.params import PursuitParams
    from beaconpursuit.theory.equilibria import find_equilibria

    path = ROOT / "examples" / "two_beacons.toml"
    result = runner.invoke(cli, ["run", str(path), "--out", str(tmp_path), "--json"])
    assert result.exit_code == EXIT_OK, result.output
    first = json.loads(result.stdout)["beacon_groups"][0]
    assert first["agents"] == [0, 1, 2] and first["position"] == [-3.0, 0.0]
    three = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=math.pi / 4, alpha=math.pi / 6)
    radii = [eq.rho_b for eq in find_equilibria(three, branch="all")]
    nearest = min(radii, key=lambda r: abs(r - first["mean_distance"]))
    assert abs(first["mean_distance"] - nearest) < 1e-6 and first["spread"] < 1e-6
    assert f"{nearest:.6f}" == "0.828427"


@needs_setup
def test_validate_names_the_law_graph_and_beacons(runner):
    result = runner.invoke(cli, ["validate", str(ROOT / "examples" / "two_beacons.toml")])
    assert result.exit_code == EXIT_OK, result.output
    assert (
        "law: the paper's law on the successor map 1->2, 2->3, 3->1, 4->5, 5->6, 6->1, "
        "2 beacons (fixed, fixed)"
    ) in result.stdout.splitlines()
    data = json.loads(
        runner.invoke(
            cli, ["validate", str(ROOT / "examples" / "two_beacons.toml"), "--json"]
        ).stdout
    )
    assert data["law"]["beacon_of"] == [0, 0, 0, 1, 1, 1]
    assert data["closed_forms"] == "there are 2 beacons"
