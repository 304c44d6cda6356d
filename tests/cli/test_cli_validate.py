"""``validate``: every check of ``run`` before it integrates, what would run, no run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from beaconpursuit.cli import EXIT_BAD_INPUT, EXIT_OK, cli
from scenarios import small_scenario

SMALL = small_scenario(t_end=20.0, save_every=7, png=False)


@pytest.fixture
def write(tmp_path):
    def write(text):
        path = tmp_path / "scenario.toml"
        path.write_text(text)
        return str(path)

    return write


def test_validate_says_what_run_would_do_and_does_not_run_it(write, monkeypatch):
    from beaconpursuit.files.scenario import load_scenario
    from beaconpursuit.simulation import simulate as simulate_module

    path = write(SMALL)
    real = simulate_module.simulate(**load_scenario(path).simulate_arguments())
    spans = []
    original = simulate_module.simulate

    def recording(**kwargs):
        spans.append(kwargs["t_span"])
        return original(**kwargs)

    monkeypatch.setattr(simulate_module, "simulate", recording)
    result = CliRunner().invoke(cli, ["validate", path, "--json"])
    assert result.exit_code == EXIT_OK, result.output
    summary = json.loads(result.stdout)
    assert (summary["n"], summary["method"], summary["t_span"]) == (3, "rk4", [0.0, 20.0])
    assert summary["steps"] == 2000 and summary["save_every"] == 7
    assert summary["frames"] == real.times.size
    assert summary["frame_bytes"] == real.states.nbytes + real.times.nbytes
    seconds = summary["seconds"]
    assert 0 < seconds["low"] <= seconds["high"] < 60
    assert seconds["steps_timed"] <= 200  # at most a tenth of the run is integrated
    assert spans and all(t1 <= 2.0 + 1e-12 for _, t1 in spans)
    text = CliRunner().invoke(cli, ["validate", path])
    assert text.exit_code == EXIT_OK
    lines = text.stdout.splitlines()
    assert lines[0].startswith("small: valid scenario")
    assert "2000 steps, 287 saved frames" in lines[1]
    assert lines[2].startswith("memory: ") and lines[3].startswith("time: ")
    quiet = CliRunner().invoke(cli, ["validate", path, "--quiet"])
    assert quiet.exit_code == EXIT_OK and quiet.output == ""


@pytest.mark.parametrize(
    ("change", "line"),
    [
        (("lam = 0.5", "lam = 1.2"), "error: params.lam: must lie in the closed interval"),
        (("t_end = 20.0", "t_end = 20.005"), "must be a whole number of steps"),
        (("t_end = 20.0", "t_end = 1e10"), "error: integrator.save_every: the saved frames need"),
        (("dt = 0.01", "dt = 5.0"), "error: integrator.dt: "),
        (
            ('kind = "ring"\nradius = 1.0', 'kind = "explicit"\nstate = [[0,0,0],[0,0,1],[1,1,0]]'),
            "error: ",
        ),
    ],
)
def test_validate_refuses_what_run_refuses_in_one_line(write, change, line):
    path = write(SMALL.replace(*change))
    validated = CliRunner().invoke(cli, ["validate", path])
    assert validated.exit_code == EXIT_BAD_INPUT, validated.output
    assert validated.stdout == ""
    assert line in validated.stderr and len(validated.stderr.splitlines()) == 1
    ran = CliRunner().invoke(cli, ["run", path, "--out", str(Path(path).parent / "out")])
    assert ran.exit_code == EXIT_BAD_INPUT
    assert ran.stderr == validated.stderr


def test_validate_an_adaptive_method(write):
    path = write(SMALL.replace("save_every = 7", 'save_every = 7\nmethod = "dopri5"'))
    result = CliRunner().invoke(cli, ["validate", path])
    assert result.exit_code == EXIT_OK, result.output
    assert "method dopri5" in result.stdout and "adaptive steps" in result.stdout


def test_validate_counts_the_copies_a_scipy_method_holds(write, monkeypatch):
    """rk45 holds its frames three times over: a memory that fits one copy is refused."""
    from beaconpursuit.simulation import integrate

    path = write(SMALL.replace("save_every = 7", 'save_every = 7\nmethod = "rk45"'))
    one_copy = 287 * (3 * 3 * 8 + 16)
    monkeypatch.setattr(integrate, "available_memory", lambda: 2 * one_copy)
    validated = CliRunner().invoke(cli, ["validate", path])
    assert validated.exit_code == EXIT_BAD_INPUT, validated.output
    assert validated.stderr.startswith("error: integrator.save_every: the saved frames need")
    ran = CliRunner().invoke(cli, ["run", path, "--out", str(Path(path).parent / "out")])
    assert ran.stderr == validated.stderr


@pytest.mark.parametrize("name", ["RK4", "DOPRI5"])
def test_validate_takes_a_method_name_in_any_case_as_run_does(write, monkeypatch, name):
    """simulate resolves "RK4" and "DOPRI5" to the compiled methods, which hold one copy of
    the frames: validate must not count three, nor call them adaptive or scipy's."""
    from beaconpursuit.simulation import integrate

    path = write(SMALL.replace("save_every = 7", f'save_every = 7\nmethod = "{name}"'))
    one_copy = 287 * (3 * 3 * 8 + 16)
    monkeypatch.setattr(integrate, "available_memory", lambda: 2 * one_copy)
    result = CliRunner().invoke(cli, ["validate", path, "--json"])
    assert result.exit_code == EXIT_OK, result.output
    summary = json.loads(result.stdout)
    assert summary["method"] == name.lower()
    assert summary["seconds"]["adaptive"] is (name == "DOPRI5")
