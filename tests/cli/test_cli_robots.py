"""`beaconpursuit export robotarium` and `beaconpursuit robustness`.

The files and numbers the commands give are the robots wing's: the export is held against a
direct call of export_robotarium, the sweep against robustness_sweep with the same seed.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from beaconpursuit.cli import COMMANDS, EXIT_BAD_INPUT, EXIT_OK, cli
from beaconpursuit.cli.robots import _DISTURBANCES
from beaconpursuit.files.scenario import load_scenario, parse_scenario
from beaconpursuit.robots import DISTURBANCE_KINDS, export_robotarium, robustness_sweep

ROOT = Path(__file__).resolve().parents[2]
ROBOTARIUM = ROOT / "examples" / "robotarium.toml"
FILES = ("main.py", "beacon_controller.py", "design.json")

# Three robots on a ring about the beacon; at level 1 the beacon jumps onto robot 0 at t = 0.
JUMP = """
name = "jump"
[params]
n = 3
lam = 0.5
mu = 1.0
alpha = "pi/6"
alpha0 = "pi/2"
[initial]
kind = "ring"
radius = 1.0
[time]
t_end = 10.0
[integrator]
dt = 0.05
[robustness]
seed = 3
[robustness.beacon]
jump = [1.0, 0.0]
jump_time = 0.0
"""


@pytest.fixture
def runner():
    return CliRunner()


def one_error_line(result, *fragments):
    """Exit 2, nothing on stdout and exactly one line `error: ...` holding every fragment."""
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


def test_commands_are_registered_and_disturbances_match_the_robots():
    assert "export" in COMMANDS and "robustness" in COMMANDS
    assert "robotarium" in cli.commands["export"].commands
    assert tuple(_DISTURBANCES) == tuple(DISTURBANCE_KINDS)


def test_help_imports_nothing_heavy():
    code = (
        "import sys; from beaconpursuit.cli import main\n"
        "for args in (['export', '--help'], ['export', 'robotarium', '--help'],"
        " ['robustness', '--help']):\n"
        "    try:\n        main(args)\n    except SystemExit:\n        pass\n"
        "heavy = ('numpy', 'numba', 'scipy', 'matplotlib', 'xarray', 'rich')\n"
        "print(sorted(m for m in heavy if m in sys.modules), file=sys.stderr)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.count("Usage: beaconpursuit") == 3
    assert "--speed-spread LEVELS" in proc.stdout and "--los-filter TAU" in proc.stdout
    assert proc.stderr.strip() == "[]"


# -- beaconpursuit export robotarium -----------------------------------------------------------


@pytest.fixture(scope="module")
def numpy_only(tmp_path_factory):
    """A folder holding numpy and nothing else, for an interpreter started with -I -S."""
    site = tmp_path_factory.mktemp("numpy_only")
    root = Path(np.__file__).resolve().parent
    os.symlink(root, site / "numpy")
    if (root.parent / "numpy.libs").is_dir():
        os.symlink(root.parent / "numpy.libs", site / "numpy.libs")
    return site


def test_export_writes_the_files_of_export_robotarium(runner, tmp_path):
    out = tmp_path / "upload"
    args = ["export", "robotarium", str(ROBOTARIUM), "--out", str(out), "--duration", "5"]
    result = runner.invoke(cli, [*args, "--seed", "4", "--los-filter", "0.3"])
    assert result.exit_code == EXIT_OK, result.output
    lines = result.stdout.splitlines()
    assert lines[:3] == [
        f"wrote experiment: {out / 'main.py'}",
        f"wrote controller: {out / 'beacon_controller.py'}",
        f"wrote design: {out / 'design.json'}",
    ]
    assert lines[3].startswith("robotarium: 5 robots, radius 0.5 m, speed 0.0900901 m/s")
    assert "m = 1 (ccw), spectral abscissa -0.0721868 1/s; 152 iterations" in lines[3]
    direct = export_robotarium(
        load_scenario(ROBOTARIUM), tmp_path / "direct", duration=5.0, seed=4, los_filter=0.3
    )
    for name, path in zip(FILES, direct, strict=True):
        assert (out / name).read_text() == path.read_text(), name


def test_exported_controller_runs_with_numpy_only(runner, tmp_path, numpy_only):
    args = ["export", "robotarium", "--robots", "4", "--out", str(tmp_path), "--duration", "3"]
    assert runner.invoke(cli, args).exit_code == EXIT_OK
    code = f"""
        import sys
        sys.path[:] = [p for p in sys.path if 'site-packages' not in p and p != '']
        sys.path[:0] = [{str(tmp_path)!r}, {str(numpy_only)!r}]
        import beacon_controller
        error, controller = beacon_controller.check()
        allowed = sys.stdlib_module_names | {{'__main__', 'numpy', 'beacon_controller'}}
        foreign = sorted(m for m in sys.modules if m.split('.')[0] not in allowed)
        print(error, controller.steps, foreign)
    """
    proc = subprocess.run(
        [sys.executable, "-I", "-S", "-c", textwrap.dedent(code)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        env={"PATH": os.environ.get("PATH", "")},
    )
    assert proc.returncode == 0, proc.stderr
    error, steps, foreign = proc.stdout.split(maxsplit=2)
    assert math.isfinite(float(error)) and int(steps) == 91
    assert foreign.strip() == "[]"


def test_export_options_reach_the_design(runner, tmp_path):
    args = ["export", "robotarium", "--robots", "4", "--out", str(tmp_path), "--radius", "0.6"]
    args += ["--speed", "0.08", "--m", "1", "--perturbation", "0.05", "--seed", "3"]
    result = runner.invoke(cli, [*args, "--duration", "10"])
    assert result.exit_code == EXIT_OK, result.output
    meta = json.loads((tmp_path / "design.json").read_text())
    assert meta["design"]["radius"] == 0.6 and meta["design"]["m"] == 1
    assert meta["controller"]["speed"] == 0.08 and meta["controller"]["n"] == 4
    assert meta["perturbation"] == 0.05 and meta["seed"] == 3 and meta["iterations"] == 304
    again = runner.invoke(cli, args)
    one_error_line(again, "main.py' exists already", "pass --force to replace it")
    assert runner.invoke(cli, [*args, "--force"]).exit_code == EXIT_OK


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["examples/spiral.toml"], ("no stable circling equilibrium",)),
        (["examples/circling.toml"], ("circling.toml: the parameters must satisfy A1-A4",)),
        ([], ("give SCENARIO or --robots N",)),
        (["examples/robotarium.toml", "--robots", "5"], ("not both",)),
        (["examples/nope.toml"], ("scenario file not found",)),
        (["--robots", "4", "--radius", "3"], ("does not fit the arena",)),
        (["--robots", "4", "--speed", "3"], ("--speed must lie in (0, 0.2) m/s",)),
        (["--robots", "1"], ("'--robots'", "x>=2")),
        (["--robots", "12", "--perturbation", "0.9"], ("lower --perturbation",)),
        (["--robots", "4", "--duration", "0"], ("'--duration'",)),
    ],
)
def test_export_bad_input_is_one_line(runner, tmp_path, monkeypatch, args, fragments):
    monkeypatch.chdir(ROOT)
    result = runner.invoke(cli, ["export", "robotarium", *args, "--out", str(tmp_path / "x")])
    one_error_line(result, *fragments)
    assert not (tmp_path / "x").exists()


def test_export_without_a_subcommand_is_a_usage_error(runner):
    one_error_line(runner.invoke(cli, ["export"]), "Missing command", "export --help")


# -- beaconpursuit robustness ------------------------------------------------------------------


def test_robustness_json_equals_the_sweep(runner, tmp_path):
    args = ["robustness", str(ROBOTARIUM), "--delay", "0,1", "--seed", "5", "--duration", "40"]
    result = runner.invoke(cli, [*args, "--window", "10", "--out", str(tmp_path), "--json"])
    assert result.exit_code == EXIT_OK, result.output
    document = json.loads(result.stdout)
    figure = tmp_path / "robotarium-robustness-delay.png"
    assert document.pop("files") == {"figure": str(figure)}
    assert figure.stat().st_size > 10_000
    direct = robustness_sweep(
        load_scenario(ROBOTARIUM), "delay", [0.0, 1.0], seed=5, duration=40.0, window=10.0
    )
    assert document == json.loads(json.dumps(direct.to_dict()))
    assert [row["status"] for row in document["rows"]] == ["ok", "ok"]


def test_robustness_table_from_the_scenarios_sweep(runner, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = ["robustness", str(ROBOTARIUM), "--duration", "15", "--window", "5"]
    result = runner.invoke(cli, args)
    assert result.exit_code == EXIT_OK, result.output
    text = result.stdout
    assert "robotarium: noise [rad] at 6 levels" in text and "seed 11" in text
    assert "reference (undisturbed): radius" in text and "window 5 of 15" in text
    for word in ("radius error (RMS)", "settling time", "limits active", "0.08"):
        assert word in text
    path = Path("out") / "robotarium" / "robotarium-robustness-noise.png"
    assert f"wrote figure: {path}" in text and (tmp_path / path).is_file()


def test_robustness_exits_0_when_a_level_collides(runner, tmp_path):
    scenario = tmp_path / "jump.toml"
    scenario.write_text(JUMP)
    args = ["robustness", str(scenario), "--beacon-jump", "0,1", "--out", str(tmp_path)]
    result = runner.invoke(cli, [*args, "--json"])
    assert result.exit_code == EXIT_OK, result.output
    rows = json.loads(result.stdout)["rows"]
    assert [r["status"] for r in rows] == ["ok", "collision"]
    assert rows[1]["radius_error"] is None and "robot-beacon" in rows[1]["message"]
    table = runner.invoke(cli, [*args, "--force"])
    assert table.exit_code == EXIT_OK
    assert "collision" in table.stdout and "breaks at beacon_jump = 1" in table.stdout


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["examples/circling.toml"], ("circling.toml: name a disturbance", "[robustness.sweep]")),
        (["examples/robotarium.toml", "--noise", "0,1", "--delay", "1"], ("--noise and --delay",)),
        (["examples/robotarium.toml", "--noise", "0:1"], ("--noise must be 'start:stop:count'",)),
        (["examples/robotarium.toml", "--period", "0,1"], ("--period must be > 0",)),
        (["examples/robotarium.toml", "--delay", "1", "--window", "-1"], ("'--window'",)),
        (["examples/nope.toml", "--delay", "1"], ("scenario file not found",)),
    ],
)
def test_robustness_bad_input_is_one_line(runner, tmp_path, monkeypatch, args, fragments):
    monkeypatch.chdir(ROOT)
    result = runner.invoke(cli, ["robustness", *args, "--out", str(tmp_path / "x")])
    one_error_line(result, *fragments)
    assert not (tmp_path / "x").exists()


def test_robustness_names_the_scenarios_bad_sweep(runner, tmp_path):
    text = JUMP + '[robustness.sweep]\ndisturbance = "delay"\nlevels = [0.0, 1.0]\n'
    parse_scenario(text)  # valid as a scenario
    scenario = tmp_path / "s.toml"
    scenario.write_text(text.replace("[0.0, 1.0]", "[0.0, -1.0]"))
    one_error_line(runner.invoke(cli, ["robustness", str(scenario)]), "robustness.sweep.levels")
